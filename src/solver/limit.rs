//! The ultimate load of a load–settlement curve, read from states in
//! equilibrium only. Every run, table and script takes it from here.
//!
//! Under load control it is the limit load: the highest pressure in
//! equilibrium before the collapse, bracketed up to the lowest pressure
//! past it.
//! - In small strain the collapse is a step that finds no equilibrium at
//!   its smallest cut: past the limit of a perfectly plastic solve there is
//!   none, and before it every step converges, however steep.
//! - In large deformation the soil under a sinking footing carries more
//!   (it is pushed in and heaves), and the curve has no limit: the collapse
//!   is where it turns, the first step whose ds/dq passes `tangent_factor`
//!   times the elastic slope, the benchmark's criterion, bisected. What the
//!   soil carried after it is reported beside the limit, not taken for it.
//! - Either way, the step that passed the settlement stop.
//!
//! The loading bisects a step that fails, or the first steep one, down to
//! the bracket tolerance ([`super::loading::Cutting`]): the bracket is that
//! narrow. Under displacement control the ultimate load is the reaction's
//! plateau. The benchmark's tangent criterion, read at the steps as they
//! came, stands beside it.

use super::loading::{Control, Driven, StepRecord, StopReason, steeper};
use serde::Serialize;

/// How the curve is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The tangent ultimate load: where ds/dq first passes this many times
    /// the first load step's (under displacement control, where the
    /// reaction's slope falls below its inverse); in large deformation, the
    /// collapse.
    pub tangent_factor: f64,
    /// Particles move (large deformation): the curve may rise again after
    /// the collapse.
    pub large_deformation: bool,
    /// The curve was followed by arc-length steps ([`super::arc_length`]).
    pub arc_length: bool,
}

/// The benchmark's slope ratio for the tangent ultimate load.
pub const TANGENT_FACTOR: f64 = 100.0;

impl Default for Reading {
    fn default() -> Self {
        Reading {
            tangent_factor: TANGENT_FACTOR,
            large_deformation: true,
            arc_length: false,
        }
    }
}

/// What ended the curve's stable part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Definition {
    /// The next step found no equilibrium, at its smallest cut.
    NoEquilibrium,
    /// The next step was steep (large deformation): the collapse began.
    RunAway,
    /// The next step passed the settlement stop.
    SettlementLimit,
    /// Displacement control: the reaction's plateau, where its slope fell
    /// below 1 / `tangent_factor` of the first step's.
    Plateau,
    /// Arc-length: the highest pressure on the curve, past its plateau.
    Peak,
}

impl Definition {
    pub fn describe(self) -> &'static str {
        match self {
            Definition::NoEquilibrium => "the highest pressure in equilibrium: none past it",
            Definition::RunAway => "the highest pressure in equilibrium before the curve turned",
            Definition::SettlementLimit => "the highest pressure before the settlement stop",
            Definition::Plateau => "the reaction's plateau",
            Definition::Peak => {
                "the highest pressure in equilibrium, the curve flat or falling past it"
            }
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
    /// After the collapse, the highest pressure carried in equilibrium later
    /// and its settlement: the soil stiffening again in large deformation.
    pub after_run_away: Option<[f64; 2]>,
    /// The index in the records of the step that decided the collapse
    /// (the run-away, the plateau): the steps after it are past it.
    pub decided_at: Option<usize>,
}

/// A plateau holds over the two steps after it, and over twice the first
/// step's settlement: one flat step of a climbing reaction can be a pause,
/// a step that converged before the soil yielded on, and steps cut small
/// can all fall in one pause (a non-associated flow's wavering curve).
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
        Driven::Pressure if reading.arc_length && !reading.large_deformation => {
            arc(&steps, stop, reading)
        }
        Driven::Pressure => load_control(&steps, stop, reading),
        Driven::Settlement => plateau(&steps, reading.tangent_factor),
    }
}

