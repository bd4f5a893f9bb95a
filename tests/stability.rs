//! Pushing the explicit scheme to its limits: the vibrating bar, Courant
//! numbers, near-incompressibility, particles pushed out of the mesh, and
//! bit-identical results for any thread count.

use common::out_dir;
use mpm::case::Case;
use mpm::material::{Elastic, Tresca};
use mpm::solver::{DynamicRelaxation, SolveError, Solver};
mod common;

use std::path::Path;

const BAR: &str = r#"
[mesh.block]
width = 1.0
height = 0.05
h = 0.05
cells = "quad"
footing = 0.05
[particles]
per_cell = 4
[[materials]]
group = "soil"
model = "elastic"
E = 100.0
nu = 0.0
density = 1.0
[[fixities]]
group = "symmetry"
x = true
y = true
[[fixities]]
group = "bottom"
y = true
[[fixities]]
group = "footing"
y = true
[[fixities]]
group = "surface"
y = true
[solver]
mode = "small"
evs = false
damping = 0.0
adaptive_damping = false
[monitor]
point = [1.0, 0.025]
"#;

fn elastic_solver(case: &Case) -> (Solver<Elastic, 4>, DynamicRelaxation) {
    common::solver(case)
}

/// Bar fixed at x = 0, free at x = L, first mode: omega_1 = (pi / 2L) sqrt(E / rho).
fn bar(courant: f64, periods: f64) -> (f64, f64, Vec<f64>) {
    let case = Case::parse(
        Path::new("bar.toml"),
        BAR,
        &[format!("solver.courant={courant}")],
    )
    .unwrap();
    let (mut s, mut dr) = elastic_solver(&case);
    let (l, c) = (1.0, 10.0);
    let omega = std::f64::consts::PI / (2.0 * l) * c;
    let v0 = 1e-3 * c;
    let p = &mut s.particles;
    for i in 0..p.len() {
        p.velocity[i] = [
            v0 * (std::f64::consts::PI * p.x[i][0] / (2.0 * l)).sin(),
            0.0,
        ];
    }
    let period = 2.0 * std::f64::consts::PI / omega;
    let dt = dr.explicit.dt;
    let steps = (periods * period / dt).ceil() as usize;
    let energy = |s: &Solver<Elastic, 4>| {
        let mut e = 0.0;
        let p = &s.particles;
        for i in 0..p.len() {
            let (v, st, eps) = (p.velocity[i], p.stress[i], p.strain[i]);
            e += 0.5 * p.mass[i] * (v[0] * v[0] + v[1] * v[1]);
            e += 0.5 * p.volume[i] * (st[0] * eps[0] + st[1] * eps[1] + st[2] * eps[2]);
        }
        e
    };
    let e0 = energy(&s);
    let mut crossings = Vec::new();
    let mut energies = Vec::new();
    let mut last = s.displacement[s.monitor][0];
    for k in 0..steps {
        dr.explicit.step(&mut s).unwrap();
        let u = s.displacement[s.monitor][0];
        if last > 0.0 && u <= 0.0 {
            // downward zero crossing, interpolated in time
            let t = (k as f64 + last / (last - u)) * dt;
            crossings.push(t);
        }
        last = u;
        energies.push(energy(&s) / e0);
    }
    let n = crossings.len();
    let measured = (crossings[n - 1] - crossings[0]) / (n - 1) as f64;
    (measured, period, energies)
}

#[test]
fn vibrating_bar_period_and_energy_over_100_periods() {
    let (measured, exact, energies) = bar(0.9, 100.0);
    assert!(
        (measured / exact - 1.0).abs() < 0.02,
        "period {measured} vs {exact}"
    );
    // The sampled energy swings a few percent within a period (velocities and
    // stresses are half a step apart); averaged over a period it must neither
    // grow (instability) nor fade (numerical damping) over 100 periods.
    let per = energies.len() / 100;
    let mean = |w: &[f64]| w.iter().sum::<f64>() / w.len() as f64;
    let (first, last) = (
        mean(&energies[..per]),
        mean(&energies[energies.len() - per..]),
    );
    assert!(
        (last / first - 1.0).abs() < 0.01,
        "energy drift over 100 periods: {first} -> {last}"
    );
    let (lo, hi) = energies
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
    assert!(lo > 0.9 && hi < 1.1, "energy swings from {lo} to {hi}");
}

