//! Per-worker scratch buffers of a frame (PRP buffers, sample planes, masks,
//! trees), kept between frames, and the plan of which beams a chunk of rows
//! fetches.

use super::*;

/// Per-worker buffers of a frame.
pub(super) struct Scratch {
    /// PRP buffer of the current base row, `(nw + 1) × (wb + 1)`.
    pub(super) cur: Vec<u16>,
    /// PRP buffer of the next base row.
    pub(super) up: Vec<u16>,
    /// Interpolated plane, `nw × wb` (`npad` rows allocated).
    pub(super) samples: Vec<u32>,
    /// Largest sample per (slice, block of rays).
    pub(super) bmax: Vec<u32>,
    /// The rays `lo..hi` of each slice whose samples the last
    /// interpolated plane holds (with `sparse`, only those are written).
    pub(super) live: Vec<(usize, usize)>,
    /// MIP with skipping: each ray's running maximum.
    pub(super) mip: Vec<u32>,
    /// Tree rows of one block of rays.
    pub(super) store: Vec<[u32; 4]>,
    /// The stored rows of a block's tree, `(position, row handle)` (rows
    /// transparent in every ray of the block are left out).
    pub(super) leaves: Vec<(usize, usize)>,
    /// Largest voxel of each (buffer row, block of 17 columns) of `cur`.
    pub(super) cur_max: Vec<u16>,
    /// The same for `up`.
    pub(super) up_max: Vec<u16>,
    /// Gradient window: the sample planes below and above the current one
    /// (empty when no gradient is read), and the block maxima of the
    /// current and next planes.
    pub(super) prev: Vec<u32>,
    pub(super) next: Vec<u32>,
    pub(super) mid: Vec<u32>,
    pub(super) mid_bmax: Vec<u32>,
    pub(super) next_bmax: Vec<u32>,
    /// Visible-slice masks of the planes (see `PlaneOut::vmask`).
    pub(super) vmask: Vec<u64>,
    pub(super) mid_vmask: Vec<u64>,
    pub(super) next_vmask: Vec<u64>,
    /// The gradient frame's ring of PRP buffers (`ring_tag`: which PRP each
    /// holds), their [`dilated_bits`], all-clear bits, and scratch.
    pub(super) ring_tag: [Option<usize>; RING],
    pub(super) ring_buf: [Vec<u16>; RING],
    pub(super) ring_wv: [Vec<u64>; RING],
    /// The lazily interpolated gradient window (planes `j − 1`, `j`, `j +
    /// 1` of row `j`; see `lazy.rs`).
    pub(super) win: [WinPlane; 3],
    pub(super) zero_wv: Vec<u64>,
    pub(super) col_bits: Vec<u64>,
    pub(super) row_bits: Vec<u64>,
    /// Per beam of a PRP (`nw + 1`): see [`Scratch::plan_beams`].
    pub(super) beam_need: Vec<bool>,
    pub(super) beam_hot: Vec<bool>,
    pub(super) beam_tmp: Vec<bool>,
    /// [`Geo::hot_beams`] of recent PRPs (`hot_tag`: which PRP a slot
    /// holds, slot `q mod HOT_SLOTS`).
    pub(super) hot_tag: [Option<i64>; HOT_SLOTS],
    pub(super) hot_ring: [Vec<bool>; HOT_SLOTS],
}

/// PRP buffers in a gradient frame's ring: the lazy window reads PRPs
/// `j − 2 ..= j + 3` while it shades row `j`.
pub(super) const RING: usize = 8;

/// One plane of the lazily interpolated gradient window: block `b`'s
/// slices `0..upto[b]` are interpolated (those a selection picks; the
/// others are never read).
#[derive(Default)]
pub(super) struct WinPlane {
    /// The plane (`None`: outside the base plane, every sample 0).
    pub(super) p: Option<usize>,
    /// Samples, `nw × wb`.
    pub(super) samples: Vec<u32>,
    /// Bit `s` of block `b` (`b · words + s / 64`): its samples of slice `s`
    /// reach the first visible sample (set as slices are interpolated).
    pub(super) vmask: Vec<u64>,
    /// Bit `s` of block `b`: the selection picks it ([`Select::Needed`]).
    pub(super) pick: Vec<u64>,
    /// Per block, the slices interpolated so far.
    pub(super) upto: Vec<u32>,
}

/// PRPs whose hot beams a worker keeps (at least the `2d + 1 = 5` one
/// fetch reads).
pub(super) const HOT_SLOTS: usize = 8;

/// The `d` of [`Scratch::plan_beams`] for frames without a gradient: a
/// block of plane `p` is picked from beams `s, s + 1` of PRPs `p, p + 1`.
pub(super) const REACH_PLAIN: usize = 1;

/// The same with a gradient: beams `s − 1 ..= s + 2` of PRPs `p − 1 ..= p + 2`.
pub(super) const REACH_SHADED: usize = 2;

impl Scratch {
    pub(super) fn new(nw: usize, wb: usize, npad: usize, nb: usize) -> Scratch {
        let cols = wb + 1;
        Scratch {
            cur: vec![0; (nw + 1) * cols],
            up: vec![0; (nw + 1) * cols],
            samples: vec![0; npad * wb],
            bmax: vec![0; nw * nb],
            live: vec![(0, 0); nw],
            mip: vec![0; wb],
            store: vec![[0; 4]; npad * BLOCK],
            leaves: Vec::with_capacity(npad),
            cur_max: vec![0; (nw + 1) * nb],
            up_max: vec![0; (nw + 1) * nb],
            prev: Vec::new(),
            next: Vec::new(),
            mid: Vec::new(),
            mid_bmax: Vec::new(),
            next_bmax: Vec::new(),
            vmask: vec![0; nb * nw.div_ceil(64)],
            mid_vmask: Vec::new(),
            next_vmask: Vec::new(),
            ring_tag: [None; RING],
            ring_buf: Default::default(),
            ring_wv: Default::default(),
            win: Default::default(),
            zero_wv: Vec::new(),
            col_bits: Vec::new(),
            row_bits: Vec::new(),
            beam_need: vec![false; nw + 1],
            beam_hot: vec![false; nw + 1],
            beam_tmp: vec![false; nw + 1],
            hot_tag: [None; HOT_SLOTS],
            hot_ring: std::array::from_fn(|_| vec![false; nw + 1]),
        }
    }

