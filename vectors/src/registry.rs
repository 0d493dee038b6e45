//! The one table of units. Everything that needs a list of units reads
//! [`UNITS`]: `cube3 vectors --list` and `--unit`, rebuilding a unit from a
//! manifest, the simulation runner's sources, `hdl-area`'s configurations,
//! the regression `cube3 vectors --all` writes (and `make hdl-sim` runs),
//! the registry-driven tests and the unit table of `docs/vectors.md`
//! (checked against this table by a test). Each entry lives in its unit's
//! file, `vectors/src/unit/<unit>.rs` (TestFloat's `functionInfos`).

use crate::VectorError;

pub use crate::unit::info::{
    defaults, AreaConfig, AreaModel, Flags, Regression, Source, UnitInfo, COMMON_SOURCES,
};

/// Every unit, in the order `cube3 vectors --list` prints them.
pub static UNITS: &[&UnitInfo] = &[
    &crate::unit::TRILIN,
    &crate::unit::ABC6,
    &crate::unit::ABC26,
    &crate::unit::ABC10,
    &crate::unit::SHADE,
    &crate::unit::CLASSIFY,
    &crate::unit::RPC_NODE,
    &crate::unit::RPC_OP,
    &crate::unit::RPC_TREE,
    &crate::unit::TEMPLATE,
    &crate::unit::PERSP_TEMPLATE,
    &crate::unit::CFB_ADDR,
];

/// The unit named `name`.
pub fn find(name: &str) -> Result<&'static UnitInfo, VectorError> {
    UNITS
        .iter()
        .copied()
        .find(|u| u.name == name)
        .ok_or_else(|| VectorError::UnknownUnit(name.to_string(), names()))
}

/// The units' names, comma-separated.
pub fn names() -> String {
    UNITS.iter().map(|u| u.name).collect::<Vec<_>>().join(", ")
}

/// The text of a Verilog source by file name: a unit's own or a shared one.
pub fn source(file: &str) -> Option<&'static str> {
    COMMON_SOURCES
        .iter()
        .chain(UNITS.iter().flat_map(|u| u.verilog.iter()))
        .find(|(n, _)| *n == file)
        .map(|(_, t)| *t)
}

/// Rebuild a unit from a manifest's `unit` and `params`.
pub fn from_manifest(
    unit: &str,
    p: &serde_json::Value,
) -> Result<Box<dyn crate::unit::UnitModel>, VectorError> {
    (find(unit)?.from_params)(p)
}
