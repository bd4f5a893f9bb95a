//! Arc-length loading (`load.arc_length`) end to end: on elastic soil the
//! arc is the load step; on Tresca soil in small strain it reads the limit
//! load that load control brackets by bisection, whatever its first step;
//! in large deformation it follows the curve past its peak, where load
//! control finds no equilibrium.

use mpm::case::Case;
use mpm::solver::StopReason;
use mpm::solver::limit::Definition;
use std::path::Path;
mod common;

/// (pressure, settlement) of each load step after the self-weight.
fn curve(out: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(out.join("load_displacement.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|&h| h == name).unwrap();
    let (k, q, s) = (col("load_step"), col("pressure_kpa"), col("settlement_m"));
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[k] != "0")
        .map(|f| (f[q].parse().unwrap(), f[s].parse().unwrap()))
        .collect()
}

fn run(sets: &[&str], name: &str) -> (mpm::output::summary::Summary, Vec<(f64, f64)>) {
    let mut all: Vec<String> = vec!["output.particles=false".into(), "output.grid=false".into()];
    all.extend(sets.iter().map(|s| s.to_string()));
    let case = Case::default_case(&all).unwrap();
    let (s, out) = common::run_quietly(&case, Path::new("case.toml"), name);
    let c = curve(&out);
    (s, c)
}

const SMALL: [&str; 2] = ["solver.mode=small", "gravity.enabled=false"];
const ARC: [&str; 2] = ["load.arc_length=true", "stop.max_settlement=1.0"];

/// A linear response: the arc's pressure step is the first step's, the
/// settlement proportional to the pressure (an arc solved wrong, or a root
/// taken wrong, breaks both).
#[test]
fn an_elastic_arc_is_the_load_step() {
    let sets = [
        &SMALL[..],
        &ARC[..],
        &["materials.0.cohesion=1e12", "load.max=40e3"],
    ]
    .concat();
    let (summary, c) = run(&sets, "arc-elastic");
    assert_eq!(summary.control, "arc-length");
    assert_eq!(c.len(), 20, "{c:?}");
    let slope = c[0].1 / c[0].0;
    for (k, w) in c.windows(2).enumerate() {
        let dq = w[1].0 - w[0].0;
        assert!((dq / 2.0 - 1.0).abs() < 1e-9, "step {}: dq {dq} kPa", k + 2);
        assert!(
            (w[1].1 / w[1].0 / slope - 1.0).abs() < 1e-9,
            "step {}: off the line",
            k + 2
        );
    }
}

/// Tresca soil in small strain: the arc stops once a doubling of the
/// settlement adds under `ultimate.bracket` to the pressure. Read to 1e-5
/// it lies in load control's bracket bisected to 1e-4 (5.299375 to
/// 5.299688 c on the default 0.5 m quads; the arc 5.299438, measured),
/// whatever the first step (2 and 20 kPa: the same 7 digits); read to the
/// default 1e-3 it is within 1e-3 below that (5.29826).
#[test]
fn the_arc_reads_the_limit_load_control_brackets() {
    let tight = ["ultimate.bracket=1e-4", "solver.min_step_fraction=1e-4"];
    let (lc, _) = run(&[&SMALL[..], &tight[..]].concat(), "arc-tresca-load");
    let [Some(lo), Some(hi)] = lc.qu_bracket.expect("a bracket") else {
        panic!("no bracket: {:?}", lc.qu_bracket)
    };
    let arc = |sets: &[&str], name: &str| {
        let (a, _) = run(&[&SMALL[..], &ARC[..], sets].concat(), name);
        assert_eq!(a.qu_definition, Some(Definition::Peak), "{name}");
        assert!(
            matches!(a.stop, StopReason::Settled { .. }),
            "{name}: {:?}",
            a.stop
        );
        a.qu_over_c.unwrap()
    };
    let q2 = arc(&["ultimate.bracket=1e-5"], "arc-tresca-2");
    let q20 = arc(
        &["ultimate.bracket=1e-5", "load.increment=20e3"],
        "arc-tresca-20",
    );
    let rough = arc(&["load.increment=20e3"], "arc-tresca-rough");
    assert!(
        lo <= q2 && q2 <= hi,
        "arc {q2} outside load control's [{lo}, {hi}]"
    );
    assert!(
        (q20 / q2 - 1.0).abs() < 1e-6,
        "first step 20 kPa: {q20} against {q2}"
    );
    assert!(
        rough <= q2 && rough >= q2 * (1.0 - 1e-3),
        "read to 1e-3: {rough} against {q2}"
    );
}

/// Large deformation with self-weight: past the turn the pressure the soil
/// carries peaks and falls. Load control stops at the peak (its highest
/// equilibrium 530.5 kPa, none at 531: measured); the arc goes over it
/// (measured peak 530.38 kPa at 20 mm, 505.9 kPa at 133 mm) and reads
/// the turn within load control's bracket.
#[test]
fn the_arc_follows_the_curve_past_its_peak() {
    let (lc, _) = run(&[], "arc-large-load");
    let after = lc
        .after_run_away
        .as_ref()
        .expect("load control past the turn");
    let (arc, c) = run(
        &["load.arc_length=true", "stop.max_settlement=0.3"],
        "arc-large",
    );
    let (peak, at) = c
        .iter()
        .enumerate()
        .map(|(i, p)| (p.0, i))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert!(
        (peak / after.pressure_kpa - 1.0).abs() < 1e-3,
        "arc peak {peak} kPa against load control's {}",
        after.pressure_kpa
    );
    let end = c.last().unwrap().0;
    assert!(
        end < 0.97 * peak,
        "the arc ends at {end} kPa, {peak} at its peak"
    );
    assert!(
        c.len() > at + 20,
        "the arc stopped {} steps past its peak",
        c.len() - at
    );
    let [Some(lo), Some(hi)] = lc.qu_bracket.unwrap() else {
        panic!("no bracket")
    };
    let q = arc.qu_over_c.unwrap();
    assert_eq!(arc.qu_definition, Some(Definition::RunAway));
    assert!(
        q > lo * (1.0 - 1e-3) && q < hi * (1.0 + 1e-3),
        "the arc's turn {q} against load control's [{lo}, {hi}]"
    );
}
