//! `mpm bench`: particle-steps per second of the time step, with no output,
//! and the share of each phase.

use crate::case::Case;
use crate::material::{Elastic, Material, Tresca};
use crate::run::setup;
use crate::solver::Solver;
use crate::solver::step::PhaseTimes;
use std::path::Path;
use std::time::Instant;

/// One measured configuration.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    pub case: String,
    pub particles: usize,
    pub threads: usize,
    pub steps: u64,
    pub particle_steps_per_second: f64,
    /// Shares of the step: particle-to-grid, grid update, grid-to-particle,
    /// stress and EVS, relocation.
    pub shares: [f64; 5],
}

/// The benchmark cases: a square elastic column (quads, 4 per cell), and the
/// footing with Tresca and EVS under load, on quads and on triangles.
pub fn case_for(kind: &str, particles: usize, empty_factor: f64) -> Case {
    let cells = particles as f64 / 4.0;
    let (base, sets): (&str, Vec<String>) = match kind {
        "column" => {
            let n = cells.sqrt().round().max(2.0);
            let h = 10.0 / n;
            (
                COLUMN,
                vec![
                    "mesh.block.width=10.0".into(),
                    "mesh.block.height=10.0".into(),
                    "solver.mode=\"large\"".into(),
                    format!("mesh.block.h={h}"),
                    format!("mesh.block.footing={h}"),
                ],
            )
        }
        "footing-quad" | "footing-tri" => {
            let per = if kind == "footing-tri" { 2.0 } else { 1.0 };
            // 5 x 5 m of soil holds `cells` cells of size h
            let n = (cells / per).sqrt().round().max(5.0);
            let n = (n / 5.0).round().max(1.0) * 5.0;
            let h = 5.0 / n;
            let cell_type = if kind == "footing-tri" { "tri" } else { "quad" };
            (
                crate::case::DEFAULT_CASE,
                vec![
                    format!("mesh.block.h={h}"),
                    format!("mesh.block.cells=\"{cell_type}\""),
                    "mesh.block.air=0.0".into(),
                ],
            )
        }
        _ => panic!("unknown bench case {kind}"),
    };
    let mut case = Case::parse(Path::new("<bench>"), base, &sets).expect("bench case parses");
    if empty_factor > 1.0 {
        // Empty cells around the material: the mesh is `empty_factor` times larger.
        if let Some(b) = case.mesh.block.as_mut() {
            b.air = b.height * (empty_factor - 1.0);
            b.air = (b.air / b.h).round() * b.h;
        }
    }
    case
}

/// The column case of `cases/column.toml`, resized per benchmark.
const COLUMN: &str = include_str!("../cases/column.toml");

/// The fastest of `repeat` measurements of `seconds` each.
fn measure<M: Material, const K: usize>(
    mut s: Solver<M, K>,
    pressure: f64,
    seconds: f64,
    repeat: usize,
) -> (u64, f64, PhaseTimes) {
    s.pressure = pressure;
    // warm up: caches, page faults, the first cell changes
    for _ in 0..5 {
        s.step().expect("bench step");
    }
    let mut best = (0, 0.0, PhaseTimes::default());
    for _ in 0..repeat {
        s.timing = Some(PhaseTimes::default());
        let start = Instant::now();
        let mut steps = 0u64;
        while steps < 10 || start.elapsed().as_secs_f64() < seconds {
            s.step().expect("bench step");
            steps += 1;
        }
        let rate = s.p.len() as f64 * steps as f64 / start.elapsed().as_secs_f64();
        let times = s.timing.take().unwrap_or_default();
        if rate > best.1 {
            best = (steps, rate, times);
        }
    }
    best
}

/// Run one configuration on a pool of `threads` threads.
pub fn bench(
    kind: &str,
    particles: usize,
    threads: usize,
    seconds: f64,
    repeat: usize,
    empty_factor: f64,
) -> BenchRow {
    let case = case_for(kind, particles, empty_factor);
    let (mesh, p, models) = setup(&case, Path::new("<bench>")).expect("bench setup");
    let n = p.len();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let (steps, rate, t) = pool.install(|| {
        crate::solver::par::with_awake_pool(|| {
            if kind == "column" {
                let mats: Vec<Elastic> = models.iter().map(|m| *m.elastic()).collect();
                measure(
                    Solver::<Elastic, 4>::new(mesh, p, mats, &case).expect("solver"),
                    0.0,
                    seconds,
                    repeat,
                )
            } else {
                let mats: Vec<Tresca> = crate::material::Model::tresca_of(&models);
                // Under 400 kPa, where the soil below the footing edge yields.
                if kind == "footing-tri" {
                    measure(
                        Solver::<Tresca, 3>::new(mesh, p, mats, &case).expect("solver"),
                        400e3,
                        seconds,
                        repeat,
                    )
                } else {
                    measure(
                        Solver::<Tresca, 4>::new(mesh, p, mats, &case).expect("solver"),
                        400e3,
                        seconds,
                        repeat,
                    )
                }
            }
        })
    });
    let total = t.p2g + t.grid + t.g2p + t.stress + t.relocate;
    let shares = [t.p2g, t.grid, t.g2p, t.stress, t.relocate].map(|x| x / total.max(1e-30));
    let mut name = kind.to_string();
    if empty_factor > 1.0 {
        name.push_str(&format!(" (mesh {empty_factor}x, empty)"));
    }
    BenchRow {
        case: name,
        particles: n,
        threads,
        steps,
        particle_steps_per_second: rate,
        shares,
    }
}
