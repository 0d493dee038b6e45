//! What the registry (`crate::registry`) holds of a unit: the `UnitInfo`
//! type each unit's file fills in, the CLI flags it is built from, its
//! regression sets, the Verilog shared between units.

use super::UnitModel;
use crate::manifest::VectorSet;
use crate::VectorError;

/// A Verilog source compiled into the binary: file name and text.
pub type Source = (&'static str, &'static str);

/// Verilog shared by several units (instantiated by them).
pub const COMMON_SOURCES: &[Source] = &[
    ("c3_round.v", include_str!("../../hdl/c3_round.v")),
    ("c3_lerp.v", include_str!("../../hdl/c3_lerp.v")),
];

/// A set of Verilog parameter overrides (`hdl-area` synthesizes each).
pub type AreaConfig = Vec<(&'static str, i64)>;

/// The unit a module's area configuration loads tables from, at its
/// Verilog parameters.
pub type AreaModel = fn(&[(&str, i64)]) -> Result<Box<dyn UnitModel>, VectorError>;

/// The command line's unit flags as plain values (`cube3 vectors --help`
/// documents each; the defaults are the CLI's). Each unit reads the flags
/// it has; the rest are ignored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Flags {
    /// TRILIN: voxel bits V.
    pub voxel_bits: u32,
    /// TRILIN, TEMPLATE, ABC 10: weight bits W.
    pub weight_bits: u32,
    /// TRILIN: guard fraction bits G.
    pub guard_bits: u32,
    /// Rounding of every stage (by name).
    pub quant: String,
    /// TRILIN: rounding of the Z-lerps, X-lerps, Y-lerp (override `quant`).
    pub z_quant: Option<String>,
    /// See `z_quant`.
    pub x_quant: Option<String>,
    /// See `z_quant`.
    pub y_quant: Option<String>,
    /// TRILIN: internal stage outputs; RPC tree: every internal node.
    pub internal: bool,
    /// ABC, CLASSIFY, RPC op, SHADE: sample width S.
    pub sample_bits: u32,
    /// ABC, CLASSIFY, SHADE: sample fraction bits G.
    pub sample_frac: u32,
    /// RPC node and tree, CLASSIFY, SHADE: opacity and colour fraction bits A.
    pub alpha_bits: u32,
    /// CLASSIFY: LUT index bits L.
    pub lut_bits: u32,
    /// RPC tree: leaves.
    pub leaves: u32,
    /// RPC tree: the leaves' fraction bits (≤ `alpha_bits`, shifted up on
    /// entry; `None`: `alpha_bits`).
    pub leaf_bits: Option<u32>,
    /// TEMPLATE: shear fraction bits S.
    pub shear_bits: u32,
    /// TEMPLATE: slice index bits N.
    pub slice_bits: u32,
    /// RPC op: the operator (`max`, `min`, `sum`, `first`).
    pub op: String,
    /// SHADE: the ABC neighbourhood it reads (`6`, `26`, `10`).
    pub gradient: String,
    /// SHADE: specular exponent.
    pub shininess: u32,
    /// SHADE: rsqrt table index bits R.
    pub rsqrt_bits: u32,
    /// CFB_ADDR: memory modules n.
    pub modules: u32,
}

impl Default for Flags {
    fn default() -> Flags {
        use cube3_rtl::{classify, shade, template, trilin};
        Flags {
            voxel_bits: trilin::DEFAULT_VOXEL_BITS,
            weight_bits: trilin::DEFAULT_WEIGHT_BITS,
            guard_bits: trilin::DEFAULT_GUARD_BITS,
            quant: "half-up".into(),
            z_quant: None,
            x_quant: None,
            y_quant: None,
            internal: false,
            sample_bits: 20,
            sample_frac: 4,
            alpha_bits: classify::DEFAULT_ALPHA_BITS,
            lut_bits: classify::DEFAULT_LUT_BITS,
            leaves: 8,
            leaf_bits: None,
            shear_bits: template::DEFAULT_SHEAR_BITS,
            slice_bits: 9,
            op: "max".into(),
            gradient: "10".into(),
            shininess: 16,
            rsqrt_bits: shade::DEFAULT_RSQRT_BITS,
            modules: 256,
        }
    }
}

impl Flags {
    /// `quant`, parsed.
    pub fn quant(&self) -> Result<cube3_rtl::fx::Quant, VectorError> {
        Ok(cube3_rtl::fx::Quant::parse("quant", &self.quant)?)
    }
}

/// One set of the regression (`cube3 vectors --all`): written into
/// `DIR/<dir>` with these flags, count and seed.
#[derive(Debug, Clone, Copy)]
pub struct Regression {
    /// Directory name under the regression's output.
    pub dir: &'static str,
    /// Random vectors.
    pub count: usize,
    /// Seed.
    pub seed: u64,
    /// The flags, from the defaults.
    pub flags: fn(&mut Flags),
}

/// Regression flags: the defaults.
pub fn defaults(_: &mut Flags) {}

/// Everything the tools know of one unit.
pub struct UnitInfo {
    /// The unit's name: `--unit`, the manifest's `unit`, the Verilog module
    /// and its file stem.
    pub name: &'static str,
    /// One line for `cube3 vectors --list`.
    pub description: &'static str,
    /// The CLI flags it reads (for the docs' unit table).
    pub flags: &'static str,
    /// Its own Verilog: the module's file first (the shared files it
    /// instantiates are named by [`UnitModel::verilog_deps`]).
    pub verilog: &'static [Source],
    /// The unit at these flags.
    pub from_flags: fn(&Flags) -> Result<Box<dyn UnitModel>, VectorError>,
    /// The unit at a manifest's `params`.
    pub from_params: fn(&serde_json::Value) -> Result<Box<dyn UnitModel>, VectorError>,
    /// The configurations `hdl-area` synthesizes.
    pub area: fn() -> Vec<AreaConfig>,
    /// For a module that loads tables (`$readmemh`): the unit whose tables
    /// a configuration's synthesis reads, at those Verilog parameters.
    pub area_model: Option<AreaModel>,
    /// The parameter sets the registry-driven tests run (contract,
    /// determinism, bound fields, both simulators).
    pub test_models: fn() -> Vec<Box<dyn UnitModel>>,
    /// Its sets in the regression `cube3 vectors --all` writes.
    pub regression: &'static [Regression],
    /// Whether the regression also captures its traffic from
    /// `scenes/phantom.toml` (units the default scene's frame runs).
    pub scene: bool,
}

impl UnitInfo {
    /// The unit's vector set at these flags: its standard classes.
    pub fn generate(&self, f: &Flags, count: usize, seed: u64) -> Result<VectorSet, VectorError> {
        crate::unit::generate((self.from_flags)(f)?.as_ref(), count, seed)
    }
}
