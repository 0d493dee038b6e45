//! `cube3 experiment interpolation` and `cube3 experiment gradients` (the paper's section 6), `cube3 experiment perspective`.

use crate::*;

/// The §6.1 experiment; returns its rows (the demo prints the headline).
pub(crate) fn cmd_interpolation(
    out: &Path,
    volume: Option<&Path>,
    dims: &[usize],
    size: usize,
    step: f64,
) -> Result<Vec<cube3_sim::experiment::InterpolationRow>, Fail> {
    use cube3_sim::experiment::interpolation_at;
    if !(step.is_finite() && step > 0.0 && step <= 90.0) {
        return Err(Fail(2, format!("--step {step}: allowed (0, 90] degrees")));
    }
    if size == 0 || size > 4096 {
        return Err(Fail(2, format!("--size {size}: allowed 1..=4096")));
    }
    let source = match volume {
        Some(p) => VolumeSource::from_path(p)?,
        None => {
            let d: [usize; 3] = dims
                .try_into()
                .map_err(|_| Fail(2, format!("--dims needs three extents, got {dims:?}")))?;
            VolumeSource::Phantom { dims: d, bits: 8 }
        }
    };
    let vol = source.load()?;
    std::fs::create_dir_all(out).map_err(|e| Fail(2, format!("{}: {e}", out.display())))?;
    let n = (90.0 / step).floor() as usize;
    let angles: Vec<f64> = (0..=n).map(|k| k as f64 * step).collect();
    let pb = progress_bar(angles.len() as u64, "angles");
    let mut rows = Vec::new();
    let mut at45 = None;
    for &a in &angles {
        let (row, imgs) = interpolation_at(&vol, &source, a, [size, size])?;
        if (a - 45.0).abs() < 1e-9 {
            at45 = Some(imgs);
        }
        rows.push(row);
        pb.inc(1);
    }
    pb.finish_and_clear();
    cube3_sim::experiment::write_interpolation(out, &rows, at45.as_ref(), &vol)?;
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8} {:>8} {:>8}",
        "angle",
        "vs volren",
        "vs true3d",
        "rtl:volren",
        "rtl:true3d",
        "rtl:f64",
        "ms rtl",
        "ms f64",
        "ms t3d",
        "ms volr"
    );
    for r in &rows {
        let v = r.values();
        let w = [10, 10, 10, 10, 10, 7, 8, 8, 8, 8];
        let prec = [4, 4, 4, 4, 4, 3, 1, 1, 1, 1];
        let cols: Vec<String> = (0..10)
            .map(|k| format!("{:>w$.p$}", v[k], w = w[k], p = prec[k]))
            .collect();
        println!("{:>6} {}", r.angle, cols.join(" "));
    }
    println!("{}", cube3_sim::experiment::interpolation_headline(&rows));
    println!(
        "wrote {0}/interpolation.csv, interpolation.png{1}",
        out.display(),
        if at45.is_some() {
            ", 45_*.png (images and difference images)"
        } else {
            ""
        }
    );
    Ok(rows)
}

