//! cube3-rtl: bit-exact fixed-point models of the Cube-3 hardware units.
//!
//! One module per hardware unit, named after it. Each unit has a `Params`
//! struct (its bit widths and rounding modes, validated once at
//! construction), named input/output port structs, a pure bit-exact `eval`,
//! and a doc comment stating its error bound against its f64 twin in
//! `cube3-golden` (same module name there).
//!
//! | module | unit |
//! |---|---|
//! | [`fx`] | fixed-point core: formats, rounding and overflow modes |
//! | [`port`] | port field descriptions (name, width, signedness, fraction bits) |
//! | [`trilin`] | TRILIN: sheared tri-linear interpolation (§3, Fig. 4) |
//! | [`template`] | TEMPLATE: discrete-ray steps and weights of a parallel view (§2–3) |
//! | [`persp_template`] | PERSP_TEMPLATE: the two n² tables of a perspective region, relative (frustum) weights (§2–4, Fig. 4b) |
//! | [`abc`] | ABC: 6-, 26- and 10-neighbourhood gradient differences (§4) |
//! | [`shade`] | SHADE: Phong shading from the ABC gradient, rsqrt-LUT normalization (§4) |
//! | [`classify`] | CLASSIFY: opacity and colour LUT by density |
//! | [`cfb`] | CFB_ADDR: skewed memory module and address of a voxel (§5) |
//! | [`rpc`] | RPC: compositing tree (Eq. 1) and the other projection trees |
//! | [`frame`] | one frame through the pipeline the scene calls for |
#![deny(missing_docs)]

pub mod abc;
pub mod cfb;
pub mod classify;
pub mod frame;
pub mod fx;
pub mod isa;
pub mod persp_template;
pub mod port;
pub mod rpc;
pub mod shade;
pub mod template;
pub mod trilin;
