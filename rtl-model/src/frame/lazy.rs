//! The gradient window interpolated lazily: TRILIN runs for a block of
//! rays of a plane only up to the slices the rows reading it reach before
//! their rays are opaque.
//!
//! With skipping, a block's tree stops at the first slice where all its
//! rays are exactly opaque; what lies behind is never shaded, and the
//! samples there are read by no gradient. The eager window
//! ([`Pipeline::shaded_rows`]) interpolates every picked block of plane
//! `j + 1` before row `j` is shaded, behind the opaque surface too (on
//! Marschner–Lobb about twelve samples interpolated per sample shaded). Here
//! each plane of the window keeps, per block, how far its slices are
//! interpolated (`WinPlane::upto`), and shading slice `s` of block `b` of
//! row `j` first extends planes `j − 1 ..= j + 1`, blocks `b − 1 ..= b + 1`,
//! to slice `s + 1` (every sample a gradient of slice `s` reads), in steps
//! of at least [`EXTEND`] slices; what row `j − 1` read of plane `j` is
//! interpolated of plane `j + 1` before row `j` starts (`prefill`: rows are
//! alike, and long runs of blocks are cheaper). The samples written are those the eager
//! window writes, the same integers; the slices never reached are not read.
//! Images and every unit count but `trilin` (and `samples_skipped`) are
//! unchanged (`lazy_window_changes_nothing_but_trilin`).

use super::*;

/// Slices an extension adds at least: fewer calls for a few samples
/// interpolated past a block's last read.
pub(super) const EXTEND: usize = 8;