/// The §6.2 experiment; returns its rows (the demo prints the headline).
pub(crate) fn cmd_gradients(
    out: &Path,
    size: usize,
) -> Result<Vec<cube3_sim::experiment::GradientRow>, Fail> {
    if !(8..=512).contains(&size) {
        return Err(Fail(2, format!("--size {size}: allowed 8..=512")));
    }
    use cube3_sim::experiment::gradients_at;
    let dims = [size; 3];
    let vol = cube3_core::volume::builtin::sphere(dims, 8)?;
    let (c, r) = cube3_core::volume::builtin::sphere_geometry(dims);
    let centre = glam::DVec3::from_array(c);
    let threshold = 0.5 * vol.max_value() as f64;
    std::fs::create_dir_all(out).map_err(|e| Fail(2, format!("{}: {e}", out.display())))?;
    let angles: Vec<f64> = (0..=18).map(|k| 5.0 * k as f64).collect();
    let pb = progress_bar(angles.len() as u64, "angles");
    let mut rows = Vec::new();
    let mut maps = Vec::new();
    for &a in &angles {
        let (row, map) = gradients_at(&vol, centre, threshold, a);
        if (30.0..=60.0).contains(&a) {
            maps.push((a, map));
        }
        rows.push(row);
        pb.inc(1);
    }
    pb.finish_and_clear();
    cube3_sim::experiment::write_gradients(out, &rows, &maps, r, size)?;
    println!(
        "{:>6} {:>8} {:>8} {:>8} {:>10} {:>10} {:>8} {:>8} {:>8} {:>8} {:>6}",
        "angle",
        "err6",
        "err26",
        "err10",
        "6 blind",
        "26 blind",
        "rtl 6",
        "rtl 26",
        "rtl 10",
        "points",
        "major"
    );
    for r in &rows {
        let w = [8, 8, 8, 10, 10, 8, 8, 8];
        let cols: Vec<String> = r
            .values()
            .iter()
            .zip(w)
            .map(|(v, w)| format!("{v:>w$.3}"))
            .collect();
        println!(
            "{:>6} {} {:>8} {:>6}",
            r.angle,
            cols.join(" "),
            r.points,
            ["x", "y", "z"][r.major]
        );
    }
    println!("{}", cube3_sim::experiment::gradients_headline(&rows));
    println!("wrote {}/gradients.csv, gradients.png, gradients_maps.png (Figure 14: top 10, bottom 26, 30..60 degrees; bands <8.5, <20, <31.5, above)", out.display());
    Ok(rows)
}

