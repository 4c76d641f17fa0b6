//! archtap: deposit and tap 2D granular beds of convex grains and measure packing fraction,
//! contacts and arches.
//!
//! Lengths are in mean grain diameters (a polygon's diameter is its circumscribed one),
//! angles in radians. The physics follows Vidales, Pugnaloni & Ippolito, "Pentagon deposits
//! unpack under gentle tapping" (arXiv:0710.1612); see the README for the model.

pub mod app;
pub mod arches;
pub mod bed;
pub mod campaign;
pub mod contact;
pub mod converge;
pub mod engine;
pub mod error;
pub mod fault;
pub mod figures;
pub mod geom;
pub mod grain;
pub mod grid;
pub mod kernels;
pub mod lag;
pub mod lock;
pub mod names;
pub mod observables;
pub mod output;
pub mod plot;
pub mod render;
pub mod rng;
pub mod run;
pub mod shape;
pub mod snapshot;
pub mod stats;
pub mod support;
pub mod tolerances;
