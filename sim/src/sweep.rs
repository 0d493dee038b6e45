//! What accuracy costs (`cube3 sweep`, `docs/sweep.md`): the rtl model at
//! every combination of widths and gradient methods, and the golden models,
//! as rows of one table — image error against Sheared3D-f64 and VolRen,
//! time per frame, and (through a callback, yosys) the size of the TRILIN
//! and ABC modules at those widths. Beside TRILIN's widths it sweeps
//! CLASSIFY's (`alpha_bits`), the compositing tree's (`tree_bits`, with one
//! RPC node's area) and SHADE's (`rsqrt_bits`, `coef_frac`); an empty list
//! keeps the scene's width.

use crate::RenderOptions;
use crate::{render, Model, SimError};
use cube3_core::gradient::Method;
use cube3_core::image::{error_measure, Rgb};
use cube3_core::scene::Scene;
use cube3_core::volume::Volume;
use serde::Serialize;
use std::collections::BTreeMap;

/// What to sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// TRILIN voxel bits.
    pub voxel_bits: Vec<u32>,
    /// Weight bits (TEMPLATE and TRILIN).
    pub weight_bits: Vec<u32>,
    /// TRILIN guard bits.
    pub guard_bits: Vec<u32>,
    /// Gradient methods (only when the scene reads a gradient).
    pub gradients: Vec<Method>,
    /// CLASSIFY opacity / colour fraction bits (empty: the scene's).
    pub alpha_bits: Vec<u32>,
    /// Compositing tree fraction bits (empty: the scene's); combinations
    /// with `tree_bits < alpha_bits` are not rows.
    pub tree_bits: Vec<u32>,
    /// SHADE rsqrt table index bits (empty: the scene's; lit scenes).
    pub rsqrt_bits: Vec<u32>,
    /// SHADE coefficient fraction bits (empty: the scene's; lit scenes).
    pub coef_frac: Vec<u32>,
    /// Golden models to add as rows.
    pub golden: Vec<Model>,
    /// Frames per configuration (the median time is reported).
    pub frames: usize,
}

/// One row of the table.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct SweepRow {
    /// `rtl` or the golden model's name.
    pub model: String,
    /// Widths (rtl rows).
    pub voxel_bits: Option<u32>,
    /// See `voxel_bits`.
    pub weight_bits: Option<u32>,
    /// See `voxel_bits`.
    pub guard_bits: Option<u32>,
    /// Gradient method (`6`, `26`, `10`), when the scene reads one.
    pub gradient: Option<String>,
    /// CLASSIFY's `alpha_bits` (rtl rows).
    pub alpha_bits: Option<u32>,
    /// The compositing tree's `tree_bits` (rtl rows).
    pub tree_bits: Option<u32>,
    /// SHADE's `rsqrt_bits` (rtl rows of a lit scene).
    pub rsqrt_bits: Option<u32>,
    /// SHADE's `coef_frac` (rtl rows of a lit scene).
    pub coef_frac: Option<u32>,
    /// Median milliseconds per frame.
    pub ms_per_frame: f64,
    /// Ray samples per second.
    pub samples_per_s: f64,
    /// Relative Euclidean RGB error against Sheared3D-f64 (same gradient method), %.
    pub err_vs_sheared_pct: f64,
    /// PSNR against Sheared3D-f64, dB (infinite when identical).
    pub psnr_vs_sheared_db: f64,
    /// Largest absolute channel difference against Sheared3D-f64, in 8-bit output LSBs.
    pub maxabs_vs_sheared_lsb: f64,
    /// Relative Euclidean RGB error against VolRen, %.
    pub err_vs_volren_pct: f64,
    /// PSNR against VolRen, dB.
    pub psnr_vs_volren_db: f64,
    /// Largest absolute channel difference against VolRen, 8-bit LSBs.
    pub maxabs_vs_volren_lsb: f64,
    /// Synthesized cells / LUTs of TRILIN at these widths (yosys).
    pub trilin_area: Option<(u64, u64)>,
    /// Synthesized cells / LUTs of the ABC unit.
    pub abc_area: Option<(u64, u64)>,
    /// Synthesized cells / LUTs of one RPC node at `tree_bits` (when the
    /// sweep varies `alpha_bits` or `tree_bits`).
    pub rpc_area: Option<(u64, u64)>,
    /// On the error-against-time Pareto front.
    pub pareto_time: bool,
    /// On the error-against-cells Pareto front (rtl rows with an area).
    pub pareto_area: bool,
}

