//! `cube3 bench`: frames per model side by side, the stage breakdown, the size table.

use crate::*;

/// `cube3 bench --sizes …`: every model, static and dynamic, per extent and
/// thread count, in one table (docs/performance.md).
pub(crate) fn cmd_bench_table(a: &BenchArgs, sizes: &[usize]) -> Result<(), Fail> {
    if a.scene.is_some() {
        return Err(Fail(
            2,
            "--sizes uses the built-in scene; drop --scene".into(),
        ));
    }
    if a.frames == 0 {
        return Err(Fail(2, "--frames must be at least 1".into()));
    }
    let mut rows = Vec::new();
    let total = sizes.len() * a.thread_counts.len() * 2 * a.models.len() * a.frames;
    let pb = progress_bar(total as u64, "frames");
    for &n in sizes {
        if !(8..=1024).contains(&n) {
            return Err(Fail(2, format!("--sizes {n}: allowed 8..=1024")));
        }
        let mut scene = Scene::builtin_default();
        scene.volume = VolumeSource::Phantom {
            dims: [n; 3],
            bits: 8,
        };
        let static_vol = scene.volume.load()?;
        for &t in &a.thread_counts {
            let pool = thread_pool(Some(t))?;
            for dynamic in [false, true] {
                for m in &a.models {
                    let mut sc = scene.clone();
                    let model = if m == "rtl-mip" {
                        sc.projection = cube3_core::scene::Projection::Mip;
                        sc.lighting = None;
                        Model::Rtl
                    } else {
                        Model::parse(m)?
                    };
                    if dynamic {
                        sc.frames = Some(a.frames);
                    }
                    let (mut times, mut samples) = (Vec::new(), 0u64);
                    for f in 0..a.frames {
                        let owned;
                        let vol = if dynamic {
                            owned = sc.volume_at(f)?;
                            &owned
                        } else {
                            &static_vol
                        };
                        let r = pool.install(|| {
                            cube3_sim::render(&sc, vol, model, &RenderOptions::default())
                        })?;
                        times.push(r.report.seconds);
                        samples = r.report.samples;
                        pb.inc(1);
                    }
                    let med = median(&mut times);
                    rows.push((n, t, dynamic, m.clone(), med * 1e3, samples as f64 / med));
                }
            }
        }
    }
    pb.finish_and_clear();
    if a.json {
        let v: Vec<serde_json::Value> = rows
            .iter()
            .map(|(n, t, d, m, ms, sps)| serde_json::json!({"size": n, "threads": t, "dynamic": d, "model": m, "ms_per_frame": ms, "samples_per_s": sps}))
            .collect();
        println!("{}", serde_json::json!({"frames": a.frames, "rows": v}));
        return Ok(());
    }
    println!(
        "built-in scene (phantom n^3, lit, 256x256), median of {} frames; dynamic: a new volume every frame, arrival excluded",
        a.frames
    );
    println!(
        "{:>6} {:>8} {:<12} {:>12} {:>12} {:>14} {:>14}",
        "n", "threads", "model", "static ms", "dynamic ms", "static Ms/s", "ns / voxel"
    );
    for (n, t, d, m, ms, sps) in rows.iter().filter(|r| !r.2) {
        let dy = rows
            .iter()
            .find(|r| r.0 == *n && r.1 == *t && r.2 && r.3 == *m)
            .map(|r| r.4)
            .unwrap_or(f64::NAN);
        let _ = d;
        println!(
            "{:>6} {:>8} {:<12} {:>12.1} {:>12.1} {:>14.1} {:>14.2}",
            n,
            t,
            m,
            ms,
            dy,
            sps / 1e6,
            ms * 1e6 / (*n as f64).powi(3)
        );
    }
    Ok(())
}

