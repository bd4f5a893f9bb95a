//! The ultimate load of a load–settlement curve, read from states in
//! equilibrium only. Every run, table and script takes it from here.
//!
//! Under load control it is the limit load: the highest pressure in
//! equilibrium before the collapse, bracketed up to the lowest pressure
//! past it. The collapse is the first of:
//! - a step that finds no equilibrium at its smallest cut;
//! - a run-away: a converged step that settled by more than
//!   `runaway_factor` times the elastic settlement under its whole
//!   pressure, after which the soil carried load again (in large
//!   deformation the footing has sunk in, and the soil stiffens). That
//!   later load is reported beside the limit, not taken for it. Run-away
//!   steps that end in no equilibrium are the collapse's last approach
//!   (small strain has no stiffening): the limit is then the last of them;
//! - the step that passed the settlement stop.
//!
//! The loading bisects a step that fails or runs away down to the bracket
//! tolerance ([`super::loading::Cutting`]), so the bracket is that narrow.
//! Under displacement control the ultimate load is the reaction's plateau.
//! The benchmark's tangent criterion is read beside it.

use super::loading::{Control, Driven, StepRecord, StopReason};
use serde::Serialize;

/// How the curve is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The tangent ultimate load: where ds/dq first passes this many times
    /// the first load step's (under displacement control, where the
    /// reaction's slope falls below its inverse).
    pub tangent_factor: f64,
    /// A converged step that settles by more than this many times the
    /// elastic settlement under its whole pressure has run away.
    pub runaway_factor: f64,
}

/// The benchmark's slope ratio for the tangent ultimate load.
pub const TANGENT_FACTOR: f64 = 100.0;

/// A run-away's settlement, in elastic settlements of the whole pressure.
/// A mechanism that forms inside one step moves a footing by a good part
/// of its width, tens to hundreds of elastic settlements, at any step
/// size. A smooth curve needs ds/dq of 10 q / dq times the elastic slope:
/// 1e4 times in a step of 0.1% of q, which a small-strain solve reaches
/// within 0.02% of its limit load.
pub const RUNAWAY_FACTOR: f64 = 10.0;

impl Default for Reading {
    fn default() -> Self {
        Reading {
            tangent_factor: TANGENT_FACTOR,
            runaway_factor: RUNAWAY_FACTOR,
        }
    }
}

/// Whether a load step to pressure `q` that settled by `ds` ran away,
/// against the elastic settlement per unit pressure `initial`.
pub fn runs_away(initial: f64, q: f64, ds: f64, factor: f64) -> bool {
    initial > 0.0 && ds > factor * initial * q
}

/// What ended the curve's stable part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Definition {
    /// The next step found no equilibrium, at its smallest cut.
    NoEquilibrium,
    /// The next step ran away.
    RunAway,
    /// The next step passed the settlement stop.
    SettlementLimit,
    /// Displacement control: the reaction's plateau, where its slope fell
    /// below 1 / `tangent_factor` of the first step's.
    Plateau,
}

impl Definition {
    pub fn describe(self) -> &'static str {
        match self {
            Definition::NoEquilibrium => "the highest pressure in equilibrium: none past it",
            Definition::RunAway => "the highest pressure in equilibrium before a run-away",
            Definition::SettlementLimit => "the highest pressure before the settlement stop",
            Definition::Plateau => "the reaction's plateau",
        }
    }
}

/// The ultimate loads of a curve.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Ultimate {
    /// The limit load (load control) or the plateau (displacement control), Pa.
    pub limit: Option<f64>,
    /// The settlement there, m.
    pub limit_settlement: Option<f64>,
    /// Where the limit lies: from `limit` up to the lowest pressure past
    /// the collapse (None above where the run never went past it).
    pub bracket: Option<[Option<f64>; 2]>,
    pub definition: Option<Definition>,
    /// The benchmark's tangent criterion, Pa, and the settlement there.
    pub tangent: Option<f64>,
    pub tangent_settlement: Option<f64>,
    /// After a run-away, the highest pressure carried in equilibrium later
    /// and its settlement: the soil stiffening again in large deformation.
    pub after_run_away: Option<[f64; 2]>,
    /// The index in the records of the step that decided the collapse
    /// (the run-away, the plateau): the steps after it are past it.
    pub decided_at: Option<usize>,
}

