//! Clear cells: the exact transparent-skip table of the golden models (levels of nested erosions) and its view in a model's permuted axes.

use super::*;
use cube3_core::volume::Voxels;

/// Where a compositing sample is exactly transparent, known without
/// interpolating it: the transfer function's opacity is 0 up to `d0`, and a
/// trilinear or sheared sample is a convex combination of its voxels, so
/// when every voxel of its neighbourhood is at most `d0 − 1` (integers) its
/// opacity is exactly 0 and it changes nothing (front-to-back compositing
/// adds `(1 − A)·0`). Cell `c` is clear when the largest voxel of
/// `[2c, 2c + 4)` along each axis (a 2-voxel cell and the next), computed per
/// frame from the voxels, is below `d0`, so one lookup bounds any
/// neighbourhood whose lower corner lies in cell `c` and that spans at most
/// 3 voxels per axis (the discrete models' neighbourhoods do; trilinear's
/// spans 2).
///
/// Each clear cell also has a **level** `L ≥ 1`: every cell within
/// Chebyshev distance `k = 2^(L−1) − 1` of it (in cells) is clear too. A
/// ray of a discrete model moves at most one voxel per slice along every
/// permuted axis, so its neighbourhood's lowest corner moves at most `j`
/// voxels in `j` slices and its cell at most `⌈j/2⌉` cells: from a cell of
/// level `L`, the next `2k + 1 = 2^L − 1` samples are all exactly
/// transparent ([`Clear::skip_box`]; VolRen's points, whose positions are
/// rounded, keep a margin: [`Clear::skip_at`]). Levels come from nested erosions of
/// the clear cells by cubes (half-width `2k + 1` from three taps at
/// `−(k + 1), 0, k + 1` of half-width `k`, per axis), cells outside the
/// grid counting as not clear.
pub(crate) struct Clear {
    /// Level of each cell (0: not clear, `1..=LEVELS`: clear).
    pub(super) level: Vec<u8>,
    pub(super) nc: [usize; 3],
}

/// Largest [`Clear`] level: a skip of at most `2^LEVELS − 1` samples.
pub(super) const LEVELS: u8 = 6;

/// `dst[c] = min` over the taps `t` of `src[c + t]` along `axis` (cells
/// `nc`), a tap outside the grid reading `outside`; in parallel by slabs,
/// each tap a contiguous run the compiler vectorizes.
pub(super) fn min_taps(
    src: &[u8],
    dst: &mut [u8],
    nc: [usize; 3],
    axis: usize,
    taps: &[i64],
    outside: u8,
) {
    let slab = nc[0] * nc[1];
    dst.par_chunks_mut(slab).enumerate().for_each(|(z, d)| {
        d.fill(u8::MAX);
        if axis == 2 {
            for &t in taps {
                match usize::try_from(z as i64 + t) {
                    Ok(zt) if zt < nc[2] => min_into(d, &src[zt * slab..(zt + 1) * slab]),
                    _ => d.iter_mut().for_each(|x| *x = (*x).min(outside)),
                }
            }
            return;
        }
        // Along x, a block is a row; along y, the slab.
        let (stride, n) = if axis == 0 {
            (1, nc[0])
        } else {
            (nc[0], nc[1])
        };
        let src = &src[z * slab..(z + 1) * slab];
        for (d, s) in d.chunks_mut(stride * n).zip(src.chunks(stride * n)) {
            for &t in taps {
                // Lines `p` with `p + t` inside `0..n`.
                let lo = (-t).clamp(0, n as i64) as usize;
                let hi = (n as i64 - t).clamp(lo as i64, n as i64) as usize;
                d[..lo * stride]
                    .iter_mut()
                    .for_each(|x| *x = (*x).min(outside));
                d[hi * stride..]
                    .iter_mut()
                    .for_each(|x| *x = (*x).min(outside));
                let from = (lo as i64 + t) as usize * stride;
                min_into(
                    &mut d[lo * stride..hi * stride],
                    &s[from..from + (hi - lo) * stride],
                );
            }
        }
    });
}

