//! The MPM solver, independent of any file format:
//! - [`problem`]: what to solve, in plain data;
//! - [`state`]: the solver state every driver shares, [`boundary`] its loads,
//!   [`kinematics`] the update from nodal displacements to the particles;
//! - [`explicit`]: the explicit time step (Eq. 10-16), with [`contact`]
//!   against rigid bodies, and a [`moving_mesh`] that follows a driven one;
//! - [`driver`]: bringing a stage to equilibrium (dynamic relaxation);
//! - [`implicit`]: Newton's method on the grid instead, its correction by
//!   [`linear`] (GMRES, [`krylov`], on factors from [`sparse`]);
//! - [`loading`]: quasi-static load stepping, reported to an observer;
//! - [`dynamic`]: a dynamic analysis, the explicit step in real time;
//! - [`strength`]: the factor of safety by strength reduction;
//! - [`evs`], [`mean_dilatation`]: against locking, enhanced volumetric
//!   strain (the paper's) and the cell's mean dilatation (for dilatant flow);
//! - [`layout`], [`locate`], [`reorder`], [`par`]: the active cells and
//!   scatter blocks, cell search, particles kept in cell order,
//!   deterministic parallel loops.

pub mod arc_length;
pub mod boundary;
pub mod checkpoint;
pub mod contact;
pub mod driver;
pub mod dynamic;
pub mod evs;
pub mod explicit;
pub mod implicit;
pub mod kinematics;
pub mod krylov;
pub mod layout;
pub mod limit;
pub mod linear;
pub mod loading;
pub mod locate;
pub mod mean_dilatation;
pub mod moving_mesh;
pub mod packing;
pub mod par;
pub mod problem;
pub mod reorder;
pub mod snapshot;
pub mod sparse;
pub mod state;
pub mod strength;

pub use driver::{Criterion, Driver, DynamicRelaxation, Equilibrium, Stage};
pub use explicit::{Damping, Explicit};
pub use implicit::{Newton, NewtonSettings};
pub use layout::Layout;
pub use loading::{Control, Driven, Loading, Observer, StepRecord, StopReason, View};
pub use problem::{
    Dashpot, Formulation, Gravity, InitialStress, LoadOn, Mode, PrescribedSettlement, Problem,
    SideWalls, SurfaceLoad,
};
pub use state::{Grid, Solver};

/// Why a run stopped early with an error, with where it happened.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SolveError {
    /// A particle moved outside the mesh.
    #[error(
        "particle {particle} left the mesh at ({:.6}, {:.6}) in time step {step}: enlarge the mesh where the soil goes",
        x[0],
        x[1]
    )]
    LeftMesh {
        particle: usize,
        x: [f64; 2],
        step: u64,
    },
    /// The implicit tangent could not be factored in the first stage.
    #[error(
        "the tangent stiffness is singular in {stage}: the material can move without straining; check that the fixities hold every body"
    )]
    Singular { stage: &'static str },
    /// NaN, infinity or a velocity past physical sense.
    #[error("numerical blow-up in time step {step}: {what}")]
    Blowup { step: u64, what: String },
    #[error("in time step {step}: {source}")]
    MovingMesh {
        step: u64,
        #[source]
        source: moving_mesh::MovingMeshError,
    },
}

/// A problem the solver cannot start on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetupError {
    #[error("no particles: no cell belongs to a material group")]
    NoParticles,
    #[error("a particle has material {0}, which is not among the materials")]
    NoMaterial(usize),
    #[error("load {group:?}: edge {a}-{b} is not an edge of a cell holding material")]
    LoadEdge { group: String, a: u64, b: u64 },
    #[error("load: {0}")]
    Load(String),
    #[error("a random strength field on material {0}, whose model has no strength")]
    NoStrength(usize),
    #[error("{0}")]
    MovingMesh(String),
}
