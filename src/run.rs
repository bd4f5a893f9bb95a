//! `mpm run`: a case from file to output folder. Builds the mesh, seeds it,
//! picks the solver's cell size and material at compile time, runs the
//! loading and writes the summary.

use crate::case::{Case, ModelKind, SolverOptions};
use crate::error::InputError;
use crate::material::{Elastic, Material, Model, Tresca};
use crate::mesh::{CellKind, Mesh, gmsh};
use crate::output::run::{Frames, RunWriter};
use crate::particles::Particles;
use crate::seed;
use crate::solver::Solver;
use crate::solver::quasi_static::{Loading, StepRecord, Stop, Ultimate, ultimate};
use crate::vtk::write_atomic;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub const PI_PLUS_2: f64 = std::f64::consts::PI + 2.0;

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub title: String,
    pub case: String,
    pub cells: usize,
    pub nodes: usize,
    pub cell_type: String,
    pub particles: usize,
    pub particles_per_cell: usize,
    pub dt: f64,
    pub cohesion: Option<f64>,
    /// q_u (tangent) / c: the headline figure.
    pub qu_over_c: Option<f64>,
    /// Relative error of `qu_over_c` against pi + 2.
    pub qu_error: Option<f64>,
    pub qu_tangent_kpa: Option<f64>,
    pub qu_convergence_kpa: Option<f64>,
    pub qu_convergence_over_c: Option<f64>,
    pub settlement_m: f64,
    /// Index of the monitored particle in the particle frames.
    pub monitor_particle: usize,
    pub load_steps: usize,
    pub time_steps: u64,
    /// Times the particles were put back in cell order in memory.
    pub particle_reorders: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
    pub output_seconds: f64,
    pub stop: Stop,
    pub threads: usize,
    /// Things about the case a user should know (e.g. hourglass-prone integration).
    pub warnings: Vec<String>,
}

impl Summary {
    /// The lines printed at the end of a run.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let fmt_q = |q: Option<f64>, c: Option<f64>| match (q, c) {
            (Some(q), Some(c)) => format!(
                "{:.1} kPa, q/c = {:.4} ({:+.2}% against pi + 2)",
                q,
                q * 1e3 / c,
                100.0 * (q * 1e3 / c / PI_PLUS_2 - 1.0)
            ),
            (Some(q), None) => format!("{q:.1} kPa"),
            (None, _) => "not reached".into(),
        };
        s.push_str(&format!(
            "ultimate load q_u (tangent, ds/dq > 100x initial): {}\n",
            fmt_q(self.qu_tangent_kpa, self.cohesion)
        ));
        s.push_str(&format!(
            "ultimate load q_u (last converged step):        {}\n",
            fmt_q(self.qu_convergence_kpa, self.cohesion)
        ));
        s.push_str(&format!(
            "settlement at the monitored point: {:.4} m\n",
            self.settlement_m
        ));
        let stop = match &self.stop {
            Stop::MaxLoad => "the maximum load was reached".to_string(),
            Stop::NotConverged { pressure } => format!(
                "the load step at {:.1} kPa did not converge",
                pressure / 1e3
            ),
            Stop::Settlement { limit } => format!("the settlement passed {limit} m"),
            Stop::GravityNotConverged => "the self-weight stage did not converge".into(),
            Stop::Error { message } => format!("error: {message}"),
            Stop::Interrupted => "interrupted".into(),
            Stop::Collapse { pressure } => format!(
                "the tangent collapse at {:.1} kPa was found (stop.steps_after_collapse)",
                pressure / 1e3
            ),
        };
        s.push_str(&format!("stopped because {stop}\n"));
        s.push_str(&format!(
            "{} load steps, {} time steps (dt {:.3e} s), {} particles, {:.2} s wall, {:.2e} particle-steps/s\n",
            self.load_steps, self.time_steps, self.dt, self.particles, self.wall_seconds, self.particle_steps_per_second
        ));
        s
    }
}

