//! Drivers bring the solver to equilibrium under the loads a stage set:
//! dynamic relaxation with explicit time steps here; a Newton solver would
//! be another [`Driver`].

use super::explicit::Explicit;
use super::{SolveError, Solver};
use crate::material::Material;

/// What a stage changed, for the driver's measure of equilibrium.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// The self-weight, applied at once.
    Gravity,
    /// The surface pressure raised from `from` to `to`, Pa.
    Load { from: f64, to: f64 },
}

/// How a stage ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium {
    pub converged: bool,
    /// Time steps or iterations taken.
    pub iterations: usize,
    pub force_error: f64,
    pub energy_error: f64,
}

/// Equilibrates a stage.
pub trait Driver<M: Material, const NODES: usize> {
    /// Bring `s` to equilibrium under its current loads; `stop` is asked
    /// now and then, and true ends the stage unconverged.
    fn equilibrate(
        &mut self,
        s: &mut Solver<M, NODES>,
        stage: Stage,
        stop: &dyn Fn() -> bool,
    ) -> Result<Equilibrium, SolveError>;

    /// A new stage's displacements start from zero.
    fn reset_stage(&mut self, s: &mut Solver<M, NODES>) {
        s.reset_stage();
    }

    /// The nodal velocities, for output, where the driver has them.
    fn node_velocity(&self) -> Option<&[[f64; 2]]> {
        None
    }

    /// The time step, where there is one.
    fn time_step(&self) -> Option<f64> {
        None
    }
}

/// Dynamic relaxation: explicit time steps, damped, until the force error
/// |F_ext - F_int| / |F_ext| and the energy error E_kin / W_ext are both
/// below tolerance (as in Anura3D), or `max_steps`.
#[derive(Clone, Debug)]
pub struct DynamicRelaxation {
    pub explicit: Explicit,
    pub force_tolerance: f64,
    pub energy_tolerance: f64,
    pub max_steps: usize,
}

impl<M: Material, const NODES: usize> Driver<M, NODES> for DynamicRelaxation {
    fn equilibrate(
        &mut self,
        s: &mut Solver<M, NODES>,
        _stage: Stage,
        stop: &dyn Fn() -> bool,
    ) -> Result<Equilibrium, SolveError> {
        let e = &mut self.explicit;
        let (mut fe, mut ee) = (f64::INFINITY, f64::INFINITY);
        for k in 1..=self.max_steps {
            e.step(s)?;
            fe = ratio(e.residual, e.f_ext_norm);
            // No positive work by the loads yet (a body that starts in
            // equilibrium, as from K0, barely moves): nothing to measure the
            // kinetic energy against, and the force criterion decides alone.
            ee = if e.w_ext > 0.0 {
                e.e_kin / e.w_ext
            } else {
                0.0
            };
            let done = |converged| Equilibrium {
                converged,
                iterations: k,
                force_error: fe,
                energy_error: ee,
            };
            if fe < self.force_tolerance && ee < self.energy_tolerance {
                return Ok(done(true));
            }
            if k % 256 == 0 && stop() {
                return Ok(done(false));
            }
        }
        Ok(Equilibrium {
            converged: false,
            iterations: self.max_steps,
            force_error: fe,
            energy_error: ee,
        })
    }

    fn reset_stage(&mut self, s: &mut Solver<M, NODES>) {
        s.reset_stage();
        self.explicit.w_ext = 0.0;
    }

    fn node_velocity(&self) -> Option<&[[f64; 2]]> {
        Some(&self.explicit.velocity)
    }

    fn time_step(&self) -> Option<f64> {
        Some(self.explicit.dt)
    }
}

/// a / b, with 0 / 0 = 0 (nothing applied, nothing out of balance).
fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else if a == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}
