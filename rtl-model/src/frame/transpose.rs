//! The x/y transpose of a volume whose beams do not run along its contiguous
//! axis (major axis x), with each beam's largest voxel; 16- or 8-bit copies,
//! the selective copy of a frame that skips beams, and the SSE2/AVX2 tile
//! kernels.

use super::*;

/// An element of the transposed copy: the voxels in 16 bits, or in 8 bits
/// when the volume's are 8-bit (half the copy's memory traffic).
#[cfg(target_arch = "x86_64")]
pub(super) trait Cell: Copy + Default + Send + Sync + crate::isa::x86::Lanes8 {
    /// The voxel `v` (which fits).
    fn from_voxel(v: u16) -> Self;
}

/// See the x86-64 definition.
#[cfg(not(target_arch = "x86_64"))]
pub(super) trait Cell: Copy + Default + Send + Sync {
    /// The voxel `v` (which fits).
    fn from_voxel(v: u16) -> Self;
}

impl Cell for u16 {
    fn from_voxel(v: u16) -> Self {
        v
    }
}

impl Cell for u8 {
    fn from_voxel(v: u16) -> Self {
        v as u8
    }
}

/// A voxel word of a volume's storage or of a copy: `u8` or `u16`.
#[cfg(target_arch = "x86_64")]
pub(super) trait Word: Copy + Sync + Into<u16> + crate::isa::x86::Load8 {}

/// See the x86-64 definition.
#[cfg(not(target_arch = "x86_64"))]
pub(super) trait Word: Copy + Sync + Into<u16> {}

impl Word for u8 {}
impl Word for u16 {}

