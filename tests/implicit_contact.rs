//! Rigid bodies under Newton (src/solver/contact/penalty.rs): a driven
//! footing carries what the same nodes pushed down carry, to the penalty's
//! 1/penalty and no further; the walls' thrusts against Rankine's; a block
//! on an incline held by Coulomb friction where tan theta < mu, and no
//! equilibrium claimed where it would slide; the same bits on 1 and 2
//! threads. (The footings against the explicit scheme: scripts/contact.py
//! --implicit, which CI runs.)

use mpm::case::Case;
use mpm::material::Elastic;
use mpm::solver::{Driver, Newton, NewtonSettings, SolveError, Solver, Stage};
use std::path::Path;
mod common;

/// Elastic soil under the footing of meshes/footing-body-quad-0.2, five
/// 1 mm settlement steps under Newton: with `footing` the [[bodies]] table
/// of the footing driven down, else its base's nodes pushed down (`rough`:
/// held sideways too).
fn elastic_footing(footing: Option<&str>, rough: bool, penalty: f64, threads: usize) -> Vec<f64> {
    let (bodies, group) = match footing {
        Some(contact) => (
            format!(
                "[[bodies]]\ngroup = \"footing\"\ntype = \"rigid\"\ndensity = 2400.0\nvelocity = [0.0, -1.0]\ncontact = \"{contact}\"\n"
            ),
            String::new(),
        ),
        None => (
            String::new(),
            format!("group = \"base\"\nrough = {rough}\n"),
        ),
    };
    let solver = format!(
        "scheme = \"implicit\"\nmode = \"small\"\nevs = false\ncontact_penalty = {penalty}\nthreads = {threads}"
    );
    let rest = format!(
        "[displacement]\n{group}increment = 1e-3\nmax = 5e-3\n[output]\nparticles = false\ngrid = false"
    );
    let text = common::footing_body_text(&bodies, &solver, &rest);
    let case = Case::parse(Path::new("footing.toml"), &text, &[]).unwrap();
    let name = format!("implicit-footing-{footing:?}-{rough}-{penalty}-{threads}");
    let (_, out) = common::run_quietly(&case, Path::new("footing.toml"), &name);
    let table = std::fs::read_to_string(out.join("load_displacement.csv")).unwrap();
    table
        .lines()
        .skip(2)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

/// The largest relative difference between two pressure curves.
fn apart(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), 5);
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_driven_footing_carries_what_its_nodes_pushed_down_carry_to_one_over_the_penalty() {
    // measured: smooth 9.4e-4 at penalty 100 and 9.4e-6 at 1e4; tied 1.0e-3
    // and 1.0e-5: the springs' overlap, falling as 1/penalty
    for (contact, rough) in [("frictionless", false), ("tied", true)] {
        let nodes = elastic_footing(None, rough, 100.0, 0);
        let soft = apart(&elastic_footing(Some(contact), rough, 100.0, 0), &nodes);
        let stiff = apart(&elastic_footing(Some(contact), rough, 1e4, 0), &nodes);
        assert!(soft < 2e-3, "{contact}: {soft:e} apart at penalty 100");
        assert!(stiff < 2e-5, "{contact}: {stiff:e} apart at penalty 1e4");
        assert!(
            stiff < soft / 50.0,
            "{contact}: {soft:e} at 100, {stiff:e} at 1e4"
        );
    }
}

#[test]
fn contact_under_newton_gives_the_same_bits_on_1_and_2_threads() {
    let one = elastic_footing(Some("tied"), true, 100.0, 1);
    let two = elastic_footing(Some("tied"), true, 100.0, 2);
    assert!(one.iter().all(|q| *q > 0.0));
    assert_eq!(
        one.iter().map(|q| q.to_bits()).collect::<Vec<_>>(),
        two.iter().map(|q| q.to_bits()).collect::<Vec<_>>()
    );
}

/// The thrust on the smooth walls of cases/wall-*.toml, run implicitly.
fn wall_thrust(case: &str) -> (f64, f64) {
    let file = common::root().join(format!("cases/{case}.toml"));
    let sets = [
        "solver.scheme=\"implicit\"".to_string(),
        "output.particles=false".into(),
        "output.grid=false".into(),
    ];
    let case_ = Case::read(&file, &sets).unwrap();
    let (s, _) = common::run_quietly(&case_, &file, &format!("implicit-{case}"));
    assert_eq!(s.stop, mpm::solver::StopReason::MaxLoad, "{case}");
    let w = s.wall.expect("a wall's thrust");
    (w.thrust_kn_per_m, w.rankine_kn_per_m)
}

#[test]
fn smooth_walls_under_newton_carry_rankines_thrusts() {
    // measured: active -0.003%, passive -0.001% (explicitly +0.25% and
    // +0.02%, at a force tolerance of 1e-3)
    for case in ["wall-active", "wall-passive"] {
        let (thrust, rankine) = wall_thrust(case);
        let error = thrust / rankine - 1.0;
        assert!(
            error.abs() < 1e-3,
            "{case}: {thrust} kN/m against {rankine}"
        );
    }
}

