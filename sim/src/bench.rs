//! `cube3 bench`'s measurement loops. Models are timed side by side in one
//! run: frame `t` of every model, then frame `t + 1` of every model, so a
//! minute of machine noise falls on all of them alike; each row reports the
//! median and the spread (fastest and slowest frame). Dynamic runs load
//! one new volume per frame, shared by the models of that frame, and time
//! its arrival apart (excluded from the frame time).

use crate::{render_with, Model, Prepared, RenderOptions, SimError};
use cube3_core::perspective::Perspective;
use cube3_core::scene::{Projection, Scene, VolumeSource};
use cube3_core::volume::Volume;
use std::collections::BTreeMap;

/// One timed configuration: a row name, the model, the scene it renders.
#[derive(Debug, Clone)]
pub struct BenchRun {
    /// Row name (`rtl`, `rtl-mip`, `volren`, …).
    pub name: String,
    /// The model.
    pub model: Model,
    /// The scene.
    pub scene: Scene,
}

/// The runs of `models` on `scene` (of a volume of `dims`): a model name,
/// `rtl-mip` (the rtl model on the scene as a MIP, unlit, without gradient
/// opacity), or `rtl-persp` (the rtl model on the scene in perspective,
/// the eye where adjacent rays of the main base plane are twice as far
/// apart at the back of the volume as at the front:
/// [`Perspective::eye_distance_for_ratio`] of 2).
pub fn runs(scene: &Scene, models: &[String], dims: [usize; 3]) -> Result<Vec<BenchRun>, SimError> {
    models
        .iter()
        .map(|m| {
            if m == "rtl-persp" {
                let mut s = scene.clone();
                let view = cube3_core::view::View::new(s.rotate, dims)?;
                s.eye_distance = Some(Perspective::eye_distance_for_ratio(&view, 2.0));
                Ok(BenchRun {
                    name: m.clone(),
                    model: Model::Rtl,
                    scene: s,
                })
            } else if m == "rtl-mip" {
                let mut s = scene.clone();
                s.projection = Projection::Mip;
                s.lighting = None;
                s.gradient_opacity = None;
                Ok(BenchRun {
                    name: m.clone(),
                    model: Model::Rtl,
                    scene: s,
                })
            } else {
                Ok(BenchRun {
                    name: m.clone(),
                    model: Model::parse(m)?,
                    scene: scene.clone(),
                })
            }
        })
        .collect()
}

/// One row of results.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// Row name.
    pub name: String,
    /// Median ms per frame.
    pub ms: f64,
    /// Fastest frame, ms.
    pub ms_min: f64,
    /// Slowest frame, ms.
    pub ms_max: f64,
    /// Every frame, ms, in the order they ran.
    pub frames_ms: Vec<f64>,
    /// Ray samples per second at the median.
    pub samples_per_s: f64,
    /// Median arrival of a new volume, ms (dynamic runs; 0 otherwise).
    pub arrival_ms: f64,
    /// The static volume's [`Prepared`] structures, made once before the
    /// frames (rtl rows with `prepare`), ms; `None` when the row's frames
    /// make everything themselves.
    pub prep_ms: Option<f64>,
    /// Median ms per stage (rtl).
    pub stages: BTreeMap<String, f64>,
}