/// `d[i] = min(d[i], s[i])`.
pub(super) fn min_into(d: &mut [u8], s: &[u8]) {
    for (x, &y) in d.iter_mut().zip(s) {
        *x = (*x).min(y);
    }
}

impl Clear {
    /// `None` unless compositing with a transfer function that is
    /// transparent over some densities from 0 up.
    pub(crate) fn new(vol: &Volume, sh: &Shading) -> Option<Clear> {
        if !matches!(sh.projection, Projection::Composite) {
            return None;
        }
        let pts = &sh.transfer.opacity;
        let d0 = pts.iter().take_while(|p| p[1] == 0.0).last()?[0];
        if d0 < 1.0 {
            return None;
        }
        let [nx, ny, nz] = vol.dims;
        let nc = [nx.div_ceil(2), ny.div_ceil(2), nz.div_ceil(2)];
        let slab = nc[0] * nc[1];
        // An integer density is below `d0` when it is at most `lim`.
        let lim = (d0 - 1.0).floor().min(u16::MAX as f64) as u16;
        // Whether each 2-cube's maximum is at most `lim`, by cell slab: the
        // slab's rows maxed voxel by voxel, then in pairs.
        let mut f = vec![0u8; slab * nc[2]];
        f.par_chunks_mut(slab).enumerate().for_each(|(cz, f)| {
            let mut m = vec![0u16; nx];
            for (cy, f) in f.chunks_mut(nc[0]).enumerate() {
                m.fill(0);
                for z in 2 * cz..(2 * cz + 2).min(nz) {
                    for y in 2 * cy..(2 * cy + 2).min(ny) {
                        let r = nx * (y + ny * z)..nx * (y + ny * z + 1);
                        match &vol.data {
                            Voxels::U8(d) => {
                                for (a, &v) in m.iter_mut().zip(&d[r]) {
                                    *a = (*a).max(v as u16);
                                }
                            }
                            Voxels::U16(d) => {
                                for (a, &v) in m.iter_mut().zip(&d[r]) {
                                    *a = (*a).max(v);
                                }
                            }
                        }
                    }
                }
                for (x, c) in f.iter_mut().zip(m.chunks(2)) {
                    *x = (c.iter().max().copied().unwrap_or(0) <= lim) as u8;
                }
            }
        });
        // A cell is clear when its 2-cube and its upper neighbours' are (a
        // 2-cube outside the grid holds only the 0 the models read there).
        let mut level = vec![0u8; f.len()];
        min_taps(&f, &mut level, nc, 0, &[0, 1], 1);
        min_taps(&level, &mut f, nc, 1, &[0, 1], 1);
        min_taps(&f, &mut level, nc, 2, &[0, 1], 1);
        // Levels by nested erosion: a cell whose neighbours at
        // `{−2^m, 0, 2^m}³` all reach level `m + 1` goes up to `m + 2`.
        let mut g = vec![0u8; level.len()];
        for m in 0..LEVELS - 1 {
            let t = 1i64 << m;
            min_taps(&level, &mut f, nc, 0, &[-t, 0, t], 0);
            min_taps(&f, &mut g, nc, 1, &[-t, 0, t], 0);
            min_taps(&g, &mut f, nc, 2, &[-t, 0, t], 0);
            let grew = level
                .par_chunks_mut(slab)
                .zip(f.par_chunks(slab))
                .map(|(l, e)| {
                    let mut grew = false;
                    for (l, &e) in l.iter_mut().zip(e) {
                        let up = e > m;
                        *l = if up { m + 2 } else { *l };
                        grew |= up;
                    }
                    grew
                })
                .reduce(|| false, |a, b| a || b);
            if !grew {
                break;
            }
        }
        Some(Clear { level, nc })
    }

    /// The view's axis mapping for [`Clear::skip_box`].
    pub(crate) fn perm(&self, view: &View) -> PermCells {
        let stride = [1, self.nc[0] as i64, (self.nc[0] * self.nc[1]) as i64];
        PermCells {
            stride: view.axes.map(|a| stride[a]),
            nc: view.axes.map(|a| self.nc[a] as i64),
            flip: view.flip,
            n: view.n.map(|x| x as i64),
        }
    }