/// Arc-length in small strain: the highest pressure in equilibrium, once
/// the curve has flattened as a plateau does under displacement control
/// (a curve falling past a peak counts as flat), or where the arc found
/// no equilibrium on. (In large deformation it is read where the curve
/// turns, as under load control: the arc's steps near the turn are short
/// in pressure, the bracket.)
fn arc(steps: &[(usize, &StepRecord)], stop: Option<&StopReason>, reading: Reading) -> Ultimate {
    let mut out = plateau(steps, reading.tangent_factor);
    let ended = matches!(stop, Some(StopReason::NotConverged { .. }));
    let top = steps
        .iter()
        .map(|(_, r)| r)
        .max_by(|a, b| a.pressure.total_cmp(&b.pressure));
    if let Some(top) = top.filter(|_| out.definition.is_some() || ended) {
        out.definition = Some(if out.definition.is_some() {
            Definition::Peak
        } else {
            Definition::NoEquilibrium
        });
        out.limit = Some(top.pressure);
        out.limit_settlement = Some(top.settlement);
    }
    out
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
    let steep = |w: &[(usize, &StepRecord)], factor: f64| {
        let (a, b) = (w[0].1, w[1].1);
        steeper(
            initial,
            b.pressure - a.pressure,
            b.settlement - a.settlement,
            factor,
        )
    };
    if let Some(w) = steps.windows(2).find(|w| steep(w, reading.tangent_factor)) {
        out.tangent = Some(w[1].1.pressure);
        out.tangent_settlement = Some(w[1].1.settlement);
    }
    let last = steps.len() - 1;
    if reading.large_deformation
        && let Some(n) = (1..=last).find(|&n| steep(&steps[n - 1..=n], reading.tangent_factor))
    {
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
/// too), held over the steps after it: at least [`PLATEAU_CONFIRM`], and
/// as many as span twice the first step's settlement.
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
    let span = 2.0 * first.settlement;
    for (n, w) in steps.windows(2).enumerate() {
        let ((_, a), (k, r)) = (w[0], w[1]);
        let after = &steps[n + 2..];
        // the confirming steps: PLATEAU_CONFIRM, and on to the span
        let reach = after
            .iter()
            .position(|(_, x)| x.settlement - r.settlement >= span * (1.0 - 1e-9))
            .map(|i| (i + 1).max(PLATEAU_CONFIRM));
        if flat(a, r)
            && reach.is_some_and(|m| m <= after.len() && after[..m].iter().all(|(_, x)| flat(r, x)))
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
            footing_settlement: None,
            loaded_width: None,
            heave: 0.0,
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

    fn read(r: &[StepRecord], stop: StopReason, large: bool) -> Ultimate {
        let reading = Reading {
            large_deformation: large,
            ..Reading::default()
        };
        ultimate(r, Some(&stop), Driven::Pressure, reading)
    }

    fn load(r: &[StepRecord], stop: StopReason) -> Ultimate {
        read(r, stop, false)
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
        assert_eq!(u.limit_settlement, Some(s));
        assert_eq!(u.bracket, Some([Some(11e3), Some(12e3)]));
        assert_eq!(u.definition, Some(Definition::NoEquilibrium));
        assert_eq!(u.tangent, Some(9e3));
        assert_eq!(u.tangent_settlement, Some(8e-3 + 0.2));
        // in large deformation the curve turned at 9 kPa: the collapse
        // began there, whatever came after
        let u = read(&r, StopReason::NotConverged { pressure: 12e3 }, true);
        assert_eq!(u.limit, Some(8e3));
        assert_eq!(u.bracket, Some([Some(8e3), Some(9e3)]));
        assert_eq!(u.definition, Some(Definition::RunAway));
        assert_eq!(u.after_run_away, Some([11e3, s]));
        // the run ended otherwise: no collapse was seen
        assert_eq!(load(&r, StopReason::MaxLoad).limit, None);
        assert_eq!(load(&r, StopReason::Interrupted).limit, None);
    }

    #[test]
    fn unconverged_records_are_never_read() {
        let mut r = curve(&[(1e3, 1e-3), (2e3, 2e-3), (3e3, 3e-3)]);
        let mut bad = rec(4, 4e3, 10.0);
        bad.converged = false;
        r.push(bad);
        for large in [false, true] {
            let u = read(&r, StopReason::NotConverged { pressure: 4e3 }, large);
            assert_eq!(u.limit, Some(3e3));
            assert_eq!(u.tangent, None);
            assert_eq!(u.bracket, Some([Some(3e3), Some(4e3)]));
        }
    }

    /// The 2 kPa run of issue 23 (c = 50 kPa): elastic at 1.3e-8 m/Pa, 5.28
    /// at 10.6 mm, a jump of 171 mm to 5.32, stiff again up to 5.44 at 188
    /// mm, then no equilibrium at 5.48.
    fn plunge_and_stiffen() -> Vec<StepRecord> {
        let c = 50e3;
        let mut p: Vec<(f64, f64)> = (1..=132)
            .map(|k| (2e3 * k as f64, 2.6e-5 * k as f64))
            .collect();
        p[131].1 = 10.6e-3;
        p.extend([(5.32 * c, 0.1819), (5.36 * c, 0.1821), (5.40 * c, 0.1829)]);
        p.push((5.44 * c, 0.1877));
        curve(&p)
    }

    #[test]
    fn a_turn_followed_by_a_plunge_and_stiffening_is_the_collapse_and_is_reported() {
        let (r, c) = (plunge_and_stiffen(), 50e3);
        let u = read(&r, StopReason::NotConverged { pressure: 5.48 * c }, true);
        // the curve turns at 5.28 (ds/dq 276 times the elastic slope), then
        // the footing plunges 171 mm and the soil stiffens again
        assert_eq!(u.definition, Some(Definition::RunAway));
        assert_eq!(u.limit, Some(262e3));
        assert_eq!(u.bracket, Some([Some(262e3), Some(264e3)]));
        assert_eq!(u.tangent, Some(264e3));
        assert_eq!(u.after_run_away, Some([5.44 * c, 0.1877]));
        assert_eq!(u.decided_at, Some(132));
    }

    #[test]
    fn a_smooth_turn_is_read_where_its_slope_passes_the_factor() {
        // elastic at 1e-8 m/Pa, yielding at 50 then 500 times that, then
        // sinking at 1,500 times, as a coarse mesh's footing does
        let mut p = vec![];
        let mut s = 0.0;
        for k in 1..=40 {
            s += 1e-8 * 1e3 * [1.0, 50.0, 500.0, 1500.0][(k - 1) / 10];
            p.push((1e3 * k as f64, s));
        }
        let u = read(&curve(&p), StopReason::MaxLoad, true);
        assert_eq!(u.limit, Some(20e3));
        assert_eq!(u.bracket, Some([Some(20e3), Some(21e3)]));
        assert_eq!(u.tangent, Some(21e3));
        assert_eq!(u.after_run_away, Some([40e3, s]));
        // in small strain the run went on to its maximum: no limit
        assert_eq!(load(&curve(&p), StopReason::MaxLoad).limit, None);
    }

    #[test]
    fn both_schemes_read_the_same_load_from_the_same_curve() {
        // the same points as an explicit run records them (time steps) and
        // as an implicit one does (Newton iterations, cuts, residuals)
        let explicit = plunge_and_stiffen();
        let mut implicit = explicit.clone();
        for (k, r) in implicit.iter_mut().enumerate() {
            r.time_steps = 0;
            r.newton_iterations = 3 + k % 4;
            r.cuts = k % 2;
            r.residuals = vec![1.0, 1e-3, 1e-9];
        }
        for large in [false, true] {
            let stop = StopReason::NotConverged { pressure: 274e3 };
            assert_eq!(
                read(&explicit, stop.clone(), large),
                read(&implicit, stop, large)
            );
        }
        // read as small strain the same curve has no plunge: its last step
        let u = load(&explicit, StopReason::NotConverged { pressure: 274e3 });
        assert_eq!(u.limit, Some(5.44 * 50e3));
        assert_eq!(u.definition, Some(Definition::NoEquilibrium));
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
        for large in [false, true] {
            let u = read(&curve(&p), StopReason::MaxLoad, large);
            assert_eq!(u.limit, None);
            assert_eq!(u.definition, None);
        }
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
        // steps cut to a tenth that pause together, the reaction climbing
        // on over the next whole step: no plateau there
        let mut p: Vec<(f64, f64)> = vec![(100e3, 1e-3), (190e3, 2e-3), (250e3, 3e-3)];
        for k in 1..=4 {
            p.push((250e3 + 10.0 * k as f64, 3e-3 + 1e-4 * k as f64));
        }
        p.extend([
            (262e3, 4e-3),
            (270e3, 5e-3),
            (270.1e3, 6e-3),
            (270.2e3, 7e-3),
            (270.3e3, 8e-3),
        ]);
        let u = ultimate(&curve(&p), None, Driven::Settlement, Reading::default());
        assert_eq!(u.limit, Some(270.1e3), "{u:?}");
    }
}
