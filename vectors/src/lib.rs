//! cube3-vectors: test-vector export, manifests, exhaustive bound searches
//! and the HDL simulation runner.
//!
//! | module | what |
//! |---|---|
//! | [`shard`] | sharded generation (`--shard K/N`) and merging shards back |
//! | [`rng`] | SplitMix64, the seeded generator behind every random class |
//! | [`word`] | packing port fields into one wide word; hex text |
//! | [`manifest`] | manifest JSON, hex files, atomic writes, validated reads |
//! | [`trilin`] | TRILIN vector classes |
//! | [`mod@unit`] | vector sets of the other units through one interface |
//! | [`capture`] | vectors of every unit captured from a scene's frame |
//! | [`prp`] | the whole-pipeline set of one projection ray plane (beams in, pixels out) |
//! | [`bounds`] | exhaustive worst-case search for TRILIN's error bound |
//! | [`check`] | comparing an RTL response file with the expected values |
//! | [`hdlsim`] | running the reference Verilog under Icarus and Verilator |
//! | [`harness`] | pipelined wrappers and live (DPI-C) testbenches of every unit |
//! | [`junit`] | JUnit XML reports of simulation runs |
//! | [`live`] | a unit as a live reference model (C ABI, DPI-C, Python) |
//! | [`formal`] | small-width proofs with yosys-smtbmc: TRILIN's bound, pipelined = combinational |
//! | [`hdlfmax`] | yosys and nextpnr: the clock each unit reaches on an iCE40 or ECP5 |
//! | [`hdlarea`] | yosys synthesis of the reference modules: cells and LUTs per width |
#![deny(missing_docs)]

pub mod bounds;
pub mod capture;
pub mod check;
pub mod formal;
pub mod harness;
pub mod hdlarea;
pub mod hdlfmax;
pub mod hdlsim;
pub mod junit;
pub mod live;
pub mod manifest;
pub mod prp;
pub mod registry;
pub mod rng;
pub mod shard;
pub mod trilin;
pub mod unit;
pub mod word;

use std::path::{Path, PathBuf};

/// Largest input space (in bits) enumerated as the `exhaustive` class of
/// every unit's vector set.
pub const EXHAUSTIVE_MAX_BITS: u32 = 20;

/// The tool name and version recorded in manifests.
pub fn tool_version() -> String {
    format!("cube3 {}", env!("CARGO_PKG_VERSION"))
}

/// Errors of the vector tools; each names the file and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum VectorError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file's content is malformed.
    #[error("{path}:{line}: {msg}")]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 when not tied to a line).
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// A hex file holds the wrong number of vectors.
    #[error("{path}: holds {found} vectors, the manifest says {expected}")]
    Count {
        /// The file.
        path: PathBuf,
        /// Vectors found.
        found: usize,
        /// Vectors expected.
        expected: usize,
    },
    /// A field or word layout problem.
    #[error("layout: {0}")]
    Layout(String),
    /// Bad parameters for a unit.
    #[error(transparent)]
    Param(#[from] cube3_rtl::fx::ParamError),
    /// An unknown unit name.
    #[error("unknown unit {0:?}: known units are {1}")]
    UnknownUnit(String, String),
    /// A simulator is missing or failed to build or run.
    #[error("{0}")]
    Sim(String),
    /// A request larger than the memory it would need.
    #[error("{0}")]
    TooLarge(String),
}

/// Memory a vector set may take: half of what the system has available
/// now, or 8 GiB where that is not known.
pub fn memory_budget() -> u64 {
    cube3_core::available_memory().map_or(8 << 30, |b| b / 2)
}

/// Check, before anything is allocated, that `count` vectors of `unit`
/// (`inputs` + `outputs` fields in words of `in_bits` + `out_bits`) fit
/// [`memory_budget`]: each vector is held as two vectors of 64-bit fields
/// and written as two lines of hex. The error names the count that would fit.
pub fn check_count(
    unit: &str,
    count: usize,
    fields: usize,
    in_bits: u32,
    out_bits: u32,
) -> Result<(), VectorError> {
    let per = 2 * 24
        + 8 * fields as u64
        + (in_bits as u64).div_ceil(4)
        + (out_bits as u64).div_ceil(4)
        + 2;
    let budget = memory_budget();
    let need = (count as u64).saturating_mul(per);
    if need > budget {
        return Err(VectorError::TooLarge(format!(
            "count = {count}: {count} vectors of {unit} need about {:.1} GiB, more than half of the memory available ({:.1} GiB): allowed count <= {}",
            need as f64 / (1u64 << 30) as f64,
            2.0 * budget as f64 / (1u64 << 30) as f64,
            budget / per
        )));
    }
    Ok(())
}

impl VectorError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        VectorError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
