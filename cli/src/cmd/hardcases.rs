//! `cube3 hardcases`: the hard-case suite (`cube3_sim::hardcases`), a table
//! of case, models, measured, bound and status; exit 1 if any case fails.

use crate::*;

pub(crate) fn cmd_hardcases(a: HardcasesArgs) -> Result<(), Fail> {
    use cube3_sim::hardcases;
    let all = || hardcases::CASES.iter().chain(&hardcases::SLOW_CASES);
    for c in &a.cases {
        if !all().any(|(n, _)| n == c) {
            return Err(Fail(
                2,
                format!(
                    "--cases {c:?}: known cases are {}",
                    all().map(|c| c.0).collect::<Vec<_>>().join(", ")
                ),
            ));
        }
    }
    let n = if a.cases.is_empty() {
        hardcases::CASES.len()
            + if a.slow {
                hardcases::SLOW_CASES.len()
            } else {
                0
            }
    } else {
        a.cases.len()
    };
    let pb = progress_bar(n as u64, "hard cases");
    let rows = hardcases::run(&a.cases, a.slow, &mut |name| {
        pb.set_message(name.to_string());
        pb.inc(1);
    })?;
    pb.finish_and_clear();
    println!(
        "{:<58} {:<30} {:>12} {:>12}  {:<18} status",
        "case", "models", "measured", "bound", "unit"
    );
    let mut failed = 0;
    for r in &rows {
        let ok = r.holds();
        failed += usize::from(!ok);
        println!(
            "{:<58} {:<30} {:>12.4e} {:>12.4e}  {:<18} {}",
            r.case,
            r.pair,
            r.measured,
            r.bound,
            r.unit,
            if ok { "ok" } else { "FAIL" }
        );
    }
    println!("{} of {} rows hold", rows.len() - failed, rows.len());
    if let Some(dir) = &a.out {
        let mut csv = String::from("case,models,measured,bound,unit,status\n");
        for r in &rows {
            csv.push_str(&format!(
                "\"{}\",\"{}\",{:e},{:e},{},{}\n",
                r.case,
                r.pair,
                r.measured,
                r.bound,
                r.unit,
                if r.holds() { "ok" } else { "fail" }
            ));
        }
        let json = serde_json::to_vec_pretty(&rows).map_err(|e| Fail(1, e.to_string()))?;
        cube3_core::write_atomic(&dir.join("hardcases.csv"), csv.as_bytes())?;
        cube3_core::write_atomic(&dir.join("hardcases.json"), &json)?;
    }
    if failed > 0 {
        return Err(Fail(
            1,
            format!("{failed} hard-case rows exceed their bound"),
        ));
    }
    Ok(())
}
