//! Vectors captured from a real frame for every unit (`cube3 vectors --unit
//! NAME --from-scene SCENE.toml`): the stimulus the unit sees while the
//! scene's pipeline renders its view, sampled uniformly with the seed, in
//! the unit's usual vector format (one class, `scene`).
//!
//! What "the unit sees" is the hardware's traffic, not the simulator's
//! (which skips work it can prove has no effect):
//!
//! | unit | population sampled |
//! |---|---|
//! | `trilin` | samples whose neighbourhood touches the volume (`trilin_from_scene`) |
//! | `classify`, `abc6/26/10`, `shade` | the same samples; their interpolated values and neighbours come from the frame's own sample planes |
//! | `rpc_node` | every node of the trees of rays that touch the volume |
//! | `rpc_op` | the same for MIP, MinIP, x-ray and first-opaque scenes (leaf flags: inside the volume for MinIP, at or above the threshold for first opaque) |
//! | `rpc_tree` | aligned groups of `leaves` consecutive leaves of those rays (the subtrees of that size) |
//! | `template` | the view's slices (every one when `count` ≥ slices) |
//! | `persp_template` | perspective scenes: entries of the region's two tables (adjacent rays, a slice), drawn uniformly |
//! | `cfb_addr` | the in-volume voxels of the beams the samples read |
//!
//! ABC and SHADE need a scene that reads a gradient with that neighbourhood
//! (lighting or gradient opacity); CLASSIFY, RPC need compositing.

use crate::rng::SplitMix64;
use crate::unit::{
    build_classes, AbcUnit, CfbUnit, ClassifyUnit, PerspTemplateUnitModel, RpcNodeUnit, RpcOpUnit,
    RpcTreeUnit, ShadeUnit, TemplateUnitModel, UnitModel,
};
use crate::VectorError;
use cube3_core::gradient::Method;
use cube3_core::view::View;
use cube3_core::volume::Volume;
use cube3_rtl::classify::Rgba;
use cube3_rtl::frame::{Cast, GradView, Pipeline, RtlProjection};
use cube3_rtl::persp_template::PerspTemplateUnit;
use cube3_rtl::rpc::composite_node;
use cube3_rtl::shade::Shade;
use std::collections::BTreeMap;

/// The frame's sample planes, computed on demand through the frame's own
/// PRP fetch and TRILIN (`Pipeline::capture_trilin`), a few rows at a time.
struct Planes<'a> {
    p: &'a Pipeline,
    vol: &'a Volume,
    cast: &'a Cast,
    wb: usize,
    hb: usize,
    nw: usize,
    cache: BTreeMap<usize, Vec<u32>>,
}