/// A plateau holds over the two steps after it: one flat step of a
/// climbing reaction can be a pause, a step that converged before the
/// soil yielded on.
const PLATEAU_CONFIRM: usize = 2;

/// Both ultimate loads of `records` (the self-weight stage, load step 0,
/// and any unconverged record left out), the run having ended for `stop`.
pub fn ultimate(
    records: &[StepRecord],
    stop: Option<&StopReason>,
    driven: Driven,
    reading: Reading,
) -> Ultimate {
    let steps: Vec<(usize, &StepRecord)> = records
        .iter()
        .enumerate()
        .filter(|(_, r)| r.load_step > 0 && r.converged)
        .collect();
    match driven {
        Driven::Pressure => load_control(&steps, stop, reading),
        Driven::Settlement => plateau(&steps, reading.tangent_factor),
    }
}

fn load_control(
    steps: &[(usize, &StepRecord)],
    stop: Option<&StopReason>,
    reading: Reading,
) -> Ultimate {
    let mut out = Ultimate::default();
    let Some(&(_, first)) = steps.first() else {
        return out;
    };
    let initial = first.settlement / first.pressure;
    let away = |w: &[(usize, &StepRecord)]| {
        let ds = w[1].1.settlement - w[0].1.settlement;
        runs_away(initial, w[1].1.pressure, ds, reading.runaway_factor)
    };
    for w in steps.windows(2) {
        let (a, b) = (w[0].1, w[1].1);
        let (dq, ds) = (b.pressure - a.pressure, b.settlement - a.settlement);
        if dq > 0.0 && ds > reading.tangent_factor * initial * dq {
            out.tangent = Some(b.pressure);
            out.tangent_settlement = Some(b.settlement);
            break;
        }
    }
    let last = steps.len() - 1;
    if let Some(n) = (1..=last).find(|&n| away(&steps[n - 1..=n])) {
        // the run-aways from n on, and whether the soil carried load after
        let chain_end = (n..=last)
            .take_while(|&m| away(&steps[m - 1..=m]))
            .last()
            .expect("n itself");
        // The soil carried load after the run-away, or the run ended past
        // it at its maximum or the settlement stop. Undecided while the run
        // goes on (the next step tells), and where it was interrupted.
        let ended_past = matches!(
            stop,
            Some(StopReason::MaxLoad | StopReason::Settlement { .. } | StopReason::Collapse { .. })
        );
        let decided = chain_end < last || ended_past;
        if decided {
            let ((_, a), (k, b)) = (steps[n - 1], steps[n]);
            out.limit = Some(a.pressure);
            out.limit_settlement = Some(a.settlement);
            out.bracket = Some([Some(a.pressure), Some(b.pressure)]);
            out.definition = Some(Definition::RunAway);
            out.decided_at = Some(k);
            out.after_run_away = steps[n + 1..]
                .iter()
                .map(|(_, r)| [r.pressure, r.settlement])
                .max_by(|a, b| a[0].total_cmp(&b[0]));
            return out;
        }
    }
    let (_, end) = steps[last];
    match stop {
        Some(StopReason::NotConverged { pressure }) => {
            out.limit = Some(end.pressure);
            out.limit_settlement = Some(end.settlement);
            out.bracket = Some([Some(end.pressure), Some(*pressure)]);
            out.definition = Some(Definition::NoEquilibrium);
        }
        Some(StopReason::Settlement { .. }) if last > 0 => {
            let (_, before) = steps[last - 1];
            out.limit = Some(before.pressure);
            out.limit_settlement = Some(before.settlement);
            out.bracket = Some([Some(before.pressure), Some(end.pressure)]);
            out.definition = Some(Definition::SettlementLimit);
        }
        _ => {}
    }
    out
}

/// Stop `after` load steps past the collapse, once it is decided: the
/// answer is known, and the run past it (most of its time) is skipped.
pub fn stop_after_collapse(
    records: &[StepRecord],
    after: Option<usize>,
    driven: Driven,
    reading: Reading,
) -> Control {
    let u = ultimate(records, None, driven, reading);
    match (after, u.decided_at, u.limit) {
        (Some(after), Some(k), Some(q)) if records.len() - 1 - k >= after => {
            Control::Stop(StopReason::Collapse { pressure: q })
        }
        _ => Control::Continue,
    }
}