/// Where a run writes and what it says on the way.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    pub progress: bool,
}

/// Errors of a run: bad input (before anything ran) or output trouble.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Input(#[from] InputError),
    /// Said once: the io error is part of the message, not a source to chain.
    #[error("{path}: {error}")]
    Output {
        path: PathBuf,
        error: std::io::Error,
    },
}

/// The mesh of a case.
pub fn case_mesh(case: &Case, case_file: &Path) -> Result<Mesh, InputError> {
    match (&case.mesh.file, &case.mesh.block) {
        (Some(f), _) => Ok(gmsh::read(f)?.0),
        (None, Some(b)) => b
            .mesh()
            .map_err(|w| InputError::at(case_file, "mesh.block", w)),
        (None, None) => Err(InputError::at(case_file, "mesh", "no mesh given")),
    }
}

/// The mesh, the seeded particles and the materials of a case, with every
/// group the case names checked against the mesh.
pub fn setup(case: &Case, case_file: &Path) -> Result<(Mesh, Particles, Vec<Model>), InputError> {
    let mesh = case_mesh(case, case_file)?;
    let bad = |place: &str, what: String| InputError::at(case_file, place, what);
    let groups: Vec<String> = mesh
        .group_names()
        .iter()
        .map(|g| format!("{} ({}D)", g.1, g.0))
        .collect();
    let known = || groups.join(", ");
    // Materials by 2D group; a cell gets one material.
    let mut density = vec![0.0; mesh.n_cells()];
    let mut material = vec![u16::MAX; mesh.n_cells()];
    for (i, m) in case.materials.iter().enumerate() {
        let set = mesh.cell_set(&m.group).ok_or_else(|| {
            bad(
                &format!("materials[{i}].group"),
                format!("no 2D group {:?} in the mesh; it has {}", m.group, known()),
            )
        })?;
        for &c in &set.cells {
            if material[c as usize] != u16::MAX {
                let other = &case.materials[material[c as usize] as usize].group;
                return Err(bad(
                    &format!("materials[{i}].group"),
                    format!(
                        "groups {other:?} and {:?} overlap: a cell can hold one material",
                        m.group
                    ),
                ));
            }
            material[c as usize] = i as u16;
            density[c as usize] = m.density;
        }
    }
    for (i, f) in case.fixities.iter().enumerate() {
        if mesh.group_nodes(&f.group).is_none() {
            return Err(bad(
                &format!("fixities[{i}].group"),
                format!("no group {:?} in the mesh; it has {}", f.group, known()),
            ));
        }
    }
    if let Some(l) = &case.load
        && mesh.edge_set(&l.group).is_none()
    {
        return Err(bad(
            "load.group",
            format!("no 1D group {:?} in the mesh; it has {}", l.group, known()),
        ));
    }
    let particles = seed::seed(
        &mesh,
        case.particles.placement,
        case.particles.per_cell,
        &density,
        &material,
    )
    .map_err(|w| bad("particles.per_cell", w))?;
    let models: Vec<Model> = case
        .materials
        .iter()
        .map(|m| {
            let e = Elastic::new(m.e, m.nu);
            match m.model {
                ModelKind::Elastic => Model::Elastic(e),
                ModelKind::Tresca => Model::Tresca(Tresca {
                    elastic: e,
                    c: m.cohesion.unwrap_or(0.0),
                }),
            }
        })
        .collect();
    Ok((mesh, particles, models))
}

