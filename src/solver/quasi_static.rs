//! Quasi-static loading: self-weight first, then the pressure in steps, each
//! run to equilibrium (force and energy errors below tolerance, as in Anura3D).

use super::{Grid, SolveError, Solver};
use crate::material::Material;
use crate::mesh::Mesh;
use crate::output::run::INTERRUPTED;
use crate::particles::Particles;
use serde::Serialize;
use std::sync::atomic::Ordering;

/// One load step's outcome: a row of `load_displacement.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct StepRecord {
    /// 0 for the self-weight stage.
    pub load_step: usize,
    pub pressure: f64,
    pub settlement: f64,
    pub converged: bool,
    pub time_steps: usize,
    pub force_error: f64,
    pub energy_error: f64,
}

/// Why the loading ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Stop {
    /// Every load step up to the case's maximum converged.
    MaxLoad,
    /// A load step did not reach equilibrium within its step limit.
    NotConverged { pressure: f64 },
    /// The monitored settlement passed the case's limit.
    Settlement { limit: f64 },
    /// The self-weight stage did not reach equilibrium.
    GravityNotConverged,
    /// The solver stopped with an error.
    Error { message: String },
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// The tangent ultimate load was found, and the case asked to stop soon after.
    Collapse { pressure: f64 },
}

/// What output sees of the solver after a load step.
pub struct View<'a> {
    pub mesh: &'a Mesh,
    pub p: &'a Particles,
    pub u: &'a [[f64; 2]],
    pub grid: &'a Grid,
    pub pressure: f64,
    pub time_steps: u64,
}

/// Receives every load step (for the CSV, frames and progress).
pub trait Observer {
    fn load_step(&mut self, view: &View, record: &StepRecord) -> std::io::Result<()>;
    /// Asked after each load step; true stops the run.
    fn interrupted(&self) -> bool {
        false
    }
}

/// Tolerances and limits of the loading.
#[derive(Clone, Debug)]
pub struct Loading {
    pub force_tolerance: f64,
    pub energy_tolerance: f64,
    pub max_steps: usize,
    pub gravity: bool,
    pub increment: f64,
    pub max_pressure: f64,
    pub max_settlement: Option<f64>,
    /// Stop this many load steps after the tangent ultimate load is found.
    pub steps_after_collapse: Option<usize>,
}

impl<M: Material, const K: usize> Solver<M, K> {
    /// Run time steps until the force error |F_ext - F_int| / |F_ext| and the
    /// energy error E_kin / W_ext are both below tolerance, or `max_steps`.
    /// Returns (converged, time steps, force error, energy error).
    pub fn equilibrate(
        &mut self,
        ftol: f64,
        etol: f64,
        max_steps: usize,
    ) -> Result<(bool, usize, f64, f64), SolveError> {
        let (mut fe, mut ee) = (f64::INFINITY, f64::INFINITY);
        for k in 1..=max_steps {
            self.step()?;
            fe = ratio(self.residual, self.f_ext_norm);
            // No positive work by the loads yet (a body that starts in
            // equilibrium, as from K0, barely moves): nothing to measure the
            // kinetic energy against, and the force criterion decides alone.
            ee = if self.w_ext > 0.0 {
                self.e_kin / self.w_ext
            } else {
                0.0
            };
            if fe < ftol && ee < etol {
                return Ok((true, k, fe, ee));
            }
            if k % 256 == 0 && INTERRUPTED.load(Ordering::Relaxed) {
                return Ok((false, k, fe, ee));
            }
        }
        Ok((false, max_steps, fe, ee))
    }

