//! True3D and Sheared3D-f64: the discrete rays of the templates, with exact or sheared trilinear interpolation, and the ABC gradients of their samples.

use super::*;

/// Voxel addressing in the view's permuted frame: the index of `(u, v, w)`
/// is `c0 + s·(u, v, w)` (the axis permutation and flips folded into signed
/// strides, the same voxel as `View::voxel_of`); 0 outside.
pub(super) struct Perm<'a> {
    data: &'a cube3_core::volume::Voxels,
    c0: i64,
    s: [i64; 3],
    n: [i64; 3],
}

impl<'a> Perm<'a> {
    fn new(vol: &'a Volume, view: &View) -> Perm<'a> {
        let [nx, ny, _] = vol.dims;
        let stride = [1i64, nx as i64, (nx * ny) as i64];
        let (mut c0, mut s) = (0i64, [0i64; 3]);
        for (k, sk) in s.iter_mut().enumerate() {
            let a = view.axes[k];
            if view.flip[k] {
                c0 += stride[a] * (view.n[k] as i64 - 1);
                *sk = -stride[a];
            } else {
                *sk = stride[a];
            }
        }
        Perm {
            data: &vol.data,
            c0,
            s,
            n: view.n.map(|x| x as i64),
        }
    }

    /// The data index of `(u, v, w)` (meaningful inside).
    #[inline(always)]
    fn index(&self, u: i64, v: i64, w: i64) -> i64 {
        self.c0 + self.s[0] * u + self.s[1] * v + self.s[2] * w
    }

    #[inline]
    fn at(&self, u: i64, v: i64, w: i64) -> f64 {
        if u < 0 || v < 0 || w < 0 || u >= self.n[0] || v >= self.n[1] || w >= self.n[2] {
            0.0
        } else {
            self.data.get(self.index(u, v, w) as usize) as f64
        }
    }
}

/// Sheared3D-f64 sample `s` of the ray of base pixel `(bu, bv)`: Z-lerps
/// with `o` along the four discrete rays, then X with `wx[s]`, then Y with
/// `wy[s]` (the f64 template `tp` from [`crate::template::eval`]). Slices
/// outside `0..n_w` read 0.
pub fn sheared_sample(
    vol: &Volume,
    view: &View,
    tp: &[template::Step],
    o: f64,
    bu: i64,
    bv: i64,
    s: i64,
) -> f64 {
    sheared_at(&Perm::new(vol, view), view, tp, o, bu, bv, s)
}

#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn sheared_at(
    pv: &Perm,
    view: &View,
    tp: &[template::Step],
    o: f64,
    bu: i64,
    bv: i64,
    s: i64,
) -> f64 {
    if s < 0 || s as usize >= view.n[2] {
        return 0.0;
    }
    let (a, b) = (tp[s as usize], tp[s as usize + 1]);
    // The neighbourhood `[bu + X, bu + 1 + X'] × [bv + Y, bv + 1 + Y'] ×
    // [s, s + 1]` (steps nondecreasing): inside the volume, its voxels are
    // read without per-voxel bounds.
    let inside = bu + a.x.min(b.x) >= 0
        && bu + 1 + a.x.max(b.x) < pv.n[0]
        && bv + a.y.min(b.y) >= 0
        && bv + 1 + a.y.max(b.y) < pv.n[1]
        && s + 1 < pv.n[2];
    // The voxels of the two slices, `(u, v)`, `(u + 1, v)`, `(u, v + 1)`,
    // `(u + 1, v + 1)` from each discrete ray's corner.
    let (f, k) = if inside {
        // Straight-line reads from the two corners' indices.
        let i = pv.index(bu + a.x, bv + a.y, s) as usize;
        let j = pv.index(bu + b.x, bv + b.y, s + 1) as usize;
        let (su, sv) = (pv.s[0] as isize, pv.s[1] as isize);
        let q = |c: usize| {
            let r = |d: isize| pv.data.get(c.wrapping_add_signed(d)) as f64;
            [r(0), r(su), r(sv), r(su + sv)]
        };
        (q(i), q(j))
    } else {
        let q = |u: i64, v: i64, w: i64| {
            [(0, 0), (1, 0), (0, 1), (1, 1)].map(|(du, dv)| pv.at(u + du, v + dv, w))
        };
        (q(bu + a.x, bv + a.y, s), q(bu + b.x, bv + b.y, s + 1))
    };
    let [z00, z10, z01, z11] = std::array::from_fn(|n| f[n] + o * (k[n] - f[n]));
    let x0 = z00 + a.wx * (z10 - z00);
    let x1 = z01 + a.wx * (z11 - z01);
    x0 + a.wy * (x1 - x0)
}

