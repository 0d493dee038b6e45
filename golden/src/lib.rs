//! cube3-golden: f64 reference ("golden") models of the Cube-3 algorithms.
//!
//! Each module is the twin of the `cube3-rtl` unit of the same name: the same
//! algorithm without quantization, so that rtl − golden isolates the
//! fixed-point error.
//!
//! | module | twin of |
//! |---|---|
//! | [`trilin`] | `cube3_rtl::trilin` |
//! | [`abc`] | `cube3_rtl::abc` |
//! | [`template`] | `cube3_rtl::template` |
//! | [`persp_template`] | `cube3_rtl::persp_template` |
//! | [`shade`] | `cube3_rtl::shade` |
//! | [`render`] | `cube3_rtl::frame` (and the VolRen / True3D models of §6) |
#![deny(missing_docs)]

pub mod abc;
pub mod persp_template;
pub mod render;
pub mod shade;
pub mod template;
pub mod trilin;
