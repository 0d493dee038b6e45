//! What each bit costs in area: synthesize the reference modules with yosys
//! (`synth_ice40`, no DSP blocks, so multipliers become LUTs) at a few widths
//! and read the cell counts of `stat`.

use crate::VectorError;
use std::path::Path;
use std::process::Command;

/// One synthesis run.
#[derive(Debug, Clone, PartialEq)]
pub struct AreaRow {
    /// Module (unit) name.
    pub unit: String,
    /// Parameters, `K=V` separated by spaces.
    pub params: String,
    /// All cells.
    pub cells: u64,
    /// 4-input LUTs (`SB_LUT4`).
    pub luts: u64,
    /// Carry cells (`SB_CARRY`).
    pub carries: u64,
    /// Flip-flops (`SB_DFF*`; 0 for the combinational references).
    pub ffs: u64,
}

/// One configuration: module, its source files, parameter overrides.
pub type Config = (&'static str, Vec<&'static str>, Vec<(&'static str, i64)>);

/// The configurations `make hdl-area` synthesizes: every registered unit's
/// (`crate::registry::UnitInfo::area`), in the registry's order.
pub fn default_configs() -> Vec<Config> {
    let mut v = Vec::new();
    for info in crate::registry::UNITS {
        let configs = (info.area)();
        if configs.is_empty() {
            continue;
        }
        let mut files: Vec<&'static str> = info.verilog.iter().map(|(f, _)| *f).collect();
        if let Ok(u) = (info.from_flags)(&crate::registry::Flags::default()) {
            files.extend(u.verilog_deps());
        }
        for c in configs {
            v.push((info.name, files.clone(), c));
        }
    }
    v
}

/// The table files a module loads at its default file names, written into
/// `work` (yosys reads `$readmemh` files relative to its working directory):
/// those of the unit the registry's `area_model` builds at the
/// configuration's parameters (CLASSIFY with the paper's transfer function,
/// SHADE's rsqrt and exponent-16 specular tables).
fn write_tables(work: &Path, module: &str, params: &[(&str, i64)]) -> Result<(), VectorError> {
    let info = crate::registry::find(module)?;
    if let Some(model) = info.area_model {
        let u = model(params)?;
        crate::unit::generate(u.as_ref(), 1, 1)?.write(work)?;
    }
    Ok(())
}

/// True when yosys is on PATH.
pub fn yosys_available() -> bool {
    Command::new("yosys").arg("-V").output().is_ok()
}

fn count(stat: &str, key: &str) -> u64 {
    stat.lines()
        .filter_map(|l| {
            let mut it = l.split_whitespace();
            match (it.next(), it.next()) {
                (Some(k), Some(n)) if k.starts_with(key) => n.parse::<u64>().ok(),
                _ => None,
            }
        })
        .sum()
}

/// Synthesize one configuration in `work`.
pub fn synthesize(
    work: &Path,
    module: &str,
    files: &[&str],
    params: &[(&str, i64)],
) -> Result<AreaRow, VectorError> {
    std::fs::create_dir_all(work).map_err(|e| VectorError::io(work, e))?;
    // Absolute: yosys runs in `work` (table files), the sources are named from here.
    let abs = std::fs::canonicalize(work).map_err(|e| VectorError::io(work, e))?;
    let work = abs.as_path();
    let mut paths = Vec::new();
    for f in files {
        let text = crate::registry::source(f)
            .ok_or_else(|| VectorError::Sim(format!("missing HDL source {f}")))?;
        let p = work.join(f);
        std::fs::write(&p, text).map_err(|e| VectorError::io(&p, e))?;
        paths.push(p.display().to_string());
    }
    let sets: Vec<String> = params
        .iter()
        .map(|(k, v)| format!("-set {k} {v}"))
        .collect();
    let script = format!(
        "read_verilog {}; chparam {} {module}; synth_ice40 -top {module}; tee -o /dev/stdout stat",
        paths.join(" "),
        sets.join(" ")
    );
    write_tables(work, module, params)?;
    let out = Command::new("yosys")
        .current_dir(work)
        .args(["-q", "-p", &script])
        .output()
        .map_err(|e| {
            VectorError::Sim(format!("cannot run yosys: {e} (apt-get install -y yosys)"))
        })?;
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    if !out.status.success() {
        return Err(VectorError::Sim(format!(
            "yosys failed on {module}:\n{text}{}",
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    let cells = text
        .lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("Number of cells:")
                .and_then(|n| n.trim().parse().ok())
        })
        .ok_or_else(|| {
            VectorError::Sim(format!("yosys printed no cell count for {module}:\n{text}"))
        })?;
    let ps: Vec<String> = params.iter().map(|(k, v)| format!("{k}={v}")).collect();
    Ok(AreaRow {
        unit: module.to_string(),
        params: ps.join(" "),
        cells,
        luts: count(&text, "SB_LUT4"),
        carries: count(&text, "SB_CARRY"),
        ffs: count(&text, "SB_DFF"),
    })
}

/// CSV text of rows (`unit,params,cells,luts,carries,ffs`).
pub fn to_csv(rows: &[AreaRow]) -> String {
    let mut s = String::from("unit,params,cells,luts,carries,ffs\n");
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{}\n",
            r.unit, r.params, r.cells, r.luts, r.carries, r.ffs
        );
    }
    s
}