impl Pipeline {
    /// [`Pipeline::shaded_rows`] with the lazy window (compositing with
    /// skipping and a first visible density `vis`, data units).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn lazy_rows(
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
        vis: u32,
    ) -> (Vec<[u64; 4]>, Ops) {
        let mut ops = Ops::default();
        let mut out = Vec::with_capacity(rows.len() * geo.wb);
        sc.ring_tag = [None; RING];
        sc.hot_tag = [None; HOT_SLOTS];
        let mut work = Work::default();
        let start = rows.start;
        let plane = |p: Option<usize>| p.filter(|&p| p < hb);
        for j in rows {
            // PRPs `p − 1 ..= p + 2` of every plane `p` of the window.
            for q in j.saturating_sub(2)..=(j + 1).min(hb - 1) + 2 {
                self.ring_prp(tok, geo, Some(vis), sc, q, &mut ops);
            }
            // The planes' picked blocks count with the block bits.
            let t = Instant::now();
            if j == start {
                for (i, p) in [j.checked_sub(1), Some(j), Some(j + 1)]
                    .into_iter()
                    .enumerate()
                {
                    self.assign_plane(geo, sc, i, plane(p), &mut work);
                }
                ops.lap("maxima", t);
            } else {
                sc.win.rotate_left(1);
                self.assign_plane(geo, sc, 2, plane(Some(j + 1)), &mut work);
                ops.lap("maxima", t);
                // Rows are alike: what row `j − 1` read of plane `j` (its
                // `upto`, extended for row `j − 1`) is interpolated of
                // plane `j + 1` at once, in long runs of blocks.
                let t = Instant::now();
                let Scratch { win, ring_buf, .. } = &mut *sc;
                let [_, w1, w2] = win;
                self.prefill(geo, w2, &w1.upto, ring_buf, &mut work);
                ops.lap("trilin", t);
            }
            let (t, k) = (Instant::now(), ticks());
            self.project_lazy(
                tok, geo, gs, classify, quant, gv, sc, npad, &mut out, &mut work, &mut ops,
            );
            work.project_ticks += ticks() - k;
            ops.lap("project", t);
        }
        // The time within `project` spent extending, from the cheap clock's
        // share of it.
        let project_ns = ops.stage_ns.get("project").copied().unwrap_or(0);
        let ns = (project_ns as f64 * work.ticks as f64 / work.project_ticks.max(1) as f64) as u64;
        ops.count("trilin", work.evaluated);
        ops.samples_skipped += work.total - work.evaluated;
        // TRILIN ran within `project` too: that time is moved to its own
        // stage.
        if let Some(p) = ops.stage_ns.get_mut("project") {
            *p = p.saturating_sub(ns);
        }
        *ops.stage_ns.entry("trilin").or_insert(0) += ns;
        (out, ops)
    }

    /// Make window plane `i` plane `p` (`None`: outside the base plane,
    /// all zero), nothing interpolated yet: its picked blocks per slice from
    /// the [`dilated_bits`] of PRPs `p − 1 ..= p + 2`, as
    /// [`Select::Needed`] picks them.
    fn assign_plane(
        &self,
        geo: &Geo,
        sc: &mut Scratch,
        i: usize,
        p: Option<usize>,
        work: &mut Work,
    ) {
        let (wb, nw) = (geo.wb, geo.nw);
        let nb = wb_blocks(wb);
        let words = nw.div_ceil(64);
        let Scratch {
            win,
            ring_wv,
            zero_wv,
            ..
        } = sc;
        let w = &mut win[i];
        w.p = p;
        w.vmask.fill(0);
        let Some(p) = p else {
            w.pick.fill(0);
            w.samples[..nw * wb].fill(0);
            w.upto.fill(nw as u32);
            return;
        };
        w.upto.fill(0);
        work.total += (nw * wb) as u64;
        // PRP −1 borders no plane that is shaded: no bit is set.
        let wv = [p.wrapping_sub(1), p, p + 1, p + 2].map(|q| {
            if q == usize::MAX {
                &zero_wv[..]
            } else {
                &ring_wv[q % RING][..]
            }
        });
        // The block bits of each slice, transposed 64 × 64 at a time into
        // each block's slice bits.
        let bwords = nb.div_ceil(64);
        let mut m = [0u64; 64];
        for s0 in (0..nw).step_by(64) {
            for k in 0..bwords {
                for (i, x) in m.iter_mut().enumerate() {
                    let at = (s0 + i) * bwords + k;
                    *x = if s0 + i < nw {
                        wv[0][at] | wv[1][at] | wv[2][at] | wv[3][at]
                    } else {
                        0
                    };
                }
                transpose64(&mut m);
                for (i, &x) in m.iter().enumerate().take(nb.saturating_sub(k * 64)) {
                    w.pick[(k * 64 + i) * words + s0 / 64] = x;
                }
            }
        }
        // Debug builds poison the samples: one read before its slice is
        // interpolated changes the image.
        if cfg!(debug_assertions) {
            w.samples.fill(u32::MAX >> 1);
        }
    }

    /// Interpolate window plane `w` (none of it yet) up to slice
    /// `limit[b]` in each block `b`, slice by slice in runs of picked
    /// blocks, as [`Pipeline::extend_block`] does block by block.
    fn prefill(
        &self,
        geo: &Geo,
        win: &mut WinPlane,
        limit: &[u32],
        ring_buf: &[Vec<u16>; RING],
        work: &mut Work,
    ) {
        let Some(p) = win.p else {
            return;
        };
        let (wb, nw) = (geo.wb, geo.nw);
        let nb = wb_blocks(wb);
        let words = nw.div_ceil(64);
        let cols = wb + 1;
        let (cur, up) = (&ring_buf[p % RING][..], &ring_buf[(p + 1) % RING][..]);
        let top = limit.iter().copied().max().unwrap_or(0) as usize;
        let top = top.min(nw);
        // Per slice, the blocks picked in it and below their limit
        // (`spick[s * bw..][..bw]`): each block's slice bits, cut at its
        // limit, transposed 64 × 64 at a time.
        let bw = nb.div_ceil(64);
        let mut spick = vec![0u64; top.div_ceil(64) * 64 * bw];
        for g in 0..top.div_ceil(64) {
            for k in 0..bw {
                let mut m = [0u64; 64];
                for (i, x) in m.iter_mut().enumerate().take(nb - k * 64) {
                    let b = k * 64 + i;
                    let l = (limit[b] as usize).saturating_sub(64 * g);
                    let below = if l >= 64 { u64::MAX } else { (1u64 << l) - 1 };
                    *x = win.pick[b * words + g] & below;
                }
                transpose64(&mut m);
                for (i, &x) in m.iter().enumerate() {
                    spick[(64 * g + i) * bw + k] = x;
                }
            }
        }
        let mut bm = vec![0u32; nb];
        for s in 0..top {
            let pick = &spick[s * bw..(s + 1) * bw];
            if pick.iter().all(|&x| x == 0) {
                continue;
            }
            let (lo, hi) = if geo.rows_live(p, s) {
                geo.live_range(s)
            } else {
                (0, 0)
            };
            let st = geo.tp.steps.get(s).copied().unwrap_or_default();
            let row = &mut win.samples[s * wb..(s + 1) * wb];
            for (start, end, picked) in Runs::new(pick, 0, nb) {
                if !picked {
                    continue;
                }
                let (x0, x1) = (start * BLOCK, (end * BLOCK).min(wb));
                let (a, e) = (x0.max(lo), x1.min(hi));
                if a < e {
                    row[x0..a].fill(0);
                    row[e..x1].fill(0);
                    let cb = (cur, up, cols);
                    work.evaluated += self.trilin_run(geo, st, cb, p, s, a, &mut row[a..e]);
                    block_max(row, &mut bm, start, end);
                    for (b, &x) in bm.iter().enumerate().take(end).skip(start) {
                        if x >= geo.first_visible {
                            win.vmask[b * words + s / 64] |= 1 << (s % 64);
                        }
                    }
                } else {
                    row[x0..x1].fill(0);
                }
            }
        }
        win.upto.copy_from_slice(limit);
        for u in win.upto.iter_mut() {
            *u = (*u).min(nw as u32);
        }
    }

    /// Interpolate block `b` of window plane `i` up to slice `s_end`: the
    /// picked slices as [`Pipeline::interpolate_plane`] writes them (0
    /// outside the live rays), their visible-slice bits.
    #[inline(always)]
    fn extend_block(
        &self,
        geo: &Geo,
        win: &mut WinPlane,
        ring_buf: &[Vec<u16>; RING],
        b: usize,
        s_end: usize,
        work: &mut Work,
    ) {
        let u = win.upto[b] as usize;
        let Some(p) = win.p.filter(|_| u < s_end) else {
            return;
        };
        let (wb, nw) = (geo.wb, geo.nw);
        let words = nw.div_ceil(64);
        let cols = wb + 1;
        let (cur, up) = (&ring_buf[p % RING][..], &ring_buf[(p + 1) % RING][..]);
        let (x0, x1) = (b * BLOCK, ((b + 1) * BLOCK).min(wb));
        let pick = &win.pick[b * words..(b + 1) * words];
        let mut s = u;
        while let Some(v) = next_bit(pick, s, s_end) {
            s = v + 1;
            let (lo, hi) = if geo.rows_live(p, v) {
                geo.live_range(v)
            } else {
                (0, 0)
            };
            let (a, e) = (x0.max(lo), x1.min(hi));
            let row = &mut win.samples[v * wb..(v + 1) * wb];
            if a < e {
                row[x0..a].fill(0);
                row[e..x1].fill(0);
                let st = geo.tp.steps.get(v).copied().unwrap_or_default();
                let cb = (cur, up, cols);
                work.evaluated += self.trilin_run(geo, st, cb, p, v, a, &mut row[a..e]);
                let m = row[x0..x1].iter().fold(0, |m, &x| m.max(x));
                if m >= geo.first_visible {
                    win.vmask[b * words + v / 64] |= 1 << (v % 64);
                }
            } else {
                row[x0..x1].fill(0);
            }
        }
        win.upto[b] = s_end as u32;
    }

    /// [`Pipeline::project_shaded`] on the lazy window: every block's
    /// visible slices in order, each after planes `j − 1 ..= j + 1`, blocks
    /// `b − 1 ..= b + 1`, are interpolated past it.
    ///
    /// The block loop is written out here and in `project_shaded` rather
    /// than shared through a closure: a closure inside the AVX2-compiled
    /// row loop is compiled without those features, and the shared version
    /// made Marschner–Lobb frames 17 % slower (`scripts/ab.py`, one thread,
    /// 4 rounds: 1.148–1.213).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn project_lazy(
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
        work: &mut Work,
        ops: &mut Ops,
    ) {
        let (wb, nw) = (geo.wb, geo.nw);
        let nb = wb_blocks(wb);
        let words = nw.div_ceil(64);
        let rc = RowCtx::new(self, geo, gs, classify, gv, tok);
        debug_assert!(rc.skip && classify.first_visible_sample() > 0);
        let Scratch {
            win,
            ring_buf,
            store,
            leaves: level,
            ..
        } = sc;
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
            // The tree streams in front to back and stops when every ray of
            // the block is opaque, as in `project_shaded`.
            let all = (1u32 << bw) - 1;
            stream.reset();
            let b = r0 / BLOCK;
            let (b0, b1) = (b.saturating_sub(1), (b + 2).min(nb));
            // Slices `0..ext` of blocks `b0..b1` of every plane are
            // interpolated.
            let mut ext = 0usize;
            let mut s = 0usize;
            while s < nw && stream.done != all {
                if s + 2 > ext && ext < nw {
                    // A visible slice is picked: jump the slices the middle
                    // plane does not pick.
                    let pick = &win[1].pick[b * words..(b + 1) * words];
                    let Some(v) = next_bit(pick, s, nw) else {
                        break;
                    };
                    s = v;
                    let want = (s + 2).max(ext + EXTEND).min(nw);
                    if want > ext {
                        let t = ticks();
                        for w in win.iter_mut() {
                            for bb in b0..b1 {
                                self.extend_block(geo, w, ring_buf, bb, want, work);
                            }
                        }
                        work.ticks += ticks() - t;
                        ext = want;
                    }
                }
                // Visible slices at or after `s` whose gradients read only
                // interpolated slices.
                let lim = if ext == nw { nw } else { ext - 1 };
                let Some(v) = next_bit(&win[1].vmask[b * words..(b + 1) * words], s, lim) else {
                    s = lim;
                    continue;
                };
                s = v + 1;
                let done = stream.done;
                let dst = &mut store[v * BLOCK..v * BLOCK + bw];
                let planes = [
                    &win[0].samples[..],
                    &win[1].samples[..],
                    &win[2].samples[..],
                ];
                let Some(any) = self.shade_row(&rc, planes, v, r0, done, dst, &mut n) else {
                    continue;
                };
                add_row(true, any, v, level, &mut stream, store, na, &mut n.tree);
            }
            let root = block_root(true, level, &mut stream, npad, store, na, &mut n.tree);
            emit_roots(out, store, root, bw);
        }
        n.report(&rc, ops);
    }
}