    pub fn view(&self) -> View<'_> {
        View {
            mesh: &self.mesh,
            p: &self.p,
            u: &self.u,
            grid: &self.grid,
            pressure: self.pressure,
            time_steps: self.steps,
        }
    }

    /// The whole loading: self-weight, then pressure steps until the maximum,
    /// a step that does not converge, or the settlement limit.
    pub fn run_loading(
        &mut self,
        l: &Loading,
        obs: &mut dyn Observer,
    ) -> std::io::Result<(Vec<StepRecord>, Stop)> {
        let mut records = Vec::new();
        // The stages: 0 is the self-weight, then the pressure steps.
        let n = if l.increment > 0.0 {
            (l.max_pressure / l.increment + 1e-9).floor() as usize
        } else {
            0
        };
        let first = if l.gravity { 0 } else { 1 };
        for k in first..=n {
            self.pressure = k as f64 * l.increment.max(0.0);
            let r = match self.equilibrate(l.force_tolerance, l.energy_tolerance, l.max_steps) {
                Ok(r) => r,
                Err(e) => {
                    return Ok((
                        records,
                        Stop::Error {
                            message: e.to_string(),
                        },
                    ));
                }
            };
            let rec = StepRecord {
                load_step: k,
                pressure: self.pressure,
                settlement: self.settlement(),
                converged: r.0,
                time_steps: r.1,
                force_error: r.2,
                energy_error: r.3,
            };
            obs.load_step(&self.view(), &rec)?;
            let settlement = rec.settlement;
            records.push(rec);
            if obs.interrupted() {
                return Ok((records, Stop::Interrupted));
            }
            match (k, r.0) {
                (0, false) => return Ok((records, Stop::GravityNotConverged)),
                // Settlements count from the end of the self-weight stage.
                (0, true) => self.reset_stage(),
                (_, false) => {
                    return Ok((
                        records,
                        Stop::NotConverged {
                            pressure: self.pressure,
                        },
                    ));
                }
                _ => {}
            }
            if let Some(limit) = l.max_settlement
                && k > 0
                && settlement > limit
            {
                return Ok((records, Stop::Settlement { limit }));
            }
            if let Some(after) = l.steps_after_collapse
                && let Some(q) = ultimate(&records).tangent
                && records.iter().filter(|r| r.pressure > q).count() >= after
            {
                return Ok((records, Stop::Collapse { pressure: q }));
            }
        }
        Ok((records, Stop::MaxLoad))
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

/// The two ultimate loads of the benchmark (section 3).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Ultimate {
    /// First pressure where ds/dq exceeds 100 times its initial elastic value.
    pub tangent: Option<f64>,
    /// Last pressure whose load step converged.
    pub convergence: Option<f64>,
}

/// Tangent slope ratio defining the tangent ultimate load.
pub const TANGENT_FACTOR: f64 = 100.0;

pub fn ultimate(records: &[StepRecord]) -> Ultimate {
    let steps: Vec<&StepRecord> = records.iter().filter(|r| r.load_step > 0).collect();
    let mut out = Ultimate {
        convergence: steps
            .iter()
            .filter(|r| r.converged)
            .map(|r| r.pressure)
            .next_back(),
        ..Default::default()
    };
    let (mut q0, mut s0) = (0.0, 0.0);
    let mut initial = None;
    for r in steps {
        let slope = (r.settlement - s0) / (r.pressure - q0);
        match initial {
            None => initial = Some(slope),
            Some(i) if slope > TANGENT_FACTOR * i && i > 0.0 => {
                out.tangent = Some(r.pressure);
                break;
            }
            _ => {}
        }
        q0 = r.pressure;
        s0 = r.settlement;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(k: usize, q: f64, s: f64, ok: bool) -> StepRecord {
        StepRecord {
            load_step: k,
            pressure: q,
            settlement: s,
            converged: ok,
            time_steps: 1,
            force_error: 0.0,
            energy_error: 0.0,
        }
    }

    #[test]
    fn ultimate_loads_from_a_curve() {
        // linear at 1e-6 m/Pa up to 10 steps, then 200 times softer
        let mut r = vec![rec(0, 0.0, 0.0, true)];
        let mut s = 0.0;
        for k in 1..=15 {
            s += if k <= 10 { 2e-3 } else { 0.4 };
            r.push(rec(k, 2e3 * k as f64, s, k < 14));
        }
        let u = ultimate(&r);
        assert_eq!(u.tangent, Some(22e3));
        assert_eq!(u.convergence, Some(26e3));
    }
}
