//! What each bit costs in area: synthesize the reference modules with yosys
//! (`synth_ice40`, no DSP blocks, so multipliers become LUTs) at a few widths
//! and read the cell counts of `stat`.

use crate::hdlsim::SOURCES;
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

/// The configurations `make hdl-area` synthesizes.
pub fn default_configs() -> Vec<Config> {
    let tri = vec!["trilin.v", "c3_lerp.v", "c3_round.v"];
    let mut v = Vec::new();
    for (vb, w, g) in [(8, 8, 4), (12, 8, 4), (16, 8, 4), (16, 8, 0), (16, 12, 8)] {
        v.push(("trilin", tri.clone(), vec![("V", vb), ("W", w), ("G", g)]));
    }
    for s in [12, 20] {
        v.push(("abc6", vec!["abc6.v"], vec![("S", s)]));
        v.push(("abc26", vec!["abc26.v"], vec![("S", s)]));
        v.push((
            "abc10",
            vec!["abc10.v", "c3_lerp.v", "c3_round.v"],
            vec![("S", s), ("W", 8)],
        ));
    }
    for a in [8, 12] {
        v.push(("rpc_node", vec!["rpc_node.v", "c3_round.v"], vec![("A", a)]));
    }
    for op in 0..4 {
        v.push(("rpc_op", vec!["rpc_op.v"], vec![("S", 12), ("OP", op)]));
    }
    v.push((
        "template",
        vec!["template.v"],
        vec![("S", 16), ("W", 8), ("N", 9)],
    ));
    v.push((
        "cfb_addr",
        vec!["cfb_addr.v"],
        vec![("NMOD", 256), ("B", 8)],
    ));
    // Units with tables: the tables are ROMs of combinational logic here (the
    // references read them asynchronously; a registered read would map them
    // to block RAM). SHADE takes about two minutes to synthesize.
    v.push((
        "classify",
        vec!["classify.v"],
        vec![("S", 12), ("L", 12), ("A", 12)],
    ));
    v.push((
        "shade",
        vec!["shade.v"],
        vec![("IN", 13), ("IF", 4), ("GG", 6), ("A", 12)],
    ));
    v
}

/// The table files a module loads at its default file names, written into
/// `work` (yosys reads `$readmemh` files relative to its working directory):
/// CLASSIFY with the paper's transfer function, SHADE's rsqrt and exponent-16
/// specular tables, at the configuration's parameters.
fn write_tables(work: &Path, module: &str, params: &[(&str, i64)]) -> Result<(), VectorError> {
    let get = |k: &str, d: i64| params.iter().find(|p| p.0 == k).map(|p| p.1).unwrap_or(d) as u32;
    let set = match module {
        "classify" => {
            let u = crate::unit::ClassifyUnit::new(cube3_rtl::classify::Params {
                sample_bits: get("S", 12),
                sample_frac: 4.min(get("S", 12) - 1),
                lut_bits: get("L", 12),
                alpha_bits: get("A", 12),
            })?;
            crate::unit::generate(&u, 1, 1)?
        }
        "shade" => {
            let mut p = cube3_rtl::shade::Params::new(get("IN", 13), get("IF", 4), get("A", 12));
            p.grad_frac = get("GG", p.grad_frac as i64);
            let u = crate::unit::ShadeUnit::new(p, 16)?;
            crate::unit::generate(&u, 1, 1)?
        }
        _ => return Ok(()),
    };
    set.write(work)?;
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
        let text = SOURCES
            .iter()
            .find(|(n, _)| n == f)
            .map(|(_, t)| *t)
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
