//! DLM/FD core: the fluid on a fixed box, fast solvers, rigid particles by distributed Lagrange
//! multipliers (Glowinski, Pan, Hesla & Joseph; seed paper eqs. 20–31).
#![warn(missing_docs)]

pub mod coupling;
pub mod fluid;
pub mod grid;
pub mod io;
pub mod parallel;
pub mod particles;
pub mod scene;
pub mod sim;
pub mod solver;

pub use dem_collisions::{D2, D3, Dim};
