//! `summary.json` and the lines `mpm run` ends with.

use crate::footing::{Reference, describe_load};
use crate::solver::StopReason;
use serde::Serialize;

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub title: String,
    pub case: String,
    pub cells: usize,
    pub nodes: usize,
    pub cell_type: String,
    pub particles: usize,
    pub particles_per_cell: usize,
    /// The explicit time step, s.
    pub dt: Option<f64>,
    /// "explicit" or "implicit".
    pub scheme: crate::case::Scheme,
    /// Implicit: seconds in the stress update (with the residual),
    /// assembly, factorisation, solve and the rest.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub phase_seconds: std::collections::BTreeMap<String, f64>,
    /// The c of q/c: the undrained strength of the first Tresca material.
    pub cohesion: Option<f64>,
    /// The closed form the case names.
    pub reference: Option<Reference>,
    /// q_u (tangent) / c: the headline figure.
    pub qu_over_c: Option<f64>,
    /// Relative error of `qu_over_c` against the reference.
    pub qu_error: Option<f64>,
    pub qu_tangent_kpa: Option<f64>,
    pub qu_convergence_kpa: Option<f64>,
    pub qu_convergence_over_c: Option<f64>,
    pub settlement_m: f64,
    /// Index of the monitored particle in the particle frames.
    pub monitor_particle: usize,
    pub load_steps: usize,
    /// Explicit time steps (0 for implicit).
    pub time_steps: u64,
    /// Newton iterations, with those of steps that were cut (0 for explicit).
    pub newton_iterations: u64,
    /// Times the particles were put back in cell order in memory.
    pub particle_reorders: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub output_seconds: f64,
    pub stop: StopReason,
    pub threads: usize,
    /// Things about the case a user should know (e.g. hourglass-prone integration).
    pub warnings: Vec<String>,
    /// q_u (tangent) is where ds/dq passes this many times the first slope.
    pub tangent_factor: f64,
    /// The settlement at which q_u (tangent) is reached, m.
    pub qu_settlement_m: Option<f64>,
    /// "load" (pressure steps) or "displacement" (settlement steps).
    pub control: String,
    /// Each body's force and displacement at the end.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<crate::output::folder::BodyState>,
    /// A wall's thrust against Rankine's.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub wall: Option<crate::wall::Thrust>,
}

impl Summary {
    /// The lines printed at the end of a run.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let q =
            |kpa: Option<f64>| describe_load(kpa.map(|q| q * 1e3), self.cohesion, self.reference);
        let at = self
            .qu_settlement_m
            .map_or(String::new(), |s| format!(", at a settlement of {s:.4} m"));
        let (first, second, settled) = if self.control == "displacement" {
            (
                format!(
                    "ultimate load q_u (plateau, dq/ds < 1/{} of the first step's)",
                    self.tangent_factor
                ),
                "reaction at the last converged step".to_string(),
                "settlement of the footing",
            )
        } else {
            (
                format!(
                    "ultimate load q_u (tangent, ds/dq > {}x initial)",
                    self.tangent_factor
                ),
                "ultimate load q_u (last converged step)".to_string(),
                "settlement at the monitored point",
            )
        };
        let w = first.len();
        s.push_str(&format!("{first}: {}{at}\n", q(self.qu_tangent_kpa)));
        let pad = w.saturating_sub(second.len()) + 1;
        s.push_str(&format!(
            "{second}:{:pad$}{}\n",
            "",
            q(self.qu_convergence_kpa)
        ));
        s.push_str(&format!("{settled}: {:.4} m\n", self.settlement_m));
        let stop = match &self.stop {
            StopReason::MaxLoad => "the maximum load was reached".to_string(),
            StopReason::NotConverged { pressure } => format!(
                "the load step at {:.1} kPa did not converge",
                pressure / 1e3
            ),
            StopReason::Settlement { limit } => format!("the settlement passed {limit} m"),
            StopReason::GravityNotConverged => "the self-weight stage did not converge".into(),
            StopReason::Error { message } => format!("error: {message}"),
            StopReason::Interrupted => "interrupted".into(),
            StopReason::Collapse { pressure } => format!(
                "the tangent collapse at {:.1} kPa was found (stop.steps_after_collapse)",
                pressure / 1e3
            ),
        };
        if let Some(w) = &self.wall {
            s.push_str(&format!(
                "thrust on the wall: {:.2} kN/m, against {}: {:.2} kN/m ({:+.2}%)\n",
                w.thrust_kn_per_m,
                self.reference.map_or("Rankine", |r| r.describe()),
                w.rankine_kn_per_m,
                100.0 * w.thrust_error
            ));
        }
        s.push_str(&format!("stopped because {stop}\n"));
        let dt = self
            .dt
            .map_or(String::new(), |dt| format!(" (dt {dt:.3e} s)"));
        if self.scheme == crate::case::Scheme::Implicit {
            s.push_str(&format!(
                "{} load steps, {} Newton iterations, {} particles, {:.2} s wall\n",
                self.load_steps, self.newton_iterations, self.particles, self.wall_seconds
            ));
        } else {
            s.push_str(&format!(
                "{} load steps, {} time steps{dt}, {} particles, {:.2} s wall, {:.2e} particle-steps/s\n",
                self.load_steps, self.time_steps, self.particles, self.wall_seconds, self.particle_steps_per_second
            ));
        }
        s
    }
}