/// The perspective experiment (`docs/perspective.md`).
pub(crate) fn cmd_perspective(
    out: &Path,
    dims: &[usize],
    size: usize,
    sphere: usize,
) -> Result<(), Fail> {
    use cube3_sim::experiment::persp;
    if size == 0 || size > 4096 {
        return Err(Fail(2, format!("--size {size}: allowed 1..=4096")));
    }
    if !(8..=512).contains(&sphere) {
        return Err(Fail(2, format!("--sphere {sphere}: allowed 8..=512")));
    }
    let d: [usize; 3] = dims
        .try_into()
        .map_err(|_| Fail(2, format!("--dims needs three extents, got {dims:?}")))?;
    let source = VolumeSource::Phantom { dims: d, bits: 8 };
    let vol = source.load()?;
    std::fs::create_dir_all(out).map_err(|e| Fail(2, format!("{}: {e}", out.display())))?;
    // Divergence: the paper's 256³ on an axis view.
    let ds = [128.0, 200.0, 250.0, 255.0, 256.0, 300.0, 512.0];
    let rhos = [1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5];
    let zooms = [0.5, 1.0, 1.25, 1.4, 1.6, 2.0, 3.0];
    let grhos = [1.0, 1.5, 2.0, 2.5];
    let pzooms = [1.0, 2.0, 3.0];
    let ks = [1usize, 2, 4];
    let pb = progress_bar(
        (ds.len() + rhos.len() + zooms.len() + grhos.len() + pzooms.len() * ks.len()) as u64,
        "steps",
    );
    let mut div = Vec::new();
    for &dd in &ds {
        div.push((dd, persp::divergence(256, dd)?));
        pb.inc(1);
    }
    let spin = 30.0;
    let mut rows = Vec::new();
    for &rho in &rhos {
        rows.push(persp::perspective_at(
            &vol,
            &source,
            spin,
            rho,
            [size, size],
        )?);
        pb.inc(1);
    }
    // Sampling: the error scene's view at rho = 2.
    let rot = cube3_core::view::tilt_then_spin(70.0, spin);
    let view = cube3_core::view::View::new(rot, vol.dims)?;
    let l2 = cube3_core::perspective::Perspective::eye_distance_for_ratio(&view, 2.0);
    let mut samp = Vec::new();
    for &z in &zooms {
        samp.push(persp::sampling_at(vol.dims, rot, l2, [size, size], z)?);
        pb.inc(1);
    }
    let sd = [sphere; 3];
    let svol = cube3_core::volume::builtin::sphere(sd, 8)?;
    let (c, _) = cube3_core::volume::builtin::sphere_geometry(sd);
    let mut grads = Vec::new();
    for &rho in &grhos {
        grads.push(persp::persp_gradients_at(
            &svol,
            glam::DVec3::from_array(c),
            0.5 * svol.max_value() as f64,
            30.0,
            rho,
        )?);
        pb.inc(1);
    }
    // Sub-pixel passes on a smooth volume (MIP of the 64³ sphere), the
    // same view direction, eye at back/front spacing 2.
    let sd = [64; 3];
    let sview = cube3_core::view::View::new(rot, sd)?;
    let ls = cube3_core::perspective::Perspective::eye_distance_for_ratio(&sview, 2.0);
    let mut prow = Vec::new();
    for &z in &pzooms {
        for &k in &ks {
            prow.push(persp::passes_at(sd, rot, ls, [size, size], z, k)?);
            pb.inc(1);
        }
    }
    pb.finish_and_clear();
    cube3_sim::experiment::write_perspective(out, &div, &rows, &samp, &grads, &prow)?;
    println!("{:>8} {:>8}", "d", "max gap");
    for (dd, g) in &div {
        println!("{dd:>8} {g:>8}");
    }
    println!(
        "{:>5} {:>9} {:>7} {:>10} {:>10} {:>10} {:>10}",
        "rho", "eye dist", "fov", "rtl:f64", "f64:t3d", "f64:volr", "t3d:volr"
    );
    for r in &rows {
        println!(
            "{:>5} {:>9.1} {:>7.2} {:>10.4} {:>10.4} {:>10.4} {:>10.4}",
            r.rho,
            r.eye_distance,
            r.fov_deg,
            r.rtl_vs_sheared_pct,
            r.sheared_vs_true3d_pct,
            r.sheared_vs_volren_pct,
            r.true3d_vs_volren_pct
        );
    }
    println!(
        "{:>5} {:>7} {:>9} {:>9} {:>9} {:>12}",
        "zoom", "fov", "min px", "median px", "max px", "undersampled"
    );
    for r in &samp {
        println!(
            "{:>5} {:>7.2} {:>9.3} {:>9.3} {:>9.3} {:>11.1}%",
            r.zoom,
            r.fov_deg,
            r.spacing_px[0],
            r.spacing_px[1],
            r.spacing_px[2],
            100.0 * r.undersampled
        );
    }
    println!(
        "{:>5} {:>8} {:>8} {:>8} {:>9} {:>9} {:>9} {:>7}",
        "rho", "err6", "err26", "err10", "err6 cor", "err26 cor", "err10 cor", "points"
    );
    for r in &grads {
        println!(
            "{:>5} {:>8.3} {:>8.3} {:>8.3} {:>9.3} {:>9.3} {:>9.3} {:>7}",
            r.rho,
            r.constant_deg[0],
            r.constant_deg[1],
            r.constant_deg[2],
            r.corrected_deg[0],
            r.corrected_deg[1],
            r.corrected_deg[2],
            r.points
        );
    }
    println!(
        "{:>5} {:>7} {:>11} {:>12} {:>8}",
        "zoom", "passes", "spacing px", "rtl:volren", "ms rtl"
    );
    for r in &prow {
        println!(
            "{:>5} {:>7} {:>11.3} {:>12.4} {:>8.1}",
            r.zoom,
            format!("{0}x{0}", r.passes),
            r.spacing_px,
            r.rtl_vs_volren_pct,
            r.ms
        );
    }
    println!("wrote {}/divergence.csv, perspective.csv, perspective.png, sampling.csv, perspective_gradients.csv, passes.csv", out.display());
    Ok(())
}
