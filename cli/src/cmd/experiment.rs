//! `cube3 experiment interpolation` and `cube3 experiment gradients` (the paper's section 6).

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
