//! The experiments' files: CSV tables, PNG curves, the images and
//! difference images at 45° (§6.1), the error maps of Figure 14 (§6.2).
//! The `cube3 experiment` commands print the tables and call these.

use super::*;
use crate::SimError;
use std::path::Path;

/// Write `interpolation.csv`, `interpolation.png` and, with the four
/// models' images at 45° (`at45`, in [`crate::Model::ALL`]'s order),
/// `45_<model>.png` and four difference images into `out`.
pub fn write_interpolation(
    out: &Path,
    rows: &[InterpolationRow],
    at45: Option<&Images>,
    vol: &Volume,
) -> Result<(), SimError> {
    use crate::Model;
    let mut csv = String::from("angle,vs_volren_pct,vs_true3d_pct,rtl_vs_volren_pct,rtl_vs_true3d_pct,rtl_vs_sheared_pct,offset,ms_rtl,ms_sheared_f64,ms_true3d,ms_volren\n");
    for r in rows {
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
    type Get = fn(&InterpolationRow) -> f64;
    let curves: [(&str, Get); 4] = [
        ("Sheared3D-f64 vs VolRen", |r| r.vs_volren_pct),
        ("Sheared3D-f64 vs True3D", |r| r.vs_true3d_pct),
        ("rtl vs VolRen", |r| r.rtl_vs_volren_pct),
        ("rtl vs True3D", |r| r.rtl_vs_true3d_pct),
    ];
    let series: Vec<crate::plot::Series> = curves
        .iter()
        .map(|(n, f)| {
            (
                n.to_string(),
                rows.iter().map(|r| (r.angle, f(r))).collect(),
            )
        })
        .collect();
    crate::plot::line_chart(
        &out.join("interpolation.png"),
        &format!(
            "Sheared interpolation error, {:?} {}-bit, 70 deg + angle",
            vol.dims, vol.bits
        ),
        "rotation about the vertical axis (degrees)",
        "relative Euclidean RGB error (%)",
        &series,
    )
    .map_err(|e| SimError::Other(format!("plot: {e}")))?;
    if let Some(imgs) = at45 {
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
    Ok(())
}

/// Write `gradients.csv`, `gradients.png` and `gradients_maps.png`
/// (Figure 14: the 10-neighbourhood's bands on top, the 26's below, one
/// column per angle of `maps`) into `out`; `r` is the sphere's radius in a
/// `size`³ volume.
pub fn write_gradients(
    out: &Path,
    rows: &[GradientRow],
    maps: &[(f64, ErrorMap)],
    r: f64,
    size: usize,
) -> Result<(), SimError> {
    let mut csv = String::from(
        "angle,err6_deg,err26_deg,err10_deg,err6_naive_deg,err26_naive_deg,rtl_err6_deg,rtl_err26_deg,rtl_err10_deg,points,major_axis\n",
    );
    for r in rows {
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
    let mut series: Vec<crate::plot::Series> = [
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
    crate::plot::line_chart(
        &out.join("gradients.png"),
        &format!("ABC gradients vs analytic normal, sphere r={r:.0} in {size}^3"),
        "rotation about the vertical axis (degrees)",
        "mean angular error (degrees)",
        &series,
    )
    .map_err(|e| SimError::Other(format!("plot: {e}")))?;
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
    Ok(())
}

/// Write the perspective experiment's files into `out`: `divergence.csv`
/// (`d, max_gap`), `perspective.csv` and `perspective.png` (errors against
/// `rho`), `sampling.csv` (ray spacing in the image against zoom) and
/// `perspective_gradients.csv` (angular errors against `rho`) and
/// `passes.csv` (sub-pixel passes against zoom).
pub fn write_perspective(
    out: &Path,
    divergence: &[(f64, i64)],
    rows: &[persp::PerspRow],
    sampling: &[persp::SamplingRow],
    gradients: &[persp::PerspGradientRow],
    passes: &[persp::PassRow],
) -> Result<(), SimError> {
    let mut csv = String::from("zoom,passes,spacing_px_median,rtl_vs_volren_pct,ms_rtl\n");
    for r in passes {
        csv += &format!(
            "{},{},{:.4},{:.5},{:.1}\n",
            r.zoom, r.passes, r.spacing_px, r.rtl_vs_volren_pct, r.ms
        );
    }
    cube3_core::write_atomic(&out.join("passes.csv"), csv.as_bytes())?;
    let mut csv = String::from("d,max_gap\n");
    for (d, g) in divergence {
        csv += &format!("{d},{g}\n");
    }
    cube3_core::write_atomic(&out.join("divergence.csv"), csv.as_bytes())?;
    let mut csv = String::from("rho,eye_distance,fov_deg,rtl_vs_sheared_pct,sheared_vs_true3d_pct,sheared_vs_volren_pct,true3d_vs_volren_pct\n");
    for r in rows {
        csv += &format!(
            "{},{:.3},{:.3},{:.5},{:.5},{:.5},{:.5}\n",
            r.rho,
            r.eye_distance,
            r.fov_deg,
            r.rtl_vs_sheared_pct,
            r.sheared_vs_true3d_pct,
            r.sheared_vs_volren_pct,
            r.true3d_vs_volren_pct
        );
    }
    cube3_core::write_atomic(&out.join("perspective.csv"), csv.as_bytes())?;
    type Get = fn(&persp::PerspRow) -> f64;
    let curves: [(&str, Get); 4] = [
        ("rtl vs Sheared3D-f64", |r| r.rtl_vs_sheared_pct),
        ("Sheared3D-f64 vs True3D", |r| r.sheared_vs_true3d_pct),
        ("Sheared3D-f64 vs VolRen", |r| r.sheared_vs_volren_pct),
        ("True3D vs VolRen", |r| r.true3d_vs_volren_pct),
    ];
    let series: Vec<crate::plot::Series> = curves
        .iter()
        .map(|(n, f)| (n.to_string(), rows.iter().map(|r| (r.rho, f(r))).collect()))
        .collect();
    crate::plot::line_chart(
        &out.join("perspective.png"),
        "Error against perspective strength (phantom, 70 deg tilt)",
        "back/front ray spacing rho (1 = parallel)",
        "relative Euclidean RGB error (%)",
        &series,
    )
    .map_err(|e| SimError::Other(format!("plot: {e}")))?;
    let mut csv = String::from(
        "zoom,fov_deg,spacing_px_min,spacing_px_median,spacing_px_max,undersampled_fraction\n",
    );
    for r in sampling {
        csv += &format!(
            "{},{:.3},{:.4},{:.4},{:.4},{:.4}\n",
            r.zoom, r.fov_deg, r.spacing_px[0], r.spacing_px[1], r.spacing_px[2], r.undersampled
        );
    }
    cube3_core::write_atomic(&out.join("sampling.csv"), csv.as_bytes())?;
    let mut csv = String::from("rho,err6_deg,err26_deg,err10_deg,err6_corrected_deg,err26_corrected_deg,err10_corrected_deg,points\n");
    for r in gradients {
        let [a, b, c] = r.constant_deg;
        let [d, e, f] = r.corrected_deg;
        csv += &format!(
            "{},{a:.4},{b:.4},{c:.4},{d:.4},{e:.4},{f:.4},{}\n",
            r.rho, r.points
        );
    }
    cube3_core::write_atomic(&out.join("perspective_gradients.csv"), csv.as_bytes())?;
    Ok(())
}
