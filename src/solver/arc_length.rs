//! Arc-length loading: the self-weight, a first load step of
//! `increment`, then steps of a set distance along the curve, the pressure
//! found with the displacements ([`Stage::Arc`], Newton's). The first step
//! sets the distance: what its free displacements moved. Where the curve
//! flattens the pressure steps shrink by themselves, and past a peak they
//! turn negative: a softening response is followed, not cut into a
//! bracket.
//!
//! - A step that finds no equilibrium (or, in large deformation, moves the
//!   grid more than half a cell) is tried again on half the arc, down to
//!   `min_fraction` of the first; there the curve ends.
//! - One that converges in `grow_below` iterations or fewer doubles the
//!   next, up to [`MAX_GROWTH`] times the first, and never to a pressure
//!   step past `increment`: the curve's resolution the case asked for.
//! - In large deformation, where the curve has no limit and q_u is where
//!   it turns ([`super::limit`]), the first steep step, and one that bends
//!   the curve more than load control allows, are cut as under load
//!   control until no wider in pressure than the bracket asked for.
//! - The run ends at `max_pressure`; in small strain once the pressure
//!   has settled on its plateau ([`settled`]: within the bracket asked
//!   for); at the settlement stop (which the case must give: a plateau
//!   may creep on); or when the observer has read the ultimate load.
//!
//! No checkpoint is written: an arc-length run is not resumed.

use super::driver::{Driver, Stage};
use super::loading::{
    BEND, Control, Loading, Observer, StepRecord, StopReason, back, steeper, stop_on,
};
use super::snapshot::Snapshot;
use super::{SolveError, Solver};
use crate::material::Material;

/// The longest arc, in first arcs.
pub const MAX_GROWTH: f64 = 64.0;

