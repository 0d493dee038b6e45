//! Rows of a frame with a gradient: a three-plane window of samples, ABC,
//! SHADE and CLASSIFY on the visible samples, and the compositing trees.

use super::*;

impl Pipeline {
    /// Rows `rows` of a frame with a gradient: a window of three sample
    /// planes (below, current, above) slides down the rows; plane `j + 1`
    /// is interpolated before row `j` is shaded and projected. Planes
    /// outside the base plane (`−1`, `hb`) and samples outside it read 0.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn shaded_rows(
        &self,
        tok: Option<Avx2>,
        geo: &Geo,
        gs: &GradientStage,
        classify: &Classify,
        quant: Quant,
        gv: &GradView,
        rows: std::ops::Range<usize>,
        hb: usize,
        sc: &mut Scratch,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        if let Some(vis) = self.visible_from().filter(|_| self.options.lazy_window) {
            return self.lazy_rows(tok, geo, gs, classify, quant, gv, rows, hb, sc, npad, vis);
        }
        let mut ops = Ops::default();
        let mut out = Vec::with_capacity(rows.len() * geo.wb);
        let start = rows.start;
        // PRPs in a ring of four (plane `p` is interpolated from PRPs `p`
        // and `p + 1`; choosing its blocks reads the maxima of PRPs
        // `p − 1 ..= p + 2`).
        sc.ring_tag = [None; RING];
        sc.hot_tag = [None; HOT_SLOTS];
        let vis = self.visible_from();
        if start > 0 {
            self.ring_plane(tok, geo, vis, sc, start - 1, &mut ops);
            std::mem::swap(&mut sc.samples, &mut sc.prev);
        } else {
            sc.prev.fill(0);
        }
        self.ring_plane(tok, geo, vis, sc, start, &mut ops);
        std::mem::swap(&mut sc.samples, &mut sc.mid);
        std::mem::swap(&mut sc.bmax, &mut sc.mid_bmax);
        std::mem::swap(&mut sc.vmask, &mut sc.mid_vmask);
        for j in rows {
            if j + 1 < hb {
                self.ring_plane(tok, geo, vis, sc, j + 1, &mut ops);
                std::mem::swap(&mut sc.samples, &mut sc.next);
                std::mem::swap(&mut sc.bmax, &mut sc.next_bmax);
                std::mem::swap(&mut sc.vmask, &mut sc.next_vmask);
            } else {
                sc.next.fill(0);
                sc.next_bmax.fill(0);
                sc.next_vmask.fill(0);
            }
            let t = Instant::now();
            self.project_shaded(
                tok, geo, gs, classify, quant, gv, sc, npad, &mut out, &mut ops,
            );
            ops.lap("project", t);
            std::mem::swap(&mut sc.prev, &mut sc.mid);
            std::mem::swap(&mut sc.mid, &mut sc.next);
            std::mem::swap(&mut sc.mid_bmax, &mut sc.next_bmax);
            std::mem::swap(&mut sc.mid_vmask, &mut sc.next_vmask);
        }
        (out, ops)
    }

    /// Interpolate plane `p` of a gradient frame into `sc.samples` /
    /// `sc.bmax` from the ring of PRPs (fetching those missing). With
    /// `vis` (see [`Pipeline::visible_from`]) only the blocks
    /// [`Select::Needed`] picks are interpolated, from the
    /// [`dilated_bits`] of PRPs `p − 1 ..= p + 2`.
    #[inline(always)]
    pub(super) fn ring_plane(
        &self,
        tok: Option<Avx2>,
        geo: &Geo,
        vis: Option<u32>,
        sc: &mut Scratch,
        p: usize,
        ops: &mut Ops,
    ) {
        for q in p.saturating_sub(1)..=p + 2 {
            self.ring_prp(tok, geo, vis, sc, q, ops);
        }
        let sel = match vis {
            Some(_) => {
                // PRP −1 borders no plane that is shaded: no bit is set.
                let wv = [p.wrapping_sub(1), p, p + 1, p + 2].map(|q| {
                    if q == usize::MAX {
                        &sc.zero_wv[..]
                    } else {
                        &sc.ring_wv[q % RING][..]
                    }
                });
                Select::Needed { wv }
            }
            None => Select::All,
        };
        let out_plane = PlaneOut {
            samples: &mut sc.samples,
            bmax: &mut sc.bmax,
            vmask: &mut sc.vmask,
            live: &mut sc.live,
            mip: &mut sc.mip,
        };
        let (cur, up) = (&sc.ring_buf[p % RING], &sc.ring_buf[(p + 1) % RING]);
        let t = Instant::now();
        self.interpolate_plane(geo, p, cur, up, sel, vis.is_some(), out_plane, ops);
        ops.lap("trilin", t);
    }

    /// Fetch PRP `q` into its ring slot unless it is there, with its
    /// [`dilated_bits`] when `vis`.
    #[inline(always)]
    pub(super) fn ring_prp(
        &self,
        tok: Option<Avx2>,
        geo: &Geo,
        vis: Option<u32>,
        sc: &mut Scratch,
        q: usize,
        ops: &mut Ops,
    ) {
        let k = q % RING;
        if sc.ring_tag[k] == Some(q) {
            return;
        }
        let t = Instant::now();
        // Blocks are picked from beams `s − 1 ..= s + 2` of PRPs `p − 1 ..=
        // p + 2` (`Select::Needed`): `d` = 2.
        let planned = sc.plan_beams(geo, q, vis, REACH_SHADED);
        let (need, hot) = (&sc.beam_need[..], &sc.beam_hot[..]);
        geo.fetch(q, &mut sc.ring_buf[k], planned.then_some(need), ops);
        let t = ops.lap_to("fetch", t);
        if let Some(th) = vis {
            let (buf, wv) = (&sc.ring_buf[k], &mut sc.ring_wv[k]);
            let (cb, rb) = (&mut sc.col_bits, &mut sc.row_bits);
            dilated_bits(tok, buf, geo, th, planned.then_some(hot), cb, rb, wv);
            ops.lap("maxima", t);
        }
        sc.ring_tag[k] = Some(q);
    }

    /// The compositing tree of every ray of the middle plane of the window,
    /// with each visible sample's opacity (2D table) and colour (SHADE) from
    /// its ABC gradient. Transparent samples (in every magnitude bin) are
    /// `[0; 4]` whatever their gradient, so with `skip` no ABC or SHADE runs
    /// for them.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn project_shaded(
        &self,
        tok: Option<Avx2>,
        geo: &Geo,
        gs: &GradientStage,
        classify: &Classify,
        quant: Quant,
        gv: &GradView,
        sc: &mut Scratch,
        npad: usize,
        out: &mut Vec<[u64; 4]>,
        ops: &mut Ops,
    ) {
        let (wb, nw) = (geo.wb, geo.nw);
        let nb = wb_blocks(wb);
        let rc = RowCtx::new(self, geo, gs, classify, gv, tok);
        let planes = [&sc.prev[..], &sc.mid[..], &sc.next[..]];
        let (store, level, bmax) = (&mut sc.store, &mut sc.leaves, &sc.mid_bmax);
        let (vmask, words) = (&sc.mid_vmask, nw.div_ceil(64));
        let skip = rc.skip;
        let first_visible = classify.first_visible_sample();
        let mut n = RowCounts::default();
        let mut stream = StreamTree::new(npad);
        for r0 in (0..wb).step_by(BLOCK) {
            let bw = BLOCK.min(wb - r0);
            let na = NodeArgs {
                bw,
                one: rc.one,
                a: rc.a,
                quant,
                tok: rc.tok,
            };
            level.clear();
            // With `skip`, the tree is built as the samples stream in, front
            // to back (a binary counter of completed subtrees: the same
            // association as level by level). Once a completed subtree of a
            // ray is opaque — opacity exactly the fixed-point 1.0 — nothing
            // behind it changes the root: every node containing it is
            // opaque (a node with an opaque right child has opacity
            // αL + (1 − αL)·1, exact) and a node with an opaque left child is
            // that child. Such a ray's later samples are taken as
            // transparent without ABC or SHADE; when all the block's rays
            // are opaque the rest of the block is not visited.
            let all = (1u32 << bw) - 1;
            stream.reset();
            let b = r0 / BLOCK;
            // Masks mark the slices reaching the first visible sample; when
            // 0 is visible every slice is visited.
            let bits = (skip && first_visible > 0).then(|| &vmask[b * words..(b + 1) * words]);
            for s in Slices::new(bits, 0..npad) {
                if skip && (s >= nw || stream.done == all) {
                    break;
                }
                if skip && bmax[s * nb + r0 / BLOCK] < first_visible {
                    continue;
                }
                let done = stream.done;
                let dst = &mut store[s * BLOCK..s * BLOCK + bw];
                if s >= nw {
                    dst.fill([0; 4]);
                    level.push((s, s));
                    continue;
                }
                let Some(any) = self.shade_row(&rc, planes, s, r0, done, dst, &mut n) else {
                    continue;
                };
                add_row(skip, any, s, level, &mut stream, store, na, &mut n.tree);
            }
            let root = block_root(skip, level, &mut stream, npad, store, na, &mut n.tree);
            emit_roots(out, store, root, bw);
        }
        n.report(&rc, ops);
    }

    /// Slice `s` of the block of rays from `r0` (`dst.len()` rays) of the
    /// middle plane of `planes` (below, current, above): each ray's leaf,
    /// its opacity (2D table) and colour (SHADE) from its ABC gradient.
    /// With `skip`, rays in `done` and samples transparent in every bin are
    /// `[0; 4]` without ABC or SHADE; `None` when that is every ray (the row
    /// need not be stored), else whether any leaf is not `[0; 4]`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn shade_row(
        &self,
        rc: &RowCtx,
        planes: [&[u32]; 3],
        s: usize,
        r0: usize,
        done: u32,
        dst: &mut [[u32; 4]],
        n: &mut RowCounts,
    ) -> Option<bool> {
        let (wb, nw, bw) = (rc.wb, rc.nw, dst.len());
        let (gs, gv, classify) = (rc.gs, rc.gv, rc.classify);
        let at = |p: usize, s: i64, r: i64| -> u32 {
            if s < 0 || r < 0 || s >= nw as i64 || r >= wb as i64 {
                0
            } else {
                planes[p][s as usize * wb + r as usize]
            }
        };
        // Samples away from the plane's edges read every neighbour inside it.
        let at_inner =
            |p: usize, s: i64, r: i64| -> u32 { planes[p][s as usize * wb + r as usize] };
        // The rays to shade: with `skip`, those not yet opaque whose sample
        // is not transparent in every bin (a bit mask, so the loop below has
        // no data-dependent branch per ray); the others are `[0; 4]`.
        let xs = &planes[1][s * wb + r0..s * wb + r0 + bw];
        let mut live = (1u32 << bw) - 1;
        if rc.skip {
            live &= !done
                & match (rc.below, <&[u32; BLOCK]>::try_from(xs)) {
                    (Some(t), Ok(xs)) => at_least_bits(xs, t),
                    _ => xs.iter().enumerate().fold(0, |m, (k, &x)| {
                        m | ((!classify.transparent_in_all_bins(x) as u32) << k)
                    }),
                };
            if live == 0 {
                // Transparent in every ray: the row is not streamed into the
                // tree, so it need not be stored.
                return None;
            }
        }
        // Away from the plane's edges, ABC runs for the block's sixteen
        // samples at once in vector lanes; each live ray reads its own.
        let dense = (rc.dense
            && s >= 1
            && s + 1 < nw
            && r0 >= 1
            && r0 + BLOCK < wb
            && bw == BLOCK
            && planes.iter().all(|p| p.len() >= nw * wb))
        .then(|| {
            gs.abc
                .eval10x16(rc.tok, planes, s * wb + r0, wb, gv.wu, gv.wv)
        });
        if let (Some(l16), Some(d), Ok(xs), Ok(dst)) = (
            &rc.lanes16,
            &dense,
            <&[u32; BLOCK]>::try_from(xs),
            <&mut [[u32; 4]; BLOCK]>::try_from(&mut *dst),
        ) {
            // Lit, 1D table, widths that fit: the sixteen samples' SHADE in
            // vector lanes, whichever are live.
            let leaves = std::array::from_fn(|k| classify.eval(xs[k]));
            let live_n = live.count_ones() as u64;
            n.grads += live_n;
            n.lookups += live_n;
            n.shaded += live_n;
            return Some(l16.shade(d, &leaves, live, dst));
        }
        dst.fill([0; 4]);
        let mut any = false;
        let mut m = live;
        if rc.lanes {
            // Lit, 1D table, widths that fit vector lanes: the gradients and
            // leaves first, then SHADE's steps 2–4 four samples at a time.
            let mut gk = [[0i64; BLOCK]; 3];
            let mut leaves = [[0u32; 4]; BLOCK];
            let mut ks = [0usize; BLOCK];
            let mut live_n = 0;
            while m != 0 {
                let k = m.trailing_zeros() as usize;
                m &= m - 1;
                let r = r0 + k;
                let dd = if let Some(d) = &dense {
                    [d[0][k] as i64, d[1][k] as i64, d[2][k] as i64]
                } else if s >= 1 && s + 1 < nw && r >= 1 && r + 1 < wb {
                    gs.differences(gv, at_inner, s as i64, r as i64)
                } else {
                    gs.differences(gv, at, s as i64, r as i64)
                };
                let g = gs.shade.gradient(&gv.sv, dd);
                for (c, &x) in g.iter().enumerate() {
                    gk[c][live_n] = x;
                }
                leaves[live_n] = classify.eval(xs[k]);
                ks[live_n] = k;
                live_n += 1;
            }
            n.grads += live_n as u64;
            n.lookups += live_n as u64;
            n.shaded += live_n as u64;
            for c0 in (0..live_n).step_by(4) {
                let g4: [[i64; 4]; 3] =
                    std::array::from_fn(|c| std::array::from_fn(|i| gk[c][c0 + i]));
                let (diff, nh) = gs.shade.normalize4(rc.tok, &gv.sv, &g4);
                for i in 0..4.min(live_n - c0) {
                    let v = gs.shade.colour_out(&gv.sv, leaves[c0 + i], diff[i], nh[i]);
                    any |= (v[0] | v[1] | v[2] | v[3]) != 0;
                    dst[ks[c0 + i]] = v.map(|c| c << rc.widen);
                }
            }
            return Some(any);
        }
        while m != 0 {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            let (r, x) = (r0 + k, xs[k]);
            n.grads += 1;
            let dd = if let Some(d) = &dense {
                [d[0][k] as i64, d[1][k] as i64, d[2][k] as i64]
            } else if s >= 1 && s + 1 < nw && r >= 1 && r + 1 < wb {
                gs.differences(gv, at_inner, s as i64, r as i64)
            } else {
                gs.differences(gv, at, s as i64, r as i64)
            };
            let g = gs.shade.gradient(&gv.sv, dd);
            n.lookups += 1;
            let leaf = if rc.modulated {
                let q: u128 = g.iter().map(|&c| (c as i128 * c as i128) as u128).sum();
                classify.eval_bin(x, Shade::magnitude_bin(q, &gv.edges_sq))
            } else {
                classify.eval(x)
            };
            let v = if gs.lighting.is_some() {
                n.shaded += 1;
                gs.shade.eval_gradient(&gv.sv, g, leaf).out
            } else {
                leaf
            };
            any |= (v[0] | v[1] | v[2] | v[3]) != 0;
            dst[k] = v.map(|c| c << rc.widen);
        }
        Some(any)
    }
}

