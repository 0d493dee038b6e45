//! `cube3 sweep` (what accuracy costs) and `cube3 hwtime` (modeled hardware time).

use crate::*;

pub(crate) fn cmd_sweep(a: SweepArgs) -> Result<(), Fail> {
    use cube3_sim::sweep::{self, SweepSpec};
    if a.frames == 0 {
        return Err(Fail(2, "--frames must be at least 1".into()));
    }
    let scene = load_scene(&a.scene)?;
    if let Some(t) = a.target_error {
        if !(t.is_finite() && t >= 0.0) {
            return Err(Fail(2, format!("--target-error {t}: a percentage >= 0")));
        }
    }
    let vol = scene.volume_at(0)?;
    // The sweep holds VolRen's image, Sheared3D-f64's per gradient method
    // (up to three and the scene's), and the row's own.
    check_frame_memory(&scene, &vol, 6)?;
    warn_precision(&scene, &vol)?;
    let gradients = match &a.gradient {
        None => vec![scene.gradient_method],
        Some(list) => list
            .iter()
            .map(|g| match g.as_str() {
                "6" => Ok(cube3_core::gradient::Method::N6),
                "26" => Ok(cube3_core::gradient::Method::N26),
                "10" => Ok(cube3_core::gradient::Method::N10),
                x => Err(Fail(2, format!("--gradient {x:?}: allowed 6, 26, 10"))),
            })
            .collect::<Result<_, _>>()?,
    };
    if a.gradient.is_some() && !scene.needs_gradient() {
        return Err(Fail(
            2,
            "--gradient: the scene reads no gradient (enable [lighting] or [gradient] opacity)"
                .into(),
        ));
    }
    let golden = a
        .models
        .iter()
        .filter(|m| !m.is_empty())
        .map(|m| match Model::parse(m)? {
            Model::Rtl => Err(Fail(
                2,
                "--models lists golden models; rtl rows come from the width lists".into(),
            )),
            g => Ok(g),
        })
        .collect::<Result<Vec<_>, _>>()?;
    if scene.lighting.is_none() && (a.rsqrt_bits.is_some() || a.coef_frac.is_some()) {
        return Err(Fail(
            2,
            "--rsqrt-bits / --coef-frac: the scene is not lit, SHADE does not run (add [lighting])"
                .into(),
        ));
    }
    let spec = SweepSpec {
        voxel_bits: a.voxel_bits.clone().unwrap_or(vec![vol.bits]),
        weight_bits: a.weight_bits.clone(),
        guard_bits: a.guard_bits.clone(),
        gradients,
        alpha_bits: a.alpha_bits.clone().unwrap_or_default(),
        tree_bits: a.tree_bits.clone().unwrap_or_default(),
        rsqrt_bits: a.rsqrt_bits.clone().unwrap_or_default(),
        coef_frac: a.coef_frac.clone().unwrap_or_default(),
        golden,
        frames: a.frames,
    };
    // Every width before anything runs: a bad value is an error naming it.
    for (k, list) in [
        ("alpha_bits", &spec.alpha_bits),
        ("tree_bits", &spec.tree_bits),
        ("rsqrt_bits", &spec.rsqrt_bits),
        ("coef_frac", &spec.coef_frac),
    ] {
        for &x in list.iter() {
            let mut s = scene.clone();
            match k {
                "alpha_bits" => s.widths.alpha_bits = Some(x),
                "tree_bits" => {
                    // Checked against its rows' alpha_bits when they run
                    // (narrower combinations are not rows).
                    let max = cube3_rtl::rpc::MAX_NODE_BITS;
                    if !(1..=max).contains(&x) {
                        return Err(Fail(
                            2,
                            format!("--tree-bits {x}: allowed 1..={max} (and at least the row's alpha bits)"),
                        ));
                    }
                    continue;
                }
                "rsqrt_bits" => s.widths.rsqrt_bits = Some(x),
                _ => s.widths.coef_frac = Some(x),
            }
            cube3_sim::pipeline(&s, &vol, Default::default())
                .map_err(|e| Fail(2, format!("--{}: {e}", k.replace('_', "-"))))?;
        }
    }
    for (name, list) in [
        ("voxel-bits", &spec.voxel_bits),
        ("weight-bits", &spec.weight_bits),
        ("guard-bits", &spec.guard_bits),
    ] {
        if list.is_empty() {
            return Err(Fail(2, format!("--{name} needs at least one value")));
        }
    }
    // Read before anything runs: a bad file is an error, not a late surprise.
    let fmax = match &a.fmax {
        Some(f) => {
            let rows = cube3_vectors::hdlfmax::read_csv(f)?;
            let dev = fmax_device(&rows, f, a.fmax_device.as_deref())?;
            Some((rows, dev))
        }
        None => None,
    };
    std::fs::create_dir_all(&a.out).map_err(|e| Fail(2, format!("{}: {e}", a.out.display())))?;
    let use_area = !a.no_area && cube3_vectors::hdlarea::yosys_available();
    let work = a.out.join("area-build");
    let mut cache: std::collections::BTreeMap<String, Option<(u64, u64)>> = Default::default();
    let mut area = |module: &str, params: &[(&str, i64)]| -> Option<(u64, u64)> {
        if !use_area {
            return None;
        }
        let key = format!("{module} {params:?}");
        if let Some(v) = cache.get(&key) {
            return *v;
        }
        let files: &[&str] = match module {
            "trilin" => &["trilin.v", "c3_lerp.v", "c3_round.v"],
            "abc10" => &["abc10.v", "c3_lerp.v", "c3_round.v"],
            "abc6" => &["abc6.v"],
            "rpc_node" => &["rpc_node.v", "c3_round.v"],
            _ => &["abc26.v"],
        };
        let dir = work.join(key.replace([' ', '[', ']', '(', ')', ',', '"'], "_"));
        let v = cube3_vectors::hdlarea::synthesize(&dir, module, files, params)
            .ok()
            .map(|r| (r.cells, r.luts));
        cache.insert(key, v);
        v
    };
    let configs = sweep::config_count(&spec, scene.needs_gradient()) + spec.golden.len();
    let pb = progress_bar(configs as u64, "configurations");
    let rows = sweep::run(&scene, &vol, &spec, &mut area, &mut |d, _| {
        pb.set_position(d as u64)
    })?;
    pb.finish_and_clear();
    cube3_core::write_atomic(&a.out.join("sweep.csv"), sweep::to_csv(&rows).as_bytes())?;
    let pts: Vec<cube3_sim::plot::Point> = rows
        .iter()
        .map(|r| {
            (
                r.ms_per_frame,
                r.err_vs_sheared_pct,
                r.label(),
                r.pareto_time,
            )
        })
        .collect();
    cube3_sim::plot::scatter_chart(
        &a.out.join("pareto.png"),
        "Error against time per frame (red: Pareto front)",
        "ms per frame",
        "error vs Sheared3D-f64 (% of max RGB distance)",
        &pts,
    )
    .map_err(|e| Fail(2, format!("plot: {e}")))?;
    let apts: Vec<cube3_sim::plot::Point> = rows
        .iter()
        .filter_map(|r| {
            r.cells()
                .map(|c| (c as f64, r.err_vs_sheared_pct, r.label(), r.pareto_area))
        })
        .collect();
    if !apts.is_empty() {
        cube3_sim::plot::scatter_chart(
            &a.out.join("area.png"),
            "Error against TRILIN + ABC cells, yosys synth_ice40 (red: Pareto front)",
            "cells",
            "error vs Sheared3D-f64 (%)",
            &apts,
        )
        .map_err(|e| Fail(2, format!("plot: {e}")))?;
    }
    println!(
        "{:<12} {:>4} {:>4} {:>4} {:>4} {:>9} {:>10} {:>9} {:>8} {:>8} {:>10} {:>8} {:>8} {:>6}",
        "model",
        "V",
        "W",
        "G",
        "grad",
        "ms",
        "vs f64 %",
        "PSNR",
        "max LSB",
        "vs VR %",
        "TRILIN",
        "ABC",
        "front",
        "",
    );
    // The other widths, when the sweep varies them.
    let other = |r: &cube3_sim::sweep::SweepRow| {
        [
            ("a", r.alpha_bits),
            ("t", r.tree_bits),
            ("r", r.rsqrt_bits),
            ("c", r.coef_frac),
        ]
        .iter()
        .filter_map(|(k, x)| x.map(|x| format!("{k}{x}")))
        .chain(r.rpc_area.map(|x| format!("RPC node {} cells", x.0)))
        .collect::<Vec<_>>()
        .join(" ")
    };
    let o = |x: Option<u32>| x.map(|v| v.to_string()).unwrap_or("-".into());
    for r in &rows {
        println!(
            "{:<12} {:>4} {:>4} {:>4} {:>4} {:>9.1} {:>10.4} {:>9.1} {:>8.0} {:>8.3} {:>10} {:>8} {:>8} {:>6} {}",
            r.model,
            o(r.voxel_bits),
            o(r.weight_bits),
            o(r.guard_bits),
            r.gradient.clone().unwrap_or("-".into()),
            r.ms_per_frame,
            r.err_vs_sheared_pct,
            r.psnr_vs_sheared_db,
            r.maxabs_vs_sheared_lsb,
            r.err_vs_volren_pct,
            r.trilin_area.map(|x| x.0.to_string()).unwrap_or("-".into()),
            r.abc_area.map(|x| x.0.to_string()).unwrap_or("-".into()),
            if r.pareto_time { "time" } else { "" },
            if r.pareto_area { "area" } else { "" },
            other(r)
        );
    }
    println!(
        "Pareto-optimal (error against time): {}",
        rows.iter()
            .filter(|r| r.pareto_time)
            .map(|r| r.label())
            .collect::<Vec<_>>()
            .join("; ")
    );
    if rows.iter().any(|r| r.cells().is_some()) {
        println!(
            "Pareto-optimal (error against cells): {}",
            rows.iter()
                .filter(|r| r.pareto_area)
                .map(|r| r.label())
                .collect::<Vec<_>>()
                .join("; ")
        );
    } else {
        println!(
            "no area columns ({})",
            if a.no_area {
                "--no-area"
            } else {
                "yosys is not installed: apt-get install -y yosys"
            }
        );
    }
    if let Some(t) = a.target_error {
        match sweep::cheapest(&rows, t) {
            Some(r) => println!(
                "cheapest within {t} %: {} ({:.4} %, {:.1} ms{})",
                r.label(),
                r.err_vs_sheared_pct,
                r.ms_per_frame,
                r.cells()
                    .map(|c| format!(", {c} cells"))
                    .unwrap_or_default()
            ),
            None => println!("no rtl configuration is within {t} % of Sheared3D-f64"),
        }
    }
    if let Some((frows, dev)) = &fmax {
        let units = frame_units(&scene);
        let view = scene.view_of(&vol)?;
        let n = vol.dims.iter().copied().max().unwrap_or(1);
        let mut csv = String::from("model,voxel_bits,weight_bits,guard_bits,gradient,device,clock_mhz,limited_by,stages,hw_ms_per_frame,hw_fps,not_measured\n");
        println!("modeled hardware frame rate at measured Fmax ({dev}, {n} pipelines):");
        println!(
            "{:<12} {:>4} {:>4} {:>4} {:>4} {:>9} {:>12} {:>9} {:>8}",
            "model", "V", "W", "G", "grad", "clock MHz", "limited by", "hw ms", "hw fps"
        );
        for r in rows.iter().filter(|r| r.model == "rtl") {
            let (v, w, g) = (
                r.voxel_bits.unwrap_or(0),
                r.weight_bits.unwrap_or(0),
                r.guard_bits.unwrap_or(0),
            );
            let tp = format!("V={v} W={w} G={g} ");
            let grad = r.gradient.clone().unwrap_or_default();
            match frame_clock(frows, dev, &units, Some(&tp)) {
                Some((f, u, s, missing)) if !missing.contains(&"trilin") => {
                    let h = cube3_sim::hwtime::model(&view, n, f, scene.needs_gradient())
                        .map_err(|e| Fail(2, e))?;
                    csv += &format!(
                        "rtl,{v},{w},{g},{grad},{dev},{f:.2},{u},{s},{:.3},{:.2},{}\n",
                        h.ms,
                        h.fps,
                        missing.join(" ")
                    );
                    println!(
                        "{:<12} {v:>4} {w:>4} {g:>4} {:>4} {f:>9.1} {u:>12} {:>9.2} {:>8.1}",
                        "rtl",
                        if grad.is_empty() { "-" } else { &grad },
                        h.ms,
                        h.fps
                    );
                }
                _ => {
                    csv += &format!("rtl,{v},{w},{g},{grad},{dev},,,,,,trilin\n");
                    println!("{:<12} {v:>4} {w:>4} {g:>4} {:>4} {:>9} (no TRILIN Fmax at these widths: cube3 hdl-fmax --units trilin --params ...)", "rtl", if grad.is_empty() { "-" } else { &grad }, "-");
                }
            }
        }
        cube3_core::write_atomic(&a.out.join("sweep-hw.csv"), csv.as_bytes())?;
    }
    println!(
        "wrote {}/sweep.csv, pareto.png{}",
        a.out.display(),
        if apts.is_empty() { "" } else { ", area.png" }
    );
    Ok(())
}

