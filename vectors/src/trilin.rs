//! Vector generator for the TRILIN unit.
//!
//! Classes, in file order:
//! 1. `corner`: all zero, all max, weights 0 and max in every combination,
//!    equal corners, alternating bit patterns, rounding ties of each stage
//!    and ±1 weight LSB around them, smallest / largest steps.
//! 2. `worst-case`: when the exhaustive bound search is cheap (small widths),
//!    the inputs that attain the largest positive and negative error.
//! 3. `exhaustive`: every input, when `8V + 3W ≤ 20` (replaces `random`).
//! 4. `random`: `count` seeded vectors biased toward extremes (each field a
//!    quarter of the time one of 0, 1, max−1, max or half), a quarter of them
//!    smooth neighbourhoods (all corners within a few LSBs), as real data is.

use crate::bounds;
pub use crate::manifest::count_event;
use crate::manifest::{ClassSpec, FileSpec, Manifest, StageCoverage, VectorSet};
use crate::rng::SplitMix64;
use crate::VectorError;
use cube3_rtl::fx::mask;
use cube3_rtl::trilin::{Params, Trilin, TrilinIn};
use std::collections::BTreeMap;

pub use crate::EXHAUSTIVE_MAX_BITS;

/// The bound formula as written in manifests.
pub const BOUND_FORMULA: &str = "max(H_z+H_x+H_y, -(L_z+L_x+L_y)) with k_z=max(0,W-G), f_z=min(G,W), \
k_x=max(0,f_z+W-G), f_x=min(G,f_z+W), k_y=max(0,f_x+W-G); [L,H](k=0)=[0,0], trunc/toward-zero [-(1-2^-k),0], \
half-up [-(1/2-2^-k),1/2], half-even [-1/2,1/2]";