    /// The cell of the permuted box `lo ..= hi` (`(u, v, w)`): its lowest
    /// object corner is `lo` along axes that run with the object axis and
    /// `n − 1 − hi` along flipped ones. `None` outside the grid.
    #[inline(always)]
    fn cell_of_box(pc: &PermCells, lo: [i64; 3], hi: [i64; 3]) -> Option<usize> {
        let mut i = 0i64;
        for k in 0..3 {
            let o = if pc.flip[k] {
                pc.n[k] - 1 - hi[k]
            } else {
                lo[k]
            };
            let c = o >> 1;
            if c < 0 || c >= pc.nc[k] {
                return None;
            }
            i += c * pc.stride[k];
        }
        Some(i as usize)
    }

    /// [`Clear::clear`] of the permuted box `lo ..= hi` (see
    /// [`Clear::cell_of_box`]).
    #[cfg(test)]
    pub(crate) fn clear_box(&self, pc: &PermCells, lo: [i64; 3], hi: [i64; 3]) -> bool {
        Self::cell_of_box(pc, lo, hi).is_some_and(|i| self.level[i] > 0)
    }

    /// How many samples of a discrete ray, from the one whose neighbourhood
    /// is the permuted box `lo ..= hi` on, are exactly transparent by the
    /// box's cell level: `2^L − 1` (0 when the cell is not clear).
    #[inline(always)]
    pub(crate) fn skip_box(&self, pc: &PermCells, lo: [i64; 3], hi: [i64; 3]) -> usize {
        Self::cell_of_box(pc, lo, hi).map_or(0, |i| (1usize << self.level[i]) - 1)
    }

    /// The cell of the neighbourhood with lower corner `p` (object voxel
    /// coordinates); `None` outside the grid.
    #[inline(always)]
    fn cell_at(&self, p: [i64; 3]) -> Option<usize> {
        let c = [0, 1, 2].map(|k| p[k].div_euclid(2));
        if (0..3).any(|k| c[k] < 0 || c[k] as usize >= self.nc[k]) {
            return None;
        }
        Some(c[0] as usize + self.nc[0] * (c[1] as usize + self.nc[1] * c[2] as usize))
    }

    /// Whether every voxel of the neighbourhood with lower corner `p`
    /// (object voxel coordinates, at most 3 voxels per axis) is below the
    /// first non-transparent density. Corners outside the volume: `false`.
    #[cfg(test)]
    pub(crate) fn clear(&self, p: [i64; 3]) -> bool {
        self.cell_at(p).is_some_and(|i| self.level[i] > 0)
    }

    /// How many points of a VolRen ray, from the one whose trilinear
    /// neighbourhood has lower corner `p` on, are exactly transparent: 0
    /// when its cell is not clear; otherwise at least this one, and at a
    /// cell of level `L`, `2^L − 3`. A step moves a point at most one
    /// voxel per axis (the direction is a unit vector), so `j` steps move
    /// its corner at most `j` voxels — `j + 1` allowing for the rounding of
    /// `q + t·d` — and its cell at most `⌈(j + 1)/2⌉ ≤ r = 2^(L−1) − 1`
    /// cells for `j ≤ 2^L − 4`: into cells of the clear ball, all in the
    /// grid. The run's points also stay inside VolRen's sampled box: from a
    /// cell at least `r` cells from the far face, `2r − 2` steps end below
    /// `2·nc − 2 + ε < n` (and no point of a clear cell is below 0).
    #[inline(always)]
    pub(crate) fn skip_at(&self, p: [i64; 3]) -> usize {
        self.cell_at(p).map_or(0, |i| match self.level[i] {
            0 => 0,
            l => ((1usize << l).saturating_sub(3)).max(1),
        })
    }
}

/// A view's permuted axes over [`Clear`]'s cells: per `u, v, w`, the cell
/// stride and count of its object axis, whether it is flipped, its extent.
pub(crate) struct PermCells {
    stride: [i64; 3],
    nc: [i64; 3],
    flip: [bool; 3],
    n: [i64; 3],
}
