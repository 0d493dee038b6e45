//! Rows of a frame without a gradient: TRILIN over the picked blocks of a
//! plane, then the plane's projection (Eq. 1 compositing, MIP, MinIP, x-ray,
//! first opaque).

use super::*;

/// Where [`Pipeline::interpolate_plane`] writes.
pub(super) struct PlaneOut<'a> {
    pub(super) samples: &'a mut [u32],
    pub(super) bmax: &'a mut [u32],
    /// Compositing with skipping: per block of rays, a bit per slice whose
    /// block maximum reaches the first visible sample (`nb × words`).
    pub(super) vmask: &'a mut [u64],
    pub(super) live: &'a mut [(usize, usize)],
    /// With [`Select::Mip`]: every ray's running maximum (reset here).
    pub(super) mip: &'a mut [u32],
}

impl Pipeline {
    /// TRILIN for rays `a .. a + out.len()` of slice `s` from the PRP pair
    /// `(cur, up, cols)`; returns the number of samples.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn trilin_run(
        &self,
        geo: &Geo,
        st: crate::template::Step,
        (cur, up, cols): (&[u16], &[u16], usize),
        j: usize,
        s: usize,
        a: usize,
        out: &mut [u32],
    ) -> u64 {
        let f0 = &cur[s * cols + a..(s + 1) * cols];
        let f1 = &up[s * cols + a..(s + 1) * cols];
        let b0 = &cur[(s + 1) * cols + a..(s + 2) * cols];
        let b1 = &up[(s + 1) * cols + a..(s + 2) * cols];
        if let Some(p) = &geo.persp {
            // Relative weights: X per ray, Y per PRP row.
            let wy = p.t.y.weight(s, j);
            let wx = p.wx(s, a, out.len());
            self.trilin
                .eval_row_wx(self.options.isa, f0, f1, b0, b1, geo.tp.offset, wx, wy, out);
            return out.len() as u64;
        }
        self.trilin.eval_row(
            self.options.isa,
            f0,
            f1,
            b0,
            b1,
            geo.tp.offset,
            st.wx,
            st.wy,
            out,
        );
        out.len() as u64
    }

    /// TRILIN over one PRP pair (`cur`: PRP `j`, `up`: PRP `j + 1`):
    /// `out.samples[s * wb + r]`, the block maxima `out.bmax` (compositing
    /// with skipping) and the live rays of each slice `out.live`.
    ///
    /// `sel` chooses the blocks of rays interpolated (see [`Select`]); the
    /// others hold 0, or with `sparse` are left unwritten (their maxima are
    /// 0 and nothing reads them).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn interpolate_plane(
        &self,
        geo: &Geo,
        j: usize,
        cur: &[u16],
        up: &[u16],
        sel: Select,
        sparse: bool,
        out: PlaneOut,
        ops: &mut Ops,
    ) {
        let PlaneOut {
            samples,
            bmax,
            vmask,
            live,
            mip,
        } = out;
        // MIP: each block's smallest running maximum (over all its rays, at
        // most the smallest over those a slice reaches).
        let mut floor = Vec::new();
        if matches!(sel, Select::Mip { .. }) {
            mip.fill(0);
            floor = vec![0u32; wb_blocks(geo.wb)];
        }
        let nb = wb_blocks(geo.wb);
        let (wb, nw) = (geo.wb, geo.nw);
        let cols = wb + 1;
        let mut evaluated = 0u64;
        let need_bmax =
            self.options.skip && matches!(self.projection, RtlProjection::Composite { .. });
        let words = nw.div_ceil(64);
        if need_bmax {
            vmask.fill(0);
        }
        // The blocks a selection picks in a slice, one bit each.
        let mut pick = vec![0u64; nb.div_ceil(64)];
        for s in 0..nw {
            let row = &mut samples[s * wb..(s + 1) * wb];
            let (lo, hi) = if !self.options.skip {
                (0, wb)
            } else if geo.rows_live(j, s) {
                geo.live_range(s)
            } else {
                (0, 0)
            };
            live[s] = (lo, hi);
            if !sparse {
                row[..lo].fill(0);
                row[hi..].fill(0);
            }
            let st = geo.tp.steps.get(s).copied().unwrap_or_default();
            let m = &mut bmax[s * nb..(s + 1) * nb];
            if need_bmax {
                m.fill(0);
            }
            // The blocks a selection may pick, and whether it picks `b`.
            let (blo, bhi) = (lo / BLOCK, hi.div_ceil(BLOCK));
            let (from, to) = match sel {
                _ if lo >= hi && !matches!(sel, Select::Needed { .. }) => continue,
                Select::Needed { .. } => (0, nb),
                _ => (blo, bhi),
            };
            if let Select::Mip { tok, g, cmax, umax } = sel {
                // The blocks that may raise a running maximum: a sample is
                // at most its largest voxel × 2^G, so a block whose voxels
                // stay at or below the smallest running maximum of its rays
                // (`floor`, kept per block) cannot raise any. All of a
                // slice's blocks are compared first (a block's floor
                // changes only when the block itself is interpolated), as
                // bits, then their runs are interpolated.
                let rows = [
                    &cmax[s * nb..(s + 1) * nb],
                    &cmax[(s + 1) * nb..(s + 2) * nb],
                    &umax[s * nb..(s + 1) * nb],
                    &umax[(s + 1) * nb..(s + 2) * nb],
                ];
                raising_bits(tok, rows, &floor, g, &mut pick);
                for (start, b, picked) in Runs::new(&pick, blo, bhi) {
                    if !picked {
                        continue;
                    }
                    let (a, e) = ((start * BLOCK).max(lo), (b * BLOCK).min(hi));
                    let cb = (cur, up, cols);
                    evaluated += self.trilin_run(geo, st, cb, j, s, a, &mut row[a..e]);
                    for (m, &x) in mip[a..e].iter_mut().zip(&row[a..e]) {
                        *m = (*m).max(x);
                    }
                    for (bb, f) in floor.iter_mut().enumerate().take(b).skip(start) {
                        let rays = &mip[bb * BLOCK..((bb + 1) * BLOCK).min(wb)];
                        // A whole block as a fixed-size array: the fold
                        // becomes a vector min without a loop.
                        *f = match <&[u32; BLOCK]>::try_from(rays) {
                            Ok(r) => r.iter().fold(u32::MAX, |x, &y| x.min(y)),
                            Err(_) => rays.iter().fold(u32::MAX, |x, &y| x.min(y)),
                        };
                    }
                }
                continue;
            }
            sel.mask(s, nb, &mut pick);
            for (start, b, picked) in Runs::new(&pick, from, to) {
                let (x0, x1) = (start * BLOCK, (b * BLOCK).min(wb));
                let (a, e) = (x0.max(lo), x1.min(hi));
                if picked {
                    if a < e {
                        row[x0..a].fill(0);
                        row[e..x1].fill(0);
                        let cb = (cur, up, cols);
                        evaluated += self.trilin_run(geo, st, cb, j, s, a, &mut row[a..e]);
                        if need_bmax {
                            block_max(row, m, start, b);
                            for (bb, &x) in m.iter().enumerate().take(b).skip(start) {
                                if x >= geo.first_visible {
                                    vmask[bb * words + s / 64] |= 1 << (s % 64);
                                }
                            }
                        }
                    } else {
                        row[x0..x1].fill(0);
                    }
                } else if !sparse && a < e {
                    row[a..e].fill(0);
                }
            }
        }
        ops.count("trilin", evaluated);
        ops.samples_skipped += (nw * wb) as u64 - evaluated;
    }

    /// The projection tree of every ray of one PRP; appends `wb` roots.
    ///
    /// Rays are processed in blocks of [`BLOCK`]: the tree is reduced level by
    /// level over rows of a block (node `k` of a level combines rows `2k` and
    /// `2k + 1`, the same association as a per-ray tree), which keeps the
    /// working set in cache and the inner loops over adjacent rays.
    #[inline(always)]
    pub(super) fn project_plane(
        &self,
        geo: &Geo,
        j: usize,
        sc: &mut Scratch,
        npad: usize,
        out: &mut Vec<[u64; 4]>,
        ops: &mut Ops,
    ) {
        let (samples, bmax, store, level) = (&sc.samples, &sc.bmax, &mut sc.store, &mut sc.leaves);
        let (vmask, words) = (&sc.vmask, geo.nw.div_ceil(64));
        let (live, mip) = (&sc.live, &sc.mip);
        let nb = wb_blocks(geo.wb);
        let (wb, nw) = (geo.wb, geo.nw);
        let mut tree = TreeOps::default();
        match &self.projection {
            RtlProjection::Composite {
                classify,
                quant,
                tree_bits,
                ..
            } => {
                // The tree's nodes work at `tree_bits`; CLASSIFY's leaves
                // (`alpha_bits`) are shifted up on entry, exactly.
                let a = *tree_bits;
                let widen = a - classify.params().alpha_bits;
                let one = 1u32 << a;
                let skip = self.options.skip;
                let skip_zero = skip && classify.zero_is_transparent();
                let mut lookups = 0u64;
                // Rows of a block live in `store`; a level is a list of row
                // handles, `None` for a row that is transparent in every ray of
                // the block (an identity node: the other child passes through
                // unchanged, exactly). Without `skip` every row is stored and
                // every node evaluated.
                let first_visible = classify.first_visible_sample();
                // With `skip` the tree is built as the rows stream in, and the
                // rays already opaque take transparent samples ([`StreamTree`]).
                let mut stream = StreamTree::new(npad);
                let tok = self.options.isa.avx2();
                for r0 in (0..wb).step_by(BLOCK) {
                    let bw = BLOCK.min(wb - r0);
                    let na = NodeArgs {
                        bw,
                        one,
                        a,
                        quant: *quant,
                        tok,
                    };
                    let all = (1u32 << bw) - 1;
                    level.clear();
                    stream.reset();
                    let b = r0 / BLOCK;
                    // Masks mark the slices reaching the first visible
                    // sample; when 0 is visible every slice is visited.
                    let bits =
                        (skip && first_visible > 0).then(|| &vmask[b * words..(b + 1) * words]);
                    for s in Slices::new(bits, 0..npad) {
                        if skip && (s >= nw || stream.done == all) {
                            break;
                        }
                        let dst = &mut store[s * BLOCK..s * BLOCK + bw];
                        let mut any = false;
                        let row = if s < nw {
                            &samples[s * wb + r0..s * wb + r0 + bw]
                        } else {
                            &samples[..0]
                        };
                        // Rows whose samples all lie below the first non-transparent
                        // LUT entry are transparent: no lookups, no writes.
                        if skip && bmax[s * nb + r0 / BLOCK] < first_visible {
                            continue;
                        }
                        let done = stream.done;
                        if s < nw {
                            for (k, (d, &x)) in dst.iter_mut().zip(row).enumerate() {
                                let v = if skip && (done >> k & 1 == 1 || skip_zero && x == 0) {
                                    [0; 4]
                                } else {
                                    lookups += 1;
                                    classify.eval(x).map(|c| c << widen)
                                };
                                any |= (v[0] | v[1] | v[2] | v[3]) != 0;
                                *d = v;
                            }
                        } else {
                            dst.fill([0; 4]);
                        }
                        add_row(skip, any, s, level, &mut stream, store, na, &mut tree);
                    }
                    let root = block_root(skip, level, &mut stream, npad, store, na, &mut tree);
                    emit_roots(out, store, root, bw);
                }
                ops.count("classify", lookups);
            }
            proj => {
                // MIP, MinIP, x-ray and first opaque are associative: a
                // front-to-back fold over the rows gives the tree's root bit
                // for bit, with the rows read contiguously. The RPC still
                // performs npad − 1 node operations per ray.
                let thr = if let RtlProjection::FirstOpaque { threshold } = proj {
                    *threshold as u64
                } else {
                    0
                };
                let mut acc = vec![0u64; wb];
                let fold = |acc: &mut [u64], op: &dyn Fn(u64, u64) -> u64| {
                    for s in 0..nw {
                        for (a, &x) in acc.iter_mut().zip(&samples[s * wb..(s + 1) * wb]) {
                            *a = op(*a, x as u64);
                        }
                    }
                };
                // The rays of slice `s` whose samples may be non-zero (with
                // sparse planes, the only ones written; a 0 sample changes
                // neither a maximum, a sum, nor MinIP, which reads only
                // samples inside the volume).
                let span = |s: usize| if self.sparse() { live[s] } else { (0, wb) };
                match proj {
                    RtlProjection::Mip if self.options.skip => {
                        // Folded during interpolation (`Select::Mip`).
                        acc.iter_mut().zip(mip).for_each(|(a, &x)| *a = x as u64);
                    }
                    RtlProjection::Mip => {
                        // Samples are u32: the maximum is taken in u32 lanes.
                        let mut m = vec![0u32; wb];
                        for s in 0..nw {
                            let (lo, hi) = span(s);
                            for (a, &x) in
                                m[lo..hi].iter_mut().zip(&samples[s * wb + lo..s * wb + hi])
                            {
                                *a = (*a).max(x);
                            }
                        }
                        acc.iter_mut().zip(&m).for_each(|(a, &x)| *a = x as u64);
                    }
                    RtlProjection::Xray => {
                        for s in 0..nw {
                            let (lo, hi) = span(s);
                            for (a, &x) in acc[lo..hi]
                                .iter_mut()
                                .zip(&samples[s * wb + lo..s * wb + hi])
                            {
                                *a += x as u64;
                            }
                        }
                    }
                    RtlProjection::MinIp => {
                        acc.fill(u64::MAX);
                        for s in 0..nw {
                            let (lo, hi) = span(s);
                            for (r, a) in acc.iter_mut().enumerate().take(hi).skip(lo) {
                                if geo.inside(j, s, r) {
                                    *a = (*a).min(samples[s * wb + r] as u64);
                                }
                            }
                        }
                        acc.iter_mut()
                            .filter(|a| **a == u64::MAX)
                            .for_each(|a| *a = 0);
                    }
                    _ => {
                        acc.fill(u64::MAX);
                        fold(&mut acc, &|a, x| {
                            if a != u64::MAX {
                                a
                            } else if x >= thr {
                                x
                            } else {
                                u64::MAX
                            }
                        });
                        acc.iter_mut()
                            .filter(|a| **a == u64::MAX)
                            .for_each(|a| *a = 0);
                    }
                }
                tree.nodes += ((npad - 1) * wb) as u64;
                out.extend(acc.iter().map(|&v| [v, 0, 0, 0]));
            }
        }
        ops.count("rpc", tree.nodes);
        ops.nodes_skipped += tree.skipped;
    }
}