/// What a case does that a user should hear about before trusting it.
pub fn warnings(case: &Case, mesh: &Mesh) -> Vec<String> {
    let mut w = mesh.warnings.clone();
    if case.particles.per_cell == 1 && mesh.count(CellKind::Quad4) > 0 {
        w.push(
            "1 particle per quad integrates each quad at one point: its hourglass modes have no stiffness \
             (on the 0.5 m footing the run stops near q/c = 3.6, far below pi + 2); use 4 or more particles per quad, or triangles"
                .into(),
        );
    }
    if !case.solver.evs && case.materials.iter().any(|m| m.nu > 0.45) {
        w.push("nu > 0.45 without enhanced volumetric strain: low-order cells lock (too stiff); set solver.evs = true".into());
    }
    if case.solver.mode == crate::case::Mode::Large && case.load.is_some() {
        let top = mesh.bounding_box()[3];
        let soil_top = case
            .materials
            .iter()
            .filter_map(|m| mesh.group_nodes(&m.group))
            .flatten()
            .map(|n| mesh.nodes[n as usize][1])
            .fold(f64::NEG_INFINITY, f64::max);
        if soil_top >= top {
            w.push("large deformation with no empty cells above the material: heaving particles will leave the mesh; add an air layer (mesh.block.air, or empty cells in Gmsh)".into());
        }
    }
    if case.solver.adaptive_damping && case.solver.damping != SolverOptions::default().damping {
        w.push(format!(
            "solver.damping = {} is not used: solver.adaptive_damping replaces the local damping",
            case.solver.damping
        ));
    }
    w
}

/// Run a case to its end, writing into `opts.out`.
pub fn run(case: &Case, case_file: &Path, opts: &RunOptions) -> Result<Summary, RunError> {
    // The solve runs on a thread of its own pool: a parallel loop then starts
    // where it is, instead of being handed across from an outside thread and
    // waited for (two context switches per loop, most of a small case's time),
    // and a pool of one runs every loop inline.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(case.solver.threads)
        .build()
        .map_err(|e| InputError::new(case_file, format!("solver.threads: {e}")))?;
    pool.install(|| crate::solver::par::with_awake_pool(|| solve(case, case_file, opts)))
}

fn solve(case: &Case, case_file: &Path, opts: &RunOptions) -> Result<Summary, RunError> {
    let (mesh, particles, models) = setup(case, case_file)?;
    if opts.progress {
        for w in warnings(case, &mesh) {
            eprintln!("warning: {w}");
        }
    }
    let k4 = mesh.uniform_kind() != Some(CellKind::Tri3);
    let all_elastic = models.iter().all(|m| matches!(m, Model::Elastic(_)));
    let all_tresca = models.iter().all(|m| matches!(m, Model::Tresca(_)));
    let elastic = || {
        models
            .iter()
            .map(|m| *m.elastic())
            .collect::<Vec<Elastic>>()
    };
    let tresca = || Model::tresca_of(&models);
    // Monomorphise the time step for the case: cell size and material.
    match (k4, all_elastic, all_tresca) {
        (true, true, _) => go::<Elastic, 4>(mesh, particles, elastic(), case, case_file, opts),
        (false, true, _) => go::<Elastic, 3>(mesh, particles, elastic(), case, case_file, opts),
        (true, _, true) => go::<Tresca, 4>(mesh, particles, tresca(), case, case_file, opts),
        (false, _, true) => go::<Tresca, 3>(mesh, particles, tresca(), case, case_file, opts),
        (true, _, _) => go::<Model, 4>(mesh, particles, models, case, case_file, opts),
        (false, _, _) => go::<Model, 3>(mesh, particles, models, case, case_file, opts),
    }
}