impl<'a> Planes<'a> {
    fn new(p: &'a Pipeline, vol: &'a Volume, cast: &'a Cast) -> Planes<'a> {
        let [wb, hb] = cast.size;
        Planes {
            p,
            vol,
            cast,
            wb,
            hb,
            nw: cast.nw(),
            cache: BTreeMap::new(),
        }
    }

    fn load(&mut self, j: usize) {
        if self.cache.contains_key(&j) {
            return;
        }
        // Keep at most a window of rows: picks come sorted by row.
        while self.cache.len() >= 4 {
            let first = *self.cache.keys().next().expect("non-empty");
            self.cache.remove(&first);
        }
        let picks: Vec<(usize, usize, usize)> = (0..self.nw)
            .flat_map(|s| (0..self.wb).map(move |r| (j, s, r)))
            .collect();
        let v = self
            .p
            .capture_cast(self.vol, self.cast, &picks)
            .into_iter()
            .map(|x| x.1)
            .collect();
        self.cache.insert(j, v);
    }

    /// Sample `(s, r)` of base row `j`; 0 outside the base plane.
    fn at(&mut self, j: i64, s: i64, r: i64) -> u32 {
        if j < 0
            || s < 0
            || r < 0
            || j >= self.hb as i64
            || s >= self.nw as i64
            || r >= self.wb as i64
        {
            return 0;
        }
        self.load(j as usize);
        self.cache[&(j as usize)][s as usize * self.wb + r as usize]
    }

    /// Rows `j − 1 ..= j + 1` as three planes for the ABC window.
    fn window(&mut self, j: usize) -> [Vec<u32>; 3] {
        let n = self.nw * self.wb;
        [j as i64 - 1, j as i64, j as i64 + 1].map(|jj| {
            if jj < 0 || jj >= self.hb as i64 {
                vec![0; n]
            } else {
                self.load(jj as usize);
                self.cache[&(jj as usize)].clone()
            }
        })
    }
}

/// `count` live samples `(j, s, r)` drawn uniformly with `r`, sorted by row.
fn live_samples(
    p: &Pipeline,
    cast: &Cast,
    count: usize,
    r: &mut SplitMix64,
) -> Result<Vec<(usize, usize, usize)>, VectorError> {
    let mut picks = draw_live(p, cast, count, r)?;
    picks.sort_unstable();
    Ok(picks)
}

/// `count` samples drawn uniformly (with `r`) among those whose
/// neighbourhood touches the volume — the samples TRILIN evaluates — in
/// drawing order.
pub(crate) fn draw_live(
    p: &Pipeline,
    cast: &Cast,
    count: usize,
    r: &mut SplitMix64,
) -> Result<Vec<(usize, usize, usize)>, VectorError> {
    // The widest unit's vector (rpc_tree's 32 leaves) bounds what a
    // captured vector takes.
    crate::check_count("a capture", count, 32 * 4 + 4, 32 * 4 * 13, 4 * 13)?;
    let [wb, hb] = cast.size;
    let nw = cast.nw();
    let mut picks = Vec::with_capacity(count);
    let mut tries = 0u64;
    while picks.len() < count {
        tries += 1;
        if tries > 1000 * count as u64 + 1000 {
            return Err(VectorError::Layout(format!(
                "the scene's frame has too few samples inside the volume to draw {count} (found {})",
                picks.len()
            )));
        }
        let pick = (
            r.below(hb as u64) as usize,
            r.below(nw as u64) as usize,
            r.below(wb as u64) as usize,
        );
        if p.cast_live(cast, pick.0, pick.1, pick.2) {
            picks.push(pick);
        }
    }
    Ok(picks)
}

/// Sample `(ss, rr)` of plane `pl` of an ABC window (0 outside the plane).
fn window_at(win: &[Vec<u32>; 3], wb: usize, nw: usize, pl: usize, ss: i64, rr: i64) -> u32 {
    if ss < 0 || rr < 0 || ss >= nw as i64 || rr >= wb as i64 {
        0
    } else {
        win[pl][ss as usize * wb + rr as usize]
    }
}

/// What SHADE is fed for sample `(s, r)` of the window's middle plane: the
/// ABC differences, the gradient, and the classified (not yet shaded) leaf
/// — CLASSIFY's 2D table with gradient opacity.
#[allow(clippy::too_many_arguments)]
fn shade_inputs(
    p: &Pipeline,
    gs: &cube3_rtl::frame::GradientStage,
    gv: &GradView,
    win: &[Vec<u32>; 3],
    wb: usize,
    nw: usize,
    s: usize,
    r: usize,
) -> ([i64; 3], [i64; 3], Rgba) {
    let RtlProjection::Composite { classify, .. } = &p.projection else {
        unreachable!("a gradient stage implies compositing")
    };
    let x = win[1][s * wb + r];
    let at = |pl: usize, ss: i64, rr: i64| window_at(win, wb, nw, pl, ss, rr);
    let d = gs.differences(gv, at, s as i64, r as i64);
    let g = gs.shade.gradient(&gv.sv, d);
    let l = if gs.mag_edges.is_some() {
        let q: u128 = g.iter().map(|&c| (c as i128 * c as i128) as u128).sum();
        classify.eval_bin(x, Shade::magnitude_bin(q, &gv.edges_sq))
    } else {
        classify.eval(x)
    };
    (d, g, l)
}

/// One sample's leaf as the frame forms it: CLASSIFY (2D with gradient
/// opacity), then SHADE when lit.
fn leaf(
    p: &Pipeline,
    gv: Option<&GradView>,
    win: &[Vec<u32>; 3],
    wb: usize,
    nw: usize,
    s: usize,
    r: usize,
) -> Rgba {
    match (p.gradient(), gv) {
        (Some(gs), Some(gv)) => {
            let (_, g, l) = shade_inputs(p, gs, gv, win, wb, nw, s, r);
            if gs.lighting.is_some() {
                gs.shade.eval_gradient(&gv.sv, g, l).out
            } else {
                l
            }
        }
        _ => {
            let RtlProjection::Composite { classify, .. } = &p.projection else {
                unreachable!("checked by the caller")
            };
            classify.eval(win[1][s * wb + r])
        }
    }
}

fn need<T>(x: Option<T>, what: &str) -> Result<T, VectorError> {
    x.ok_or_else(|| VectorError::Layout(what.to_string()))
}

/// Capture `count` stimuli of `unit` from the frame of `view` (see the
/// module docs); `leaves` is the `rpc_tree` size. The unit's parameters are
/// the pipeline's.
pub fn from_scene(
    unit: &str,
    p: &Pipeline,
    vol: &Volume,
    view: &View,
    count: usize,
    seed: u64,
    leaves: u32,
) -> Result<crate::manifest::VectorSet, VectorError> {
    from_cast(unit, p, vol, &p.cast(view), count, seed, leaves)
}

/// [`from_scene`] for the rays of any frame: a parallel view's
/// ([`Pipeline::cast`]) or a perspective region's
/// ([`Pipeline::cast_region`]; then `persp_template` is the template unit).
pub fn from_cast(
    unit: &str,
    p: &Pipeline,
    vol: &Volume,
    cast: &Cast,
    count: usize,
    seed: u64,
    leaves: u32,
) -> Result<crate::manifest::VectorSet, VectorError> {
    if count == 0 {
        return Err(VectorError::Layout(
            "count = 0: a capture needs at least 1 vector".into(),
        ));
    }
    crate::check_count("a capture", count, 32 * 4 + 4, 32 * 4 * 13, 4 * 13)?;
    if unit == "trilin" {
        return trilin_from_cast(p, vol, cast, count, seed);
    }
    let mut rng = SplitMix64::new(seed);
    let [wb, _] = cast.size;
    let nw = cast.nw();
    let tparams = p.trilin.params();
    let sample_bits = tparams.voxel_bits + tparams.guard_bits;
    let composite = match &p.projection {
        RtlProjection::Composite {
            classify, quant, ..
        } => Some((classify, *quant)),
        _ => None,
    };
    let gv = p.gradient().map(|g| g.setup(&cast.view));
    let mut planes = Planes::new(p, vol, cast);
    let (model, stim): (Box<dyn UnitModel>, Vec<Vec<u64>>) = match unit {
        "classify" => {
            let (c, _) = need(
                composite,
                "classify sees no traffic: the scene's projection is not composite",
            )?;
            if c.mag_bits() > 0 {
                return Err(VectorError::Layout(
                    "classify capture of a gradient-modulated scene is not supported: its table is 2D (density x magnitude bin) and the unit's vectors have a density port only".into(),
                ));
            }
            let picks = live_samples(p, cast, count, &mut rng)?;
            let stim = picks
                .iter()
                .map(|&(j, s, r)| vec![planes.at(j as i64, s as i64, r as i64) as u64])
                .collect();
            let u = ClassifyUnit::with_table(c.clone(), format!("scene {}", cast.label.clone()));
            (Box::new(u), stim)
        }
        "abc6" | "abc26" | "abc10" => {
            let gs = need(p.gradient(), "the scene reads no gradient (no lighting, no gradient opacity): the ABC unit is not in its pipeline")?;
            let n: u32 = unit[3..].parse().expect("known names");
            let m = match n {
                6 => Method::N6,
                26 => Method::N26,
                _ => Method::N10,
            };
            if gs.method != m {
                return Err(VectorError::Layout(format!(
                    "the scene's gradient method is {}, not {n}: set [gradient] method = \"{n}\"",
                    gs.method.name()
                )));
            }
            let gv = gv.as_ref().expect("with a gradient stage");
            let picks = live_samples(p, cast, count, &mut rng)?;
            let mut stim = Vec::with_capacity(count);
            for (j, s, r) in picks {
                let (j, s, r) = (j as i64, s as i64, r as i64);
                let mut at = |pl: i64, ss: i64, rr: i64| planes.at(j + pl, ss, rr) as u64;
                let v: Vec<u64> = match m {
                    Method::N6 => vec![
                        at(0, s, r - 1),
                        at(0, s, r + 1),
                        at(-1, s, r),
                        at(1, s, r),
                        at(0, s - 1, r),
                        at(0, s + 1, r),
                    ],
                    Method::N26 => (0..27)
                        .filter(|&k| k != 13)
                        .map(|k| {
                            let [i, jj, kk] = cube3_core::gradient::n26_offset(k);
                            at(jj, s + kk, r + i)
                        })
                        .collect(),
                    Method::N10 => vec![
                        at(0, s - 1, r),
                        at(0, s + 1, r),
                        at(0, s, r - 1),
                        at(0, s + 1, r - 1),
                        at(0, s, r + 1),
                        at(0, s - 1, r + 1),
                        at(-1, s, r),
                        at(-1, s + 1, r),
                        at(1, s, r),
                        at(1, s - 1, r),
                        gv.wu as u64,
                        gv.wv as u64,
                    ],
                };
                stim.push(v);
            }
            (Box::new(AbcUnit { n, abc: gs.abc }), stim)
        }
        "shade" => {
            let gs = need(
                p.gradient(),
                "the scene reads no gradient: the SHADE unit is not in its pipeline",
            )?;
            let (phong, _) = need(gs.lighting, "the scene is unlit ([lighting] enabled = false): SHADE's Phong datapath does not run")?;
            let gv = gv.as_ref().expect("with a gradient stage");
            let u = ShadeUnit {
                shade: gs.shade.clone(),
                shininess: phong.shininess,
            };
            let picks = live_samples(p, cast, count, &mut rng)?;
            let mut stim = Vec::with_capacity(count);
            let mut win_row = None;
            let mut win = [Vec::new(), Vec::new(), Vec::new()];
            for (j, s, r) in picks {
                if win_row != Some(j) {
                    win = planes.window(j);
                    win_row = Some(j);
                }
                let (d, _, l) = shade_inputs(p, gs, gv, &win, wb, nw, s, r);
                stim.push(u.pack(d, l, &gv.sv));
            }
            (Box::new(u), stim)
        }
        "rpc_node" | "rpc_tree" => {
            let (c, quant) = need(
                composite,
                "the RPC compositing tree sees no traffic: the scene's projection is not composite",
            )?;
            // Leaves of CLASSIFY's (SHADE's) `alpha_bits`, nodes of the
            // tree's `tree_bits` (the same unless the scene widens the tree).
            let (a, t) = (c.params().alpha_bits, p.tree_bits());
            let npad = nw.next_power_of_two();
            let tree_leaves = if unit == "rpc_tree" {
                if !leaves.is_power_of_two() || !(2..=32).contains(&leaves) {
                    return Err(VectorError::Layout(format!(
                        "leaves = {leaves}: allowed a power of two 2..=32"
                    )));
                }
                if leaves as usize > npad {
                    return Err(VectorError::Layout(format!(
                        "leaves = {leaves} is more than the scene's padded ray length {npad}"
                    )));
                }
                leaves as usize
            } else {
                2
            };
            // Rays through the volume, then a node (or subtree) of each.
            let rays = live_samples(p, cast, count, &mut rng)?;
            let mut picks: Vec<(usize, usize, usize)> = rays
                .iter()
                .map(|&(j, _, r)| {
                    let node = if unit == "rpc_tree" {
                        rng.below((npad / tree_leaves) as u64) as usize
                    } else {
                        rng.below(npad as u64 - 1) as usize
                    };
                    (j, r, node)
                })
                .collect();
            picks.sort_unstable();
            let mut stim = Vec::with_capacity(count);
            let mut win_row = None;
            let mut win = [Vec::new(), Vec::new(), Vec::new()];
            for (j, r, node) in picks {
                if win_row != Some(j) {
                    win = planes.window(j);
                    win_row = Some(j);
                }
                let mut level: Vec<Rgba> = (0..npad)
                    .map(|s| {
                        if s < nw {
                            leaf(p, gv.as_ref(), &win, wb, nw, s, r)
                        } else {
                            [0; 4]
                        }
                    })
                    .collect();
                if unit == "rpc_tree" {
                    let g = &level[node * tree_leaves..(node + 1) * tree_leaves];
                    stim.push(g.iter().flat_map(|l| l.iter().map(|&x| x as u64)).collect());
                    continue;
                }
                // A node's inputs are the tree's words.
                for l in level.iter_mut() {
                    *l = l.map(|x| x << (t - a));
                }
                // Node `node` in level order: level 0 has npad/2 nodes, ...
                let (mut k, mut width) = (node, npad / 2);
                loop {
                    if k < width {
                        let (l, rr) = (level[2 * k], level[2 * k + 1]);
                        stim.push(l.iter().chain(&rr).map(|&x| x as u64).collect());
                        break;
                    }
                    k -= width;
                    level = (0..width)
                        .map(|i| composite_node(level[2 * i], level[2 * i + 1], t, quant))
                        .collect();
                    width /= 2;
                }
            }
            let node_unit = RpcNodeUnit::new(t, quant)?;
            let u: Box<dyn UnitModel> = if unit == "rpc_tree" {
                Box::new(RpcTreeUnit::new(t, quant, tree_leaves as u32)?.with_leaf_bits(a)?)
            } else {
                Box::new(node_unit)
            };
            (u, stim)
        }
        "rpc_op" => {
            use cube3_rtl::rpc::NodeOp;
            let (op, thr) = match &p.projection {
                RtlProjection::Mip => (NodeOp::Max, 0),
                RtlProjection::MinIp => (NodeOp::Min, 0),
                RtlProjection::Xray => (NodeOp::Sum, 0),
                RtlProjection::FirstOpaque { threshold } => (NodeOp::First, *threshold as u64),
                RtlProjection::Composite { .. } => {
                    return Err(VectorError::Layout(
                        "rpc_op sees no traffic in a compositing scene (its RPC nodes are rpc_node): use projection = mip, minip, xray or first-opaque".into(),
                    ))
                }
            };
            let npad = nw.next_power_of_two();
            let depth = npad.trailing_zeros();
            // Sums grow one bit a level: the unit is as wide as the root.
            let width = sample_bits + if op == NodeOp::Sum { depth } else { 0 };
            let rays = live_samples(p, cast, count, &mut rng)?;
            let mut picks: Vec<(usize, usize, usize)> = rays
                .iter()
                .map(|&(j, _, r)| (j, r, rng.below(npad as u64 - 1) as usize))
                .collect();
            picks.sort_unstable();
            let mut stim = Vec::with_capacity(count);
            for (j, r, node) in picks {
                let mut level: Vec<(u64, bool)> = (0..npad)
                    .map(|s| {
                        if s >= nw {
                            return (0, false);
                        }
                        let x = planes.at(j as i64, s as i64, r as i64) as u64;
                        let f = match op {
                            NodeOp::Min => p.cast_inside(cast, j, s, r),
                            NodeOp::First => x >= thr,
                            _ => true,
                        };
                        (x, f)
                    })
                    .collect();
                let (mut k, mut w) = (node, npad / 2);
                loop {
                    if k < w {
                        let (l, rr) = (level[2 * k], level[2 * k + 1]);
                        stim.push(vec![l.0, l.1 as u64, rr.0, rr.1 as u64]);
                        break;
                    }
                    k -= w;
                    level = level.chunks_exact(2).map(|c| op.eval(c[0], c[1])).collect();
                    w /= 2;
                }
            }
            (Box::new(RpcOpUnit::new(op, width)?), stim)
        }
        "template" if cast.persp.is_some() => {
            return Err(VectorError::Layout(
                "the scene is a perspective view: its template unit is persp_template".into(),
            ))
        }
        "persp_template" => {
            let pt = need(
                cast.persp.as_ref(),
                "persp_template sees no traffic in a parallel view (set [view] eye_distance; its template unit is template)",
            )?;
            let pu = PerspTemplateUnit::new(*p.template.params())?;
            let bits = (usize::BITS - nw.leading_zeros()).max(1);
            let u = PerspTemplateUnitModel {
                unit: pu,
                slice_bits: crate::unit::checked_slice_bits(bits)?,
            };
            let amax =
                pt.x.slopes
                    .iter()
                    .chain(&pt.y.slopes)
                    .map(|a| a.unsigned_abs())
                    .max()
                    .unwrap_or(0);
            let o_req = pu.quantize_offset(cast.view.offset);
            let sb = p.template.params().shear_bits + 2;
            // Entries of both tables, drawn uniformly: (table, ray, slice).
            let (nx, ny) = (pt.x.rays() - 1, pt.y.rays() - 1);
            let n = (nx + ny) * nw;
            let stim = (0..count.min(n))
                .map(|_| {
                    let k = rng.below(n as u64) as usize;
                    let (s, e) = (k % nw, k / nw);
                    let (ax, r) = if e < nx { (&pt.x, e) } else { (&pt.y, e - nx) };
                    let (a0, a1) = (ax.slopes[r], ax.slopes[r + 1]);
                    let t = |a: i64| (a as u64) & ((1u64 << sb) - 1);
                    vec![t(a0), t(a1), amax, ax.start as u64, o_req as u64, s as u64]
                })
                .collect();
            (Box::new(u), stim)
        }
        "template" => {
            let tu = p.template;
            let view = &cast.view;
            let bits = (usize::BITS - nw.leading_zeros()).max(1);
            let u = TemplateUnitModel {
                unit: tu,
                slice_bits: crate::unit::checked_slice_bits(bits)?,
            };
            let (dx, dy, o) = (
                tu.quantize_shear(view.dx),
                tu.quantize_shear(view.dy),
                tu.quantize_offset(view.offset),
            );
            let n = nw + 1;
            let slices: Vec<usize> = if count >= n {
                (0..n).collect()
            } else {
                let mut all: Vec<usize> = (0..n).collect();
                for i in 0..count {
                    let k = i + rng.below((n - i) as u64) as usize;
                    all.swap(i, k);
                }
                let mut v = all[..count].to_vec();
                v.sort_unstable();
                v
            };
            let stim = slices
                .iter()
                .map(|&s| vec![dx as u64, dy as u64, o as u64, s as u64])
                .collect();
            (Box::new(u), stim)
        }
        "cfb_addr" => {
            let n = *vol.dims.iter().max().expect("three dims") as u32;
            let cfb = cube3_rtl::cfb::CfbAddr::new(cube3_rtl::cfb::Params { n: n.max(2) })?;
            let mut stim = Vec::with_capacity(count);
            let mut tries = 0usize;
            while stim.len() < count {
                tries += 1;
                if tries > 100 * count + 100 {
                    return Err(VectorError::Layout(
                        "too few in-volume voxels in the scene's beams".into(),
                    ));
                }
                let picks = live_samples(p, cast, 1, &mut rng)?;
                let (j, s, r) = picks[0];
                let [u, v] = cast.beam_voxel(j, s, r);
                let [x, y, z] = cast.view.voxel_of(u, v, s as i64);
                let [nx, ny, nz] = vol.dims.map(|d| d as i64);
                if (0..nx).contains(&x) && (0..ny).contains(&y) && (0..nz).contains(&z) {
                    stim.push(vec![x as u64, y as u64, z as u64]);
                }
            }
            (Box::new(CfbUnit { cfb }), stim)
        }
        u => {
            return Err(VectorError::UnknownUnit(
                u.to_string(),
                crate::registry::names(),
            ))
        }
    };
    build_classes(model.as_ref(), vec![("scene".to_string(), stim)], seed)
}

/// Vectors captured from a real frame: `count` TRILIN stimuli the frame's
/// pipeline feeds the unit while rendering `view` of `vol`, sampled
/// uniformly (with `seed`) over the samples the frame evaluates, read from
/// the frame's own PRP buffers. One class, `scene`. The unit's parameters
/// are the pipeline's (from the scene's widths).
pub fn trilin_from_scene(
    p: &cube3_rtl::frame::Pipeline,
    vol: &cube3_core::volume::Volume,
    view: &cube3_core::view::View,
    count: usize,
    seed: u64,
) -> Result<crate::manifest::VectorSet, VectorError> {
    trilin_from_cast(p, vol, &p.cast(view), count, seed)
}

/// [`trilin_from_scene`] for the rays of any frame ([`Cast`]).
pub fn trilin_from_cast(
    p: &cube3_rtl::frame::Pipeline,
    vol: &cube3_core::volume::Volume,
    cast: &Cast,
    count: usize,
    seed: u64,
) -> Result<crate::manifest::VectorSet, VectorError> {
    let mut r = SplitMix64::new(seed);
    let picks = draw_live(p, cast, count, &mut r)?;
    let captured = p.capture_cast(vol, cast, &picks);
    for (i, smp) in &captured {
        debug_assert_eq!(
            p.trilin.eval(i).sample,
            *smp,
            "captured stimulus does not reproduce the frame's sample"
        );
    }
    crate::trilin::build_set(
        &p.trilin,
        seed,
        vec![(
            "scene".to_string(),
            captured.into_iter().map(|c| c.0).collect(),
        )],
    )
}
