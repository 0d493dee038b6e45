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
    let mut csv = String::from("angle,vs_volren_pct,vs_true3d_pct,rtl_vs_volren_pct,rtl_vs_true3d_pct,rtl_vs_sheared_pct,offset,ms_rtl,ms_sheared_f64,ms_true3d,ms_volren\n");
    for r in &rows {
        let v = r.values();
        let prec = [5, 5, 5, 5, 5, 4, 1, 1, 1, 1];
        let cols: Vec<String> = v
            .iter()
            .zip(prec)
            .map(|(x, p)| format!("{x:.p$}"))
            .collect();
        csv += &format!("{},{}\n", r.angle, cols.join(","));
    }
    cube3_core::write_atomic(&out.join("interpolation.csv"), csv.as_bytes())?;
    type Get = fn(&cube3_sim::experiment::InterpolationRow) -> f64;
    let curves: [(&str, Get); 4] = [
        ("Sheared3D-f64 vs VolRen", |r| r.vs_volren_pct),
        ("Sheared3D-f64 vs True3D", |r| r.vs_true3d_pct),
        ("rtl vs VolRen", |r| r.rtl_vs_volren_pct),
        ("rtl vs True3D", |r| r.rtl_vs_true3d_pct),
    ];
    let series: Vec<cube3_sim::plot::Series> = curves
        .iter()
        .map(|(n, f)| {
            (
                n.to_string(),
                rows.iter().map(|r| (r.angle, f(r))).collect(),
            )
        })
        .collect();
    cube3_sim::plot::line_chart(
        &out.join("interpolation.png"),
        &format!(
            "Sheared interpolation error, {:?} {}-bit, 70 deg + angle",
            vol.dims, vol.bits
        ),
        "rotation about the vertical axis (degrees)",
        "relative Euclidean RGB error (%)",
        &series,
    )
    .map_err(|e| Fail(2, format!("plot: {e}")))?;
    if let Some(imgs) = &at45 {
        for (m, img) in Model::ALL.iter().zip(imgs) {
            img.save_png(&out.join(format!("45_{}.png", m.name())))?;
        }
        for (a, b) in [(1usize, 3usize), (1, 2), (0, 3), (0, 1)] {
            let (d, _) = cube3_core::image::difference_image(&imgs[a], &imgs[b])?;
            d.save_png(&out.join(format!(
                "45_diff_{}_vs_{}.png",
                Model::ALL[a].name(),
                Model::ALL[b].name()
            )))?;
        }
    }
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
    use cube3_sim::experiment::{band, gradients_at};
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
    let mut csv = String::from(
        "angle,err6_deg,err26_deg,err10_deg,err6_naive_deg,err26_naive_deg,rtl_err6_deg,rtl_err26_deg,rtl_err10_deg,points,major_axis\n",
    );
    for r in &rows {
        let cols: Vec<String> = r.values().iter().map(|v| format!("{v:.4}")).collect();
        csv += &format!(
            "{},{},{},{}\n",
            r.angle,
            cols.join(","),
            r.points,
            ["x", "y", "z"][r.major]
        );
    }
    cube3_core::write_atomic(&out.join("gradients.csv"), csv.as_bytes())?;
    let mut series: Vec<cube3_sim::plot::Series> = [
        (0, "6-neighbourhood"),
        (1, "26-neighbourhood"),
        (2, "10-neighbourhood"),
    ]
    .iter()
    .map(|&(k, n)| {
        (
            n.to_string(),
            rows.iter().map(|r| (r.angle, r.err_deg[k])).collect(),
        )
    })
    .collect();
    for (k, n) in [(0, "6, slant-blind"), (1, "26, slant-blind")] {
        series.push((
            n.to_string(),
            rows.iter().map(|r| (r.angle, r.naive_deg[k])).collect(),
        ));
    }
    cube3_sim::plot::line_chart(
        &out.join("gradients.png"),
        &format!("ABC gradients vs analytic normal, sphere r={r:.0} in {size}^3"),
        "rotation about the vertical axis (degrees)",
        "mean angular error (degrees)",
        &series,
    )
    .map_err(|e| Fail(2, format!("plot: {e}")))?;
    // Figure 14: rows 10 (top) and 26 (bottom), columns 30..60.
    let cw = maps.iter().map(|m| m.1.size[0]).max().unwrap_or(1);
    let ch = maps.iter().map(|m| m.1.size[1]).max().unwrap_or(1);
    let mut img = cube3_core::image::Rgb::new(cw * maps.len(), ch * 2);
    let grey = [0.25, 0.5, 0.75, 1.0];
    for (col, (_, m)) in maps.iter().enumerate() {
        for (row, k) in [(0usize, 2usize), (1, 1)] {
            for y in 0..m.size[1] {
                for x in 0..m.size[0] {
                    let e = m.err[x + m.size[0] * y][k];
                    if e.is_finite() {
                        img.data[(col * cw + x) + img.width * (row * ch + y)] = [grey[band(e)]; 3];
                    }
                }
            }
        }
    }
    img.save_png(&out.join("gradients_maps.png"))?;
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
