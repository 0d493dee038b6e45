//! Running a vector set through the reference Verilog under Icarus Verilog
//! and Verilator.
//!
//! The Verilog sources are compiled into this crate (`include_str!`), so the
//! `cube3` binary runs anywhere. For each manifest the runner validates the
//! hex files, writes the sources into a work directory, builds the unit's
//! testbench with the manifest's parameters (`-P` for Icarus, `-G` for
//! Verilator) and `DEPTH` = the vector count, runs it with `+STIM`, `+EXPECT`
//! and `+RESP`, reads the closing `N passed, M failed` line, and checks the
//! response file the testbench wrote against the expected file with
//! [`crate::check`]. Both verdicts must agree.

use crate::check;
use crate::manifest::{read_hex, Manifest};
use crate::VectorError;
use cube3_rtl::fx::Quant;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Reference Verilog sources: (file name, text).
pub const SOURCES: &[(&str, &str)] = &[
    ("c3_round.v", include_str!("../hdl/c3_round.v")),
    ("c3_lerp.v", include_str!("../hdl/c3_lerp.v")),
    ("trilin.v", include_str!("../hdl/trilin.v")),
    ("tb_trilin.v", include_str!("../hdl/tb_trilin.v")),
];

/// A simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sim {
    /// Icarus Verilog (`iverilog` + `vvp`), 4-state.
    Icarus,
    /// Verilator (`verilator --binary`), 2-state.
    Verilator,
}

impl Sim {
    /// Both simulators.
    pub const ALL: [Sim; 2] = [Sim::Icarus, Sim::Verilator];

    /// Name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Sim::Icarus => "icarus",
            Sim::Verilator => "verilator",
        }
    }

    /// Parse a simulator name.
    pub fn parse(s: &str) -> Result<Sim, VectorError> {
        match s {
            "icarus" | "iverilog" => Ok(Sim::Icarus),
            "verilator" => Ok(Sim::Verilator),
            _ => Err(VectorError::Sim(format!(
                "unknown simulator {s:?}: allowed icarus, verilator"
            ))),
        }
    }

    /// True when the simulator's programs are on PATH.
    pub fn available(self) -> bool {
        let progs: &[&str] = match self {
            Sim::Icarus => &["iverilog", "vvp"],
            Sim::Verilator => &["verilator"],
        };
        progs.iter().all(|p| {
            Command::new(p)
                .arg(if *p == "vvp" { "-V" } else { "--version" })
                .output()
                .is_ok()
        })
    }
}

/// The testbench top module and the source files of a unit, testbench first.
pub fn unit_sources(unit: &str) -> Result<(&'static str, Vec<&'static str>), VectorError> {
    match unit {
        "trilin" => Ok((
            "tb_trilin",
            vec!["tb_trilin.v", "trilin.v", "c3_lerp.v", "c3_round.v"],
        )),
        _ => Err(VectorError::UnknownUnit(
            unit.to_string(),
            "trilin".to_string(),
        )),
    }
}

/// Verilog parameter overrides for the manifest's unit and params.
pub fn param_overrides(m: &Manifest) -> Result<Vec<(String, i64)>, VectorError> {
    let p = &m.params;
    let int = |k: &str| {
        p.get(k).and_then(|v| v.as_i64()).ok_or_else(|| {
            VectorError::Layout(format!("manifest params.{k} is missing or not an integer"))
        })
    };
    let quant = |k: &'static str| -> Result<i64, VectorError> {
        let s = p
            .get(k)
            .and_then(|v| v.as_str())
            .ok_or_else(|| VectorError::Layout(format!("manifest params.{k} is missing")))?;
        Ok(Quant::parse(k, s)?.code() as i64)
    };
    let mut out = match m.unit.as_str() {
        "trilin" => vec![
            ("V".to_string(), int("voxel_bits")?),
            ("W".to_string(), int("weight_bits")?),
            ("G".to_string(), int("guard_bits")?),
            ("QZ".to_string(), quant("z_quant")?),
            ("QX".to_string(), quant("x_quant")?),
            ("QY".to_string(), quant("y_quant")?),
        ],
        u => {
            return Err(VectorError::UnknownUnit(
                u.to_string(),
                "trilin".to_string(),
            ))
        }
    };
    out.push(("DEPTH".to_string(), m.count as i64));
    Ok(out)
}

/// Outcome of one simulation.
#[derive(Debug, Clone)]
pub struct SimOutcome {
    /// The simulator.
    pub sim: Sim,
    /// Unit name.
    pub unit: String,
    /// Set name.
    pub name: String,
    /// Vectors that passed, from the testbench's closing line.
    pub passed: usize,
    /// Vectors that failed.
    pub failed: usize,
    /// The simulator's exit status was success.
    pub exit_ok: bool,
    /// The response file's check against the expected file.
    pub response_failed: usize,
    /// The testbench's output (stdout and stderr).
    pub log: String,
    /// Where the response file was written.
    pub response: PathBuf,
}

impl SimOutcome {
    /// True when every vector matched, by the testbench and by the response check.
    pub fn ok(&self) -> bool {
        self.exit_ok && self.failed == 0 && self.response_failed == 0
    }
}