pub fn run<M: Material, const NODES: usize, D: Driver<M, NODES>>(
    s: &mut Solver<M, NODES>,
    driver: &mut D,
    l: &Loading,
    obs: &mut dyn Observer,
) -> std::io::Result<(Vec<StepRecord>, StopReason)> {
    let mut records = Vec::new();
    let mut snap = Snapshot::default();
    let (Some(cutting), None) = (l.cutting, driver.time_step()) else {
        return Err(std::io::Error::other(
            "arc-length loading needs Newton's driver and step cutting",
        ));
    };
    if l.gravity {
        let r = match driver.equilibrate(s, Stage::Gravity, &|| obs.interrupted()) {
            Ok(r) => r,
            Err(e) => return Ok((records, stop_on(e))),
        };
        records.push(StepRecord::of(
            s,
            driver,
            0,
            (0.0, 0.0),
            &r,
            r.iterations,
            0,
        ));
        let control = observe(s, driver, obs, &records)?;
        if !r.converged {
            let why = if obs.interrupted() {
                StopReason::Interrupted
            } else {
                StopReason::GravityNotConverged
            };
            return Ok((records, why));
        }
        if let Some(why) = control {
            return Ok((records, why));
        }
        driver.reset_stage(s);
    }
    // the first step under load control: the reference slope, and the arc
    let mut to = l.increment;
    let (mut spent, mut cuts) = (0, 0);
    let first = loop {
        s.save(&mut snap);
        driver.save();
        s.loads.pressure = to;
        let stage = Stage::Load {
            from: 0.0,
            to,
            reference: l.tight_reference,
            runaway: None,
        };
        let r = match driver.equilibrate(s, stage, &|| obs.interrupted()) {
            Ok(r) => r,
            Err(SolveError::LeftMesh { .. }) => {
                back(s, driver, &snap);
                Default::default()
            }
            Err(e) => {
                back(s, driver, &snap);
                return Ok((records, stop_on(e)));
            }
        };
        spent += r.iterations;
        if r.converged && !r.too_large {
            break r;
        }
        back(s, driver, &snap);
        if obs.interrupted() {
            return Ok((records, StopReason::Interrupted));
        }
        if 0.5 * to < cutting.min_fraction * l.increment {
            return Ok((records, StopReason::NotConverged { pressure: to }));
        }
        to *= 0.5;
        cuts += 1;
    };
    let at = (s.loads.pressure, s.settlement());
    records.push(StepRecord::of(s, driver, 1, at, &first, spent, cuts));
    if let Some(why) = observe(s, driver, obs, &records)? {
        return Ok((records, why));
    }
    let shortest = first.travel * cutting.min_fraction;
    let longest = first.travel * MAX_GROWTH;
    let mut length = first.travel;
    let mut level = s.loads.pressure;
    // the elastic settlement per unit pressure; the last step's slope
    let initial = s.settlement() / level;
    let mut last_slope: Option<f64> = None;
    let mut collapsed = false;
    let large = s.formulation.mode == super::Mode::Large;
    let mut k = 2;
    (spent, cuts) = (0, 0);
    // (to rounding: arcs of the increment add it to 1e-11)
    while level < l.max_pressure * (1.0 - 1e-9) {
        s.save(&mut snap);
        driver.save();
        let start = s.settlement();
        let stage = Stage::Arc {
            from: level,
            length,
        };
        let r = match driver.equilibrate(s, stage, &|| obs.interrupted()) {
            Ok(r) => r,
            Err(SolveError::LeftMesh { .. }) => Default::default(),
            Err(e) => {
                back(s, driver, &snap);
                return Ok((records, stop_on(e)));
            }
        };
        spent += r.iterations;
        let (dq, ds) = (r.level.unwrap_or(level) - level, s.settlement() - start);
        let steep = steeper(initial, dq, ds, l.steep_factor);
        let bends = dq > 0.0 && last_slope.is_some_and(|last| ds / dq > BEND * last);
        let narrowing = large
            && !collapsed
            && (steep || bends)
            && dq.abs() > cutting.bracket * level.abs()
            && 0.5 * length >= shortest;
        let Some(reached) = r
            .level
            .filter(|_| r.converged && !r.too_large && !narrowing)
        else {
            back(s, driver, &snap);
            if obs.interrupted() {
                return Ok((records, StopReason::Interrupted));
            }
            if 0.5 * length < shortest {
                return Ok((records, StopReason::NotConverged { pressure: level }));
            }
            length *= 0.5;
            cuts += 1;
            continue;
        };
        let step = (reached - level).abs();
        level = reached;
        collapsed |= steep;
        if dq > 0.0 {
            last_slope = Some(ds / dq);
        }
        let at = (level, s.settlement());
        records.push(StepRecord::of(s, driver, k, at, &r, spent, cuts));
        let control = observe(s, driver, obs, &records)?;
        if obs.interrupted() {
            return Ok((records, StopReason::Interrupted));
        }
        if let Some(limit) = l.max_settlement
            && at.1 > limit
        {
            return Ok((records, StopReason::Settlement { limit }));
        }
        if let Some(why) = control {
            return Ok((records, why));
        }
        if !large && let Some(q) = settled(&records, l) {
            return Ok((records, StopReason::Settled { pressure: q }));
        }
        // no pressure step past the increment
        let cap = if step > 0.0 {
            length * l.increment / step
        } else {
            f64::INFINITY
        };
        if r.iterations <= cutting.grow_below {
            length = (2.0 * length).min(longest);
        }
        length = length.min(cap);
        (spent, cuts) = (0, 0);
        k += 1;
    }
    Ok((records, StopReason::MaxLoad))
}

/// Small strain: the highest pressure, once the curve is past its plateau
/// and the pressure rose by under the bracket (times itself) while the
/// settlement doubled. A perfectly plastic curve creeps up to its limit,
/// about as much again as over the last doubling: the bracket is then the
/// reading's error bar, as it is under load control.
fn settled(records: &[StepRecord], l: &Loading) -> Option<f64> {
    let bracket = l.cutting?.bracket;
    let reading = super::limit::Reading {
        tangent_factor: l.steep_factor,
        large_deformation: false,
        arc_length: true,
    };
    let u = super::limit::ultimate(records, None, super::Driven::Pressure, reading);
    let top = u
        .limit
        .filter(|_| u.definition == Some(super::limit::Definition::Peak))?;
    let last = records.last()?.settlement;
    let half = records
        .iter()
        .filter(|r| r.load_step > 0 && r.settlement <= 0.5 * last)
        .map(|r| r.pressure)
        .fold(f64::NEG_INFINITY, f64::max);
    (half > 0.0 && top - half <= bracket * top).then_some(top)
}

/// The observer's look at the last record; its stop, if it asks for one.
fn observe<M: Material, const NODES: usize, D: Driver<M, NODES>>(
    s: &Solver<M, NODES>,
    driver: &D,
    obs: &mut dyn Observer,
    records: &[StepRecord],
) -> std::io::Result<Option<StopReason>> {
    let (eps_p, c) = (|| s.plastic_strain(), || s.strengths());
    Ok(
        match obs.load_step(&s.view(driver.node_velocity(), &eps_p, &c), records)? {
            Control::Stop(why) => Some(why),
            Control::Continue => None,
        },
    )
}
