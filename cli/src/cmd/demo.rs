//! `cube3 demo`: the main job on the built-in default.

use crate::*;

pub(crate) fn cmd_demo(a: DemoArgs) -> Result<(), Fail> {
    let scene = load_scene(&a.scene)?;
    let vol = scene.volume.load()?;
    check_frame_memory(&scene, &vol, 1)?;
    std::fs::create_dir_all(&a.out).map_err(|e| Fail(2, format!("{}: {e}", a.out.display())))?;
    println!(
        "scene {}: {:?} {}-bit volume, rotate {:?}, {}x{} image, {}",
        scene.origin,
        vol.dims,
        vol.bits,
        scene.rotate,
        scene.size[0],
        scene.size[1],
        scene.projection.name()
    );
    let pb = progress_bar(Model::ALL.len() as u64, "rendering");
    let mut frames = Vec::new();
    for m in Model::ALL {
        let r = cube3_sim::render(&scene, &vol, m, &RenderOptions::default())?;
        r.image.save_png(&a.out.join(format!("{}.png", m.name())))?;
        frames.push((m, r));
        pb.inc(1);
    }
    pb.finish_and_clear();
    let img = |m: Model| &frames.iter().find(|f| f.0 == m).expect("rendered").1.image;
    println!(
        "{:<12} {:>10} {:>12} {:>14} {:>14} {:>14}",
        "model", "ms/frame", "samples", "vs volren %", "vs true3d %", "vs sheared %"
    );
    for (m, r) in &frames {
        let e = |other: Model| -> Result<String, Fail> {
            Ok(if other == *m {
                "-".to_string()
            } else {
                format!(
                    "{:.4}",
                    cube3_core::image::error_measure(&r.image, img(other))?.pct_of_max
                )
            })
        };
        println!(
            "{:<12} {:>10.1} {:>12} {:>14} {:>14} {:>14}",
            m.name(),
            r.report.seconds * 1e3,
            r.report.samples,
            e(Model::VolRen)?,
            e(Model::True3D)?,
            e(Model::ShearedF64)?
        );
    }
    for (a_m, b_m) in [
        (Model::ShearedF64, Model::VolRen),
        (Model::ShearedF64, Model::True3D),
        (Model::Rtl, Model::ShearedF64),
    ] {
        let (d, _) = cube3_core::image::difference_image(img(a_m), img(b_m))?;
        let p = a
            .out
            .join(format!("diff_{}_vs_{}.png", a_m.name(), b_m.name()));
        d.save_png(&p)?;
    }
    println!("error: mean per-pixel RGB distance as % of the largest (sqrt 3); images and difference images in {}", a.out.display());
    let rtl = &frames[0].1.report;
    println!(
        "units that ran (rtl): {}",
        rtl.units
            .iter()
            .map(|(k, v)| format!("{k} {}", v.ops))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if !a.no_experiments {
        println!();
        println!("section 6.1 (Figures 12-13), every 15 degrees on the default phantom (full run: cube3 experiment interpolation --out DIR):");
        let interp = cmd_interpolation(
            &a.out.join("interpolation"),
            None,
            &[256, 256, 225],
            256,
            15.0,
        )?;
        println!();
        println!("section 6.2 (Figures 14-15), sphere in 128^3:");
        let grads = cmd_gradients(&a.out.join("gradients"), 128)?;
        println!();
        println!("headlines beside the paper:");
        println!(
            "  6.1  {}",
            cube3_sim::experiment::interpolation_headline(&interp)
        );
        println!(
            "  6.2  {}",
            cube3_sim::experiment::gradients_headline(&grads)
        );
    }
    Ok(())
}
