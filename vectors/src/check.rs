//! Compare an RTL (or FPGA) response file with a vector set's expected
//! values and report mismatches decoded field by field.

use crate::manifest::{read_hex, FieldSpec, Manifest};
use crate::VectorError;
use std::fmt;
use std::path::Path;

/// One mismatching output field of one vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// Vector index (0-based line of vectors).
    pub index: usize,
    /// The vector's class.
    pub class: String,
    /// Stimulus fields: name and raw value.
    pub inputs: Vec<(String, u64)>,
    /// The output field that differs.
    pub field: String,
    /// Expected raw value.
    pub expected: u64,
    /// Actual raw value.
    pub actual: u64,
    /// actual − expected in the field's LSBs (signed fields sign-extended).
    pub diff_lsb: i128,
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ins: Vec<String> = self
            .inputs
            .iter()
            .map(|(n, v)| format!("{n}={v:#x}"))
            .collect();
        write!(
            f,
            "vector {} ({}): {} | {} expected {:#x} got {:#x} (diff {:+} LSB)",
            self.index,
            self.class,
            ins.join(" "),
            self.field,
            self.expected,
            self.actual,
            self.diff_lsb
        )
    }
}

/// Outcome of a check.
#[derive(Debug, Clone)]
pub struct CheckReport {
    /// Unit name.
    pub unit: String,
    /// Set name.
    pub name: String,
    /// Vectors compared.
    pub count: usize,
    /// Vectors with at least one mismatching field.
    pub failed: usize,
    /// The first mismatches (at most the number asked for).
    pub first: Vec<Mismatch>,
}

fn signed_value(f: &FieldSpec, raw: u64) -> i128 {
    if f.signed && f.width < 64 && (raw >> (f.width - 1)) & 1 == 1 {
        raw as i128 - (1i128 << f.width)
    } else {
        raw as i128
    }
}

/// Check `response` against the set described by `manifest`. Errors (not
/// mismatches) for unreadable files, malformed lines or a wrong count.
pub fn check(
    manifest: &Path,
    response: &Path,
    max_report: usize,
) -> Result<CheckReport, VectorError> {
    let m = Manifest::read(manifest)?;
    let dir = manifest.parent().unwrap_or(Path::new("."));
    let stim = read_hex(&dir.join(&m.stim.file), &m.stim, m.count)?;
    let expect = read_hex(&dir.join(&m.expect.file), &m.expect, m.count)?;
    let resp = read_hex(response, &m.expect, m.count)?;
    let mut failed = 0;
    let mut first = Vec::new();
    for (idx, (e, r)) in expect.iter().zip(&resp).enumerate() {
        let ev = m.expect.unpack(e);
        let rv = m.expect.unpack(r);
        let mut bad = false;
        for (k, f) in m.expect.fields.iter().enumerate() {
            if ev[k] != rv[k] {
                bad = true;
                if first.len() < max_report {
                    let sv = m.stim.unpack(&stim[idx]);
                    first.push(Mismatch {
                        index: idx,
                        class: m.class_of(idx).to_string(),
                        inputs: m
                            .stim
                            .fields
                            .iter()
                            .map(|f| f.name.clone())
                            .zip(sv)
                            .collect(),
                        field: f.name.clone(),
                        expected: ev[k],
                        actual: rv[k],
                        diff_lsb: signed_value(f, rv[k]) - signed_value(f, ev[k]),
                    });
                }
            }
        }
        failed += bad as usize;
    }
    Ok(CheckReport {
        unit: m.unit,
        name: m.name,
        count: m.count,
        failed,
        first,
    })
}
