//! `mpm`: the Material Point Method for large-deformation geotechnics.
//!
//! The pipeline, one module each: [`mesh`] (Gmsh import, the built-in block)
//! → [`seed`] (material points per cell, into [`particles`]) → [`solver`]
//! (the time step and quasi-static loading, over [`shape`] and [`material`])
//! → [`output`] (VTU/PVD frames through [`vtk`], the load–displacement table).
//! [`case`] reads the case file; [`run`] ties a case to its output folder.

// Index loops read like the equations; `!(x > 0.0)` deliberately catches NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod case;
pub mod error;
pub mod material;
pub mod mesh;
pub mod output;
pub mod particles;
pub mod plot;
pub mod run;
pub mod seed;
pub mod shape;
pub mod solver;
pub mod vtk;

pub use error::InputError;
