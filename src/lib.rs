//! `mpm`: the Material Point Method for large-deformation geotechnics.
//!
//! The pipeline, one module each: [`mesh`] (Gmsh import, the built-in block)
//! → [`seed`] (material points per cell, into [`particles`]) → [`solver`]
//! (the problem in plain data, the time step, drivers and quasi-static
//! loading, over [`shape`] and [`material`]) → [`output`] (VTU/PVD frames,
//! the load–displacement table, the summary, plots).
//!
//! [`case`] reads the case file and builds the solver's problem from it;
//! [`footing`] holds what is particular to the strip footing benchmark;
//! [`runner`] ties a case to its output folder; [`bench`] times the step.

// Index loops read like the equations; `!(x > 0.0)` deliberately catches NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod case;
pub mod commands;
pub mod error;
pub mod footing;
pub mod material;
pub mod mesh;
pub mod output;
pub mod particles;
pub mod random_field;
pub mod runner;
pub mod seed;
pub mod shape;
pub mod solver;
pub mod wall;

pub use error::InputError;