pub(crate) fn cmd_bench(a: BenchArgs) -> Result<(), Fail> {
    if let Some(sizes) = a.sizes.clone() {
        return cmd_bench_table(&a, &sizes);
    }
    let mut scene = match &a.scene {
        Some(p) => Scene::load(p)?,
        None => {
            let mut s = Scene::builtin_default();
            s.volume = VolumeSource::Phantom {
                dims: [256, 256, 256],
                bits: 8,
            };
            s
        }
    };
    if a.frames == 0 {
        return Err(Fail(2, "--frames must be at least 1".into()));
    }
    if a.dynamic && scene.frames.is_none() {
        scene.frames = Some(a.frames);
    }
    // (row name, model, scene)
    let mut runs: Vec<(String, Model, Scene)> = Vec::new();
    for m in &a.models {
        if m == "rtl-mip" {
            let mut s = scene.clone();
            s.projection = cube3_core::scene::Projection::Mip;
            s.lighting = None;
            s.gradient_opacity = None;
            runs.push((m.clone(), Model::Rtl, s));
        } else {
            runs.push((m.clone(), Model::parse(m)?, scene.clone()));
        }
    }
    let pool = thread_pool(a.threads)?;
    let static_vol = if a.dynamic {
        None
    } else {
        Some(scene.volume.load()?)
    };
    let dims = match &static_vol {
        Some(v) => v.dims,
        None => scene.volume_at(0)?.dims,
    };
    let mut rows = Vec::new();
    for (name, m, sc) in &runs {
        let pb = progress_bar(a.frames as u64, name);
        let (mut times, mut arrivals) = (Vec::new(), Vec::new());
        let mut stages: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        let mut samples = 0;
        for t in 0..a.frames {
            let owned;
            let vol = match &static_vol {
                Some(v) => v,
                None => {
                    let t0 = std::time::Instant::now();
                    owned = sc.volume_at(t % sc.frames.unwrap_or(1).max(1))?;
                    arrivals.push(t0.elapsed().as_secs_f64());
                    &owned
                }
            };
            let r = pool.install(|| cube3_sim::render(sc, vol, *m, &RenderOptions::default()))?;
            times.push(r.report.seconds);
            for (k, ms) in &r.report.stages_ms {
                stages.entry(k.clone()).or_default().push(*ms);
            }
            samples = r.report.samples;
            pb.inc(1);
        }
        pb.finish_and_clear();
        let t = median(&mut times);
        let arr = if arrivals.is_empty() {
            0.0
        } else {
            median(&mut arrivals)
        };
        let stages: BTreeMap<String, f64> = stages
            .into_iter()
            .map(|(k, mut v)| (k, median(&mut v)))
            .collect();
        rows.push((name.clone(), t * 1e3, samples as f64 / t, arr * 1e3, stages));
    }
    if a.json {
        let models: Vec<serde_json::Value> = rows
            .iter()
            .map(|(m, ms, sps, arr, st)| {
                let mut v =
                    serde_json::json!({"model": m, "ms_per_frame": ms, "samples_per_s": sps});
                if a.dynamic {
                    v["arrival_ms"] = serde_json::json!(arr);
                }
                if a.stages && !st.is_empty() {
                    v["stages_ms"] = serde_json::json!(st);
                }
                v
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({ "threads": pool.current_num_threads(), "frames": a.frames, "dynamic": a.dynamic, "dims": dims, "models": models })
        );
    } else {
        println!(
            "{} {:?} volume{}, {}x{} image, {} threads, median of {} frames",
            scene.origin,
            dims,
            if a.dynamic {
                ", a new volume every frame (arrival excluded)"
            } else {
                ""
            },
            scene.size[0],
            scene.size[1],
            pool.current_num_threads(),
            a.frames
        );
        println!(
            "{:<12} {:>12} {:>16} {:>12}",
            "model", "ms/frame", "Msamples/s", "arrival ms"
        );
        for (m, ms, sps, arr, _) in &rows {
            let arr = if a.dynamic {
                format!("{arr:.1}")
            } else {
                "-".into()
            };
            println!("{m:<12} {ms:>12.1} {:>16.1} {arr:>12}", sps / 1e6);
        }
        if a.stages {
            print_stages(&rows);
        }
    }
    Ok(())
}

/// A `cube3 bench` row: model, ms per frame, samples per second, arrival
/// ms, stage ms (rtl).
pub(crate) type BenchRow = (String, f64, f64, f64, BTreeMap<String, f64>);

/// The rtl rows' stage table of `cube3 bench --stages`.
pub(crate) fn print_stages(rows: &[BenchRow]) {
    // Wall-clock stages, then the row work summed over threads.
    const WALL: [&str; 5] = ["transpose", "beams", "rows", "finish", "warp"];
    const THREADS: [&str; 4] = ["fetch", "maxima", "trilin", "project"];
    println!();
    println!("where the rtl frame's time goes (median ms per frame)");
    print!("{:<12}", "model");
    for k in WALL {
        print!(" {k:>10}");
    }
    print!("  |");
    for k in THREADS {
        print!(" {k:>10}");
    }
    println!();
    for (m, _, _, _, st) in rows.iter().filter(|r| !r.4.is_empty()) {
        print!("{m:<12}");
        for k in WALL {
            print!(" {:>10.1}", st.get(k).copied().unwrap_or(0.0));
        }
        print!("  |");
        for k in THREADS {
            print!(" {:>10.1}", st.get(k).copied().unwrap_or(0.0));
        }
        println!();
    }
    println!("(left: wall-clock; right: thread time within `rows`, summed over worker threads)");
}
