//! Port descriptions shared by every unit: what the vector exporter and the
//! manifests need to know about a field.

use serde::Serialize;

/// One port field: name, width and meaning of its raw bits.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct PortField {
    /// Port name, as in the Verilog module.
    pub name: &'static str,
    /// Width in bits.
    pub width: u32,
    /// Two's complement when true.
    pub signed: bool,
    /// The field's value is its raw integer / 2^frac_bits.
    pub frac_bits: u32,
}