impl SweepRow {
    /// TRILIN + ABC (+ one RPC node, when measured) cells, when known.
    pub fn cells(&self) -> Option<u64> {
        let t = self.trilin_area?.0;
        Some(t + self.abc_area.map_or(0, |a| a.0) + self.rpc_area.map_or(0, |a| a.0))
    }

    /// A short label: `v8 w6 g2 n10` or the model name; a sweep of the
    /// other widths adds them (`a12 t16 r8 c14`).
    pub fn label(&self) -> String {
        match (self.voxel_bits, self.weight_bits, self.guard_bits) {
            (Some(v), Some(w), Some(g)) => {
                let mut l = format!(
                    "v{v} w{w} g{g}{}",
                    self.gradient
                        .as_ref()
                        .map(|m| format!(" n{m}"))
                        .unwrap_or_default()
                );
                for (k, x) in [
                    ("a", self.alpha_bits),
                    ("t", self.tree_bits),
                    ("r", self.rsqrt_bits),
                    ("c", self.coef_frac),
                ] {
                    if let Some(x) = x {
                        l += &format!(" {k}{x}");
                    }
                }
                l
            }
            _ => self.model.clone(),
        }
    }
}

/// PSNR of `a` against `b` (images in [0, 1]), dB.
pub fn psnr(a: &Rgb, b: &Rgb) -> f64 {
    let n = (a.data.len() * 3).max(1) as f64;
    let mse: f64 = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / n;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (1.0 / mse).log10()
    }
}

