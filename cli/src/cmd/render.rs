//! `cube3 render` (one frame, or a time series into PNGs and an animated PNG) and `cube3 diff`.

use crate::*;

pub(crate) fn cmd_render(a: RenderArgs) -> Result<(), Fail> {
    let mut scene = load_scene(&a.scene)?;
    if let Some(v) = &a.volume {
        scene.volume = VolumeSource::from_path(v)?;
        // A 4D NIfTI file is a time series of its dim[4] volumes.
        if let VolumeSource::Nifti { path } = &scene.volume {
            let t = cube3_core::volume::nifti_frames(path)?;
            if t > 1 {
                scene.frames = Some(t);
                scene.first = 0;
            }
        }
    }
    if let Some(r) = &a.rotate {
        if r.len() != 3 {
            return Err(Fail(
                2,
                format!("--rotate takes X,Y,Z (3 angles), got {} values", r.len()),
            ));
        }
        for (k, x) in r.iter().enumerate() {
            if !x.is_finite() {
                return Err(Fail(2, format!("--rotate: angle {k} = {x} is not finite")));
            }
        }
        scene.rotate = [r[0], r[1], r[2]];
    }
    if let Some(l) = a.eye_distance {
        if l.is_nan() || l <= 0.0 {
            return Err(Fail(
                2,
                format!("--eye-distance = {l} is not a distance: allowed a positive number of voxels, or inf"),
            ));
        }
        scene.eye_distance = l.is_finite().then_some(l);
    }
    if let Some(k) = a.passes {
        if !(1..=4).contains(&k) {
            return Err(Fail(2, format!("--passes {k}: allowed 1..=4")));
        }
        scene.passes = k;
    }
    if scene.passes > 1 && scene.eye_distance.is_none() {
        return Err(Fail(
            2,
            "--passes is for perspective views: give --eye-distance or [view] eye_distance".into(),
        ));
    }
    let model = Model::parse(&a.model)?;
    let pool = thread_pool(a.threads)?;
    if let Some(n) = scene.frames {
        return render_series(&scene, n, model, &pool, &a);
    }
    let vol = scene.volume.load()?;
    check_frame_memory(&scene, &vol, 1)?;
    if model == Model::Rtl {
        warn_precision(&scene, &vol)?;
    }
    let r = pool.install(|| {
        cube3_sim::render(&scene, &vol, model, &RenderOptions::with_skip(!a.no_skip))
    })?;
    let json = serde_json::to_string_pretty(&r.report).map_err(|e| Fail(2, e.to_string()))? + "\n";
    r.image.save_png(&a.out)?;
    if let Some(p) = &a.report {
        cube3_core::write_atomic(p, json.as_bytes())?;
    }
    println!(
        "{} {}x{}: {} samples in {:.1} ms -> {}",
        r.report.model,
        r.report.image[0],
        r.report.image[1],
        r.report.samples,
        r.report.seconds * 1e3,
        a.out.display()
    );
    println!("  {:<10} {:>14}", "unit", "ops");
    for (k, v) in &r.report.units {
        println!("  {k:<10} {:>14}", v.ops);
    }
    Ok(())
}

/// A dynamic scene: every time step is a new volume (built or read anew,
/// its arrival timed apart), rendered from raw voxels; one PNG per step
/// (`OUT_0000.png`, …) and an animated PNG at `OUT`.
pub(crate) fn render_series(
    scene: &Scene,
    n: usize,
    model: Model,
    pool: &rayon::ThreadPool,
    a: &RenderArgs,
) -> Result<(), Fail> {
    let stem = a.out.with_extension("");
    let pb = progress_bar(n as u64, "time steps");
    let (mut images, mut steps) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut last = None;
    for t in 0..n {
        let t0 = std::time::Instant::now();
        let vol = scene.volume_at(t)?;
        check_frame_memory(scene, &vol, 1)?;
        let arrival = t0.elapsed().as_secs_f64();
        if t == 0 && model == Model::Rtl {
            pb.suspend(|| warn_precision(scene, &vol))?;
        }
        let r = pool.install(|| {
            cube3_sim::render(scene, &vol, model, &RenderOptions::with_skip(!a.no_skip))
        })?;
        let path = PathBuf::from(format!("{}_{t:04}.png", stem.display()));
        r.image.save_png(&path)?;
        steps.push(serde_json::json!({"t": t, "seconds": r.report.seconds, "arrival_seconds": arrival, "samples": r.report.samples, "image": path.display().to_string()}));
        images.push(r.image.clone());
        last = Some(r);
        pb.inc(1);
    }
    pb.finish_and_clear();
    cube3_core::image::save_apng(&a.out, &images, 100)?;
    let last = last.expect("n >= 1");
    let mut secs: Vec<f64> = steps.iter().filter_map(|s| s["seconds"].as_f64()).collect();
    let med = cube3_sim::bench::median(&mut secs);
    if let Some(p) = &a.report {
        let mut rep = serde_json::to_value(&last.report).map_err(|e| Fail(2, e.to_string()))?;
        rep["seconds"] = serde_json::json!(med);
        rep["frames"] = serde_json::json!(steps);
        let json = serde_json::to_string_pretty(&rep).map_err(|e| Fail(2, e.to_string()))? + "\n";
        cube3_core::write_atomic(p, json.as_bytes())?;
    }
    println!(
        "{} {}x{}: {n} time steps, median {:.1} ms per frame (volume arrival excluded) -> {} (animated) and {}_0000.png ...",
        last.report.model,
        last.report.image[0],
        last.report.image[1],
        med * 1e3,
        a.out.display(),
        stem.display()
    );
    println!(
        "{:>6} {:>12} {:>12} {:>12}",
        "step", "arrival ms", "frame ms", "samples"
    );
    for st in &steps {
        println!(
            "{:>6} {:>12.1} {:>12.1} {:>12}",
            st["t"].as_u64().unwrap_or(0),
            st["arrival_seconds"].as_f64().unwrap_or(0.0) * 1e3,
            st["seconds"].as_f64().unwrap_or(0.0) * 1e3,
            st["samples"].as_u64().unwrap_or(0)
        );
    }
    Ok(())
}

pub(crate) fn cmd_diff(a: DiffArgs) -> Result<(), Fail> {
    let ia = cube3_core::image::Rgb::load_png(&a.a)?;
    let ib = cube3_core::image::Rgb::load_png(&a.b)?;
    let m = cube3_core::image::error_measure(&ia, &ib)?;
    println!(
        "relative Euclidean RGB error: {:.4} % of the largest distance (mean |A-B| / sqrt(3))",
        m.pct_of_max
    );
    println!(
        "alternative normalisation:    {:.4} % of the reference's mean RGB length",
        m.pct_of_reference
    );
    println!(
        "largest pixel distance:       {:.4} (of sqrt(3) = 1.7321)",
        m.max_distance
    );
    if let Some(out) = &a.out {
        let (img, scale) = cube3_core::image::difference_image(&ia, &ib)?;
        img.save_png(out)?;
        println!(
            "difference image (white = distance {:.4}) -> {}",
            1.0 / scale,
            out.display()
        );
    }
    Ok(())
}
