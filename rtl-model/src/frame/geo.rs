//! Geometry shared by the PRPs of one frame: where a PRP's beams are
//! (template steps, base-plane origin, strides), the fetch into a 2D buffer,
//! live ranges and inside tests.

use super::*;

/// Geometry shared by the PRPs of one frame.
pub(super) struct Geo<'a> {
    /// Voxels, laid out with `strides` (object x, y, z).
    pub(super) data: Voxels<'a>,
    pub(super) strides: [i64; 3],
    pub(super) view: &'a View,
    pub(super) tp: &'a Template,
    pub(super) u0: i64,
    pub(super) v0: i64,
    pub(super) wb: usize,
    pub(super) nw: usize,
    /// Compositing: the smallest sample that is not transparent (the
    /// visible-slice masks mark blocks reaching it); `u32::MAX` otherwise.
    pub(super) first_visible: u32,
    /// The largest voxel of each contiguous row of `n_u` voxels of `data`
    /// (every beam is such a row, or part of one), when the frame skips the
    /// beams no picked block reads; `None`: every beam is fetched.
    pub(super) beams: Option<&'a [u16]>,
    /// Debug builds fill skipped beams with this (the largest voxel value),
    /// so that a block reading one would change the image.
    pub(super) poison: u16,
    /// Rows of `data` per step of v and of w (u, the beams' axis, is its
    /// contiguous axis: stride ±1, rows of `n_u` voxels).
    pub(super) row_strides: [i64; 2],
    /// A perspective region's rays (`None`: the parallel template's).
    pub(super) persp: Option<PerspRays<'a>>,
}

/// `dst[k] = f(beam[cols[k]])`: the de-fanning gather of one beam.
#[inline(always)]
fn gather<T: Copy>(dst: &mut [u16], cols: &[i32], beam: &[T], f: impl Fn(T) -> u16) {
    for (o, &c) in dst.iter_mut().zip(cols) {
        *o = f(beam[c as usize]);
    }
}

/// [`gather`] from a beam stored against u (`beam[n_u − 1 − c]`).
#[inline(always)]
fn gather_rev<T: Copy>(dst: &mut [u16], cols: &[i32], beam: &[T], f: impl Fn(T) -> u16) {
    let top = beam.len() - 1;
    for (o, &c) in dst.iter_mut().zip(cols) {
        *o = f(beam[top - c as usize]);
    }
}

/// The rays of a perspective region as the frame reads them: absolute
/// columns and rows of every ray at every slice (from the PERSP_TEMPLATE
/// tables), and per slice the rays inside the volume and the live rays.
pub(super) struct PerspRays<'a> {
    pub(super) t: &'a PerspTemplate,
    /// `u0 + r + ξ_r[s]`, `[s * nr + r]`, `s ∈ 0 ..= nw`, `r ∈ 0 ..= wb`.
    /// (i32: 4096-voxel extents and their aprons fit; the table is read
    /// once per PRP, so its size is the fetch's traffic.)
    cols: Vec<i32>,
    /// `v0 + j + η_j[s]`, `[s * nj + j]`, `j ∈ 0 ..= hb + 1`.
    rows: Vec<i64>,
    nr: usize,
    nj: usize,
    /// Per slice `0 .. nw`: the buffer columns whose voxel is inside along u.
    span: Vec<(usize, usize)>,
    /// Per slice `0 .. nw`: rays whose neighbourhood may touch the volume.
    live: Vec<(usize, usize)>,
}

impl PerspRays<'_> {
    /// Column of ray `r` at slice `s`.
    #[inline(always)]
    pub(super) fn col(&self, s: usize, r: usize) -> i64 {
        self.cols[s * self.nr + r] as i64
    }

    /// Row of PRP `j` at slice `s` (`None` beyond the table).
    #[inline(always)]
    pub(super) fn row(&self, s: usize, j: i64) -> Option<i64> {
        (j >= 0 && (j as usize) < self.nj).then(|| self.rows[s * self.nj + j as usize])
    }

    /// TRILIN's X weights of rays `a .. a + len` at slice `s`.
    #[inline(always)]
    pub(super) fn wx(&self, s: usize, a: usize, len: usize) -> &[u32] {
        &self.t.x.weights[s * self.nr + a..s * self.nr + a + len]
    }
}