fn run_cmd(cmd: &mut Command, what: &str) -> Result<(bool, String), VectorError> {
    let out = cmd.output().map_err(|e| {
        VectorError::Sim(format!("{what}: cannot run {:?}: {e}", cmd.get_program()))
    })?;
    let mut log = String::from_utf8_lossy(&out.stdout).into_owned();
    log.push_str(&String::from_utf8_lossy(&out.stderr));
    Ok((out.status.success(), log))
}

/// Parse the closing `N passed, M failed` line.
pub fn parse_summary(log: &str) -> Option<(usize, usize)> {
    log.lines().rev().find_map(|l| {
        let l = l.trim();
        let (p, rest) = l.split_once(" passed, ")?;
        let f = rest.strip_suffix(" failed")?;
        Some((p.trim().parse().ok()?, f.trim().parse().ok()?))
    })
}

/// Simulate the set of `manifest` with `sim`, building in `work`. With
/// `vcd`, the testbench dumps waveforms there.
pub fn run(
    manifest: &Path,
    sim: Sim,
    work: &Path,
    vcd: Option<&Path>,
) -> Result<SimOutcome, VectorError> {
    let m = Manifest::read(manifest)?;
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let abs = |p: PathBuf| std::fs::canonicalize(&p).map_err(|e| VectorError::io(&p, e));
    let stim = abs(dir.join(&m.stim.file))?;
    let expect = abs(dir.join(&m.expect.file))?;
    // Validate before simulating: a malformed line must be an error, not a
    // silently short memory (Verilator is 2-state and cannot see x entries).
    read_hex(&stim, &m.stim, m.count)?;
    read_hex(&expect, &m.expect, m.count)?;

    let (top, files) = unit_sources(&m.unit)?;
    let params = param_overrides(&m)?;
    let build = work.join(format!("{}_{}_n{}", sim.name(), m.name, m.count));
    std::fs::create_dir_all(&build).map_err(|e| VectorError::io(&build, e))?;
    let build = abs(build)?;
    let mut srcs = Vec::new();
    for f in &files {
        let text = SOURCES
            .iter()
            .find(|(n, _)| n == f)
            .map(|(_, t)| *t)
            .ok_or_else(|| VectorError::Sim(format!("missing HDL source {f}")))?;
        let p = build.join(f);
        std::fs::write(&p, text).map_err(|e| VectorError::io(&p, e))?;
        srcs.push(p);
    }
    let response = build.join(format!("{}.resp.hex", m.unit));
    let _ = std::fs::remove_file(&response);
    let mut plus = vec![
        format!("+STIM={}", stim.display()),
        format!("+EXPECT={}", expect.display()),
        format!("+RESP={}", response.display()),
    ];
    let mut verilator_trace = false;
    if let Some(v) = vcd {
        plus.push(format!("+VCD={}", v.display()));
        verilator_trace = true;
    }

    let (exit_ok, log) = match sim {
        Sim::Icarus => {
            let vvp = build.join("tb.vvp");
            let mut c = Command::new("iverilog");
            c.args(["-g2005", "-Wall", "-o"]).arg(&vvp);
            for (k, v) in &params {
                c.arg("-P").arg(format!("{top}.{k}={v}"));
            }
            c.args(&srcs);
            let (ok, log) = run_cmd(&mut c, "iverilog")?;
            if !ok {
                return Err(VectorError::Sim(format!(
                    "iverilog failed to build {top}:\n{log}"
                )));
            }
            run_cmd(Command::new("vvp").arg("-n").arg(&vvp).args(&plus), "vvp")?
        }
        Sim::Verilator => {
            let obj = build.join("obj");
            let mut c = Command::new("verilator");
            c.args(["--binary", "-Wall", "--top-module", top, "-Mdir"])
                .arg(&obj)
                .args(["-o", "Vtb"]);
            if verilator_trace {
                c.arg("--trace");
            }
            for (k, v) in &params {
                c.arg(format!("-G{k}={v}"));
            }
            c.args(&srcs);
            let (ok, log) = run_cmd(&mut c, "verilator")?;
            if !ok {
                return Err(VectorError::Sim(format!(
                    "verilator failed to build {top}:\n{log}"
                )));
            }
            run_cmd(Command::new(obj.join("Vtb")).args(&plus), "Vtb")?
        }
    };
    let (passed, failed) = parse_summary(&log).ok_or_else(|| {
        VectorError::Sim(format!(
            "{} {top}: no 'N passed, M failed' line in the output:\n{log}",
            sim.name()
        ))
    })?;
    if passed + failed != m.count {
        return Err(VectorError::Sim(format!(
            "{} {top}: ran {} vectors, the manifest has {}",
            sim.name(),
            passed + failed,
            m.count
        )));
    }
    let response_failed = if response.exists() {
        check::check(manifest, &response, 0)?.failed
    } else {
        return Err(VectorError::Sim(format!(
            "{} {top}: wrote no response file\n{log}",
            sim.name()
        )));
    };
    Ok(SimOutcome {
        sim,
        unit: m.unit,
        name: m.name,
        passed,
        failed,
        exit_ok,
        response_failed,
        log,
        response,
    })
}
