//! `mpm bench`: particle-steps per second of the time step, with no output,
//! and the share of each phase.

use crate::case::Case;
use crate::case::problem::setup;
use crate::material::{AnyModel, Elastic, Material, Tresca};
use crate::solver::explicit::PhaseTimes;
use crate::solver::{Explicit, Formulation, Problem, Solver};
use std::path::Path;
use std::time::Instant;

/// The benchmark cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchCase {
    /// A square elastic column under self-weight, quads, 4 per cell.
    Column,
    /// The footing, Tresca with EVS, under load, on quads.
    FootingQuad,
    /// The same on triangles.
    FootingTri,
}

impl BenchCase {
    pub fn name(self) -> &'static str {
        match self {
            BenchCase::Column => "column",
            BenchCase::FootingQuad => "footing-quad",
            BenchCase::FootingTri => "footing-tri",
        }
    }
}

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
pub fn case_for(kind: BenchCase, particles: usize, empty_factor: f64) -> Case {
    let cells = particles as f64 / 4.0;
    let (base, sets): (&str, Vec<String>) = match kind {
        BenchCase::Column => {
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
        BenchCase::FootingQuad | BenchCase::FootingTri => {
            let per = if kind == BenchCase::FootingTri {
                2.0
            } else {
                1.0
            };
            // 5 x 5 m of soil holds `cells` cells of size h
            let n = (cells / per).sqrt().round().max(5.0);
            let n = (n / 5.0).round().max(1.0) * 5.0;
            let h = 5.0 / n;
            let cell_type = if kind == BenchCase::FootingTri {
                "tri"
            } else {
                "quad"
            };
            (
                crate::case::DEFAULT_CASE,
                vec![
                    format!("mesh.block.h={h}"),
                    format!("mesh.block.cells=\"{cell_type}\""),
                    "mesh.block.air=0.0".into(),
                ],
            )
        }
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

/// The fastest of `repeat` measurements of `seconds` each, under `pressure`.
fn measure<M: Material, const NODES: usize>(
    problem: Problem<M>,
    formulation: Formulation,
    courant: f64,
    pressure: f64,
    seconds: f64,
    repeat: usize,
) -> (u64, f64, PhaseTimes) {
    let mut s = Solver::<M, NODES>::new(problem, formulation).expect("bench solver");
    let mut e = Explicit::new(&s, courant, false, 0.75);
    s.loads.pressure = pressure;
    // warm up: caches, page faults, the first cell changes
    for _ in 0..5 {
        e.step(&mut s).expect("bench step");
    }
    let mut best = (0, 0.0, PhaseTimes::default());
    for _ in 0..repeat {
        e.timing = Some(PhaseTimes::default());
        let start = Instant::now();
        let mut steps = 0u64;
        while steps < 10 || start.elapsed().as_secs_f64() < seconds {
            e.step(&mut s).expect("bench step");
            steps += 1;
        }
        let rate = s.particles.len() as f64 * steps as f64 / start.elapsed().as_secs_f64();
        let times = e.timing.take().unwrap_or_default();
        if rate > best.1 {
            best = (steps, rate, times);
        }
    }
    best
}

/// The one model of a bench case's materials.
fn only<T>(materials: Vec<AnyModel>, pick: impl Fn(AnyModel) -> Option<T>) -> Vec<T> {
    materials
        .into_iter()
        .map(|m| pick(m).expect("the bench case's model"))
        .collect()
}

/// Run one configuration on a pool of `threads` threads.
pub fn bench(
    kind: BenchCase,
    particles: usize,
    threads: usize,
    seconds: f64,
    repeat: usize,
    empty_factor: f64,
) -> BenchRow {
    let case = case_for(kind, particles, empty_factor);
    let setup = setup(&case, Path::new("<bench>")).expect("bench setup");
    let (f, courant) = (setup.formulation, setup.relaxation.courant);
    let mut problem = setup.problem;
    let n = problem.particles.len();
    let materials = std::mem::take(&mut problem.materials);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let (steps, rate, t) = pool.install(|| {
        crate::solver::par::with_awake_pool(|| match kind {
            BenchCase::Column => {
                let m: Vec<Elastic> = only(materials, |m| match m {
                    AnyModel::Elastic(e) => Some(e),
                    _ => None,
                });
                measure::<_, 4>(problem.with_materials(m), f, courant, 0.0, seconds, repeat)
            }
            // Under 400 kPa, where the soil below the footing edge yields.
            BenchCase::FootingQuad | BenchCase::FootingTri => {
                let m: Vec<Tresca> = only(materials, |m| match m {
                    AnyModel::Tresca(t) => Some(t),
                    _ => None,
                });
                let p = problem.with_materials(m);
                if kind == BenchCase::FootingTri {
                    measure::<_, 3>(p, f, courant, 400e3, seconds, repeat)
                } else {
                    measure::<_, 4>(p, f, courant, 400e3, seconds, repeat)
                }
            }
        })
    });
    let total = t.p2g + t.grid + t.g2p + t.stress + t.relocate;
    let shares = [t.p2g, t.grid, t.g2p, t.stress, t.relocate].map(|x| x / total.max(1e-30));
    let mut name = kind.name().to_string();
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

/// `mpm bench`: a row per case, size and thread count, on stdout.
pub fn print_table(
    cases: &[BenchCase],
    particles: &[usize],
    threads: &[usize],
    seconds: f64,
    repeat: usize,
    empty: Option<f64>,
) {
    println!(
        "{:<34} {:>9} {:>7} {:>7} {:>14}   p2g  grid   g2p stress reloc",
        "case", "particles", "threads", "steps", "particle-steps/s"
    );
    let mut runs: Vec<(BenchCase, usize, f64)> = Vec::new();
    for &c in cases {
        for &n in particles {
            runs.push((c, n, 1.0));
            if let (Some(f), BenchCase::Column) = (empty, c) {
                runs.push((c, n, f));
            }
        }
    }
    for (c, n, f) in runs {
        for &t in threads {
            let r = bench(c, n, t, seconds, repeat.max(1), f);
            let s = r.shares.map(|x| format!("{:>5.0}%", 100.0 * x)).join("");
            println!(
                "{:<34} {:>9} {:>7} {:>7} {:>14.3e} {s}",
                r.case, r.particles, r.threads, r.steps, r.particle_steps_per_second
            );
        }
    }
}