impl<'a> Geo<'a> {
    /// The frame geometry of `view` over voxels `data` laid out with `strides`.
    pub(super) fn new(
        data: Voxels<'a>,
        strides: [i64; 3],
        view: &'a View,
        tp: &'a Template,
    ) -> Geo<'a> {
        let [wb, _] = view.base_size();
        let [u0, v0] = view.base_origin();
        Geo {
            data,
            strides,
            view,
            tp,
            u0,
            v0,
            wb,
            nw: view.n[2],
            first_visible: u32::MAX,
            beams: None,
            poison: 0,
            row_strides: [1, 2].map(|k| strides[view.axes[k]] / view.n[0].max(1) as i64),
            persp: None,
        }
    }

    /// The frame geometry of perspective region `reg` (its frame in
    /// `reg.view`) with template `pt`; `tp` carries only the offset.
    pub(super) fn new_persp(
        data: Voxels<'a>,
        strides: [i64; 3],
        reg: &'a Region,
        tp: &'a Template,
        pt: &'a PerspTemplate,
    ) -> Geo<'a> {
        let mut g = Geo::new(data, strides, &reg.view, tp);
        let [wb, hb] = reg.size;
        let [u0, v0] = reg.origin;
        let (nr, nj, nw) = (wb + 1, hb + 2, reg.view.n[2]);
        debug_assert_eq!((pt.x.rays(), pt.y.rays(), pt.n), (nr, nj, nw));
        let cols: Vec<i32> = (0..=nw)
            .flat_map(|s| (0..nr).map(move |r| (u0 + r as i64 + pt.x.step(s, r) as i64) as i32))
            .collect();
        let rows: Vec<i64> = (0..=nw)
            .flat_map(|s| (0..nj).map(move |j| v0 + j as i64 + pt.y.step(s, j) as i64))
            .collect();
        let nu = reg.view.n[0] as i32;
        // Columns increase with r (the rays keep their order), so each
        // range is found by a partition point.
        let first =
            |s: usize, t: i32, k: usize| cols[s * nr..s * nr + k].partition_point(|&c| c < t);
        let span = (0..nw)
            .map(|s| (first(s, 0, nr), first(s, nu, nr)))
            .collect();
        let live = (0..nw)
            .map(|s| {
                // Ray r reads columns of r and r + 1 at s and s + 1.
                let lo = (0..wb)
                    .position(|r| cols[s * nr + r + 1].max(cols[(s + 1) * nr + r + 1]) >= 0)
                    .unwrap_or(wb);
                let hi = (0..wb)
                    .rposition(|r| cols[s * nr + r].min(cols[(s + 1) * nr + r]) < nu)
                    .map_or(0, |r| r + 1);
                (lo, hi.max(lo))
            })
            .collect();
        g.u0 = u0;
        g.v0 = v0;
        g.wb = wb;
        g.persp = Some(PerspRays {
            t: pt,
            cols,
            rows,
            nr,
            nj,
            span,
            live,
        });
        g
    }

    /// Row `v` of beam `s` of PRP `j`: `v0 + j + Y[s]` (parallel) or the
    /// Y table's (perspective; `None` beyond it).
    #[inline(always)]
    pub(super) fn beam_v(&self, j: i64, s: usize) -> Option<i64> {
        match &self.persp {
            None => Some(self.v0 + j + self.tp.steps[s].y as i64),
            Some(p) => p.row(s, j),
        }
    }

    /// `out[s]` (`nw + 1` entries): whether beam `s` of PRP `j` (which may
    /// lie beyond the base plane's rows) may hold a voxel of at least `t`.
    /// False outside the volume and for the all-zero row behind the last
    /// slice; from the row maxima `beams` (an upper bound of the beam's
    /// voxels), true for every beam without them.
    pub(super) fn hot_beams(&self, j: i64, t: u32, out: &mut [bool]) {
        let n = self.view.n;
        for (s, h) in out.iter_mut().enumerate() {
            *h = s < self.nw && {
                let v = self.beam_v(j, s).unwrap_or(-1);
                v >= 0
                    && v < n[1] as i64
                    && self
                        .beams
                        .is_none_or(|bm| bm[self.beam_row(v, s)] as u32 >= t)
            };
        }
    }

    /// The chunks of `chunk` base rows of a frame of `hb` rows, heaviest
    /// first by an estimate of their work (ties in index order): the beams
    /// that may hold a voxel of at least `t` ([`Geo::hot_beams`]) among
    /// every fourth PRP and every second slice of the chunk. Index order
    /// without the beam maxima. Only the schedule follows it
    /// ([`Pipeline::run_chunks`]); every chunk's result is the same.
    pub(super) fn chunk_order(&self, hb: usize, chunk: usize, t: u32) -> Vec<usize> {
        let nc = hb.div_ceil(chunk.max(1));
        let Some(bm) = self.beams else {
            return (0..nc).collect();
        };
        let nv = self.view.n[1] as i64;
        let mut cost: Vec<(usize, usize)> = (0..nc)
            .map(|c| {
                let rows = (c * chunk..((c + 1) * chunk).min(hb)).step_by(4);
                let hot = rows
                    .flat_map(|j| (0..self.nw).step_by(2).map(move |s| (j, s)))
                    .filter(|&(j, s)| {
                        let v = self.beam_v(j as i64, s).unwrap_or(-1);
                        v >= 0 && v < nv && bm[self.beam_row(v, s)] as u32 >= t
                    })
                    .count();
                (hot, c)
            })
            .collect();
        cost.sort_by_key(|&(hot, c)| (std::cmp::Reverse(hot), c));
        cost.into_iter().map(|(_, c)| c).collect()
    }

    /// The row of `beams` (the contiguous row of `data`) that holds beam
    /// `s` at `v` (inside the volume).
    #[inline(always)]
    pub(super) fn beam_row(&self, v: i64, s: usize) -> usize {
        let (n, flip) = (self.view.n, self.view.flip);
        let vf = if flip[1] { n[1] as i64 - 1 - v } else { v };
        let wf = if flip[2] {
            n[2] as i64 - 1 - s as i64
        } else {
            s as i64
        };
        let row = vf * self.row_strides[0] + wf * self.row_strides[1];
        debug_assert_eq!(row, {
            let p = self.view.voxel_of(0, v, s as i64);
            let i: i64 = (0..3).map(|k| p[k] * self.strides[k]).sum();
            i / n[0] as i64
        });
        row as usize
    }

    /// Fetch the PRP of base row `j` into `buf` (`(nw + 1) × (wb + 1)`):
    /// beam `s` is row `v = bv + Y[s]` of slice `s`, read from
    /// `u = u0 + r + X[s]` on; 0 outside the volume. With `need`, only the
    /// beams `s` with `need[s]` are fetched (the other rows keep whatever
    /// they held; debug builds fill them with `poison`).
    #[inline(always)]
    pub(super) fn fetch(&self, j: usize, buf: &mut [u16], need: Option<&[bool]>, ops: &mut Ops) {
        let cols = self.wb + 1;
        let bv = self.v0 + j as i64;
        let idx =
            |p: [i64; 3]| p[0] * self.strides[0] + p[1] * self.strides[1] + p[2] * self.strides[2];
        let mut fetched = 0u64;
        if let Some(p) = &self.persp {
            // De-fanning: per slice an order-preserving gather of each
            // ray's voxel from its beam (the voxels between rays are not
            // stored, Fig. 3b).
            for s in 0..self.nw {
                let row = &mut buf[s * cols..(s + 1) * cols];
                if need.is_some_and(|n| !n[s]) {
                    if cfg!(debug_assertions) {
                        row.fill(self.poison);
                    }
                    continue;
                }
                let (lo, hi) = self.beam_span(j, s);
                row[..lo].fill(0);
                row[hi..].fill(0);
                if lo >= hi {
                    continue;
                }
                let v = p.row(s, j as i64).unwrap_or(-1);
                let p0 = idx(self.view.voxel_of(0, v, s as i64));
                let stride = idx(self.view.voxel_of(1, v, s as i64)) - p0;
                let nu = self.view.n[0];
                let cs = &p.cols[s * p.nr + lo..s * p.nr + hi];
                let dst = &mut row[lo..hi];
                // The beam as a slice of `n_u` voxels (contiguous when u
                // is the data's first axis, as the frame arranges); each
                // ray's column indexes it.
                if stride == 1 || stride == -1 {
                    let a = if stride == 1 {
                        p0
                    } else {
                        p0 - (nu as i64 - 1)
                    } as usize;
                    // This beam's row in the next PRP, asked for ahead (as
                    // in the parallel fetch below).
                    if let Some(vn) = p.row(s, j as i64 + 1).filter(|&vn| vn >= 0) {
                        let pn = idx(self.view.voxel_of(0, vn, s as i64));
                        let an = if stride == 1 {
                            pn
                        } else {
                            pn - (nu as i64 - 1)
                        };
                        match self.data {
                            Voxels::Wide(d) => cube3_core::prefetch(d, an, nu),
                            Voxels::Narrow(d) => cube3_core::prefetch(d, an, nu),
                        }
                    }
                    match (self.data, stride == 1) {
                        (Voxels::Wide(d), true) => gather(dst, cs, &d[a..a + nu], |x| x),
                        (Voxels::Wide(d), false) => gather_rev(dst, cs, &d[a..a + nu], |x| x),
                        (Voxels::Narrow(d), true) => gather(dst, cs, &d[a..a + nu], |x| x as u16),
                        (Voxels::Narrow(d), false) => {
                            gather_rev(dst, cs, &d[a..a + nu], |x| x as u16)
                        }
                    }
                } else {
                    for (out, &c) in dst.iter_mut().zip(cs) {
                        let i = (p0 + stride * c as i64) as usize;
                        *out = match self.data {
                            Voxels::Wide(d) => d[i],
                            Voxels::Narrow(d) => d[i] as u16,
                        };
                    }
                }
                fetched += (hi - lo) as u64;
            }
            buf[self.nw * cols..(self.nw + 1) * cols].fill(0);
            ops.count("prp_fetch", fetched);
            return;
        }
        // The data index of a voxel's neighbour at v + 1: where the beams of
        // PRP `j + 1`, the next fetched, lie.
        let next = idx(self.view.voxel_of(0, 1, 0)) - idx(self.view.voxel_of(0, 0, 0));
        for s in 0..self.nw {
            let st = self.tp.steps[s];
            let v = bv + st.y as i64;
            let row = &mut buf[s * cols..(s + 1) * cols];
            if need.is_some_and(|n| !n[s]) {
                if cfg!(debug_assertions) {
                    row.fill(self.poison);
                }
                continue;
            }
            let (lo, hi) = self.beam_span(j, s);
            if lo >= hi {
                row.fill(0);
                continue;
            }
            let off = self.u0 + st.x as i64;
            // Only the columns outside the volume are cleared.
            row[..lo].fill(0);
            row[hi..].fill(0);
            let p0 = idx(self.view.voxel_of(off, v, s as i64));
            let stride = idx(self.view.voxel_of(off + 1, v, s as i64)) - p0;
            let dst = &mut row[lo..hi];
            if stride == 1 || stride == -1 {
                // A contiguous run; when u runs against the data's first
                // axis, a copy, reversed.
                let a = if stride == 1 {
                    (p0 + lo as i64) as usize
                } else {
                    (p0 - (hi as i64 - 1)) as usize
                };
                // The next PRP's beam is one row away in a plane of its
                // own: each of the `nw` beams is a stream of its own, too
                // many for the hardware prefetcher, so it is asked for a
                // row ahead (measured: docs/performance.md).
                let ahead = a as i64 + next;
                match self.data {
                    Voxels::Wide(d) => {
                        cube3_core::prefetch(d, ahead, hi - lo);
                        dst.copy_from_slice(&d[a..a + dst.len()]);
                    }
                    Voxels::Narrow(d) => {
                        cube3_core::prefetch(d, ahead, hi - lo);
                        for (o, &v) in dst.iter_mut().zip(&d[a..a + hi - lo]) {
                            *o = v as u16;
                        }
                    }
                }
                if stride == -1 {
                    dst.reverse();
                }
            } else {
                for (r, out) in dst.iter_mut().enumerate() {
                    let i = (p0 + stride * (lo + r) as i64) as usize;
                    *out = match self.data {
                        Voxels::Wide(d) => d[i],
                        Voxels::Narrow(d) => d[i] as u16,
                    };
                }
            }
            fetched += (hi - lo) as u64;
        }
        // The row behind the last slice (the back plane of the last sample).
        buf[self.nw * cols..(self.nw + 1) * cols].fill(0);
        ops.count("prp_fetch", fetched);
    }

    /// The columns `lo..hi` of beam `s` of PRP `j`'s buffer that lie in
    /// the volume (empty when the beam's row is outside it; the rest of the
    /// buffer row is 0).
    #[inline(always)]
    pub(super) fn beam_span(&self, j: usize, s: usize) -> (usize, usize) {
        let n = self.view.n;
        if s >= self.nw {
            return (0, 0);
        }
        if let Some(p) = &self.persp {
            return match p.row(s, j as i64) {
                Some(v) if v >= 0 && v < n[1] as i64 => p.span[s],
                _ => (0, 0),
            };
        }
        let st = self.tp.steps[s];
        let v = self.v0 + j as i64 + st.y as i64;
        if v < 0 || v >= n[1] as i64 {
            return (0, 0);
        }
        let off = self.u0 + st.x as i64;
        let lo = (-off).max(0) as usize;
        let hi = ((n[0] as i64 - off).min((self.wb + 1) as i64)).max(0) as usize;
        (lo.min(hi), hi)
    }

    /// Rays `r` of slice `s` whose neighbourhood may touch the volume.
    #[inline(always)]
    pub(super) fn live_range(&self, s: usize) -> (usize, usize) {
        if let Some(p) = &self.persp {
            return p.live[s];
        }
        let n = self.view.n;
        let (a, b) = (self.tp.steps[s].x as i64, self.tp.steps[s + 1].x as i64);
        let lo = (-(self.u0 + b) - 1).max(0) as usize;
        let hi = (n[0] as i64 - (self.u0 + a)).clamp(0, self.wb as i64) as usize;
        (lo.min(hi), hi)
    }

    /// Whether any voxel of slices `s, s+1` of PRPs `j, j+1` is in the volume along v.
    #[inline(always)]
    pub(super) fn rows_live(&self, j: usize, s: usize) -> bool {
        let n = self.view.n[1] as i64;
        if let Some(p) = &self.persp {
            return s < self.nw
                && [(s, j), (s, j + 1), (s + 1, j), (s + 1, j + 1)]
                    .iter()
                    .any(|&(s, j)| p.row(s, j as i64).is_some_and(|v| v >= 0 && v < n));
        }
        let bv = self.v0 + j as i64;
        let (a, b) = (self.tp.steps[s].y as i64, self.tp.steps[s + 1].y as i64);
        [bv + a, bv + 1 + a, bv + b, bv + 1 + b]
            .iter()
            .any(|&v| v >= 0 && v < n)
            && s < self.nw
    }

    /// Whether the full neighbourhood of sample `(r, s)` in PRP `j` is inside.
    #[inline(always)]
    pub(super) fn inside(&self, j: usize, s: usize, r: usize) -> bool {
        let n = self.view.n;
        if s + 1 >= self.nw {
            return false;
        }
        if let Some(p) = &self.persp {
            let (j, nv) = (j as i64, n[1] as i64);
            let u_lo = p.col(s, r).min(p.col(s + 1, r));
            let u_hi = p.col(s, r + 1).max(p.col(s + 1, r + 1));
            let (Some(a), Some(b), Some(c), Some(d)) = (
                p.row(s, j),
                p.row(s + 1, j),
                p.row(s, j + 1),
                p.row(s + 1, j + 1),
            ) else {
                return false;
            };
            return u_lo >= 0 && u_hi < n[0] as i64 && a.min(b) >= 0 && c.max(d) < nv;
        }
        let bv = self.v0 + j as i64;
        let (a, b) = (self.tp.steps[s], self.tp.steps[s + 1]);
        let u_lo = self.u0 + r as i64 + a.x as i64;
        let u_hi = self.u0 + r as i64 + 1 + b.x as i64;
        let v_lo = bv + a.y as i64;
        let v_hi = bv + 1 + b.y as i64;
        u_lo >= 0 && u_hi < n[0] as i64 && v_lo >= 0 && v_hi < n[1] as i64
    }
}
