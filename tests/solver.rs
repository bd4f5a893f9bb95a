//! The solver against closed-form answers (benchmark file, section 4) and
//! the footing against q/c = pi + 2.

use mpm::case::Case;
use mpm::footing::PI_PLUS_2;
use mpm::material::Elastic;
use mpm::runner::{RunOptions, run};
use mpm::solver::{Driver, Solver, Stage};
mod common;

use common::out_dir;
use std::path::Path;

const COLUMN: &str = include_str!("../cases/column.toml");

/// sigma_yy = -rho g z, sigma_xx = nu / (1 - nu) sigma_yy, and the settlement
/// u(y) = rho g (L y - y^2 / 2) / E_oed, which is rho g L^2 / (2 E_oed) on top.
/// Linear cells have a strain constant over the cell's height, exact at its
/// mid-height: that is where each particle's stress is compared.
fn check_column(mode: &str, cells: &str, tol: f64) {
    if cells == "tri" {
        check_column_with::<3>(mode, cells, tol, &[]);
    } else {
        check_column_with::<4>(mode, cells, tol, &[]);
    }
}

/// On `NODES`-node cells: 3 for a triangle mesh, as `mpm run` compiles it.
fn check_column_with<const NODES: usize>(mode: &str, cells: &str, tol: f64, sets: &[&str]) {
    let mut all = vec![
        format!("solver.mode={mode}"),
        format!("mesh.block.cells={cells}"),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let case = Case::parse(Path::new("column.toml"), COLUMN, &all).unwrap();
    let (mut s, mut dr): (Solver<Elastic, NODES>, _) = common::solver(&case);
    dr.force_tolerance = 1e-6;
    dr.energy_tolerance = 1e-9;
    dr.max_steps = 200_000;
    let x0 = s.particles.x.clone();
    let r = dr.equilibrate(&mut s, Stage::Gravity, &|| false).unwrap();
    assert!(
        r.converged,
        "{mode}: no equilibrium in {} steps",
        r.iterations
    );
    let (rho, g, l, e) = (2000.0, 9.81, 5.0, Elastic::new(10e6, 0.3));
    let k0 = 0.3 / 0.7;
    let scale = rho * g * l;
    for i in 0..s.particles.len() {
        let c = s.particles.cell[i] as usize;
        let ys: Vec<f64> = s.mesh.cells[c][..s.mesh.kinds[c].nodes()]
            .iter()
            .map(|&n| s.mesh.nodes[n as usize][1])
            .collect();
        let mid = 0.5
            * (ys.iter().copied().fold(f64::INFINITY, f64::min)
                + ys.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        let z = l - mid;
        let syy = s.particles.stress[i][1];
        assert!(
            (syy + rho * g * z).abs() < tol * scale,
            "{mode} particle {i} at depth {z}: sigma_yy {syy} vs {}",
            -rho * g * z
        );
        assert!(
            (s.particles.stress[i][0] - k0 * syy).abs() < tol * scale,
            "{mode}: sigma_xx"
        );
        assert!(
            (s.particles.stress[i][3] - k0 * syy).abs() < tol * scale,
            "{mode}: sigma_zz"
        );
    }
    let i = s.monitor;
    let y0 = x0[i][1];
    let want = rho * g * (l * y0 - 0.5 * y0 * y0) / e.oedometric();
    let top = rho * g * l * l / (2.0 * e.oedometric());
    assert!(
        (s.settlement() - want).abs() < 0.01 * want,
        "{mode}: settlement {} vs {want} (top {top})",
        s.settlement()
    );
    // small strain leaves the particles where they started; large moves
    // each by its displacement
    for ((x, x0), u) in s.particles.x.iter().zip(&x0).zip(&s.displacement) {
        let want = if mode == "small" {
            *x0
        } else {
            [x0[0] + u[0], x0[1] + u[1]]
        };
        for d in 0..2 {
            assert!(
                (x[d] - want[d]).abs() <= 1e-12 * l,
                "{mode}: {x:?} against {want:?}"
            );
        }
    }
}

#[test]
fn elastic_column_under_self_weight_small_strain() {
    check_column("small", "quad", 0.01);
}

#[test]
fn elastic_column_under_self_weight_large_deformation() {
    check_column("large", "quad", 0.01);
}

#[test]
fn elastic_column_under_self_weight_with_adaptive_damping() {
    check_column_with::<4>("large", "quad", 0.01, &["solver.adaptive_damping=true"]);
}

#[test]
fn elastic_column_under_self_weight_triangles() {
    // One diagonal direction breaks the column's symmetry: the interior nodes
    // move sideways a little, 1.4% of rho g L in the top cells' stress.
    check_column("large", "tri", 0.02);
    check_column("small", "tri", 0.02);
}

/// The elastic settlement under a small pressure with nu = 0.495: full
/// integration without EVS locks (far stiffer); EVS frees it.
#[test]
fn evs_frees_the_locked_footing() {
    let settle = |evs: bool| common::elastic_footing_settlement(0.495, evs, 1e-4);
    let (with, without) = (settle(true), settle(false));
    assert!(with > 0.0 && without > 0.0);
    assert!(
        without < 0.85 * with,
        "locking: {without} without EVS vs {with} with"
    );
}

fn footing(h: f64) -> f64 {
    let sets = [
        format!("mesh.block.h={h}"),
        "output.particles=false".to_string(),
        "output.grid=false".into(),
    ];
    let case = Case::default_case(&sets).unwrap();
    let (s, out) = common::run_quietly(&case, Path::new("default"), &format!("footing-{h}"));
    let csv = std::fs::read_to_string(out.join("load_displacement.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        s.load_steps + 2,
        "a row per load step, the self-weight stage and the header"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let r = json["qu_over_c"].as_f64().expect("q_u reached");
    assert_eq!(Some(r), s.qu_over_c);
    r
}

#[test]
fn footing_default_case_is_near_pi_plus_2_and_a_finer_mesh_is_closer() {
    let coarse = footing(1.0);
    let default = footing(0.5);
    let err = |r: f64| (r / PI_PLUS_2 - 1.0).abs();
    // measured: 5.280 (+2.7%) on 0.5 m, 5.600 (+8.9%) on 1.0 m, where the
    // curves turn; the bracket is 0.1%, and solver settings and rounding
    // move them by 0.2% (scripts/invariance.py): no more is allowed
    assert!(
        (5.27..=5.29).contains(&default),
        "default case: q_u/c = {default}, measured 5.280"
    );
    assert!(
        (5.59..=5.61).contains(&coarse),
        "1.0 m: q_u/c = {coarse}, measured 5.600"
    );
    assert!(
        err(default) < err(coarse),
        "0.5 m ({default}) must beat 1.0 m ({coarse})"
    );
}

/// Time to the answer: stopping a few load steps after the collapse gives
/// the same q_u with fewer steps (the implicit scheme: its iterations are
/// the work).
#[test]
fn faster_answers_give_the_same_ultimate_load() {
    let go = |name: &str, extra: &[&str]| {
        let mut sets = vec![
            "solver.scheme=implicit".to_string(),
            "output.particles=false".into(),
            "output.grid=false".into(),
        ];
        sets.extend(extra.iter().map(|s| s.to_string()));
        let case = Case::default_case(&sets).unwrap();
        run(
            &case,
            Path::new("default"),
            &RunOptions {
                out: out_dir(name),
                resume: false,
                progress: false,
                verbose: false,
            },
        )
        .unwrap()
        .quasi_static()
        .expect("a quasi-static run")
    };
    let full = go("full", &[]);
    let early = go("early", &["stop.steps_after_collapse=1"]);
    let q = full.qu_over_c.unwrap();
    assert_eq!(early.qu_over_c, Some(q));
    assert_eq!(early.qu_bracket, full.qu_bracket);
    assert!(
        matches!(early.stop, mpm::solver::StopReason::Collapse { .. }),
        "{:?}",
        early.stop
    );
    assert!(
        early.newton_iterations < full.newton_iterations && early.load_steps < full.load_steps,
        "{} vs {} iterations",
        early.newton_iterations,
        full.newton_iterations
    );
}

/// Displacement control on 0.5 m quads, small strain, by both schemes: the
/// reaction rises with every step, steeply at first, to a plateau that the
/// two schemes find within 0.5% of each other, above pi + 2 by the coarse
/// mesh's error (a rigid footing's edge is singular: 14 to 16% here, 5 to
/// 8% on 0.2 m quads; it was 2% low while the explicit increment went on
/// in one time step and its shock yielded the soil).
#[test]
fn displacement_control_smooth_and_rough_agree_between_schemes() {
    for name in ["smooth", "rough"] {
        let file = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(format!("cases/footing-displacement-{name}.toml"));
        let mut found = Vec::new();
        for scheme in ["explicit", "implicit"] {
            let case = Case::read(
                &file,
                &[
                    "output.particles=false".into(),
                    "output.grid=false".into(),
                    "mesh.block.h=0.5".into(),
                    "displacement.increment=1e-3".into(),
                    "displacement.max=0.03".into(),
                    format!("solver.scheme={scheme}"),
                ],
            )
            .unwrap();
            let (s, out) =
                common::run_quietly(&case, &file, &format!("displacement-{name}-{scheme}"));
            let csv = std::fs::read_to_string(out.join("load_displacement.csv")).unwrap();
            let rows: Vec<Vec<f64>> = csv
                .lines()
                .skip(2)
                .map(|l| {
                    l.split(',')
                        .take(8)
                        .filter_map(|v| v.parse().ok())
                        .collect()
                })
                .collect();
            // pressure_kpa, q_over_c, settlement_m: the soil at the footing's
            // edge yields from the first steps, so the second is just short of
            // twice the first (to the explicit tolerance of 1%)
            let (q1, s1, q2, s2) = (rows[0][1], rows[0][3], rows[1][1], rows[1][3]);
            assert!((s2 - 2.0 * s1).abs() < 1e-12, "settlement steps {s1}, {s2}");
            assert!(
                q1 > 0.0 && q2 / q1 > 1.8 && q2 / q1 < 2.01,
                "{name}, {scheme}: first reactions {q1}, {q2} kPa"
            );
            // each step to its tolerance: explicit's 1% of the force (the
            // reaction wanders by about 1% of its plateau), Newton's 1e-8
            let slack = if scheme == "explicit" {
                0.01 * rows[rows.len() - 1][1]
            } else {
                1e-6 * q1
            };
            for w in rows.windows(2) {
                assert!(
                    w[1][1] >= w[0][1] - slack,
                    "{name}, {scheme}: the reaction fell: {w:?}"
                );
            }
            let end = rows.last().expect("a reaction at the end")[2];
            let plateau = s.qu_over_c.expect("a plateau");
            for q in [end, plateau] {
                assert!(
                    q > 1.1 * PI_PLUS_2 && q < 1.2 * PI_PLUS_2,
                    "{name}, {scheme}: q/c = {q}"
                );
            }
            assert!(plateau <= end && s.qu_settlement_m.unwrap() < 0.05);
            found.push((plateau, end));
        }
        let ((pe, ee), (pi, ei)) = (found[0], found[1]);
        assert!(
            (pe / pi - 1.0).abs() < 0.005 && (ee / ei - 1.0).abs() < 0.005,
            "{name}: explicit {pe}, {ee}; implicit {pi}, {ei}"
        );
    }
}

/// The fixity groups' reactions balance the loads: the bottom carries the
/// soil's weight and the footing's load, the sides' thrusts cancel with
/// the bottom's shear, each written per step to reactions.csv and at the
/// end to the summary; the loaded surface's mean settlement is less than
/// its centre's (a flexible footing dishes).
#[test]
fn supports_carry_the_weight_and_the_load() {
    for scheme in ["implicit", "explicit"] {
        let case = Case::default_case(&[
            format!("solver.scheme={scheme}"),
            "load.increment=20e3".into(),
            "load.max=100e3".into(),
            "output.particles=false".into(),
            "output.grid=false".into(),
        ])
        .unwrap();
        let (s, out) =
            common::run_quietly(&case, Path::new("default"), &format!("supports-{scheme}"));
        let r = |g: &str| s.reactions.iter().find(|r| r.group == g).unwrap();
        let weight = 1800.0 * 9.81 * 5.0 * 5.0 / 1e3;
        // Newton to 1e-8 of each step's force; explicit to 1% of it
        let tol = if scheme == "implicit" { 1e-9 } else { 2e-3 };
        let (fy, want) = (r("bottom").y_kn_per_m, weight + 100.0);
        assert!(
            (fy / want - 1.0).abs() < tol,
            "{scheme}: bottom {fy} kN/m, weight and load {want}"
        );
        let sum_x: f64 = s.reactions.iter().map(|r| r.x_kn_per_m).sum();
        assert!(
            sum_x.abs() < tol * weight,
            "{scheme}: the x reactions sum to {sum_x}"
        );
        assert!(r("symmetry").x_kn_per_m > 0.0 && r("far").x_kn_per_m < 0.0);
        let rows = std::fs::read_to_string(out.join("reactions.csv")).unwrap();
        assert_eq!(rows.lines().count(), 1 + 3 * (s.load_steps + 1), "{rows}");
        let mean = s.footing_settlement_m.unwrap();
        assert!(
            mean > 0.0 && mean < s.settlement_m,
            "{scheme}: mean {mean}, centre {}",
            s.settlement_m
        );
    }
}

/// The first load step, the reference of every slope, is solved a hundred
/// times tighter and is allowed REFERENCE_STEPS times the time steps: with
/// a limit the later steps meet, it still converges.
#[test]
fn the_reference_step_gets_its_extra_time_steps() {
    let case = Case::default_case(&[
        "solver.scheme=explicit".into(),
        "load.max=10e3".into(),
        "solver.max_steps_per_load_step=800".into(),
        "output.particles=false".into(),
        "output.grid=false".into(),
    ])
    .unwrap();
    let (s, out) = common::run_quietly(&case, Path::new("default"), "reference-steps");
    assert_eq!(s.stop, mpm::solver::StopReason::MaxLoad);
    let csv = std::fs::read_to_string(out.join("load_displacement.csv")).unwrap();
    let steps: Vec<usize> = csv
        .lines()
        .skip(2)
        .map(|l| l.split(',').nth(5).unwrap().parse().unwrap())
        .collect();
    // the reference took more than the others may, and under its own limit
    assert!(
        steps[0] > 800 && steps[0] <= 800 * mpm::solver::driver::REFERENCE_STEPS,
        "{steps:?}"
    );
    assert!(steps[1..].iter().all(|&n| n <= 800), "{steps:?}");
}

/// The packing's fill (`solver::packing`) is 1 wherever a seeding's
/// particles tile the mesh, and (3/2)^2 inside a cloud of them drawn
/// together to 2/3 of their spacing, their volumes kept: a lattice whose
/// spacing divides the cells sums the nodes' hat functions exactly, so
/// both are exact; the crowded share is the cloud's.
#[test]
fn the_packing_reads_particles_drawn_closer_than_their_volumes() {
    use mpm::solver::{locate, packing};
    let sets = [
        "mesh.block.width=6.0",
        "mesh.block.height=6.0",
        "mesh.block.h=0.5",
    ]
    .map(String::from);
    let case = Case::parse(Path::new("column.toml"), COLUMN, &sets).unwrap();
    let (mut s, _): (Solver<Elastic, 4>, _) = common::solver(&case);
    for (i, f) in packing::fill(&s).into_iter().enumerate() {
        assert!((f - 1.0).abs() < 1e-12, "as seeded, particle {i}: fill {f}");
    }
    assert_eq!(packing::crowded_share(&s), 0.0);
    // every particle drawn to the block's centre by 2/3: spacing h/3
    let c = 3.0;
    for i in 0..s.particles.len() {
        let x = s.particles.x[i].map(|v| c + (v - c) * 2.0 / 3.0);
        let (cell, xi) = locate::find_cell(&s.mesh, s.particles.cell[i], x).expect("in the block");
        s.particles.x[i] = x;
        s.particles.cell[i] = cell;
        s.particles.xi[i] = xi;
        s.refresh_shape(i);
    }
    let fill = packing::fill(&s);
    let mut inside = 0;
    for (i, f) in fill.iter().enumerate() {
        // the cloud fills [1, 5]^2; a particle within 1.5 of the centre
        // reads only nodes whose hats lie in it
        if s.particles.x[i].iter().all(|&v| (v - c).abs() < 1.5) {
            assert!(
                (f - 2.25).abs() < 1e-9,
                "in the cloud, particle {i}: fill {f}"
            );
            inside += 1;
        }
    }
    assert_eq!(inside, 18 * 18, "the particles within 1.5 of the centre");
    let share = packing::crowded_share(&s);
    // all but the cloud's edge, where the hats reach out of it
    assert!(share > 0.5 && share < 1.0, "crowded share {share}");
}