/// Displacement control: the first step where the reaction's slope falls
/// below 1 / `factor` of the first step's (a softening reaction passes
/// too), held over the steps after it.
fn plateau(steps: &[(usize, &StepRecord)], factor: f64) -> Ultimate {
    let mut out = Ultimate::default();
    let Some(&(_, first)) = steps.first() else {
        return out;
    };
    let initial = first.pressure / first.settlement;
    if !(initial > 0.0) {
        return out;
    }
    let flat = |a: &StepRecord, b: &StepRecord| {
        let ds = b.settlement - a.settlement;
        ds > 0.0 && (b.pressure - a.pressure) / ds * factor < initial
    };
    for (n, w) in steps.windows(2).enumerate() {
        let ((_, a), (k, r)) = (w[0], w[1]);
        let after = &steps[n + 2..];
        if flat(a, r)
            && after.len() >= PLATEAU_CONFIRM
            && after[..PLATEAU_CONFIRM].iter().all(|(_, x)| flat(r, x))
        {
            out.limit = Some(r.pressure);
            out.limit_settlement = Some(r.settlement);
            out.tangent = out.limit;
            out.tangent_settlement = out.limit_settlement;
            out.definition = Some(Definition::Plateau);
            out.decided_at = Some(k);
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(k: usize, q: f64, s: f64) -> StepRecord {
        StepRecord {
            load_step: k,
            pressure: q,
            settlement: s,
            converged: true,
            time_steps: 1,
            force_error: 0.0,
            energy_error: 0.0,
            newton_iterations: 0,
            cuts: 0,
            residuals: Vec::new(),
        }
    }

    /// Self-weight, then a curve through the (pressure, settlement) points.
    fn curve(points: &[(f64, f64)]) -> Vec<StepRecord> {
        let mut r = vec![rec(0, 0.0, 0.0)];
        for (k, &(q, s)) in points.iter().enumerate() {
            r.push(rec(k + 1, q, s));
        }
        r
    }

    fn load(r: &[StepRecord], stop: StopReason) -> Ultimate {
        ultimate(r, Some(&stop), Driven::Pressure, Reading::default())
    }

    #[test]
    fn a_sharp_collapse_is_the_last_pressure_in_equilibrium_bracketed_by_the_failure() {
        // linear at 1e-6 m/Pa, softening to 200 times that, then no
        // equilibrium at 12 kPa
        let mut p = Vec::new();
        let mut s = 0.0;
        for k in 1..=11 {
            s += if k <= 8 { 1e-3 } else { 0.2 };
            p.push((1e3 * k as f64, s));
        }
        let r = curve(&p);
        let u = load(&r, StopReason::NotConverged { pressure: 12e3 });
        assert_eq!(u.limit, Some(11e3));
        assert_eq!(u.bracket, Some([Some(11e3), Some(12e3)]));
        assert_eq!(u.definition, Some(Definition::NoEquilibrium));
        assert_eq!(u.tangent, Some(9e3));
        assert_eq!(u.tangent_settlement, Some(8e-3 + 0.2));
        // had the run ended at its maximum load, the run-away from 8 kPa
        // on would be the collapse; interrupted, nothing is decided
        let u = load(&r, StopReason::MaxLoad);
        assert_eq!(u.limit, Some(8e3));
        assert_eq!(u.definition, Some(Definition::RunAway));
        assert_eq!(load(&r, StopReason::Interrupted).limit, None);
    }

    #[test]
    fn unconverged_records_are_never_read() {
        let mut r = curve(&[(1e3, 1e-3), (2e3, 2e-3), (3e3, 3e-3)]);
        let mut bad = rec(4, 4e3, 10.0);
        bad.converged = false;
        r.push(bad);
        let u = load(&r, StopReason::NotConverged { pressure: 4e3 });
        assert_eq!(u.limit, Some(3e3));
        assert_eq!(u.tangent, None);
        assert_eq!(u.bracket, Some([Some(3e3), Some(4e3)]));
    }

    #[test]
    fn a_run_away_followed_by_stiffening_is_the_collapse_and_is_reported() {
        // 5.28 at 10.6 mm, a jump of 171 mm to 5.32, then stiff again up
        // to 5.44 and no equilibrium at 5.48 (the 2 kPa run of issue 23)
        let c = 50e3;
        let mut p: Vec<(f64, f64)> = (1..=132)
            .map(|k| (2e3 * k as f64, 2.6e-5 * k as f64))
            .collect();
        p[131].1 = 10.6e-3;
        p.push((5.32 * c, 0.1819));
        p.push((5.36 * c, 0.1821));
        p.push((5.40 * c, 0.1829));
        p.push((5.44 * c, 0.1877));
        let r = curve(&p);
        let u = load(&r, StopReason::NotConverged { pressure: 5.48 * c });
        assert_eq!(u.definition, Some(Definition::RunAway));
        assert_eq!(u.limit, Some(264e3));
        assert_eq!(u.bracket, Some([Some(264e3), Some(5.32 * c)]));
        assert_eq!(u.after_run_away, Some([5.44 * c, 0.1877]));
        assert_eq!(u.decided_at, Some(133));
    }

    #[test]
    fn a_steep_rising_curve_is_no_collapse() {
        // a footing pushed ever deeper: soft, but stiffening, never flat
        let p: Vec<(f64, f64)> = (1..=60)
            .map(|k| {
                let q = 1e3 * k as f64;
                (q, 1e-6 * q + 1e-12 * q * q)
            })
            .collect();
        let u = load(&curve(&p), StopReason::MaxLoad);
        assert_eq!(u.limit, None);
        assert_eq!(u.definition, None);
    }

    #[test]
    fn the_stop_after_the_collapse_counts_steps_past_it() {
        // a plateau at 3 mm, then a softening reaction: no step carries
        // more than the plateau, and the stop still comes
        let p: Vec<(f64, f64)> = [100e3, 190e3, 250e3, 249e3, 247e3, 246e3, 245e3, 244e3]
            .iter()
            .enumerate()
            .map(|(k, &q)| (q, 1e-3 * (k + 1) as f64))
            .collect();
        let r = curve(&p);
        let at = |n: usize, after| {
            stop_after_collapse(&r[..n], after, Driven::Settlement, Reading::default())
        };
        // the plateau (step 4) is held by steps 5 and 6, which are the two
        // steps past it
        assert_eq!(at(6, Some(2)), Control::Continue);
        assert_eq!(
            at(7, Some(2)),
            Control::Stop(StopReason::Collapse { pressure: 249e3 })
        );
        assert_eq!(at(7, Some(3)), Control::Continue);
        assert_eq!(at(9, None), Control::Continue);
    }

    #[test]
    fn the_settlement_stop_brackets_from_the_step_before() {
        let r = curve(&[(1e3, 1e-3), (2e3, 2e-3), (3e3, 3e-3), (4e3, 4e-3)]);
        let u = load(&r, StopReason::Settlement { limit: 3.5e-3 });
        assert_eq!(u.limit, Some(3e3));
        assert_eq!(u.bracket, Some([Some(3e3), Some(4e3)]));
        assert_eq!(u.definition, Some(Definition::SettlementLimit));
    }

    #[test]
    fn plateaus_under_displacement_control() {
        let settle = |q: &[f64]| {
            let p: Vec<(f64, f64)> = q
                .iter()
                .enumerate()
                .map(|(k, &q)| (q, 1e-3 * (k + 1) as f64))
                .collect();
            ultimate(&curve(&p), None, Driven::Settlement, Reading::default())
        };
        // a reaction that peaks and softens: the first step past the peak
        let u = settle(&[100e3, 190e3, 250e3, 260e3, 259e3, 255e3, 254e3]);
        assert_eq!(u.limit, Some(259e3));
        assert_eq!(u.definition, Some(Definition::Plateau));
        // a climbing reaction that pauses for a step is not on its plateau
        let u = settle(&[
            100e3, 190e3, 250e3, 250.1e3, 280e3, 290e3, 290.1e3, 290.2e3, 290.3e3,
        ]);
        assert_eq!(u.limit, Some(290.1e3));
        // a flat last step with nothing after it is not yet a plateau
        let u = settle(&[100e3, 190e3, 250e3, 250.1e3]);
        assert_eq!(u.limit, None);
    }
}