/// Corner-case stimuli for `t`'s parameters (deduplicated, in a fixed order).
pub fn corner_cases(t: &Trilin) -> Vec<TrilinIn> {
    let p = t.params();
    let (v, w, g) = (p.voxel_bits, p.weight_bits, p.guard_bits);
    let vmax = mask(v) as u32;
    let wmax = mask(w) as u32;
    let half = 1u32 << (w - 1);
    let alt_a = (0xaaaa_aaaau64 & mask(v)) as u32;
    let alt_b = (0x5555_5555u64 & mask(v)) as u32;
    let walt_a = (0xaaaa_aaaau64 & mask(w)) as u32;
    let walt_b = (0x5555_5555u64 & mask(w)) as u32;
    let mut out = Vec::new();
    let ws = [0, 1.min(wmax), half, wmax.saturating_sub(1), wmax];
    // All zero / all max, every weight extreme combination.
    let wcomb = [0, wmax];
    for &vv in &[0, vmax] {
        for &a in &wcomb {
            for &b in &wcomb {
                for &c in &wcomb {
                    out.push(TrilinIn::from_voxels([vv; 8], a, b, c));
                }
            }
        }
    }
    // A distinct voxel per corner, every weight extreme: selects each corner.
    let distinct: [u32; 8] = std::array::from_fn(|n| ((n as u64 * mask(v) / 7) & mask(v)) as u32);
    let checker: [u32; 8] = std::array::from_fn(|n| {
        if (n ^ (n >> 1) ^ (n >> 2)) & 1 == 1 {
            vmax
        } else {
            0
        }
    });
    for vox in [distinct, checker] {
        for &a in &ws {
            for &b in &ws {
                for &c in &ws {
                    out.push(TrilinIn::from_voxels(vox, a, b, c));
                }
            }
        }
    }
    // Equal corners: the sample must equal the voxel exactly.
    for &vv in &[0, 1.min(vmax), alt_a, alt_b, vmax.saturating_sub(1), vmax] {
        for &a in &ws {
            out.push(TrilinIn::from_voxels([vv; 8], a, wmax - a, a ^ walt_a));
        }
    }
    // Alternating bit patterns.
    let alt = [alt_a, alt_b, alt_a, alt_b, alt_b, alt_a, alt_b, alt_a];
    let alt2 = alt.map(|x| x ^ vmax);
    for vox in [alt, alt2] {
        for (a, b, c) in [
            (walt_a, walt_b, walt_a),
            (walt_b, walt_a, walt_b),
            (walt_a, walt_a, walt_a),
        ] {
            out.push(TrilinIn::from_voxels(vox, a, b, c));
        }
    }
    // Rounding ties and ±1 weight LSB around them, at both ends of the range.
    let lo_hi = [(0u32, 1u32.min(vmax)), (vmax.saturating_sub(1), vmax)];
    // Stage z drops kz = W − G bits; a tie needs wz·(b − a) ≡ 2^(kz−1) mod 2^kz.
    if w > g {
        let kz = w - g;
        let tie = 1u32 << (kz - 1);
        for &(a, b) in &lo_hi {
            for d in [-1i64, 0, 1] {
                let wz = tie as i64 + d;
                if (0..=wmax as i64).contains(&wz) {
                    for &(wx, wy) in &[(0, 0), (half, half)] {
                        out.push(TrilinIn::from_voxels(
                            [a, a, a, a, b, b, b, b],
                            wz as u32,
                            wx,
                            wy,
                        ));
                        out.push(TrilinIn::from_voxels(
                            [b, b, b, b, a, a, a, a],
                            wz as u32,
                            wx,
                            wy,
                        ));
                    }
                }
            }
        }
    }
    // Stages x and y drop W bits: a one-LSB step between their inputs and a
    // weight of one half is a tie (needs G = 0 for a one-voxel step to be one
    // LSB; with G > 0 the step of one voxel is 2^G LSB and the tie comes from
    // the z stage's rounded fractions, which the worst-case class covers).
    for &(a, b) in &lo_hi {
        for d in [-1i64, 0, 1] {
            let wt = half as i64 + d;
            if !(0..=wmax as i64).contains(&wt) {
                continue;
            }
            let wt = wt as u32;
            // x tie: p100 − p000 = 1, wz = 0.
            out.push(TrilinIn::from_voxels([a, b, a, b, a, b, a, b], 0, wt, 0));
            // y tie: p010 − p000 = 1.
            out.push(TrilinIn::from_voxels([a, a, b, b, a, a, b, b], 0, 0, wt));
            // all three at once.
            out.push(TrilinIn::from_voxels([a, b, b, a, b, a, a, b], wt, wt, wt));
        }
    }
    // Tie chain: each of the seven roundings sees an exact tie and every
    // rounded-up error adds (z pairs 0→1, 0→3, 0→3, 0→5 with wz = 2^(W−G−1)
    // give z = 1, 2, 2, 3 LSB, one half LSB high each; x and y then step by
    // one LSB with weight one half). With half-up and G < W this attains
    // the +3/2 LSB bound; its mirror (max − p) the negative side.
    if vmax >= 5 && w > g {
        let wz = 1u32 << (w - g - 1);
        let chain = [0, 0, 0, 0, 1, 3, 3, 5];
        out.push(TrilinIn::from_voxels(chain, wz, half, half));
        out.push(TrilinIn::from_voxels(
            chain.map(|x| vmax - x),
            wz,
            half,
            half,
        ));
    }
    // Largest steps: 0 → max along each axis, weight just below one.
    for axis in 0..3 {
        let mut vox = [0u32; 8];
        for (n, x) in vox.iter_mut().enumerate() {
            if (n >> axis) & 1 == 1 {
                *x = vmax;
            }
        }
        for &wt in &[1.min(wmax), wmax] {
            let ww = [
                if axis == 2 { wt } else { 0 },
                if axis == 0 { wt } else { 0 },
                if axis == 1 { wt } else { 0 },
            ];
            out.push(TrilinIn::from_voxels(vox, ww[0], ww[1], ww[2]));
            out.push(TrilinIn::from_voxels(
                vox.map(|x| vmax - x),
                ww[0],
                ww[1],
                ww[2],
            ));
        }
    }
    let mut seen = std::collections::HashSet::new();
    out.retain(|i| seen.insert(*i));
    out
}

