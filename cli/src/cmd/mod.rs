//! One file a subcommand; `main.rs` keeps the arguments and the dispatch.

mod bench;
mod bounds;
mod demo;
mod experiment;
mod export;
mod hardcases;
mod hdl;
mod live;
mod render;
mod sweep;
mod vectors;

pub(crate) use bench::*;
pub(crate) use bounds::*;
pub(crate) use demo::*;
pub(crate) use experiment::*;
pub(crate) use export::*;
pub(crate) use hardcases::*;
pub(crate) use hdl::*;
pub(crate) use live::*;
pub(crate) use render::*;
pub(crate) use sweep::*;
pub(crate) use vectors::*;