fn go<M: Material, const K: usize>(
    mesh: Mesh,
    particles: Particles,
    materials: Vec<M>,
    case: &Case,
    case_file: &Path,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    let out_err = |path: &Path| {
        let path = path.to_path_buf();
        move |error| RunError::Output { path, error }
    };
    let cohesion = case.materials.iter().find_map(|m| m.cohesion);
    let cell_type = match mesh.uniform_kind() {
        Some(CellKind::Tri3) => "tri3",
        Some(CellKind::Quad4) => "quad4",
        None => "mixed",
    };
    let (cells, nodes) = (mesh.n_cells(), mesh.n_nodes());
    let mut solver = Solver::<M, K>::new(mesh, particles, materials, case)
        .map_err(|w| InputError::new(case_file, w))?;
    let loading = Loading {
        force_tolerance: case.solver.force_tolerance,
        energy_tolerance: case.solver.energy_tolerance,
        max_steps: case.solver.max_steps_per_load_step,
        gravity: case.gravity.enabled,
        increment: case.load.as_ref().map_or(0.0, |l| l.increment),
        max_pressure: case.load.as_ref().map_or(0.0, |l| l.max),
        max_settlement: case.stop.max_settlement,
        steps_after_collapse: case.stop.steps_after_collapse,
    };
    let planned =
        (loading.max_pressure / loading.increment.max(f64::MIN_POSITIVE)).floor() as usize;
    let frames = Frames {
        every: case.output.every,
        particles: case.output.particles,
        grid: case.output.grid,
        fields: case.output.fields.clone(),
        materials: case.materials.iter().map(|m| m.group.clone()).collect(),
    };
    let mut writer = RunWriter::new(
        &opts.out,
        frames,
        cohesion.unwrap_or(f64::NAN),
        opts.progress,
        planned.max(1),
    )
    .map_err(out_err(&opts.out))?;
    let case_copy = opts.out.join("case.toml");
    write_atomic(&case_copy, |w| w.write_all(case.to_toml().as_bytes()))
        .map_err(out_err(&case_copy))?;
    let start = Instant::now();
    let (records, stop) = solver
        .run_loading(&loading, &mut writer)
        .map_err(out_err(&opts.out))?;
    let wall = start.elapsed().as_secs_f64();
    writer.finish_progress();
    // The last frame, whatever stopped the run.
    let last = records.last().map_or(0, |r| r.load_step);
    writer
        .frame(&solver.view(), last)
        .map_err(out_err(&opts.out))?;
    let summary = summarize(
        case,
        case_file,
        &solver,
        &records,
        stop,
        wall,
        writer.write_seconds,
        cohesion,
        cell_type,
        cells,
        nodes,
    );
    let path = opts.out.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
    write_atomic(&path, |w| w.write_all(json.as_bytes())).map_err(out_err(&path))?;
    Ok(summary)
}

#[allow(clippy::too_many_arguments)]
fn summarize<M: Material, const K: usize>(
    case: &Case,
    case_file: &Path,
    s: &Solver<M, K>,
    records: &[StepRecord],
    stop: Stop,
    wall: f64,
    output_seconds: f64,
    cohesion: Option<f64>,
    cell_type: &str,
    cells: usize,
    nodes: usize,
) -> Summary {
    let Ultimate {
        tangent,
        convergence,
    } = ultimate(records);
    let over_c = |q: Option<f64>| q.zip(cohesion).map(|(q, c)| q / c);
    let qu_over_c = over_c(tangent);
    let compute = (wall - output_seconds).max(1e-9);
    Summary {
        title: case.title.clone(),
        case: case_file.display().to_string(),
        cells,
        nodes,
        cell_type: cell_type.into(),
        particles: s.p.len(),
        particles_per_cell: case.particles.per_cell,
        dt: s.opts.dt,
        cohesion,
        qu_over_c,
        qu_error: qu_over_c.map(|r| r / PI_PLUS_2 - 1.0),
        qu_tangent_kpa: tangent.map(|q| q / 1e3),
        qu_convergence_kpa: convergence.map(|q| q / 1e3),
        qu_convergence_over_c: over_c(convergence),
        settlement_m: records.last().map_or(0.0, |r| r.settlement),
        monitor_particle: s.p.id[s.monitor] as usize,
        load_steps: records.iter().filter(|r| r.load_step > 0).count(),
        time_steps: s.steps,
        particle_reorders: s.reorder.count,
        wall_seconds: wall,
        particle_steps_per_second: s.steps as f64 * s.p.len() as f64 / compute,
        output_seconds,
        stop,
        threads: rayon::current_num_threads(),
        warnings: warnings(case, &s.mesh),
    }
}