    /// Before fetching PRP `j`: with the frame's beam maxima and a
    /// threshold `t`, set `beam_hot` ([`Geo::hot_beams`] of PRP `j`) and
    /// `beam_need`, and return true; otherwise false (fetch every beam).
    ///
    /// `beam_need[s]`: whether a block picked from voxels of at least `t`
    /// in beams `s − d ..= s + d` of PRPs `j − d ..= j + d` may read beam
    /// `s` of PRP `j` — false only where all those beams are below `t`.
    /// `d` = 1 for [`Select::Visible`] (a block of slice `s'` in plane `p`
    /// reads beams `s', s' + 1` of PRPs `p, p + 1` and is picked from
    /// those), 2 for [`Select::Needed`] (picked from beams `s' − 1 ..=
    /// s' + 2` of PRPs `p − 1 ..= p + 2`). The hot beams of the last PRPs
    /// are kept (`hot_tag`, cleared at the start of every chunk).
    pub(super) fn plan_beams(&mut self, geo: &Geo, j: usize, t: Option<u32>, d: usize) -> bool {
        let Some(t) = t.filter(|_| geo.beams.is_some()) else {
            return false;
        };
        let slot = |q: i64| q.rem_euclid(HOT_SLOTS as i64) as usize;
        self.beam_need.fill(false);
        for q in j as i64 - d as i64..=j as i64 + d as i64 {
            let k = slot(q);
            if self.hot_tag[k] != Some(q) {
                geo.hot_beams(q, t, &mut self.hot_ring[k]);
                self.hot_tag[k] = Some(q);
            }
            for (o, &h) in self.beam_need.iter_mut().zip(&self.hot_ring[k]) {
                *o |= h;
            }
        }
        // Dilate along the slices: `need[s]` is the OR of `tmp[s − d ..=
        // s + d]` (clipped), as 2d shifted ORs (no branch per beam).
        self.beam_tmp.copy_from_slice(&self.beam_need);
        let n = self.beam_tmp.len();
        for k in 1..=d.min(n) {
            let (need, tmp) = (&mut self.beam_need, &self.beam_tmp);
            for (o, &x) in need[..n - k].iter_mut().zip(&tmp[k..]) {
                *o |= x;
            }
            for (o, &x) in need[k..].iter_mut().zip(&tmp[..n - k]) {
                *o |= x;
            }
        }
        self.beam_hot
            .copy_from_slice(&self.hot_ring[slot(j as i64)]);
        true
    }

    pub(super) fn with_window(mut self) -> Scratch {
        let n = self.samples.len();
        self.prev = vec![0; n];
        self.next = vec![0; n];
        self.mid = vec![0; n];
        self.mid_bmax = vec![0; self.bmax.len()];
        self.next_bmax = vec![0; self.bmax.len()];
        self.mid_vmask = vec![0; self.vmask.len()];
        self.next_vmask = vec![0; self.vmask.len()];
        self.ring_buf = std::array::from_fn(|_| vec![0; self.cur.len()]);
        // Block bits per slice (`nw` slices of `nb` blocks).
        let nw = self.live.len();
        let words = (self.bmax.len() / nw.max(1)).div_ceil(64);
        self.ring_wv = std::array::from_fn(|_| vec![0; nw * words]);
        self.zero_wv = vec![0; nw * words];
        self.col_bits = vec![0; (self.cur.len() / (nw + 1)).div_ceil(64)];
        self.row_bits = vec![0; (nw + 1) * words];
        let nb = self.bmax.len() / nw.max(1);
        self.win = std::array::from_fn(|_| WinPlane {
            p: None,
            samples: vec![0; n],
            vmask: vec![0; self.vmask.len()],
            pick: vec![0; self.vmask.len()],
            upto: vec![0; nb],
        });
        self
    }
}

thread_local! {
    /// Each worker thread's frame buffers, kept between chunks and frames
    /// of the same sizes (so their pages are not faulted in again; every
    /// chunk rewrites what it reads: nothing computed carries over).
    static SCRATCH: std::cell::RefCell<Option<([usize; 4], bool, Scratch)>> =
        const { std::cell::RefCell::new(None) };
}

/// Run `f` with this thread's [`Scratch`] for sizes `[nw, wb, npad, nb]`
/// (with the gradient window when `window`), reallocated when they change.
pub(super) fn with_scratch<R>(
    key: [usize; 4],
    window: bool,
    f: impl FnOnce(&mut Scratch) -> R,
) -> R {
    SCRATCH.with(|cell| {
        let mut slot = cell.borrow_mut();
        let fits = matches!(&*slot, Some((k, w, _)) if *k == key && *w == window);
        if !fits {
            let [nw, wb, npad, nb] = key;
            let sc = Scratch::new(nw, wb, npad, nb);
            *slot = Some((key, window, if window { sc.with_window() } else { sc }));
        }
        let (_, _, sc) = slot.as_mut().expect("scratch just set");
        f(sc)
    })
}