/// The bar set moving in its first mode: the Rayleigh quotient of that
/// motion is omega_1, so adaptive damping takes c = 2 omega_1 and damps it
/// critically: the end creeps back to rest without swinging through it.
#[test]
fn adaptive_damping_finds_the_bar_frequency_and_damps_it_critically() {
    let case = Case::parse(
        Path::new("bar.toml"),
        BAR,
        &["solver.adaptive_damping=true".into()],
    )
    .unwrap();
    let (mut s, mut dr) = elastic_solver(&case);
    let (l, cd) = (1.0, 10.0);
    let omega = std::f64::consts::PI / (2.0 * l) * cd;
    let p = &mut s.particles;
    for i in 0..p.len() {
        let x = p.x[i][0];
        p.velocity[i] = [1e-2 * (std::f64::consts::PI * x / (2.0 * l)).sin(), 0.0];
    }
    let period = 2.0 * std::f64::consts::PI / omega;
    let steps = (3.0 * period / dr.explicit.dt).ceil() as usize;
    let (mut peak, mut lowest) = (0.0f64, 0.0f64);
    for k in 0..steps {
        dr.explicit.step(&mut s).unwrap();
        let mpm::solver::Damping::Adaptive { c } = dr.explicit.damping else {
            panic!("adaptive damping is off");
        };
        if k == 20 {
            assert!(
                (c / (2.0 * omega) - 1.0).abs() < 0.01,
                "c = {c} against 2 omega_1 = {}",
                2.0 * omega
            );
        }
        let u = s.displacement[s.monitor][0];
        peak = peak.max(u);
        lowest = lowest.min(u);
    }
    let u = s.displacement[s.monitor][0];
    // undamped, the end would swing to -peak; critically damped it does not
    // cross zero, and after 3 periods it is nearly back
    assert!(
        peak > 0.0 && lowest > -0.01 * peak,
        "swung to {lowest} from {peak}"
    );
    assert!(u.abs() < 0.02 * peak, "still at {u} of {peak}");
}

#[test]
fn courant_numbers_from_0_1_to_1_agree() {
    let periods: Vec<f64> = [0.1, 0.5, 1.0].iter().map(|&c| bar(c, 5.0).0).collect();
    for p in &periods {
        assert!((p / periods[0] - 1.0).abs() < 0.01, "{periods:?}");
    }
    // above 1 is refused when the case is read
    let e = Case::parse(Path::new("bar.toml"), BAR, &["solver.courant=1.01".into()]).unwrap_err();
    assert!(e.to_string().contains("courant"), "{e}");
}

fn footing_settlement(nu: f64, evs: bool) -> f64 {
    common::elastic_footing_settlement(nu, evs, 1e-5)
}

#[test]
fn near_incompressible_with_evs_converges_and_without_locks() {
    let s3 = footing_settlement(0.3, true);
    let s499 = footing_settlement(0.499, true);
    let s4999 = footing_settlement(0.4999, true);
    assert!(
        (s4999 / s499 - 1.0).abs() < 0.02,
        "nu 0.4999: {s4999}, nu 0.499: {s499}"
    );
    assert!(s3 > s499, "incompressibility stiffens: {s3} vs {s499}");
    let locked = footing_settlement(0.4999, false);
    assert!(
        locked < 0.7 * s4999,
        "without EVS {locked} against {s4999} with"
    );
}

#[test]
fn particles_pushed_out_of_the_mesh_stop_the_run_clearly() {
    let case = Case::parse(Path::new("bar.toml"), BAR, &["solver.mode=large".into()]).unwrap();
    let (mut s, mut dr) = elastic_solver(&case);
    for v in s.particles.velocity.iter_mut() {
        *v = [50.0, 0.0];
    }
    let err = loop {
        if let Err(e) = dr.explicit.step(&mut s) {
            break e;
        }
        assert!(s.steps < 10_000, "no particle left the mesh");
    };
    match &err {
        SolveError::LeftMesh { particle, x, step } => {
            assert!(x[0] > 1.0, "{x:?}");
            assert!(*particle < s.particles.len() && *step < 10);
        }
        other => panic!("{other}"),
    }
    assert!(err.to_string().contains("left the mesh"));
}

#[test]
fn heavy_grid_crossing_keeps_mass_and_stays_finite() {
    let case = Case::default_case(&[
        "particles.per_cell=16".into(),
        "mesh.block.h=1.0".into(),
        "gravity.enabled=false".into(),
    ])
    .unwrap();
    let (mut s, mut dr): (Solver<Tresca, 4>, _) = common::solver(&case);
    let mass0: f64 = s.particles.mass.iter().sum();
    // far past collapse: the footing punches in, particles cross cells
    s.loads.pressure = 900e3;
    let mut crossed = 0;
    let cells0 = s.particles.cell.clone();
    for _ in 0..4000 {
        dr.explicit.step(&mut s).unwrap();
    }
    let p = &s.particles;
    for (k, &c) in p.cell.iter().enumerate() {
        crossed += (cells0[p.id[k] as usize] != c) as usize;
    }
    assert!(crossed > 20, "only {crossed} particles changed cell");
    // every particle's mass is on the grid, once
    let grid_mass: f64 = s.grid.active.iter().map(|&n| s.grid.mass[n as usize]).sum();
    assert!(
        (grid_mass - mass0).abs() < 1e-9 * mass0,
        "grid mass {grid_mass} vs {mass0}"
    );
    // and each particle is where its cell and natural coordinates say: the
    // cell search kept up with the crossings
    for i in 0..p.len() {
        let c = p.cell[i] as usize;
        let (n, _) = mpm::solver::locate::shape_at(&s.mesh, c, p.xi[i]);
        let nodes = mpm::solver::locate::padded_nodes(&s.mesh, c);
        let mut x = [0.0; 2];
        for a in 0..4 {
            let xn = s.mesh.nodes[nodes[a] as usize];
            x[0] += n[a] * xn[0];
            x[1] += n[a] * xn[1];
        }
        assert!(
            (x[0] - p.x[i][0]).abs() < 1e-9 && (x[1] - p.x[i][1]).abs() < 1e-9,
            "particle {i} at {:?}, its cell {c} puts it at {x:?}",
            p.x[i]
        );
        assert!(
            n.iter().all(|&w| w > -1e-9),
            "particle {i} outside its cell: {n:?}"
        );
    }
    assert!(p.stress.iter().flatten().all(|v| v.is_finite()));
    assert!(s.settlement() > 0.1, "settlement {}", s.settlement());
}

