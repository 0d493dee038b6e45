//! Exhaustive worst-case search for the TRILIN error bound.
//!
//! Enumerating every input (`2^(8V + 3W)`: 2^41 at V = 4, W = 3) is out of
//! reach, but the error separates. With `err = rtl − exact` and, for a lerp
//! with weight `w = raw / 2^W`,
//!
//! ```text
//! err_out = e_round + (1 − w)·err_a + w·err_b
//! ```
//!
//! where `e_round` depends only on the two *rounded* inputs and the weight,
//! and `err_a`, `err_b` come from disjoint voxels. So for every stage and
//! every rounded value it suffices to keep the largest and smallest error
//! with which that value can be produced; combining these tables stage by
//! stage gives the exact maximum and minimum of `err` over **every** input,
//! at a cost of `2^W·4^V + (4^W + 8^W)·4^(V+G)` steps instead of
//! `2^(8V+3W)`. All arithmetic is exact (integers in units of
//! `2^-(G+3W)`), the inputs that attain the extremes are reconstructed and
//! re-evaluated through the rtl unit and the exact Eq. 2 as a self-check,
//! and a test compares the search with brute-force enumeration at widths
//! where that is possible.

use cube3_golden::trilin::eval_exact_scaled;
use cube3_rtl::fx::{lerp_raw, Quant};
use cube3_rtl::trilin::{Trilin, TrilinIn};

/// Search cost below which vector generation includes the worst-case class.
pub const CHEAP_SEARCH: u128 = 1 << 24;
/// Search cost above which `cube3 bounds` does not attempt the search.
pub const MAX_SEARCH: u128 = 1 << 32;

/// Steps the search takes for `p` (see the module docs).
pub fn trilin_search_cost(p: &cube3_rtl::trilin::Params) -> u128 {
    let (v, w, g) = (
        p.voxel_bits as u128,
        p.weight_bits as u128,
        p.guard_bits as u128,
    );
    if 2 * (v + g) + 3 * w > 120 {
        return u128::MAX;
    }
    (1u128 << (w + 2 * v)) + ((1u128 << (2 * w)) + (1u128 << (3 * w))) * (1u128 << (2 * (v + g)))
}

/// Result of the exhaustive search.
#[derive(Debug, Clone, PartialEq)]
pub struct WorstCase {
    /// Largest `rtl − exact` over every input, in output LSBs.
    pub max_err_lsb: f64,
    /// Smallest (most negative) `rtl − exact`, in output LSBs.
    pub min_err_lsb: f64,
    /// An input attaining `max_err_lsb`.
    pub max_input: TrilinIn,
    /// An input attaining `min_err_lsb`.
    pub min_input: TrilinIn,
    /// log2 of the number of inputs covered: `8V + 3W`.
    pub input_space_bits: u32,
}

impl WorstCase {
    /// Largest |rtl − exact| in output LSBs.
    pub fn max_abs_lsb(&self) -> f64 {
        self.max_err_lsb.max(-self.min_err_lsb)
    }
}

#[derive(Clone, Copy)]
struct Extreme<T: Copy> {
    max: i128,
    max_from: T,
    min: i128,
    min_from: T,
}

fn put<T: Copy>(
    tab: &mut [Option<Extreme<T>>],
    idx: usize,
    hi: i128,
    hi_from: T,
    lo: i128,
    lo_from: T,
) {
    match &mut tab[idx] {
        None => {
            tab[idx] = Some(Extreme {
                max: hi,
                max_from: hi_from,
                min: lo,
                min_from: lo_from,
            })
        }
        Some(e) => {
            if hi > e.max {
                e.max = hi;
                e.max_from = hi_from;
            }
            if lo < e.min {
                e.min = lo;
                e.min_from = lo_from;
            }
        }
    }
}

/// `((2^W − w)·a + w·b) / 2^W`, which is exact for the scaled errors here.
fn mix(a: i128, b: i128, w: i128, wb: u32) -> i128 {
    let s = ((1i128 << wb) - w) * a + w * b;
    debug_assert_eq!(s % (1i128 << wb), 0, "inexact error mix");
    s >> wb
}

/// Exact error `rtl − exact` of one input, in units of `2^-(G+3W)`.
pub fn trilin_error_scaled(t: &Trilin, i: &TrilinIn) -> i128 {
    let p = t.params();
    let n = eval_exact_scaled(&i.voxels(), i.wz, i.wx, i.wy, p.weight_bits);
    ((t.eval(i).sample as i128) << (3 * p.weight_bits)) - (n << p.guard_bits)
}