/// One random stimulus biased toward extremes.
pub fn random_input(t: &Trilin, r: &mut SplitMix64) -> TrilinIn {
    let p = t.params();
    let (v, w) = (p.voxel_bits, p.weight_bits);
    let vmax = mask(v);
    let wmax = mask(w);
    let ext_v = [
        0,
        1.min(vmax),
        vmax.saturating_sub(1),
        vmax,
        1u64 << (v - 1),
    ];
    let ext_w = [
        0,
        1.min(wmax),
        wmax.saturating_sub(1),
        wmax,
        1u64 << (w - 1),
    ];
    let weight = |r: &mut SplitMix64| if r.chance(1, 4) { r.pick(&ext_w) } else { r.bits(w) } as u32;
    let (wz, wx, wy) = (weight(r), weight(r), weight(r));
    let vox: [u32; 8] = if r.chance(1, 4) {
        // Smooth neighbourhood: a base value and small deltas, clamped.
        let base = r.bits(v) as i64;
        let spread = r.below(4) as i64 + 1;
        std::array::from_fn(|_| {
            (base + r.below(2 * spread as u64 + 1) as i64 - spread).clamp(0, vmax as i64) as u32
        })
    } else {
        std::array::from_fn(|_| if r.chance(1, 4) { r.pick(&ext_v) } else { r.bits(v) } as u32)
    };
    TrilinIn::from_voxels(vox, wz, wx, wy)
}

/// Every input of the unit, in counting order (`wy` fastest). Only for
/// input spaces of at most 2^20 vectors.
pub fn exhaustive_inputs(t: &Trilin) -> Option<Vec<TrilinIn>> {
    let p = t.params();
    let (v, w) = (p.voxel_bits, p.weight_bits);
    let bits = 8 * v + 3 * w;
    if bits > EXHAUSTIVE_MAX_BITS {
        return None;
    }
    let mut out = Vec::with_capacity(1 << bits);
    for n in 0u64..(1 << bits) {
        let mut f = [0u32; 11];
        let mut rest = n;
        for k in (0..11).rev() {
            let width = if k >= 8 { w } else { v };
            f[k] = (rest & mask(width)) as u32;
            rest >>= width;
        }
        out.push(TrilinIn::from_fields(&f));
    }
    Some(out)
}

/// The `params` as the manifest records them.
pub fn params_json(p: &Params) -> serde_json::Value {
    serde_json::json!({
        "voxel_bits": p.voxel_bits,
        "weight_bits": p.weight_bits,
        "guard_bits": p.guard_bits,
        "z_quant": p.z_quant.name(),
        "x_quant": p.x_quant.name(),
        "y_quant": p.y_quant.name(),
    })
}

fn add_coverage(cov: &mut BTreeMap<String, StageCoverage>, t: &Trilin, i: &TrilinIn) {
    let tr = t.eval_trace(i);
    for (n, ev) in tr.events.iter().enumerate() {
        let stage = match n {
            0..=3 => "z",
            4 | 5 => "x",
            _ => "y",
        };
        count_event(cov, stage, ev);
    }
}

/// The expect fields: `sample`, after the stage outputs `z00 z10 z01 z11
/// x0 x1` when `internal`.
pub fn output_fields(t: &Trilin, internal: bool) -> Vec<cube3_rtl::port::PortField> {
    let mut out_fields = Vec::new();
    if internal {
        let f = t.output_fields()[0].clone();
        for name in INTERNAL_STAGES {
            out_fields.push(cube3_rtl::port::PortField { name, ..f.clone() });
        }
    }
    out_fields.extend(t.output_fields());
    out_fields
}

/// The internal stage outputs, in expect order.
pub const INTERNAL_STAGES: [&str; 6] = ["z00", "z10", "z01", "z11", "x0", "x1"];

