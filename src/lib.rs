//! `mpm`: the Material Point Method for large-deformation geotechnics.
//!
//! The pipeline, one module each: [`mesh`] (Gmsh import, the built-in block)
//! → [`seed`] (material points per cell, into [`particles`]) → [`vtk`] output.

pub mod error;
pub mod mesh;
pub mod output;
pub mod particles;
pub mod seed;
pub mod shape;
pub mod vtk;

pub use error::InputError;