/// Exhaustive worst case of TRILIN at `t`'s parameters. The caller checks
/// [`trilin_search_cost`] first; this takes as long as that says.
pub fn trilin_worst_case(t: &Trilin) -> WorstCase {
    trilin_worst_case_with_progress(t, &mut |_, _| {})
}

/// [`trilin_worst_case`], calling `progress(done, total)` after each value
/// of `wz` (there are `2^W`).
pub fn trilin_worst_case_with_progress(
    t: &Trilin,
    progress: &mut dyn FnMut(u64, u64),
) -> WorstCase {
    let p = *t.params();
    let (v, wb, g) = (p.voxel_bits, p.weight_bits, p.guard_bits);
    let n_states = 1usize << (v + g);
    let vcount = 1u32 << v;
    let wcount = 1u32 << wb;
    let mut best_max: Option<(i128, TrilinIn)> = None;
    let mut best_min: Option<(i128, TrilinIn)> = None;
    for wz in 0..wcount {
        // Stage z: rounded value → extreme errors and the voxel pair (a, b).
        let mut s1: Vec<Option<Extreme<(u32, u32)>>> = vec![None; n_states];
        for a in 0..vcount {
            for b in 0..vcount {
                let zr = t.z_lerp(a, b, wz);
                let acc = lerp_raw(a as i64, b as i64, wz as i64, wb) as i128;
                let err = ((zr as i128) << (3 * wb)) - (acc << (g + 2 * wb));
                put(&mut s1, zr as usize, err, (a, b), err, (a, b));
            }
        }
        let z_present: Vec<usize> = (0..n_states).filter(|&k| s1[k].is_some()).collect();
        for wx in 0..wcount {
            // Stage x: rounded value → extreme errors and the (z0, z1) pair.
            let mut s2: Vec<Option<Extreme<(u32, u32)>>> = vec![None; n_states];
            for &z0 in &z_present {
                let e0 = s1[z0].expect("present");
                for &z1 in &z_present {
                    let e1 = s1[z1].expect("present");
                    let xr = t.x_lerp(z0 as u32, z1 as u32, wx);
                    let acc = lerp_raw(z0 as i64, z1 as i64, wx as i64, wb) as i128;
                    let e = ((xr as i128) << (3 * wb)) - (acc << (2 * wb));
                    let hi = e + mix(e0.max, e1.max, wx as i128, wb);
                    let lo = e + mix(e0.min, e1.min, wx as i128, wb);
                    put(
                        &mut s2,
                        xr as usize,
                        hi,
                        (z0 as u32, z1 as u32),
                        lo,
                        (z0 as u32, z1 as u32),
                    );
                }
            }
            let x_present: Vec<usize> = (0..n_states).filter(|&k| s2[k].is_some()).collect();
            // Rebuild a full input from the tables: `hi` picks the maximising chain.
            let rebuild = |x0: usize, x1: usize, wy: u32, hi: bool| -> TrilinIn {
                let zpair = |x: usize| {
                    let e = s2[x].expect("present");
                    if hi {
                        e.max_from
                    } else {
                        e.min_from
                    }
                };
                let vox = |z: u32| {
                    let e = s1[z as usize].expect("present");
                    if hi {
                        e.max_from
                    } else {
                        e.min_from
                    }
                };
                let (z00, z10) = zpair(x0);
                let (z01, z11) = zpair(x1);
                let (p000, p001) = vox(z00);
                let (p100, p101) = vox(z10);
                let (p010, p011) = vox(z01);
                let (p110, p111) = vox(z11);
                TrilinIn {
                    p000,
                    p100,
                    p010,
                    p110,
                    p001,
                    p101,
                    p011,
                    p111,
                    wz,
                    wx,
                    wy,
                }
            };
            for wy in 0..wcount {
                for &x0 in &x_present {
                    let e0 = s2[x0].expect("present");
                    for &x1 in &x_present {
                        let e1 = s2[x1].expect("present");
                        let sr = t.y_lerp(x0 as u32, x1 as u32, wy);
                        let acc = lerp_raw(x0 as i64, x1 as i64, wy as i64, wb) as i128;
                        let e = ((sr as i128) << (3 * wb)) - (acc << (2 * wb));
                        let hi = e + mix(e0.max, e1.max, wy as i128, wb);
                        let lo = e + mix(e0.min, e1.min, wy as i128, wb);
                        if best_max.as_ref().is_none_or(|b| hi > b.0) {
                            best_max = Some((hi, rebuild(x0, x1, wy, true)));
                        }
                        if best_min.as_ref().is_none_or(|b| lo < b.0) {
                            best_min = Some((lo, rebuild(x0, x1, wy, false)));
                        }
                    }
                }
            }
        }
        progress(wz as u64 + 1, wcount as u64);
    }
    let (max, max_input) = best_max.expect("non-empty input space");
    let (min, min_input) = best_min.expect("non-empty input space");
    // Self-check: the reconstructed inputs attain the extremes through the
    // rtl unit and the exact Eq. 2.
    assert_eq!(
        trilin_error_scaled(t, &max_input),
        max,
        "worst-case search: max input does not reproduce"
    );
    assert_eq!(
        trilin_error_scaled(t, &min_input),
        min,
        "worst-case search: min input does not reproduce"
    );
    let unit = ((3 * wb) as f64).exp2();
    WorstCase {
        max_err_lsb: max as f64 / unit,
        min_err_lsb: min as f64 / unit,
        max_input,
        min_input,
        input_space_bits: 8 * v + 3 * wb,
    }
}

