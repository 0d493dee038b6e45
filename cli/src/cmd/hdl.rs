//! `cube3 hdl-sim` and `cube3 hdl-area`: run vector sets through the reference Verilog, synthesize the modules with yosys.

use crate::*;

/// The vector sets in `dir` and in its immediate subdirectories (one set
/// per unit and directory), build directories excluded.
pub(crate) fn manifests_in(dir: &Path) -> Result<Vec<PathBuf>, Fail> {
    let list = |d: &Path| -> Result<Vec<PathBuf>, Fail> {
        let rd = std::fs::read_dir(d).map_err(|e| Fail(2, format!("{}: {e}", d.display())))?;
        Ok(rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
    };
    let is_manifest = |p: &PathBuf| {
        p.file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(".manifest.json"))
    };
    let mut v = Vec::new();
    for p in list(dir)? {
        if p.is_dir() && p.file_name().is_some_and(|n| n != "hdl-build") {
            v.extend(list(&p)?.into_iter().filter(is_manifest));
        } else if is_manifest(&p) {
            v.push(p);
        }
    }
    v.sort();
    if v.is_empty() {
        return Err(Fail(
            2,
            format!(
                "{}: no *.manifest.json vector sets found (in it or its subdirectories)",
                dir.display()
            ),
        ));
    }
    Ok(v)
}

pub(crate) fn cmd_hdl_sim(a: HdlSimArgs) -> Result<(), Fail> {
    let sims: Vec<Sim> = a
        .sim
        .iter()
        .map(|s| Sim::parse(s))
        .collect::<Result<_, _>>()?;
    let in_ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let manifests = manifests_in(&a.vectors)?;
    let work = a.work.unwrap_or_else(|| a.vectors.join("hdl-build"));
    let mut rows = Vec::new();
    let mut cases = Vec::new();
    let mut bad = 0;
    for sim in sims {
        if !sim.available() {
            if in_ci {
                return Err(Fail(
                    2,
                    format!(
                        "{} is not installed, and CI=true: HDL tests must run in CI",
                        sim.name()
                    ),
                ));
            }
            println!(
                "SKIP {}: not installed (apt-get install -y iverilog verilator)",
                sim.name()
            );
            rows.push((
                sim.name().to_string(),
                "-".to_string(),
                "skipped".to_string(),
            ));
            continue;
        }
        for m in &manifests {
            let mf = Manifest::read(m)?;
            if mf.unit == "prp" {
                println!(
                    "SKIP {} {}: the whole-pipeline set has no reference Verilog; check an RTL's response with cube3 vectors check",
                    sim.name(),
                    mf.name
                );
                continue;
            }
            let name = mf.name;
            let vcd = a
                .vcd
                .then(|| work.join(format!("{}_{name}.vcd", sim.name())));
            if let Some(parent) = vcd.as_ref().and_then(|v| v.parent()) {
                std::fs::create_dir_all(parent)
                    .map_err(|e| Fail(2, format!("{}: {e}", parent.display())))?;
            }
            let t0 = std::time::Instant::now();
            let o = hdlsim::run_with(m, sim, &work, vcd.as_deref(), a.stages)?;
            cases.push(cube3_vectors::junit::Case {
                class: format!("hdl-sim.{}", sim.name()),
                name: o.name.clone(),
                seconds: t0.elapsed().as_secs_f64(),
                failure: (!o.ok()).then(|| {
                    let mism: Vec<&str> = o
                        .log
                        .lines()
                        .filter(|l| l.starts_with("MISMATCH"))
                        .take(10)
                        .collect();
                    format!(
                        "testbench {} failed, response check {} failed\n{}",
                        o.failed,
                        o.response_failed,
                        mism.join("\n")
                    )
                }),
            });
            for l in o.log.lines().filter(|l| l.starts_with("MISMATCH")) {
                println!("{l}");
            }
            let status = if o.ok() {
                "ok".to_string()
            } else {
                bad += 1;
                format!(
                    "FAIL (testbench {} failed, response check {} failed)",
                    o.failed, o.response_failed
                )
            };
            rows.push((
                sim.name().to_string(),
                o.name.clone(),
                format!("{} passed, {} failed  {status}", o.passed, o.failed),
            ));
        }
    }
    println!("{:<10} {:<28} result", "simulator", "vector set");
    for (s, n, r) in &rows {
        println!("{s:<10} {n:<28} {r}");
    }
    let ran = rows.iter().filter(|r| r.2 != "skipped").count();
    if let Some(j) = &a.junit {
        cube3_vectors::junit::write(j, "cube3 hdl-sim", &cases)?;
    }
    println!("hdl-sim: {} passed, {} failed", ran - bad, bad);
    if bad > 0 {
        return Err(Fail(1, format!("{bad} simulation(s) failed")));
    }
    Ok(())
}

pub(crate) fn cmd_hdl_area(out: &Path, work: &Path) -> Result<(), Fail> {
    use cube3_vectors::hdlarea;
    if !hdlarea::yosys_available() {
        return Err(Fail(
            2,
            "yosys is not installed (apt-get install -y yosys)".into(),
        ));
    }
    let configs = hdlarea::default_configs();
    let pb = progress_bar(configs.len() as u64, "synthesizing");
    let mut rows = Vec::new();
    for (k, (m, files, params)) in configs.iter().enumerate() {
        rows.push(hdlarea::synthesize(
            &work.join(format!("{k:02}_{m}")),
            m,
            files,
            params,
        )?);
        pb.inc(1);
    }
    pb.finish_and_clear();
    cube3_core::write_atomic(out, hdlarea::to_csv(&rows).as_bytes())?;
    println!(
        "{:<10} {:<22} {:>8} {:>8} {:>8}",
        "unit", "params", "cells", "LUT4", "carry"
    );
    for r in &rows {
        println!(
            "{:<10} {:<22} {:>8} {:>8} {:>8}",
            r.unit, r.params, r.cells, r.luts, r.carries
        );
    }
    println!(
        "yosys synth_ice40 (no DSP), combinational reference modules -> {}",
        out.display()
    );
    Ok(())
}