/// The bound per expect field, in LSBs: the sample's, and with `internal`
/// each stage output's own interval bound so far (z: stage z; x: z + x).
pub fn bound_lsb(t: &Trilin, internal: bool) -> BTreeMap<String, f64> {
    let mut b = BTreeMap::from([("sample".to_string(), t.bound_lsb())]);
    if internal {
        let [z, x, _] = t.stage_intervals_lsb();
        for n in ["z00", "z10", "z01", "z11"] {
            b.insert(n.to_string(), z.1.max(-z.0));
        }
        for n in ["x0", "x1"] {
            b.insert(n.to_string(), (z.1 + x.1).max(-(z.0 + x.0)));
        }
    }
    b
}

/// Build the vector set from named classes of stimuli.
pub fn build_set(
    t: &Trilin,
    seed: u64,
    classes: Vec<(String, Vec<TrilinIn>)>,
) -> Result<VectorSet, VectorError> {
    build_set_with(t, seed, classes, false)
}

/// [`build_set`], optionally with the internal stage outputs
/// `z00 z10 z01 z11 x0 x1` as expect fields before `sample`, so that a
/// mismatch points at a stage.
pub fn build_set_with(
    t: &Trilin,
    seed: u64,
    classes: Vec<(String, Vec<TrilinIn>)>,
    internal: bool,
) -> Result<VectorSet, VectorError> {
    let unit = Trilin::NAME;
    let stim_spec = FileSpec::layout(format!("{unit}.stim.hex"), &t.input_fields());
    let out_fields = output_fields(t, internal);
    let expect_spec = FileSpec::layout(format!("{unit}.expect.hex"), &out_fields);
    let mut stim = Vec::new();
    let mut expect = Vec::new();
    let mut class_specs = Vec::new();
    let mut coverage = BTreeMap::new();
    for (name, inputs) in classes {
        if inputs.is_empty() {
            continue;
        }
        let first = stim.len();
        let cov = coverage.entry(name.clone()).or_insert_with(BTreeMap::new);
        for i in &inputs {
            stim.push(i.to_fields().iter().map(|&x| x as u64).collect());
            let tr = t.eval_trace(i);
            let mut e: Vec<u64> = if internal {
                tr.z.iter().chain(tr.x.iter()).map(|&v| v as u64).collect()
            } else {
                Vec::new()
            };
            e.push(tr.sample as u64);
            expect.push(e);
            add_coverage(cov, t, i);
        }
        class_specs.push(ClassSpec {
            name,
            first,
            count: inputs.len(),
        });
    }
    let manifest = Manifest {
        unit: unit.to_string(),
        name: t.params().tag(),
        version: crate::tool_version(),
        params: {
            let mut p = params_json(t.params());
            p["internal"] = serde_json::Value::Bool(internal);
            p
        },
        seed,
        count: stim.len(),
        bound_lsb: bound_lsb(t, internal),
        bound_formula: BOUND_FORMULA.to_string(),
        classes: class_specs,
        stim: stim_spec,
        expect: expect_spec,
        coverage,
        tables: Vec::new(),
        latency: None,
    };
    Ok(VectorSet {
        manifest,
        stim,
        expect,
        tables: Vec::new(),
    })
}

/// The standard set: corner, worst-case (when cheap), then exhaustive or
/// `count` random vectors from `seed`.
pub fn generate(t: &Trilin, count: usize, seed: u64) -> Result<VectorSet, VectorError> {
    generate_with(t, count, seed, false)
}

/// [`generate`], optionally with the internal stage outputs as expect fields.
pub fn generate_with(
    t: &Trilin,
    count: usize,
    seed: u64,
    internal: bool,
) -> Result<VectorSet, VectorError> {
    let mut classes = vec![("corner".to_string(), corner_cases(t))];
    if bounds::trilin_search_cost(t.params()) <= bounds::CHEAP_SEARCH {
        let wc = bounds::trilin_worst_case(t);
        classes.push(("worst-case".to_string(), vec![wc.max_input, wc.min_input]));
    }
    match exhaustive_inputs(t) {
        Some(all) => classes.push(("exhaustive".to_string(), all)),
        None => {
            let mut r = SplitMix64::new(seed);
            classes.push((
                "random".to_string(),
                (0..count).map(|_| random_input(t, &mut r)).collect(),
            ));
        }
    }
    build_set_with(t, seed, classes, internal)
}