/// One row of the SHADE bound table: at gradient magnitude `mag` (data
/// units per voxel) and `n·H` in `[nh_lo, nh_hi]`, the largest stated
/// per-input bound and the largest error measured against the f64 twin over
/// random views, gradient directions, lights and leaves.
#[derive(Debug, Clone, PartialEq)]
pub struct ShadeBoundRow {
    /// `|g|`, data units per voxel.
    pub mag: f64,
    /// The range of the exact `|ĝ·H|` the row's inputs have.
    pub nh_lo: f64,
    /// Its upper end.
    pub nh_hi: f64,
    /// Largest stated per-input bound over the trials, output LSBs.
    pub bound_lsb: f64,
    /// Largest |rtl − twin| over the trials, output LSBs.
    pub worst_lsb: f64,
    /// Mean |rtl − twin|.
    pub mean_lsb: f64,
    /// Inputs measured.
    pub trials: usize,
}

impl ShadeBoundRow {
    /// Stated over measured (∞ when nothing was measured off).
    pub fn ratio(&self) -> f64 {
        if self.worst_lsb > 0.0 {
            self.bound_lsb / self.worst_lsb
        } else {
            f64::INFINITY
        }
    }
}

/// The gradient magnitudes of [`shade_table`] (data units per voxel).
pub const SHADE_TABLE_MAGS: [f64; 5] = [0.25, 1.0, 4.0, 16.0, 64.0];
/// Its ranges of `n·H`: the specular term's slope `n·(n·H)^(n−1)` grows
/// steeply towards the highlight, so the bound is stated per range.
pub const SHADE_TABLE_NH: [(f64, f64); 4] = [(0.0, 0.7), (0.7, 0.9), (0.9, 0.97), (0.97, 1.0)];