/// What shading a row of a block reads besides its samples.
pub(super) struct RowCtx<'a> {
    pub(super) gs: &'a GradientStage,
    pub(super) classify: &'a Classify,
    pub(super) gv: &'a GradView,
    pub(super) wb: usize,
    pub(super) nw: usize,
    /// Tree nodes' bits, their 1.0, and the shift from leaves (`alpha_bits`)
    /// up to them (exact).
    pub(super) a: u32,
    pub(super) one: u32,
    pub(super) widen: u32,
    pub(super) skip: bool,
    /// A gradient-magnitude-modulated (2D) table.
    pub(super) modulated: bool,
    /// [`Classify::transparent_below`]: a row's rays to shade are one
    /// vector compare ([`at_least_bits`]).
    pub(super) below: Option<u32>,
    /// The instruction set's token, and whether SHADE runs four samples
    /// at a time ([`Shade::normalize4`]: lit, a 1D table, widths that fit).
    pub(super) tok: Option<Avx2>,
    pub(super) lanes: bool,
    /// SHADE sixteen samples at a time ([`Shade::lanes16`]; with `dense`
    /// and `lanes`).
    pub(super) lanes16: Option<Lanes16<'a>>,
    /// ABC runs sixteen samples at a time in vector lanes
    /// ([`Abc::eval10x16`]: the instruction set's token, the
    /// 10-neighbourhood, [`Abc::lanes_fit`]).
    pub(super) dense: bool,
}