/// The median of `v` (the mean of the middle two for an even count).
///
/// # Panics
/// When `v` is empty.
pub fn median(v: &mut [f64]) -> f64 {
    assert!(!v.is_empty(), "median of no values");
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Time `frames` frames of every run, interleaved, in `pool`. With
/// `static_vol`, every frame renders it (with `prepare`, the rtl frames,
/// parallel or perspective, read its [`Prepared`] structures, made once
/// and timed apart: `BenchRow::prep_ms`); without, frame `t` renders
/// `runs[0].scene.volume_at(t mod frames)` (a time series: the runs share
/// the scene's volume; every frame makes what it needs). `tick` is called
/// after each frame.
pub fn run(
    runs: &[BenchRun],
    frames: usize,
    static_vol: Option<&Volume>,
    prepare: bool,
    pool: &rayon::ThreadPool,
    mut tick: impl FnMut(),
) -> Result<Vec<BenchRow>, SimError> {
    if frames == 0 || runs.is_empty() {
        return Err(SimError::Other(
            "a benchmark needs at least one frame and one model".into(),
        ));
    }
    let n = runs.len();
    let mut times = vec![Vec::with_capacity(frames); n];
    let mut stages: Vec<BTreeMap<String, Vec<f64>>> = vec![BTreeMap::new(); n];
    let mut samples = vec![0u64; n];
    let mut arrivals = Vec::new();
    let reads_prep = |r: &BenchRun| r.model == Model::Rtl;
    let mut prep_ms = None;
    let prep = match static_vol {
        Some(v) if prepare && runs.iter().any(reads_prep) => {
            let t0 = std::time::Instant::now();
            let isa = RenderOptions::default().frame.isa;
            let p = pool.install(|| Prepared::new(v, isa));
            prep_ms = Some(t0.elapsed().as_secs_f64() * 1e3);
            Some(p)
        }
        _ => None,
    };
    for t in 0..frames {
        let owned;
        let vol = match static_vol {
            Some(v) => v,
            None => {
                let sc = &runs[0].scene;
                let t0 = std::time::Instant::now();
                owned = sc.volume_at(t % sc.frames.unwrap_or(1).max(1))?;
                arrivals.push(t0.elapsed().as_secs_f64());
                &owned
            }
        };
        for (k, r) in runs.iter().enumerate() {
            let p = prep.as_ref().filter(|_| reads_prep(r));
            let opts = RenderOptions::default();
            let out = pool.install(|| render_with(&r.scene, vol, r.model, &opts, p))?;
            times[k].push(out.report.seconds);
            for (s, ms) in &out.report.stages_ms {
                stages[k].entry(s.clone()).or_default().push(*ms);
            }
            samples[k] = out.report.samples;
            tick();
        }
    }
    let arrival_ms = if arrivals.is_empty() {
        0.0
    } else {
        median(&mut arrivals) * 1e3
    };
    Ok(runs
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let t = &mut times[k];
            let frames_ms = t.iter().map(|x| x * 1e3).collect();
            let med = median(t);
            BenchRow {
                name: r.name.clone(),
                ms: med * 1e3,
                ms_min: t[0] * 1e3,
                ms_max: t[t.len() - 1] * 1e3,
                frames_ms,
                samples_per_s: samples[k] as f64 / med,
                arrival_ms,
                prep_ms: prep_ms.filter(|_| reads_prep(r)),
                stages: std::mem::take(&mut stages[k])
                    .into_iter()
                    .map(|(s, mut v)| (s, median(&mut v)))
                    .collect(),
            }
        })
        .collect())
}

/// One row of the size table (`cube3 bench --sizes`).
#[derive(Debug, Clone, PartialEq)]
pub struct SizeRow {
    /// Extent `n` of the `n³` phantom.
    pub n: usize,
    /// Worker threads.
    pub threads: usize,
    /// A new volume every frame.
    pub dynamic: bool,
    /// The timings.
    pub row: BenchRow,
}

/// The size table: the built-in scene on an `n³` phantom for every `n` of
/// `sizes`, every thread count, static and dynamic, every model (models
/// interleaved frame by frame); `tick` after each frame.
pub fn size_table(
    sizes: &[usize],
    thread_counts: &[usize],
    models: &[String],
    frames: usize,
    mut tick: impl FnMut(),
) -> Result<Vec<SizeRow>, SimError> {
    if let Some(n) = sizes.iter().find(|n| !(8..=1024).contains(*n)) {
        return Err(SimError::Other(format!("size {n}: allowed 8..=1024")));
    }
    if let Some(t) = thread_counts.iter().find(|t| !(1..=256).contains(*t)) {
        return Err(SimError::Other(format!(
            "thread count {t}: allowed 1..=256"
        )));
    }
    let mut out = Vec::new();
    for &n in sizes {
        let mut scene = Scene::builtin_default();
        scene.volume = VolumeSource::Phantom {
            dims: [n; 3],
            bits: 8,
        };
        let static_vol = scene.volume.load()?;
        for &t in thread_counts {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| SimError::Other(format!("thread pool: {e}")))?;
            for dynamic in [false, true] {
                let mut sc = scene.clone();
                if dynamic {
                    sc.frames = Some(frames);
                }
                let rs = runs(&sc, models, static_vol.dims)?;
                let vol = (!dynamic).then_some(&static_vol);
                for row in run(&rs, frames, vol, false, &pool, &mut tick)? {
                    out.push(SizeRow {
                        n,
                        threads: t,
                        dynamic,
                        row,
                    });
                }
            }
        }
    }
    Ok(out)
}