/// Measure SHADE against its twin per gradient magnitude and range of `n·H`
/// (`trials` random inputs each, from `seed`): widths `p`, Phong
/// 0.2/0.7/0.3, exponent `shininess`. Each trial draws a stencil (method and
/// fractional offsets), a gradient of the row's magnitude in a random
/// direction (its differences `D = M·g` rounded to ABC's LSB), a light, a
/// leaf, and a half-way vector at an angle to the exact gradient whose
/// cosine is uniform in the row's `n·H` range.
pub fn shade_table(
    p: cube3_rtl::shade::Params,
    shininess: u32,
    trials: usize,
    seed: u64,
) -> Result<Vec<ShadeBoundRow>, cube3_rtl::fx::ParamError> {
    use cube3_core::gradient::{Method, Stencil};
    use cube3_golden::shade as golden;
    use cube3_rtl::shade::{Phong, Shade};
    let s = Shade::new(p)?;
    let mut r = crate::rng::SplitMix64::new(seed);
    let u = |r: &mut crate::rng::SplitMix64| r.bits(30) as f64 / (1u64 << 30) as f64;
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let unit = |v: [f64; 3]| {
        let n = norm(v).max(1e-12);
        v.map(|x| x / n)
    };
    let dir = |r: &mut crate::rng::SplitMix64| loop {
        let v = [u(r) - 0.5, u(r) - 0.5, u(r) - 0.5];
        if norm(v) > 0.05 {
            break unit(v);
        }
    };
    let ph = Phong {
        ambient: 0.2,
        diffuse: 0.7,
        specular: 0.3,
        shininess,
    };
    let a = (p.alpha_bits as f64).exp2();
    let fd = (p.in_frac as f64).exp2();
    let dmax = ((1i64 << (p.in_bits - 1)) - 1) as f64 / fd;
    // |rtl − twin| and the stated bound per colour channel, output LSBs.
    let measure = |sv: &cube3_rtl::shade::ShadeView, d: [i64; 3], leaf: [u32; 4]| {
        let out = s.eval(sv, d, leaf).out;
        let din = d.map(|x| x as f64 / fd);
        let want = golden::shade(
            golden::transform(&sv.t_f64, din),
            sv.l_f64,
            sv.h_f64,
            [ph.ambient, ph.diffuse, ph.specular],
            shininess,
            leaf.map(|x| x as f64 / a),
        );
        let e = [0, 1, 2].map(|k| (out[k + 1] as f64 - want[k + 1] * a).abs());
        (e, s.bound_lsb(sv, d, leaf))
    };
    const CLIMB_STARTS: usize = 48;
    const CLIMB_STEPS: usize = 3000;
    let mut rows = Vec::new();
    for mag in SHADE_TABLE_MAGS {
        for (lo, hi) in SHADE_TABLE_NH {
            let (mut bound, mut worst, mut sum, mut n, mut done) = (0.0f64, 0.0f64, 0.0, 0usize, 0);
            let mut best: Vec<(f64, cube3_rtl::shade::ShadeView, [i64; 3], [u32; 4])> = Vec::new();
            let mut tries = 0;
            while done < trials && tries < 4 * trials {
                tries += 1;
                let m = Method::ALL[r.below(3) as usize];
                let st = Stencil::new(m, u(&mut r), u(&mut r));
                let t = [0, 1, 2].map(|k| st.m.inverse().row(k).to_array());
                // A gradient of magnitude `mag` in a random direction: D = M·g.
                let g = dir(&mut r).map(|x| x * mag);
                let dreal = [0, 1, 2].map(|k| {
                    st.m.row(k)
                        .to_array()
                        .iter()
                        .zip(&g)
                        .map(|(a, b)| a * b)
                        .sum::<f64>()
                });
                if dreal.iter().any(|x| x.abs() > dmax) {
                    continue;
                }
                let d = dreal.map(|x| (x * fd).round() as i64);
                let din = d.map(|x| x as f64 / fd);
                let ge = golden::transform(&t, din);
                if norm(ge) == 0.0 {
                    continue;
                }
                // H at cos = nh from the exact gradient, towards a random
                // perpendicular.
                let gh = unit(ge);
                let w = dir(&mut r);
                let wd = w[0] * gh[0] + w[1] * gh[1] + w[2] * gh[2];
                let perp = [0, 1, 2].map(|k| w[k] - wd * gh[k]);
                if norm(perp) < 1e-3 {
                    continue;
                }
                let perp = unit(perp);
                let c = lo + (hi - lo) * u(&mut r);
                let sn = (1.0 - c * c).max(0.0).sqrt();
                let sign = if r.below(2) == 0 { 1.0 } else { -1.0 };
                let half = [0, 1, 2].map(|k| sign * (c * gh[k] + sn * perp[k]));
                let sv = s.view(t, dir(&mut r), half, ph)?;
                let al = r.below((1 << p.alpha_bits) + 1) as u32;
                let leaf = [
                    al,
                    r.below(al as u64 + 1) as u32,
                    al,
                    r.below(al as u64 + 1) as u32,
                ];
                let (e, b) = measure(&sv, d, leaf);
                for k in 0..3 {
                    worst = worst.max(e[k]);
                    bound = bound.max(b[k]);
                    sum += e[k];
                    n += 1;
                }
                let top = e.iter().cloned().fold(0.0, f64::max);
                best.push((top, sv, d, leaf));
                best.sort_by(|x, y| y.0.total_cmp(&x.0));
                best.truncate(CLIMB_STARTS);
                done += 1;
            }
            // Climb from the worst inputs found: nudge D by a few LSBs
            // (keeping |g| within 2 % and n·H in the row's range) and keep
            // what is worse. The gradient's rounding phases decide how the
            // errors align; random draws rarely align them all.
            for (mut top, sv, mut d, mut leaf) in std::mem::take(&mut best) {
                for i in 0..CLIMB_STEPS {
                    // Odd steps move the leaf (the colour roundings' phases).
                    let mut nl = leaf;
                    let mut nd = d;
                    if i % 2 == 1 {
                        let one = 1i64 << p.alpha_bits;
                        nl[0] = (leaf[0] as i64 + r.below(9) as i64 - 4).clamp(0, one) as u32;
                        for k in 1..4 {
                            let c = leaf[k] as i64 + r.below(9) as i64 - 4;
                            nl[k] = c.clamp(0, nl[0] as i64) as u32;
                        }
                    } else {
                        let step = [0, 1, 2].map(|_| r.below(7) as i64 - 3);
                        nd = [0, 1, 2].map(|k| d[k] + step[k]);
                    }
                    let din = nd.map(|x| x as f64 / fd);
                    let ge = golden::transform(&sv.t_f64, din);
                    let gm = norm(ge);
                    if (gm - mag).abs() > 0.02 * mag || din.iter().any(|x| x.abs() > dmax) {
                        continue;
                    }
                    let c = (ge[0] * sv.h_f64[0] + ge[1] * sv.h_f64[1] + ge[2] * sv.h_f64[2]).abs()
                        / gm;
                    if c < lo || c > hi {
                        continue;
                    }
                    let (e, b) = measure(&sv, nd, nl);
                    bound = b.iter().fold(bound, |x, &y| x.max(y));
                    let t = e.iter().cloned().fold(0.0, f64::max);
                    if t > top {
                        (top, d, leaf) = (t, nd, nl);
                        worst = worst.max(t);
                    }
                }
            }
            rows.push(ShadeBoundRow {
                mag,
                nh_lo: lo,
                nh_hi: hi,
                bound_lsb: bound,
                worst_lsb: worst,
                mean_lsb: sum / n.max(1) as f64,
                trials: done,
            });
        }
    }
    Ok(rows)
}