/// What the lazy window interpolated: samples, of how many its planes
/// hold, and the [`ticks`] it took within `project` (of how many).
#[derive(Default)]
pub(super) struct Work {
    pub(super) evaluated: u64,
    pub(super) total: u64,
    pub(super) ticks: u64,
    pub(super) project_ticks: u64,
}

/// A cheap monotonic clock for the time split within `project` (tens of
/// thousands of laps a frame): the time-stamp counter on x86-64, where
/// reading it costs a few nanoseconds; elsewhere none (the split is then 0).
#[inline(always)]
fn ticks() -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: RDTSC is part of x86-64.
        unsafe { std::arch::x86_64::_rdtsc() }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        0
    }
}

/// The first set bit `≥ from` and `< to` of a bit set.
#[inline(always)]
pub(super) fn next_bit(bits: &[u64], from: usize, to: usize) -> Option<usize> {
    let mut w = from / 64;
    if from >= to {
        return None;
    }
    let mut x = bits[w] & (u64::MAX << (from % 64));
    loop {
        if x != 0 {
            let v = w * 64 + x.trailing_zeros() as usize;
            return (v < to).then_some(v);
        }
        w += 1;
        if w * 64 >= to {
            return None;
        }
        x = bits[w];
    }
}

/// Transpose a 64 × 64 bit matrix in place: bit `c` of row `i` becomes bit
/// `i` of row `c` (`transpose64_is_the_transpose`). Six rounds of block
/// swaps (Hacker's Delight, 7–3, for bit 0 as column 0).
#[inline(always)]
pub(super) fn transpose64(a: &mut [u64; 64]) {
    let mut j = 32;
    let mut m: u64 = 0x0000_0000_FFFF_FFFF;
    while j != 0 {
        let mut k = 0;
        while k < 64 {
            let t = ((a[k] >> j) ^ a[k + j]) & m;
            a[k + j] ^= t;
            a[k] ^= t << j;
            k = (k + j + 1) & !j;
        }
        j >>= 1;
        m ^= m << j;
    }
}