/// The ABC differences (f64 twin) of a sample from its neighbours
/// `smp(du, dv, ds)` (ray, plane, slice offsets), as the rtl pipeline forms
/// them.
pub fn stencil_differences(
    method: Method,
    st: &Stencil,
    smp: impl Fn(i64, i64, i64) -> f64,
) -> [f64; 3] {
    match method {
        Method::N6 => abc::eval6(
            smp(-1, 0, 0),
            smp(1, 0, 0),
            smp(0, -1, 0),
            smp(0, 1, 0),
            smp(0, 0, -1),
            smp(0, 0, 1),
        ),
        Method::N26 => {
            let p: [f64; 27] = std::array::from_fn(|n| {
                let [i, j, k] = cube3_core::gradient::n26_offset(n);
                smp(i, j, k)
            });
            abc::eval26(&p)
        }
        Method::N10 => abc::eval10(
            smp(0, 0, -1),
            smp(0, 0, 1),
            [smp(-1, 0, 0), smp(-1, 0, 1)],
            [smp(1, 0, 0), smp(1, 0, -1)],
            [smp(0, -1, 0), smp(0, -1, 1)],
            [smp(0, 1, 0), smp(0, 1, -1)],
            st.t_u,
            st.t_v,
        ),
    }
}

thread_local! {
    /// Each worker thread's remembered values of the discrete models and
    /// their "holds a value" bits (see [`discrete`]), kept between chunks.
    static MEMO: std::cell::RefCell<(Vec<f64>, Vec<u64>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// Which discrete-ray golden model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscreteModel {
    /// Exact 8-neighbourhood at the discrete model's sample positions.
    True3D,
    /// Sheared tri-linear interpolation between the discrete rays, in f64.
    Sheared3D,
}

/// A discrete-ray golden model: base-plane image (size from
/// [`View::base_size`]) and the sample count.
pub fn discrete(
    vol: &Volume,
    view: &View,
    sh: &Shading,
    model: DiscreteModel,
    opts: GoldenOptions,
) -> (Vec<[f64; 3]>, u64) {
    let o = view.offset;
    let nw = view.n[2];
    let tp = template::eval(view.dx, view.dy, o, nw);
    let [wb, hb] = view.base_size();
    let [u0, v0] = view.base_origin();
    let n = view.n;
    let pv = Perm::new(vol, view);
    // Exactly transparent samples are not interpolated (see [`Clear`]).
    let clear = Clear::new(vol, sh).filter(|_| opts.shortcuts);
    let pc = clear.as_ref().map(|c| c.perm(view));
    let om = view.object_map();
    // The model's value at base pixel `(u, v)`, slice `w` (0 outside the
    // base plane and the slices), interpolated from the voxels.
    let value = |u: i64, v: i64, w: i64| -> f64 {
        if u < u0 || u >= u0 + wb as i64 || v < v0 || v >= v0 + hb as i64 || w < 0 || w >= nw as i64
        {
            return 0.0;
        }
        match model {
            DiscreteModel::Sheared3D => sheared_at(&pv, view, &tp, o, u, v, w),
            DiscreteModel::True3D => {
                trilinear(vol, om.sample_point(u as f64, v as f64, w as f64, o)).0
            }
        }
    };
    let stencil = sh
        .gradient
        .as_ref()
        .map(|gg| (gg.method, Stencil::new(gg.method, view.dx, view.dy)));
    // Rows of rays go in chunks of `ROWS`; each chunk remembers every value
    // it interpolates (its rows and one row either side), so a value that
    // is a sample of one ray and a gradient neighbour of up to 26 others is
    // interpolated once per chunk. Values are a pure function of
    // `(u, v, w)`: remembering them changes no bit of the image.
    const ROWS: usize = 8;
    // Only gradients read a value twice.
    let remember = opts.shortcuts && sh.gradient.is_some();
    let chunks: Vec<(Vec<[f64; 3]>, u64)> = (0..hb.div_ceil(ROWS))
        .into_par_iter()
        .map(|c| {
            MEMO.with(|m| {
                let (j0, j1) = (c * ROWS, ((c + 1) * ROWS).min(hb));
                let vlo = v0 + j0 as i64 - 1;
                // The thread's buffers: values (contents from earlier chunks are
                // never read) and one "holds a value" bit each, cleared per chunk.
                // They span the chunk's rays with one more on each side, its
                // rows with one more above and below, and the slices with one
                // more at each end: every sample of the chunk and every
                // neighbour of its gradients.
                let (pu, pw) = (wb + 2, nw + 2);
                let len = if remember { (j1 - j0 + 2) * pu * pw } else { 0 };
                let (store, held) = &mut *m.borrow_mut();
                if store.len() < len {
                    store.resize(len, 0.0);
                }
                held.clear();
                held.resize(len.div_ceil(64), 0);
                let memo = std::cell::Cell::from_mut(&mut store[..]).as_slice_of_cells();
                let held = std::cell::Cell::from_mut(&mut held[..]).as_slice_of_cells();
                // The memo slot of `(u, v, w)`, for the chunk's samples and
                // their neighbours (a neighbour `(du, dv, dw)` away is
                // `(dv·pu + du)·pw + dw` slots away).
                let slot = |u: i64, v: i64, w: i64| -> i64 {
                    let (i, r) = (u - u0 + 1, v - vlo);
                    debug_assert!(
                        (0..pu as i64).contains(&i)
                            && (0..(j1 - j0 + 2) as i64).contains(&r)
                            && (-1..=nw as i64).contains(&w)
                    );
                    (r * pu as i64 + i) * pw as i64 + w + 1
                };
                // `value(u, v, w)` through its slot `k`.
                let fetch = |k: i64, u: i64, v: i64, w: i64| -> f64 {
                    let k = k as usize;
                    let (word, bit) = (&held[k / 64], 1u64 << (k % 64));
                    if word.get() & bit != 0 {
                        return memo[k].get();
                    }
                    let x = value(u, v, w);
                    memo[k].set(x);
                    word.set(word.get() | bit);
                    x
                };
                let mut rows = Vec::with_capacity((j1 - j0) * wb);
                let mut count = 0u64;
                for j in j0..j1 {
                    let bv = v0 + j as i64;
                    for i in 0..wb {
                        let bu = u0 + i as i64;
                        let mut acc = RayAcc::new(&sh.projection);
                        // With a transparent-skip table, opacity is 0 at density 0,
                        // so samples whose neighbourhood lies wholly outside the
                        // volume change nothing either: walk only the slices where
                        // it meets the volume (an interval, the template's steps
                        // being nondecreasing).
                        let slices = if clear.is_some() {
                            let lo =
                                tp[1..].partition_point(|t| bu + 1 + t.x < 0 || bv + 1 + t.y < 0);
                            let hi = tp[..nw].partition_point(|t| {
                                bu + t.x < n[0] as i64 && bv + t.y < n[1] as i64
                            });
                            lo..hi.max(lo)
                        } else {
                            0..nw
                        };
                        let mut s = slices.start;
                        while s < slices.end {
                            let (a, b) = (tp[s], tp[s + 1]);
                            // Skip samples whose neighbourhood is entirely outside (value 0).
                            let (ulo, uhi) = (bu + a.x, bu + 1 + b.x);
                            let (vlo, vhi) = (bv + a.y, bv + 1 + b.y);
                            let inside = ulo >= 0
                                && uhi < n[0] as i64
                                && vlo >= 0
                                && vhi < n[1] as i64
                                && s + 1 < nw;
                            let outside =
                                uhi < 0 || ulo >= n[0] as i64 || vhi < 0 || vlo >= n[1] as i64;
                            if !outside {
                                if let (Some(cl), Some(pc)) = (&clear, &pc) {
                                    // The neighbourhood's lowest object corner: the
                                    // permuted box `[ulo, uhi] × [vlo, vhi] × [s, s + 1]`
                                    // (True3D's point lies inside it too). This
                                    // and the next samples by its level are
                                    // transparent, and all inside the slices that
                                    // meet the volume.
                                    let k = cl.skip_box(
                                        pc,
                                        [ulo, vlo, s as i64],
                                        [uhi, vhi, s as i64 + 1],
                                    );
                                    if k > 0 {
                                        let k = k.min(slices.end - s);
                                        count += k as u64;
                                        s += k;
                                        continue;
                                    }
                                }
                            }
                            let val = if outside {
                                0.0
                            } else {
                                count += 1;
                                let s = s as i64;
                                if remember {
                                    fetch(slot(bu, bv, s), bu, bv, s)
                                } else {
                                    value(bu, bv, s)
                                }
                            };
                            // The gradient from the neighbouring samples of the
                            // same model (0 outside the base plane), with the ABC
                            // stencil of the rtl pipeline.
                            let grad = || {
                                let (method, st) =
                                    stencil.as_ref().expect("asked only with a gradient");
                                let s = s as i64;
                                let d = if remember {
                                    let k = slot(bu, bv, s);
                                    let (pw, ppw) = (pw as i64, (pu * pw) as i64);
                                    stencil_differences(*method, st, |di, dj, ds| {
                                        fetch(k + dj * ppw + di * pw + ds, bu + di, bv + dj, s + ds)
                                    })
                                } else {
                                    stencil_differences(*method, st, |di, dj, ds| {
                                        value(bu + di, bv + dj, s + ds)
                                    })
                                };
                                st.gradient_object(view, d)
                            };
                            if !acc.add(sh, val, inside, grad) {
                                break;
                            }
                            s += 1;
                        }
                        rows.push(acc.rgb(sh, nw));
                    }
                }
                (rows, count)
            })
        })
        .collect();
    let mut base = Vec::with_capacity(wb * hb);
    let mut count = 0;
    for (r, c) in chunks {
        base.extend(r);
        count += c;
    }
    (base, count)
}