/// One row of the compositing search (`cube3 bounds --unit rpc`): over the
/// rays of `leaves` samples searched, the largest error of the tree and of
/// sequential compositing (output LSBs; `α` and the largest colour
/// channel), the closed-form bounds for colours up to 1, and the largest
/// error over per-ray bound of either (≤ 1: the per-ray bound held).
#[derive(Debug, Clone, PartialEq)]
pub struct CompositeRow {
    /// What was searched.
    pub case: String,
    /// Opacity/colour fraction bits `A`.
    pub alpha_bits: u32,
    /// The node's rounding.
    pub quant: Quant,
    /// Samples per ray.
    pub leaves: usize,
    /// Rays evaluated.
    pub rays: u64,
    /// Tree: largest `|δα|`, `|δC|`.
    pub tree: [f64; 2],
    /// Sequential: largest `|δα|`, `|δC|`.
    pub seq: [f64; 2],
    /// The tree's closed form `[α, C]` at the case's largest colour.
    pub tree_closed: [f64; 2],
    /// Sequential's closed form.
    pub seq_closed: [f64; 2],
    /// The largest of the tree's per-ray bound `[α, C]` over the rays.
    pub tree_ray: [f64; 2],
    /// The same for sequential compositing.
    pub seq_ray: [f64; 2],
    /// The largest error over per-ray bound, tree and sequential.
    pub used: f64,
}

struct CompositeAcc {
    tree: [f64; 2],
    seq: [f64; 2],
    tree_ray: [f64; 2],
    seq_ray: [f64; 2],
    used: f64,
    rays: u64,
    cmax: u32,
}

impl CompositeAcc {
    fn new() -> CompositeAcc {
        CompositeAcc {
            tree: [0.0; 2],
            seq: [0.0; 2],
            tree_ray: [0.0; 2],
            seq_ray: [0.0; 2],
            used: 0.0,
            rays: 0,
            cmax: 0,
        }
    }