pub(crate) fn cmd_hwtime(
    scene: &Option<PathBuf>,
    pipelines: usize,
    clock_mhz: f64,
    json: bool,
) -> Result<(), Fail> {
    use cube3_sim::hwtime::model;
    let sc = load_scene(scene)?;
    let (dims, spacing) = match &sc.volume {
        VolumeSource::Sphere { dims, .. }
        | VolumeSource::MarschnerLobb { dims, .. }
        | VolumeSource::Phantom { dims, .. }
        | VolumeSource::Raw { dims, .. } => (*dims, sc.spacing.unwrap_or([1.0; 3])),
        other => {
            let v = other.load()?;
            (v.dims, sc.spacing_of(&v))
        }
    };
    let grad = sc.needs_gradient();
    // Anisotropic voxels: the base plane and shears of the index-space ray.
    let view = cube3_core::view::View::with_spacing(sc.rotate, dims, spacing)?;
    let this = model(&view, pipelines, clock_mhz, grad).map_err(|e| Fail(2, e))?;
    let mut scale = Vec::new();
    for n in [128usize, 256, 512, 1024] {
        let v = cube3_core::view::View::new(sc.rotate, [n; 3])?;
        for p in [n, pipelines] {
            scale.push(model(&v, p, clock_mhz, grad).map_err(|e| Fail(2, e))?);
        }
        let axis = cube3_core::view::View::new([0.0; 3], [n; 3])?;
        scale.push(model(&axis, n, clock_mhz, grad).map_err(|e| Fail(2, e))?);
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"scene": this, "scaling": scale}))
                .map_err(|e| Fail(2, e.to_string()))?
        );
        return Ok(());
    }
    let row = |h: &cube3_sim::hwtime::HwTime, view: &str| {
        println!(
            "{:>16} {:>12} {:>9} {:>12} {:>14} {:>10} {:>12} {:>10} {:>9.2} {:>8.1}",
            format!("{:?}", h.dims),
            view,
            h.pipelines,
            h.beams,
            h.samples,
            h.latency,
            h.cycles,
            h.bound_by,
            h.ms,
            h.fps
        );
    };
    println!(
        "scene {} (gradient: {}), {clock_mhz} MHz; model in docs/hwtime.md",
        sc.origin, grad
    );
    println!(
        "{:>16} {:>12} {:>9} {:>12} {:>14} {:>10} {:>12} {:>10} {:>9} {:>8}",
        "volume",
        "view",
        "pipelines",
        "beams",
        "samples",
        "latency",
        "cycles",
        "bound by",
        "ms",
        "fps"
    );
    let rot = format!("{:?}", sc.rotate);
    row(&this, &rot);
    println!("scaling with n (cubic volumes):");
    for h in &scale {
        let v = if h.samples == (h.dims[0] as u64).pow(3) {
            "axis".to_string()
        } else {
            rot.clone()
        };
        row(h, &v);
    }
    Ok(())
}