/// The elastic block of meshes/incline-quad-0.1 on its held floor, Coulomb
/// friction `mu`, gravity at `theta` from the vertical: its self-weight
/// under Newton. Whether it converged (an error where its tangent has no
/// friction to hold it), the floor's force from the block, and the
/// block's weight.
fn block_on_incline(mu: f64, theta: f64) -> (Result<bool, SolveError>, [f64; 2], [f64; 2]) {
    let mesh = common::root().join("meshes/incline-quad-0.1.msh");
    let text = format!(
        r#"
[mesh]
file = "{}"
[particles]
per_cell = 4
[[materials]]
group = "block"
model = "elastic"
E = 1e9
nu = 0.3
density = 2000.0
[[bodies]]
group = "floor"
type = "rigid"
density = 2400.0
velocity = [0.0, 0.0]
contact = "coulomb"
friction = {mu}
[gravity]
enabled = true
[solver]
scheme = "implicit"
mode = "small"
evs = false
"#,
        mesh.display()
    );
    let case = Case::parse(Path::new("incline.toml"), &text, &[]).unwrap();
    let (mut s, _): (Solver<Elastic, 4>, _) = common::solver(&case);
    let g = 9.81;
    s.loads.gravity = [g * theta.sin(), -g * theta.cos()];
    let mut newton = Newton::new(&s, NewtonSettings::default());
    let eq = newton.equilibrate(&mut s, Stage::Gravity, &|| false);
    let m: f64 = s.particles.mass.iter().sum();
    let weight = [m * s.loads.gravity[0], m * s.loads.gravity[1]];
    (eq.map(|e| e.converged), s.bodies.list[0].force, weight)
}

#[test]
fn coulomb_friction_under_newton_holds_a_block_where_tan_theta_is_below_mu_and_only_there() {
    let mu = 0.4;
    // tan 20 deg = 0.36: held, the floor carrying the whole weight
    let (converged, force, weight) = block_on_incline(mu, 20f64.to_radians());
    assert!(converged.unwrap());
    for d in 0..2 {
        assert!(
            (force[d] - weight[d]).abs() < 1e-6 * weight[1].abs(),
            "{force:?} against {weight:?}"
        );
    }
    // tan 25 deg = 0.47: it slides, and no step says it rests
    let (converged, ..) = block_on_incline(mu, 25f64.to_radians());
    assert!(
        matches!(converged, Ok(false) | Err(SolveError::Singular { .. })),
        "{converged:?}"
    );
}

/// The whole-domain footing on elastic soil at eccentricity `e`
/// (tests/common), in small strain, in `scheme` (implicit: at contact
/// penalty 1e4).
fn eccentric(e: f64, scheme: &str) -> mpm::output::summary::Summary {
    let solver = format!(
        "scheme = \"{scheme}\"\nmode = \"small\"\nevs = false\ncontact_penalty = 1e4\nforce_tolerance = 1e-6\nenergy_tolerance = 1e-6\nmax_steps_per_load_step = 200000"
    );
    common::eccentric_footing(e, &solver, &format!("implicit-eccentric-{e}-{scheme}"))
}

#[test]
fn a_loaded_footing_under_newton_turns_as_the_explicit_one_with_the_soil_balancing_its_moment() {
    let (newton, relaxed) = (eccentric(0.25, "implicit"), eccentric(0.25, "explicit"));
    let (b, e) = (&newton.bodies[0], &relaxed.bodies[0]);
    let (f, m, turned) = (b.force.unwrap(), b.moment.unwrap(), b.rotation.unwrap());
    // 100 kPa over B = 2 m, 0.25 m right of the centre: the soil pushes
    // back as much, to Newton's tolerance, and balances the load's moment
    // (in small strain the load's point stays where it was put)
    let load = 100e3 * 2.0;
    assert!((f[1] / load - 1.0).abs() < 1e-7, "{f:?}");
    assert!(f[0].abs() < 1e-7 * load, "{f:?}");
    let moment = 0.25 * load;
    assert!((m / moment - 1.0).abs() < 1e-7, "{m} against {moment}");
    // measured: the rotation 2.4e-5 and the settlement 1.1e-5 from the
    // explicit scheme's at a force tolerance of 1e-6 (at penalty 100: 2.4e-3
    // and 1.0e-3, the springs' overlap)
    let (rotation, settlement) = (e.rotation.unwrap(), relaxed.settlement_m);
    assert!(
        (turned / rotation - 1.0).abs() < 1e-4,
        "{turned} against {rotation}"
    );
    let s = newton.settlement_m;
    assert!(
        (s / settlement - 1.0).abs() < 1e-4,
        "{s} against {settlement}"
    );
}

#[test]
fn a_free_footing_under_newton_rests_on_the_soil_with_its_weight() {
    // the half footing of meshes/footing-body on elastic soil, neither
    // driven nor loaded: its weight (1 m x 0.4 m of 2400 kg/m3) in the
    // self-weight stage, and a load step of nothing after it
    let bodies = "[[bodies]]\ngroup = \"footing\"\ntype = \"rigid\"\ndensity = 2400.0\ncontact = \"frictionless\"";
    let solver = "scheme = \"implicit\"\nmode = \"small\"\nevs = false";
    let text = common::footing_body_text(bodies, solver, "[output]\nevery = 0");
    let case = Case::parse(Path::new("free.toml"), &text, &[]).unwrap();
    let (summary, _) = common::run_quietly(&case, Path::new("free.toml"), "implicit-free-footing");
    let f = summary.bodies[0].force.unwrap();
    let weight = 2400.0 * 0.4 * 9.81;
    // the soil holds it up, to Newton's tolerance; nothing pushes it sideways
    assert!((f[1] / weight - 1.0).abs() < 1e-6, "{f:?} against {weight}");
    assert!(f[0].abs() < 1e-6 * weight, "{f:?}");
}