    fn add(&mut self, ray: &[cube3_rtl::classify::Rgba], a: u32, q: Quant) {
        use cube3_rtl::rpc::bound as rb;
        let ex = rb::exact(ray, a);
        let et = rb::error_lsb(rb::tree(ray, a, q), ex, a);
        let es = rb::error_lsb(rb::sequential(ray, a, q), ex, a);
        let bt = rb::tree_bound(ray, a, q);
        let bs = rb::sequential_bound(ray, a, q);
        let two = |e: [f64; 4]| [e[0], e[1].max(e[2]).max(e[3])];
        let (t2, s2, b2, c2) = (two(et), two(es), two(bt), two(bs));
        for k in 0..2 {
            self.tree[k] = self.tree[k].max(t2[k]);
            self.seq[k] = self.seq[k].max(s2[k]);
            self.tree_ray[k] = self.tree_ray[k].max(b2[k]);
            self.seq_ray[k] = self.seq_ray[k].max(c2[k]);
        }
        for k in 0..4 {
            for (e, b) in [(et[k], bt[k]), (es[k], bs[k])] {
                let u = if b > 0.0 {
                    e / b
                } else if e > 1e-9 {
                    f64::INFINITY
                } else {
                    0.0
                };
                self.used = self.used.max(u);
            }
        }
        self.cmax = self.cmax.max(
            ray.iter()
                .map(|x| x[1].max(x[2]).max(x[3]))
                .max()
                .unwrap_or(0),
        );
        self.rays += 1;
    }

    fn row(self, case: String, a: u32, q: Quant, leaves: usize) -> CompositeRow {
        use cube3_rtl::rpc::bound as rb;
        let c = self.cmax as f64 / (a as f64).exp2();
        CompositeRow {
            case,
            alpha_bits: a,
            quant: q,
            leaves,
            rays: self.rays,
            tree: self.tree,
            seq: self.seq,
            tree_closed: rb::tree_bound_closed(leaves, c, a, q),
            seq_closed: rb::sequential_bound_closed(leaves, c, a, q),
            tree_ray: self.tree_ray,
            seq_ray: self.seq_ray,
            used: self.used,
        }
    }
}

/// Every ray of `n` samples at `A` fraction bits whose samples are
/// `(α, c, 0, 0)` with `c ≤ α` (one colour channel): the exhaustive
/// search at small widths. `((2^A + 1)(2^A + 2)/2)^n` rays.
pub fn composite_exhaustive(a: u32, n: usize, q: Quant) -> CompositeRow {
    let one = 1u32 << a;
    let samples: Vec<cube3_rtl::classify::Rgba> = (0..=one)
        .flat_map(|al| (0..=al).map(move |c| [al, c, 0, 0]))
        .collect();
    let mut acc = CompositeAcc::new();
    let mut idx = vec![0usize; n];
    let mut ray = vec![samples[0]; n];
    loop {
        for (r, &i) in ray.iter_mut().zip(&idx) {
            *r = samples[i];
        }
        acc.add(&ray, a, q);
        let mut k = 0;
        loop {
            if k == n {
                return acc.row("exhaustive".into(), a, q, n);
            }
            idx[k] += 1;
            if idx[k] < samples.len() {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
    }
}

/// The long translucent ray of issue 17: `n` equal samples of opacity
/// `alpha` LSBs, white (premultiplied colour = opacity).
pub fn composite_slab(a: u32, n: usize, alpha: u32, q: Quant) -> CompositeRow {
    let mut acc = CompositeAcc::new();
    acc.add(&vec![[alpha, alpha, alpha, alpha]; n], a, q);
    acc.row(format!("slab alpha={alpha}"), a, q, n)
}

/// `rays` random translucent rays of `n` samples: opacities drawn from
/// `0..=amax` LSBs (a quarter of them 0), colours up to the opacity.
pub fn composite_random(
    a: u32,
    n: usize,
    amax: u32,
    rays: u64,
    seed: u64,
    q: Quant,
) -> CompositeRow {
    let mut r = crate::rng::SplitMix64::new(seed);
    let mut acc = CompositeAcc::new();
    let mut ray = vec![[0u32; 4]; n];
    for _ in 0..rays {
        for x in ray.iter_mut() {
            let al = if r.below(4) == 0 {
                0
            } else {
                r.below(amax as u64 + 1) as u32
            };
            *x = [
                al,
                r.below(al as u64 + 1) as u32,
                r.below(al as u64 + 1) as u32,
                r.below(al as u64 + 1) as u32,
            ];
        }
        acc.add(&ray, a, q);
    }
    acc.row(format!("random alpha<={amax}"), a, q, n)
}