/// The footing punched far past collapse, `steps` time steps, with the
/// particles reordered into cell order once `fraction` of them moved.
fn punched_footing(fraction: f64, steps: usize) -> Solver<Tresca, 4> {
    let case =
        Case::default_case(&["mesh.block.h=0.5".into(), "gravity.enabled=false".into()]).unwrap();
    let (mut s, mut dr): (Solver<Tresca, 4>, _) = common::solver(&case);
    s.reorder.fraction = fraction;
    s.loads.pressure = 900e3;
    for _ in 0..steps {
        dr.explicit.step(&mut s).unwrap();
    }
    s
}

#[test]
fn reordering_particles_in_memory_changes_no_bit_of_the_result() {
    let never = punched_footing(f64::INFINITY, 3000);
    let often = punched_footing(0.01, 3000);
    assert_eq!(never.reorder.count, 0);
    assert!(
        never
            .particles
            .id
            .iter()
            .enumerate()
            .all(|(k, &i)| k == i as usize)
    );
    assert!(often.reorder.count >= 3, "{} reorders", often.reorder.count);
    // kept in cell order: cells ascend along memory, up to the last moves
    let (np, op) = (&never.particles, &often.particles);
    let descents = op.cell.windows(2).filter(|w| w[1] < w[0]).count();
    assert!(descents < op.len() / 50, "{descents} out of order");
    // the same particle, seed index k, has the same bits either way
    let at = op.seed_order().expect("reordered");
    for (k, &j) in at.iter().enumerate() {
        let j = j as usize;
        assert_eq!(op.id[j] as usize, k);
        assert_eq!(np.x[k], op.x[j], "particle {k}");
        assert_eq!(np.stress[k], op.stress[j], "particle {k}");
        assert_eq!(never.state[k], often.state[j], "particle {k}");
        assert_eq!(np.cell[k], op.cell[j], "particle {k}");
        assert_eq!(never.displacement[k], often.displacement[j], "particle {k}");
    }
    assert_eq!(never.settlement(), often.settlement());
    assert!(
        never.settlement() > 0.05,
        "settlement {}",
        never.settlement()
    );
}

#[test]
fn one_and_two_threads_give_identical_csv_and_vtu() {
    // 6,400 particles: every loop runs in parallel chunks on two threads
    for adaptive in [false, true] {
        identical_on_one_and_two_threads(adaptive);
    }
}

fn identical_on_one_and_two_threads(adaptive: bool) {
    let exe = env!("CARGO_BIN_EXE_mpm");
    let mut outs = Vec::new();
    for threads in [1, 2] {
        let out = out_dir(&format!("threads-{threads}-{adaptive}"));
        let r = std::process::Command::new(exe)
            .args([
                "run",
                "-q",
                "--set",
                "mesh.block.h=0.125",
                "--set",
                "load.max=4e3",
                "--set",
                "output.every=1",
                "--set",
                "ultimate.tight_reference=false",
            ])
            .args([
                "--set",
                &format!("solver.threads={threads}"),
                "--set",
                &format!("solver.adaptive_damping={adaptive}"),
                "--set",
                "solver.scheme=explicit",
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        outs.push(out);
    }
    let files: Vec<String> = std::fs::read_dir(&outs[0])
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|f| f.ends_with(".vtu") || f.ends_with(".csv") || f.ends_with(".pvd"))
        .collect();
    assert!(files.len() >= 6, "{files:?}");
    for f in files {
        let a = std::fs::read(outs[0].join(&f)).unwrap();
        let b = std::fs::read(outs[1].join(&f)).unwrap();
        assert!(
            a == b,
            "{f} differs between 1 and 2 threads (adaptive damping {adaptive})"
        );
    }
}

/// A load far past any capacity drives the soil past MAX_SPEED in the first
/// time step: the run stops there, naming the node and the speed, exits
/// non-zero, and keeps the output written.
#[test]
fn a_velocity_past_any_quasi_static_motion_stops_the_run() {
    let out = out_dir("blowup");
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_mpm"))
        .args([
            "run",
            "-q",
            "--set",
            "solver.scheme=explicit",
            "--set",
            "load.increment=1e12",
            "--set",
            "load.max=1e12",
        ])
        .args(["--set", "output.grid=false", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!r.status.success());
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("numerical blow-up in time step 1")
            && err.contains(&format!("past {} m/s", mpm::solver::explicit::MAX_SPEED)),
        "{err}"
    );
    assert!(out.join("summary.json").exists() && out.join("particles_0000.vtu").exists());
}
