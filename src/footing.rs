//! What is particular to the strip footing benchmark: Prandtl's collapse
//! pressure q_u = (pi + 2) c on undrained (Tresca) clay, the two ultimate
//! loads of the benchmark read off the load-displacement curve, and the stop
//! soon after the collapse. Everything else in `mpm` is problem-agnostic.

use crate::solver::loading::{Control, StepRecord, StopReason};
use serde::{Deserialize, Serialize};

/// Prandtl's bearing capacity factor N_c of a smooth or rough strip footing
/// on Tresca soil: q_u / c = pi + 2.
pub const PI_PLUS_2: f64 = std::f64::consts::PI + 2.0;

/// A closed-form answer a case can name (`reference = "prandtl"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reference {
    /// A strip footing on Tresca clay: q_u / c = pi + 2, c the undrained
    /// strength of the loaded material.
    Prandtl,
    /// A smooth wall moved away from Tresca soil ([`crate::wall`]).
    RankineActive,
    /// A smooth wall pushed into Tresca soil ([`crate::wall`]).
    RankinePassive,
}

impl Reference {
    /// The collapse pressure over c, for a footing.
    pub fn qu_over_c(self) -> Option<f64> {
        match self {
            Reference::Prandtl => Some(PI_PLUS_2),
            _ => None,
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            Reference::Prandtl => "pi + 2",
            Reference::RankineActive => "Rankine's active thrust",
            Reference::RankinePassive => "Rankine's passive thrust",
        }
    }
}

/// The two ultimate loads of the benchmark (its section 3).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Ultimate {
    /// First pressure where ds/dq exceeds `factor` times its initial value
    /// (under displacement control: where the reaction's slope falls below
    /// 1/`factor` of the first step's, the plateau).
    pub tangent: Option<f64>,
    /// The settlement there.
    pub tangent_settlement: Option<f64>,
    /// Last pressure whose load step converged.
    pub convergence: Option<f64>,
}

/// The benchmark's tangent slope ratio defining the tangent ultimate load.
pub const TANGENT_FACTOR: f64 = 100.0;

/// Both ultimate loads of a load-displacement curve (the self-weight stage,
/// load step 0, is left out); the tangent one where ds/dq first exceeds
/// `factor` times the first step's.
pub fn ultimate(records: &[StepRecord], factor: f64) -> Ultimate {
    let steps: Vec<&StepRecord> = records.iter().filter(|r| r.load_step > 0).collect();
    let mut out = Ultimate {
        convergence: steps
            .iter()
            .filter(|r| r.converged)
            .map(|r| r.pressure)
            .next_back(),
        ..Default::default()
    };
    // the slope dq/ds against the first step's: under load control ds/dq
    // passing `factor` times its first value; under displacement control
    // the reaction's slope falling below 1/`factor` of its first, which a
    // softening reaction (dq < 0) passes too
    // A flat step must stay flat: the secants to the next CONFIRM steps
    // (those there are) must be as flat, or a pause in a climbing reaction
    // (a step that converged before the soil had yielded on) is taken for
    // the plateau. That read 5.31 for a plateau of 5.43.
    const CONFIRM: usize = 2;
    let (mut q0, mut s0) = (0.0, 0.0);
    let mut initial = None;
    for (k, r) in steps.iter().enumerate() {
        let (dq, ds) = (r.pressure - q0, r.settlement - s0);
        let slope = dq / ds;
        match initial {
            None => initial = Some(slope),
            Some(i) if i > 0.0 && ds > 0.0 && slope * factor < i => {
                let stays = steps[k + 1..].iter().take(CONFIRM).all(|n| {
                    let ds = n.settlement - r.settlement;
                    ds > 0.0 && (n.pressure - r.pressure) / ds * factor < i
                });
                if stays {
                    out.tangent = Some(r.pressure);
                    out.tangent_settlement = Some(r.settlement);
                    break;
                }
            }
            _ => {}
        }
        q0 = r.pressure;
        s0 = r.settlement;
    }
    out
}

/// Stop `after` load steps past the tangent collapse: the answer is known,
/// and the run past it (most of its time steps) is skipped.
pub fn stop_after_collapse(records: &[StepRecord], after: Option<usize>, factor: f64) -> Control {
    if let Some(after) = after
        && let Some(q) = ultimate(records, factor).tangent
        && records.iter().filter(|r| r.pressure > q).count() >= after
    {
        return Control::Stop(StopReason::Collapse { pressure: q });
    }
    Control::Continue
}

/// "q/c = 5.3800 (+4.64% against pi + 2)", or the pressure alone.
pub fn describe_load(
    q: Option<f64>,
    cohesion: Option<f64>,
    reference: Option<Reference>,
) -> String {
    match (q, cohesion) {
        (None, _) => "not reached".into(),
        (Some(q), None) => format!("{:.1} kPa", q / 1e3),
        (Some(q), Some(c)) => {
            let mut s = format!("{:.1} kPa, q/c = {:.4}", q / 1e3, q / c);
            if let Some(r) = reference
                && let Some(nc) = r.qu_over_c()
            {
                s.push_str(&format!(
                    " ({:+.2}% against {})",
                    100.0 * (q / c / nc - 1.0),
                    r.describe()
                ));
            }
            s
        }
    }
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
            newton_iterations: 0,
            cuts: 0,
            residuals: Vec::new(),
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
        let u = ultimate(&r, TANGENT_FACTOR);
        assert_eq!(u.tangent, Some(22e3));
        assert_eq!(u.convergence, Some(26e3));
        assert_eq!(
            stop_after_collapse(&r[..13], Some(2), TANGENT_FACTOR),
            Control::Continue
        );
        assert_eq!(
            stop_after_collapse(&r[..14], Some(2), TANGENT_FACTOR),
            Control::Stop(StopReason::Collapse { pressure: 22e3 })
        );
        assert_eq!(
            stop_after_collapse(&r, None, TANGENT_FACTOR),
            Control::Continue
        );
        // a reaction that peaks and softens under displacement control: its
        // plateau is the first step past the peak
        let mut r = vec![rec(0, 0.0, 0.0, true)];
        for (k, q) in [100e3, 190e3, 250e3, 260e3, 259e3, 255e3]
            .iter()
            .enumerate()
        {
            r.push(rec(k + 1, *q, 1e-3 * (k + 1) as f64, true));
        }
        assert_eq!(ultimate(&r, TANGENT_FACTOR).tangent, Some(259e3));
        // a climbing reaction that pauses for a step is not on its plateau
        let mut r = vec![rec(0, 0.0, 0.0, true)];
        for (k, q) in [100e3, 190e3, 250e3, 250.1e3, 280e3, 290e3, 290.1e3, 290.2e3]
            .iter()
            .enumerate()
        {
            r.push(rec(k + 1, *q, 1e-3 * (k + 1) as f64, true));
        }
        assert_eq!(ultimate(&r, TANGENT_FACTOR).tangent, Some(290.1e3));
    }

    #[test]
    fn loads_are_described_against_the_reference_when_there_is_one() {
        let q = Some(538e3);
        assert_eq!(
            describe_load(q, Some(100e3), Some(Reference::Prandtl)),
            "538.0 kPa, q/c = 5.3800 (+4.64% against pi + 2)"
        );
        assert_eq!(
            describe_load(q, Some(100e3), None),
            "538.0 kPa, q/c = 5.3800"
        );
        assert_eq!(describe_load(q, None, None), "538.0 kPa");
        assert_eq!(describe_load(None, None, None), "not reached");
    }
}