impl<'a> RowCtx<'a> {
    #[inline(always)]
    pub(super) fn new(
        pl: &Pipeline,
        geo: &Geo,
        gs: &'a GradientStage,
        classify: &'a Classify,
        gv: &'a GradView,
        tok: Option<Avx2>,
    ) -> RowCtx<'a> {
        let a = pl.tree_bits();
        let modulated = gs.mag_edges.is_some();
        let widen = a - classify.params().alpha_bits;
        let lanes = gs.lighting.is_some() && !modulated && gs.shade.lanes_fit();
        let dense = tok.is_some() && gs.method == Method::N10 && gs.abc.lanes_fit();
        RowCtx {
            gs,
            classify,
            gv,
            wb: geo.wb,
            nw: geo.nw,
            a,
            one: 1u32 << a,
            widen,
            skip: pl.options.skip,
            modulated,
            below: classify.transparent_below(),
            tok,
            lanes,
            dense,
            lanes16: (lanes && dense)
                .then(|| gs.shade.lanes16(tok, &gv.sv, widen))
                .flatten(),
        }
    }
}

/// What the shaded rows counted.
#[derive(Default)]
pub(super) struct RowCounts {
    pub(super) lookups: u64,
    pub(super) grads: u64,
    pub(super) shaded: u64,
    pub(super) tree: TreeOps,
}

impl RowCounts {
    pub(super) fn report(&self, rc: &RowCtx, ops: &mut Ops) {
        ops.count("classify", self.lookups);
        ops.count("abc", self.grads);
        let lit = rc.gs.lighting.is_some();
        ops.count("shade", if lit { self.shaded } else { self.grads });
        ops.count("rpc", self.tree.nodes);
        ops.nodes_skipped += self.tree.skipped;
    }
}

/// Bit `k`: whether `xs[k] ≥ t` (`at_least_bits_is_the_comparison`).
/// Written on a fixed-size array so that the AVX2 build compiles it to
/// vector compares.
#[inline(always)]
pub(super) fn at_least_bits(xs: &[u32; BLOCK], t: u32) -> u32 {
    let mut m = 0u32;
    for (k, &x) in xs.iter().enumerate() {
        m |= ((x >= t) as u32) << k;
    }
    m
}
