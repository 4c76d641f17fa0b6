//! Exact pair kernels. Disks carry theirs inline (`grain::disk`); the polygon kernels,
//! being longer, live here.

pub mod polygon;