/// Bit `b` of `out` (`⌈nb / 64⌉` words): whether block `b`'s largest voxel
/// (the largest of `rows[..][b]`) times `2^g` exceeds `floor[b]` (`g <
/// 32`), 64 blocks at a time without a branch per block. With AVX2, a
/// word of at least 16 blocks goes 16 at a time
/// ([`crate::isa::x86::raising_bits16`]), the last 16 overlapping the
/// ones before when its blocks are not a multiple of 16.
#[inline(always)]
pub(super) fn raising_bits(
    tok: Option<Avx2>,
    rows: [&[u16]; 4],
    floor: &[u32],
    g: u32,
    out: &mut [u64],
) {
    let nb = floor.len();
    for (w, o) in out.iter_mut().enumerate() {
        let (lo, hi) = (64 * w, (64 * w + 64).min(nb));
        #[cfg(target_arch = "x86_64")]
        if let Some(tok) = tok.filter(|_| hi - lo >= 16) {
            let mut bits = 0u64;
            let mut k = lo;
            while k < hi {
                let k0 = k.min(hi - 16);
                let r = rows.map(|r| <&[u16; 16]>::try_from(&r[k0..k0 + 16]).expect("16 blocks"));
                let f = <&[u32; 16]>::try_from(&floor[k0..k0 + 16]).expect("16 blocks");
                bits |= u64::from(crate::isa::x86::raising_bits16(tok, r, f, g)) << (k0 - lo);
                k += 16;
            }
            *o = bits;
            continue;
        }
        let mut b = [0u8; 64];
        let [r0, r1, r2, r3] = rows.map(|r| &r[lo..hi]);
        let f = &floor[lo..hi];
        let it = r0.iter().zip(r1).zip(r2).zip(r3).zip(f);
        for (x, ((((&a, &b), &c), &d), &f)) in b.iter_mut().zip(it) {
            let v = a.max(b).max(c).max(d) as u32;
            *x = ((v << g) > f) as u8;
        }
        *o = pack_bytes(&b);
    }
}
