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
    let total = sizes.len() * a.thread_counts.len() * 2 * a.models.len() * a.frames;
    let pb = progress_bar(total as u64, "frames");
    let table =
        cube3_sim::bench::size_table(sizes, &a.thread_counts, &a.models, a.frames, || pb.inc(1))?;
    let rows: Vec<_> = table
        .iter()
        .map(|r| {
            (
                r.n,
                r.threads,
                r.dynamic,
                r.row.name.clone(),
                r.row.ms,
                r.row.samples_per_s,
            )
        })
        .collect();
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
    let pool = thread_pool(a.threads)?;
    let static_vol = if a.dynamic {
        None
    } else {
        Some(scene.volume.load()?)
    };
    let first = match &static_vol {
        Some(v) => v.clone(),
        None => scene.volume_at(0)?,
    };
    check_frame_memory(&scene, &first, 1)?;
    let dims = first.dims;
    let runs = cube3_sim::bench::runs(&scene, &a.models, dims)?;
    if runs.iter().any(|r| r.model == Model::Rtl) {
        warn_precision(&scene, &first)?;
    }
    drop(first);
    let pb = progress_bar((a.frames * runs.len()) as u64, "frames");
    let prepare = !a.no_prepare;
    let results =
        cube3_sim::bench::run(&runs, a.frames, static_vol.as_ref(), prepare, &pool, || {
            pb.inc(1)
        })?;
    pb.finish_and_clear();
    let rows: Vec<BenchRow> = results
        .iter()
        .map(|r| {
            (
                r.name.clone(),
                r.ms,
                r.samples_per_s,
                r.arrival_ms,
                r.stages.clone(),
            )
        })
        .collect();
    if a.json {
        let models: Vec<serde_json::Value> = rows
            .iter()
            .map(|(m, ms, sps, arr, st)| {
                let row = results.iter().find(|r| &r.name == m);
                let spread = row.map(|r| [r.ms_min, r.ms_max]);
                let frames = row.map(|r| r.frames_ms.clone());
                let mut v = serde_json::json!({"model": m, "ms_per_frame": ms, "ms_min_max": spread, "frames_ms": frames, "samples_per_s": sps});
                if a.dynamic {
                    v["arrival_ms"] = serde_json::json!(arr);
                }
                if let Some(p) = row.and_then(|r| r.prep_ms) {
                    v["prep_ms"] = serde_json::json!(p);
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
            "{} {:?} volume{}, {}x{} image, {} threads, median of {} frames (models interleaved frame by frame)",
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
            "{:<12} {:>12} {:>16} {:>16} {:>12} {:>10}",
            "model", "ms/frame", "spread ms", "Msamples/s", "arrival ms", "prep ms"
        );
        for (r, (m, ms, sps, arr, _)) in results.iter().zip(&rows) {
            let arr = if a.dynamic {
                format!("{arr:.1}")
            } else {
                "-".into()
            };
            let prep = r.prep_ms.map_or("-".into(), |p| format!("{p:.1}"));
            let spread = format!("{:.1}-{:.1}", r.ms_min, r.ms_max);
            println!(
                "{m:<12} {ms:>12.1} {spread:>16} {:>16.1} {arr:>12} {prep:>10}",
                sps / 1e6
            );
        }
        if results.iter().any(|r| r.prep_ms.is_some()) {
            println!(
                "prep ms: the static volume's transposed copy and beam maxima, made once before the frames (not in ms/frame; --no-prepare: every frame makes its own)"
            );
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