/// Largest absolute channel difference in 8-bit LSBs.
pub fn max_abs_lsb(a: &Rgb, b: &Rgb) -> f64 {
    a.data
        .iter()
        .zip(&b.data)
        .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
        .fold(0.0, f64::max)
        * 255.0
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// An area callback: `(module, params) → (cells, LUTs)`.
pub type AreaFn<'a> = dyn FnMut(&str, &[(&str, i64)]) -> Option<(u64, u64)> + 'a;

/// Run the sweep. `progress(done, total)` after each configuration.
pub fn run(
    scene: &Scene,
    vol: &Volume,
    spec: &SweepSpec,
    area: &mut AreaFn,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<SweepRow>, SimError> {
    if spec.frames == 0 {
        return Err(SimError::Other(
            "frames = 0: a sweep times at least 1 frame".into(),
        ));
    }
    let reads_gradient = scene.needs_gradient();
    let methods: Vec<Option<Method>> = if reads_gradient {
        spec.gradients.iter().map(|&m| Some(m)).collect()
    } else {
        vec![None]
    };
    let lit = scene.lighting.is_some();
    if !lit && (!spec.rsqrt_bits.is_empty() || !spec.coef_frac.is_empty()) {
        return Err(SimError::Other(
            "rsqrt_bits / coef_frac lists: the scene is not lit (SHADE does not run); add [lighting]".into(),
        ));
    }
    let opt = |l: &[u32]| -> Vec<Option<u32>> {
        if l.is_empty() {
            vec![None]
        } else {
            l.iter().map(|&x| Some(x)).collect()
        }
    };
    let mut configs: Vec<Config> = Vec::new();
    for &v in &spec.voxel_bits {
        for &w in &spec.weight_bits {
            for &g in &spec.guard_bits {
                for &m in &methods {
                    for &alpha in &opt(&spec.alpha_bits) {
                        for &tree in &opt(&spec.tree_bits) {
                            for &rsqrt in &opt(&spec.rsqrt_bits) {
                                for &coef in &opt(&spec.coef_frac) {
                                    configs.push(Config {
                                        v,
                                        w,
                                        g,
                                        m,
                                        alpha,
                                        tree,
                                        rsqrt,
                                        coef,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    // A tree narrower than its leaves is not a configuration.
    let leaf = |c: &Config| {
        c.alpha
            .or(scene.widths.alpha_bits)
            .unwrap_or(cube3_rtl::classify::DEFAULT_ALPHA_BITS)
    };
    // (The scene's own tree_bits counts when the sweep does not list any.)
    configs.retain(|c| {
        c.tree
            .or(scene.widths.tree_bits)
            .is_none_or(|t| t >= leaf(c))
    });
    if configs.is_empty() {
        return Err(SimError::Other(
            "no configuration: every tree_bits is below its alpha_bits".into(),
        ));
    }
    let rpc_swept = !(spec.alpha_bits.is_empty() && spec.tree_bits.is_empty());
    let total = configs.len() + spec.golden.len();
    let timed = |s: &Scene, m: Model| -> Result<(Rgb, f64, f64), SimError> {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..spec.frames {
            let r = render(s, vol, m, &RenderOptions::default())?;
            times.push(r.report.seconds);
            last = Some(r);
        }
        let r = last.expect("frames >= 1");
        let t = median(&mut times);
        Ok((r.image, t * 1e3, r.report.samples as f64 / t))
    };
    let with_method = |m: Option<Method>| {
        let mut s = scene.clone();
        if let Some(m) = m {
            s.gradient_method = m;
        }
        s
    };
    // References: Sheared3D-f64 per gradient method, VolRen once.
    let volren = render(scene, vol, Model::VolRen, &RenderOptions::default())?.image;
    let mut sheared: BTreeMap<Option<&'static str>, Rgb> = BTreeMap::new();
    for m in configs.iter().map(|c| c.m).chain([None]) {
        let key = m.map(|m| m.name());
        if let std::collections::btree_map::Entry::Vacant(e) = sheared.entry(key) {
            e.insert(
                render(
                    &with_method(m),
                    vol,
                    Model::ShearedF64,
                    &RenderOptions::default(),
                )?
                .image,
            );
        }
    }
    let compare = |img: &Rgb, m: Option<Method>| -> Result<[f64; 6], SimError> {
        let sref = &sheared[&m.map(|m| m.name())];
        Ok([
            error_measure(img, sref)?.pct_of_max,
            psnr(img, sref),
            max_abs_lsb(img, sref),
            error_measure(img, &volren)?.pct_of_max,
            psnr(img, &volren),
            max_abs_lsb(img, &volren),
        ])
    };
    let mut rows = Vec::new();
    for (k, c) in configs.iter().enumerate() {
        let Config { v, w, g, m, .. } = *c;
        let mut s = with_method(m);
        s.widths.voxel_bits = Some(v);
        s.widths.weight_bits = Some(w);
        s.widths.guard_bits = Some(g);
        for (dst, x) in [
            (&mut s.widths.alpha_bits, c.alpha),
            (&mut s.widths.tree_bits, c.tree),
            (&mut s.widths.rsqrt_bits, c.rsqrt),
            (&mut s.widths.coef_frac, c.coef),
        ] {
            if x.is_some() {
                *dst = x;
            }
        }
        let (img, ms, sps) = timed(&s, Model::Rtl)?;
        let e = compare(&img, m)?;
        let trilin_area = area(
            "trilin",
            &[("V", v as i64), ("W", w as i64), ("G", g as i64)],
        );
        let abc_area = m.and_then(|m| {
            let sb = (v + g) as i64;
            match m {
                Method::N6 => area("abc6", &[("S", sb)]),
                Method::N26 => area("abc26", &[("S", sb)]),
                Method::N10 => area("abc10", &[("S", sb), ("W", 8)]),
            }
        });
        let rpc_area = if rpc_swept {
            let t = c.tree.or(scene.widths.tree_bits).unwrap_or(leaf(c));
            area("rpc_node", &[("A", t as i64)])
        } else {
            None
        };
        let mut r = row(
            "rtl",
            Some((v, w, g)),
            m,
            (ms, sps),
            e,
            (trilin_area, abc_area),
        );
        r.alpha_bits = c.alpha;
        r.tree_bits = c.tree;
        r.rsqrt_bits = c.rsqrt;
        r.coef_frac = c.coef;
        r.rpc_area = rpc_area;
        rows.push(r);
        progress(k + 1, total);
    }
    let gm = if reads_gradient {
        Some(scene.gradient_method)
    } else {
        None
    };
    for (k, &m) in spec.golden.iter().enumerate() {
        let (img, ms, sps) = timed(scene, m)?;
        let e = compare(&img, gm)?;
        rows.push(row(m.name(), None, gm, (ms, sps), e, (None, None)));
        progress(configs.len() + k + 1, total);
    }
    mark_fronts(&mut rows);
    Ok(rows)
}

/// Cells and LUTs of a synthesized module, when known.
type Area = Option<(u64, u64)>;

/// One rtl configuration of the sweep (`None`: the scene's width).
#[derive(Debug, Clone, Copy)]
struct Config {
    v: u32,
    w: u32,
    g: u32,
    m: Option<Method>,
    alpha: Option<u32>,
    tree: Option<u32>,
    rsqrt: Option<u32>,
    coef: Option<u32>,
}

/// Rtl configurations a spec makes before those with `tree_bits <
/// alpha_bits` are dropped (the progress bar's upper bound).
pub fn config_count(spec: &SweepSpec, reads_gradient: bool) -> usize {
    let n = |l: &[u32]| l.len().max(1);
    spec.voxel_bits.len()
        * spec.weight_bits.len()
        * spec.guard_bits.len()
        * if reads_gradient {
            spec.gradients.len()
        } else {
            1
        }
        * n(&spec.alpha_bits)
        * n(&spec.tree_bits)
        * n(&spec.rsqrt_bits)
        * n(&spec.coef_frac)
}

/// A row from its parts (`e`: the six error columns in table order).
fn row(
    model: &str,
    widths: Option<(u32, u32, u32)>,
    gradient: Option<Method>,
    (ms, sps): (f64, f64),
    e: [f64; 6],
    (trilin_area, abc_area): (Area, Area),
) -> SweepRow {
    SweepRow {
        model: model.into(),
        voxel_bits: widths.map(|w| w.0),
        weight_bits: widths.map(|w| w.1),
        guard_bits: widths.map(|w| w.2),
        gradient: gradient.map(|m| m.name().to_string()),
        alpha_bits: None,
        tree_bits: None,
        rsqrt_bits: None,
        coef_frac: None,
        ms_per_frame: ms,
        samples_per_s: sps,
        err_vs_sheared_pct: e[0],
        psnr_vs_sheared_db: e[1],
        maxabs_vs_sheared_lsb: e[2],
        err_vs_volren_pct: e[3],
        psnr_vs_volren_db: e[4],
        maxabs_vs_volren_lsb: e[5],
        trilin_area,
        abc_area,
        rpc_area: None,
        pareto_time: false,
        pareto_area: false,
    }
}

/// Mark the two Pareto fronts: error against Sheared3D-f64 versus ms per
/// frame (every row), and versus TRILIN + ABC cells (rtl rows with an area).
pub fn mark_fronts(rows: &mut [SweepRow]) {
    let xy: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.ms_per_frame, r.err_vs_sheared_pct))
        .collect();
    for (r, f) in rows.iter_mut().zip(crate::plot::pareto_front(&xy)) {
        r.pareto_time = f;
    }
    let xy: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| match r.cells() {
            Some(c) => (c as f64, r.err_vs_sheared_pct),
            None => (f64::NAN, f64::NAN),
        })
        .collect();
    for (r, f) in rows.iter_mut().zip(crate::plot::pareto_front(&xy)) {
        r.pareto_area = f;
    }
}

/// The cheapest rtl row whose error against Sheared3D-f64 is at most
/// `target` %: fewest cells when areas are known, else fastest.
pub fn cheapest(rows: &[SweepRow], target: f64) -> Option<&SweepRow> {
    let ok = rows
        .iter()
        .filter(|r| r.model == "rtl" && r.err_vs_sheared_pct <= target);
    if rows.iter().any(|r| r.cells().is_some()) {
        ok.filter(|r| r.cells().is_some())
            .min_by_key(|r| r.cells().unwrap_or(u64::MAX))
    } else {
        ok.min_by(|a, b| a.ms_per_frame.total_cmp(&b.ms_per_frame))
    }
}

/// The CSV of the table (columns in `docs/sweep.md`).
pub fn to_csv(rows: &[SweepRow]) -> String {
    let mut s = String::from("model,voxel_bits,weight_bits,guard_bits,gradient,ms_per_frame,samples_per_s,err_vs_sheared_pct,psnr_vs_sheared_db,maxabs_vs_sheared_lsb,err_vs_volren_pct,psnr_vs_volren_db,maxabs_vs_volren_lsb,trilin_cells,trilin_luts,abc_cells,abc_luts,pareto_time,pareto_area,alpha_bits,tree_bits,rsqrt_bits,coef_frac,rpc_cells,rpc_luts\n");
    let o = |x: Option<u32>| x.map(|v| v.to_string()).unwrap_or_default();
    let a = |x: Option<(u64, u64)>, k: usize| {
        x.map(|v| if k == 0 { v.0 } else { v.1 }.to_string())
            .unwrap_or_default()
    };
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{:.3},{:.0},{:.5},{:.2},{:.1},{:.5},{:.2},{:.1},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.model,
            o(r.voxel_bits),
            o(r.weight_bits),
            o(r.guard_bits),
            r.gradient.clone().unwrap_or_default(),
            r.ms_per_frame,
            r.samples_per_s,
            r.err_vs_sheared_pct,
            r.psnr_vs_sheared_db,
            r.maxabs_vs_sheared_lsb,
            r.err_vs_volren_pct,
            r.psnr_vs_volren_db,
            r.maxabs_vs_volren_lsb,
            a(r.trilin_area, 0),
            a(r.trilin_area, 1),
            a(r.abc_area, 0),
            a(r.abc_area, 1),
            r.pareto_time,
            r.pareto_area,
            o(r.alpha_bits),
            o(r.tree_bits),
            o(r.rsqrt_bits),
            o(r.coef_frac),
            a(r.rpc_area, 0),
            a(r.rpc_area, 1)
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::pareto_front;

    #[test]
    fn pareto_front_keeps_the_undominated() {
        let f = pareto_front(&[
            (1.0, 5.0),
            (2.0, 1.0),
            (3.0, 1.0),
            (2.0, 2.0),
            (0.5, 9.0),
            (f64::NAN, 0.0),
        ]);
        assert_eq!(f, [true, true, false, false, true, false]);
    }

    #[test]
    fn sweep_compositing_and_shade_width_lists() {
        let mut s = Scene::builtin_default();
        s.volume = cube3_core::scene::VolumeSource::Phantom {
            dims: [20, 20, 18],
            bits: 8,
        };
        s.size = [24, 24];
        let vol = s.volume.load().unwrap();
        let mut spec = SweepSpec {
            voxel_bits: vec![8],
            weight_bits: vec![8],
            guard_bits: vec![4],
            gradients: vec![Method::N10],
            alpha_bits: vec![10, 14],
            tree_bits: vec![12, 16],
            rsqrt_bits: vec![],
            coef_frac: vec![],
            golden: vec![],
            frames: 1,
        };
        let mut area = |m: &str, p: &[(&str, i64)]| {
            (m == "rpc_node")
                .then(|| (p[0].1 as u64 * 10, 1))
                .or(Some((1000, 1)))
        };
        let rows = run(&s, &vol, &spec, &mut area, &mut |_, _| {}).unwrap();
        // (14, 12) is not a row: the tree is narrower than its leaves.
        let got: Vec<_> = rows.iter().map(|r| (r.alpha_bits, r.tree_bits)).collect();
        assert_eq!(
            got,
            [
                (Some(10), Some(12)),
                (Some(10), Some(16)),
                (Some(14), Some(16))
            ]
        );
        assert_eq!(rows[1].rpc_area, Some((160, 1)));
        assert_eq!(rows[1].cells(), Some(1000 + 1000 + 160));
        assert_eq!(rows[2].label(), "v8 w8 g4 n10 a14 t16");
        // Fewer CLASSIFY bits cost accuracy.
        assert!(rows[0].err_vs_sheared_pct > rows[2].err_vs_sheared_pct);
        // SHADE's widths on a lit scene; refused on an unlit one.
        spec.alpha_bits.clear();
        spec.tree_bits.clear();
        spec.rsqrt_bits = vec![4, 12];
        spec.coef_frac = vec![14];
        let rows = run(&s, &vol, &spec, &mut area, &mut |_, _| {}).unwrap();
        assert_eq!(rows.len(), 2);
        assert!(rows
            .iter()
            .all(|r| r.rpc_area.is_none() && r.coef_frac == Some(14)));
        assert!(rows[0].err_vs_sheared_pct > rows[1].err_vs_sheared_pct);
        s.lighting = None;
        assert!(run(&s, &vol, &spec, &mut area, &mut |_, _| {}).is_err());
        assert_eq!(config_count(&spec, false), 2);
        // A scene's own tree_bits drops the alpha_bits above it.
        spec.rsqrt_bits.clear();
        spec.coef_frac.clear();
        spec.alpha_bits = vec![12, 15];
        s.widths.tree_bits = Some(13);
        let rows = run(&s, &vol, &spec, &mut area, &mut |_, _| {}).unwrap();
        assert_eq!(
            rows.iter().map(|r| r.alpha_bits).collect::<Vec<_>>(),
            [Some(12)]
        );
    }

    #[test]
    fn sweep_small_scene_rows_fronts_and_cheapest() {
        let mut s = Scene::builtin_default();
        s.volume = cube3_core::scene::VolumeSource::Phantom {
            dims: [24, 24, 20],
            bits: 8,
        };
        s.size = [32, 32];
        let vol = s.volume.load().unwrap();
        let spec = SweepSpec {
            voxel_bits: vec![8],
            weight_bits: vec![3, 8],
            guard_bits: vec![0, 4],
            gradients: vec![Method::N6, Method::N10],
            alpha_bits: vec![],
            tree_bits: vec![],
            rsqrt_bits: vec![],
            coef_frac: vec![],
            golden: vec![Model::ShearedF64, Model::VolRen],
            frames: 1,
        };
        let mut calls = 0;
        let mut area = |_: &str, p: &[(&str, i64)]| {
            calls += 1;
            Some((p.iter().map(|x| x.1 as u64).sum::<u64>() * 100, 1))
        };
        let mut done = 0;
        let rows = run(&s, &vol, &spec, &mut area, &mut |d, _| done = d).unwrap();
        assert_eq!(rows.len(), 2 * 2 * 2 + 2);
        assert_eq!(done, rows.len());
        assert!(calls >= 16);
        let f64row = rows.iter().find(|r| r.model == "sheared-f64").unwrap();
        assert_eq!(f64row.err_vs_sheared_pct, 0.0);
        assert!(f64row.pareto_time, "zero error is always on the time front");
        let w3 = rows
            .iter()
            .find(|r| r.weight_bits == Some(3) && r.guard_bits == Some(0))
            .unwrap();
        let w8 = rows
            .iter()
            .find(|r| {
                r.weight_bits == Some(8) && r.guard_bits == Some(4) && r.gradient == w3.gradient
            })
            .unwrap();
        assert!(
            w3.err_vs_sheared_pct > w8.err_vs_sheared_pct,
            "3 weight bits must be worse than 8"
        );
        let c = cheapest(&rows, 1e9).unwrap();
        assert_eq!(c.cells(), rows.iter().filter_map(|r| r.cells()).min());
        assert!(cheapest(&rows, -1.0).is_none());
        let csv = to_csv(&rows);
        assert_eq!(csv.lines().count(), rows.len() + 1);
        assert!(csv.starts_with("model,voxel_bits,weight_bits,guard_bits,gradient,ms_per_frame"));
    }
}