/// The voxels a frame fetches beams from: 16-bit, or 8-bit (a volume
/// stored in bytes, or an 8-bit copy).
#[derive(Clone, Copy)]
pub(super) enum Voxels<'a> {
    Wide(&'a [u16]),
    Narrow(&'a [u8]),
}

impl<'a> Voxels<'a> {
    /// A volume's voxels as they are stored.
    pub(super) fn of(vol: &'a Volume) -> Voxels<'a> {
        match &vol.data {
            cube3_core::volume::Voxels::U8(d) => Voxels::Narrow(d),
            cube3_core::volume::Voxels::U16(d) => Voxels::Wide(d),
        }
    }
}

/// A frame's transposed copy, handed back to its pool when the frame ends
/// (or a [`Prepared`] one).
#[derive(Debug, PartialEq, Eq)]
pub(super) enum Transposed {
    Wide(Vec<u16>),
    Narrow(Vec<u8>),
}

/// The volume with x and y exchanged: `t[y + ny·(x + nx·z)] = v[x + nx·(y + ny·z)]`,
/// written into `t` (resized as needed; 8-bit cells take the low byte),
/// and the largest voxel of each of `t`'s rows (the beams along y):
/// `beams[x + nx·z] = max_y v[x + nx·(y + ny·z)]`.
///
/// With `skip = (t, d)` (a frame skipping beams, [`Scratch::plan_beams`]
/// with threshold `t` and reach `d`), only the columns a PRP may fetch are
/// copied: the 8-column groups ([`near_groups`]) within ±`d` columns and
/// ±`p` planes of a beam reaching `t`, `skip = (t, d, p)` (a beam within
/// ±`d` PRPs and ±`d` slices of a fetched one: major axis x, slices are
/// columns of x and PRPs run along z; `p = 2d` for a parallel view, the
/// template's Y stepping by at most one per slice, `d·(gap + step)` for a
/// perspective region whose adjacent PRPs are up to `gap` rows apart and
/// whose rows step by up to `step` a slice). The
/// other rows of `t` keep what they held; debug builds fill them with
/// `poison`, so that a frame reading one would change its image. A run
/// takes each plane's maxima `p` planes before it copies the plane (the
/// copy of plane `z` needs the maxima up to `z + p`), so the copy reads
/// voxels the maxima have just brought into cache.
pub(super) fn transpose_xy<C: Cell>(
    isa: Isa,
    vol: &Volume,
    t: &mut Vec<C>,
    beams: &mut Vec<u16>,
    skip: Option<(u32, usize, usize)>,
    poison: C,
) {
    match &vol.data {
        cube3_core::volume::Voxels::U8(d) => {
            transpose_words(isa, d, vol.dims, t, beams, skip, poison)
        }
        cube3_core::volume::Voxels::U16(d) => {
            transpose_words(isa, d, vol.dims, t, beams, skip, poison)
        }
    }
}

/// [`transpose_xy`] of voxels `data` (x fastest) of extent `[nx, ny, nz]`.
fn transpose_words<S: Word, C: Cell>(
    isa: Isa,
    data: &[S],
    [nx, ny, nz]: [usize; 3],
    t: &mut Vec<C>,
    beams: &mut Vec<u16>,
    skip: Option<(u32, usize, usize)>,
    poison: C,
) {
    let plane = nx * ny;
    t.resize(data.len(), C::default());
    beams.clear();
    beams.resize(nx * nz, 0);
    let Some((th, d, p)) = skip else {
        let planes = t.par_chunks_mut(plane).zip(beams.par_chunks_mut(nx));
        planes.enumerate().for_each(|(z, (dst, bz))| {
            let src = &data[z * plane..(z + 1) * plane];
            transpose_plane_any(isa, src, dst, Some(bz), None, nx, ny);
        });
        return;
    };
    // Runs of planes, each swept in order with its own maxima of the `p`
    // planes either side.
    const RUN: usize = 32;
    let ng = nx.div_ceil(TILE);
    let runs = t
        .par_chunks_mut(RUN * plane)
        .zip(beams.par_chunks_mut(RUN * nx));
    runs.enumerate().for_each(|(c, (dst, bz))| {
        let (z0, z1) = (c * RUN, (c * RUN + RUN).min(nz));
        let (h0, h1) = (z0.saturating_sub(p), (z1 + p).min(nz));
        // Maxima and near groups of planes `h0..h1`.
        let mut maxima = vec![0u16; (h1 - h0) * nx];
        let mut near = vec![false; (h1 - h0) * ng];
        let mut need = vec![false; ng];
        let mut next = z0;
        let mut copy = |z: usize, near: &[bool], need: &mut [bool]| {
            need.fill(false);
            for q in z.saturating_sub(p).max(h0)..(z + p + 1).min(h1) {
                for (o, &h) in need.iter_mut().zip(&near[(q - h0) * ng..(q - h0 + 1) * ng]) {
                    *o |= h;
                }
            }
            let src = &data[z * plane..(z + 1) * plane];
            let dst = &mut dst[(z - z0) * plane..(z - z0 + 1) * plane];
            transpose_plane_any(isa, src, dst, None, Some(need), nx, ny);
            if cfg!(debug_assertions) {
                for (x, row) in dst.chunks_mut(ny).enumerate() {
                    if !need[x / TILE] {
                        row.fill(poison);
                    }
                }
            }
        };
        for z in h0..h1 {
            let m = &mut maxima[(z - h0) * nx..(z - h0 + 1) * nx];
            column_maxima(isa, &data[z * plane..(z + 1) * plane], m);
            near_groups(m, th, d, &mut near[(z - h0) * ng..(z - h0 + 1) * ng]);
            while next < z1 && next + p <= z {
                copy(next, &near, &mut need);
                next += 1;
            }
        }
        while next < z1 {
            copy(next, &near, &mut need);
            next += 1;
        }
        bz.copy_from_slice(&maxima[(z0 - h0) * nx..(z1 - h0) * nx]);
    });
}

/// [`transpose_plane`], at the instruction-set level `isa`.
#[inline(always)]
pub(super) fn transpose_plane_any<S: Word, C: Cell>(
    isa: Isa,
    src: &[S],
    dst: &mut [C],
    bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = isa.avx2() {
        transpose_plane_avx2(tok, src, dst, bz, need, nx, ny);
        return;
    }
    let _ = isa;
    transpose_plane(src, dst, bz, need, nx, ny)
}

/// `bz[x] = max_y src[x + nx·y]` for a plane `src` of rows of `nx = bz.len()`
/// (rows maxed lane by lane; compiled for AVX2 at that level).
pub(super) fn column_maxima<S: Word>(isa: Isa, src: &[S], bz: &mut [u16]) {
    #[inline(always)]
    fn plain<S: Word>(src: &[S], bz: &mut [u16]) {
        bz.fill(0);
        for row in src.chunks_exact(bz.len()) {
            for (m, &v) in bz.iter_mut().zip(row) {
                *m = (*m).max(v.into());
            }
        }
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn wide<S: Word>(_: Avx2, src: &[S], bz: &mut [u16]) {
        plain(src, bz)
    }
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = isa.avx2() {
        // SAFETY: the token proves the CPU has AVX2.
        unsafe { wide(tok, src, bz) };
        return;
    }
    let _ = isa;
    plain(src, bz)
}

/// `out[g]`: whether a column of group `g` (columns `8g .. 8g + 8`) lies
/// within ±`d` columns of a beam whose maximum (`bz`) reaches `t`.
pub(super) fn near_groups(bz: &[u16], t: u32, d: usize, out: &mut [bool]) {
    out.fill(false);
    let n = bz.len();
    for (x, &m) in bz.iter().enumerate() {
        if m as u32 >= t {
            let (g0, g1) = (x.saturating_sub(d) / TILE, (x + d).min(n - 1) / TILE);
            out[g0..=g1].fill(true);
        }
    }
}

/// Tile side of the transpose, and the width of a column group of
/// [`needed_groups`].
pub(super) const TILE: usize = 8;

/// One z-plane of [`transpose_xy`]: `src` (`nx × ny`, x fastest) into
/// `dst` (y fastest) — with `need`, the columns of the groups it sets —
/// and, with `bz`, `bz[x]` = the largest voxel of column `x`.
#[inline(always)]
pub(super) fn transpose_plane<S: Word, C: Cell>(
    src: &[S],
    dst: &mut [C],
    mut bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    // 8×8 tiles (in-register on x86-64); the ragged edges go element by
    // element. A tile's rows are eight y of the same x: their lane-wise
    // maximum is what the tile adds to its eight beams.
    const T: usize = TILE;
    let (fx, fy) = (nx - nx % T, ny - ny % T);
    for y0 in (0..fy).step_by(T) {
        for x0 in (0..fx).step_by(T) {
            if need.is_some_and(|n| !n[x0 / T]) {
                continue;
            }
            let rows: [[u16; T]; T] = std::array::from_fn(|dy| {
                let o = x0 + nx * (y0 + dy);
                std::array::from_fn(|k| src[o + k].into())
            });
            let rows: [&[u16; T]; T] = std::array::from_fn(|dy| &rows[dy]);
            if let Some(bz) = bz.as_deref_mut() {
                let b: &mut [u16; T] = (&mut bz[x0..x0 + T]).try_into().expect("tile beams");
                for r in rows {
                    for (m, &v) in b.iter_mut().zip(r) {
                        *m = (*m).max(v);
                    }
                }
            }
            let cols = transpose8(rows);
            for (dx, c) in cols.iter().enumerate() {
                let o = y0 + ny * (x0 + dx);
                for (d, &v) in dst[o..o + T].iter_mut().zip(c) {
                    *d = C::from_voxel(v);
                }
            }
        }
    }
    transpose_edges(src, dst, bz, need, [nx, ny], [fx, fy]);
}

/// The ragged edges of a plane's transpose (outside the whole 8×8 tiles,
/// which end at `fx`, `fy`), element by element.
#[inline(always)]
pub(super) fn transpose_edges<S: Word, C: Cell>(
    src: &[S],
    dst: &mut [C],
    mut bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    [nx, ny]: [usize; 2],
    [fx, fy]: [usize; 2],
) {
    for y in 0..ny {
        let xs = if y < fy { fx..nx } else { 0..nx };
        for x in xs {
            if need.is_some_and(|n| !n[x / TILE]) {
                continue;
            }
            let v = src[x + nx * y].into();
            dst[y + ny * x] = C::from_voxel(v);
            if let Some(bz) = bz.as_deref_mut() {
                bz[x] = bz[x].max(v);
            }
        }
    }
}

/// [`transpose_plane`] for AVX2 CPUs: each 8×8 tile is loaded, maximized
/// into its beams and transposed in registers
/// ([`crate::isa::x86::transpose_tiles`]), with the bounds checked once per
/// plane instead of once per tile row; then the ragged edges.
#[cfg(target_arch = "x86_64")]
pub(super) fn transpose_plane_avx2<S: Word, C: Cell>(
    tok: Avx2,
    src: &[S],
    dst: &mut [C],
    bz: Option<&mut [u16]>,
    need: Option<&[bool]>,
    nx: usize,
    ny: usize,
) {
    let mut bz = bz;
    crate::isa::x86::transpose_tiles(tok, src, dst, bz.as_deref_mut(), need, nx, ny);
    let (fx, fy) = (nx - nx % TILE, ny - ny % TILE);
    transpose_edges(src, dst, bz, need, [nx, ny], [fx, fy]);
}

/// The largest voxel of each contiguous row of `n0` voxels of `data` (the
/// beams when they run along the data's first axis), into `out`.
pub(super) fn row_beams(data: Voxels, n0: usize, out: &mut Vec<u16>) {
    fn rows<S: Word>(data: &[S], n0: usize, out: &mut Vec<u16>) {
        const ROWS: usize = 256;
        out.clear();
        out.resize(data.len() / n0, 0);
        out.par_chunks_mut(ROWS)
            .zip(data.par_chunks(ROWS * n0))
            .for_each(|(o, d)| {
                for (m, row) in o.iter_mut().zip(d.chunks_exact(n0)) {
                    *m = row.iter().fold(0, |a, &v| a.max(v.into()));
                }
            });
    }
    match data {
        Voxels::Narrow(d) => rows(d, n0, out),
        Voxels::Wide(d) => rows(d, n0, out),
    }
}

/// The transpose of an 8×8 tile given as its rows: `out[c][r] = rows[r][c]`
/// (SSE2 on x86-64, part of its baseline).
#[inline(always)]
pub(super) fn transpose8(rows: [&[u16; 8]; 8]) -> [[u16; 8]; 8] {
    #[cfg(target_arch = "x86_64")]
    {
        crate::isa::x86::transpose8(rows)
    }
    #[cfg(not(target_arch = "x86_64"))]
    std::array::from_fn(|c| std::array::from_fn(|r| rows[r][c]))
}

/// The transpose buffer, kept between frames so its pages are not faulted
/// in again every frame (its contents are rewritten every frame: nothing
/// computed from a volume carries over).
pub(super) static TRANSPOSE_BUF: std::sync::Mutex<Vec<u16>> = std::sync::Mutex::new(Vec::new());

/// The same for 8-bit volumes' 8-bit copies.
pub(super) static TRANSPOSE_BUF8: std::sync::Mutex<Vec<u8>> = std::sync::Mutex::new(Vec::new());
