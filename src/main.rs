//! The `mpm` command line: a thin layer over the library.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use mpm::mesh::{Mesh, gmsh, report::MeshReport};
use mpm::seed::{self, Placement};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "mpm",
    version,
    about = "Material Point Method for large-deformation geotechnics"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a Gmsh mesh and check that it is fit to compute on.
    Mesh {
        /// A Gmsh .msh file (4.1 or 2.2, ASCII or binary).
        file: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Write the mesh with its groups to this .vtu file.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Run a case: the quasi-static footing solve to failure.
    Run {
        /// A case file (TOML); without it, the compiled-in default case.
        case: Option<PathBuf>,
        /// Override a case value, e.g. --set solver.evs=false (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder [default: out/<case name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress line.
        #[arg(short, long)]
        quiet: bool,
        /// Print the case as it would run, defaults filled in, and stop.
        #[arg(long)]
        print_case: bool,
    },
    /// Draw the load-displacement curves of run folders to a PNG.
    Plot {
        /// Run output folders (each with load_displacement.csv).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// The PNG to write [default: <first run>/load_displacement.png].
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Title of the plot.
        #[arg(long, default_value = "strip footing: load against settlement")]
        title: String,
        /// Settlement axis up to this, m (a zoom).
        #[arg(long)]
        xmax: Option<f64>,
    },
    /// Particle-steps per second of the time step, no output written.
    Bench {
        /// Particle counts.
        #[arg(long, value_delimiter = ',', default_values_t = [10_000usize, 100_000, 1_000_000])]
        particles: Vec<usize>,
        /// Thread counts.
        #[arg(long, value_delimiter = ',', default_values_t = [1usize, 2])]
        threads: Vec<usize>,
        /// Cases: column, footing-quad, footing-tri.
        #[arg(long, value_delimiter = ',', default_values_t = ["column".to_string(), "footing-quad".to_string(), "footing-tri".to_string()])]
        cases: Vec<String>,
        /// Seconds of stepping per measurement.
        #[arg(long, default_value_t = 1.0)]
        seconds: f64,
        /// Measurements per configuration; the fastest is printed (a shared
        /// machine is only ever slowed down by its neighbours).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Also measure the column on a mesh this many times larger, the rest empty.
        #[arg(long)]
        empty: Option<f64>,
    },
    /// Seed material points in every cell of a mesh.
    #[command(after_help = format!("Supported particles per cell: {}", seed::SUPPORTED))]
    Seed {
        /// A Gmsh .msh file.
        file: PathBuf,
        /// Particles per cell.
        #[arg(long, default_value_t = 4)]
        ppc: usize,
        /// Where the particles go in a cell.
        #[arg(long, value_enum, default_value_t = Placement::Uniform)]
        placement: Placement,
        /// Density for the particle masses, kg/m3.
        #[arg(long, default_value_t = 1800.0, allow_negative_numbers = true)]
        density: f64,
        /// Write the particles to this .vtu file.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so a closed pipe makes println! panic; restore the
    // default: `mpm mesh --json | head` ends quietly, as `cat` would.
    #[cfg(unix)]
    // SAFETY: set once, before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn read_mesh(file: &Path) -> Result<Mesh> {
    let (mesh, _) = gmsh::read(file)?;
    Ok(mesh)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run {
            case,
            set,
            out,
            quiet,
            print_case,
        } => {
            let (case_path, c) = match &case {
                Some(p) => (p.clone(), mpm::case::Case::read(p, &set)?),
                None => (
                    PathBuf::from("<default case>"),
                    mpm::case::Case::default_case(&set)?,
                ),
            };
            if print_case {
                print!("{}", c.to_toml());
                return Ok(());
            }
            let stem = case
                .as_ref()
                .and_then(|p| p.file_stem())
                .map_or("default".into(), |s| s.to_string_lossy().to_string());
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(stem));
            let opts = mpm::run::RunOptions {
                out: out.clone(),
                progress: !quiet,
            };
            // Ctrl-C or SIGTERM: stop at the next check, write a last frame and
            // a summary saying so; a second signal ends the process at once.
            let _ = ctrlc::set_handler(|| {
                if mpm::output::run::INTERRUPTED.swap(true, std::sync::atomic::Ordering::Relaxed) {
                    std::process::exit(130);
                }
            });
            let summary = mpm::run::run(&c, &case_path, &opts)?;
            print!("{}", summary.text());
            println!("output in {}", out.display());
            if summary.stop == mpm::solver::quasi_static::Stop::Interrupted {
                eprintln!(
                    "interrupted: the output so far, a last frame and the summary are in {}",
                    out.display()
                );
                std::process::exit(130);
            }
            if let mpm::solver::quasi_static::Stop::Error { message } = &summary.stop {
                bail!(
                    "{}: {message} (output so far is in {})",
                    case_path.display(),
                    out.display()
                );
            }
        }
        Command::Plot {
            runs,
            output,
            title,
            xmax,
        } => {
            let curves = runs
                .iter()
                .map(|r| mpm::plot::read_curve(r))
                .collect::<Result<Vec<_>, _>>()
                .map_err(anyhow::Error::msg)?;
            let out = output.unwrap_or_else(|| runs[0].join("load_displacement.png"));
            mpm::plot::plot(&curves, &title, xmax, &out)
                .with_context(|| format!("{}: cannot write", out.display()))?;
            println!("wrote {}", out.display());
        }
        Command::Bench {
            particles,
            threads,
            cases,
            seconds,
            repeat,
            empty,
        } => {
            for c in &cases {
                if !["column", "footing-quad", "footing-tri"].contains(&c.as_str()) {
                    bail!(
                        "--cases: unknown case {c:?}; cases are column, footing-quad, footing-tri"
                    );
                }
            }
            println!(
                "{:<34} {:>9} {:>7} {:>7} {:>14}   p2g  grid   g2p stress reloc",
                "case", "particles", "threads", "steps", "particle-steps/s"
            );
            let mut runs: Vec<(String, usize, f64)> = Vec::new();
            for c in &cases {
                for &n in &particles {
                    runs.push((c.clone(), n, 1.0));
                    if let (Some(f), "column") = (empty, c.as_str()) {
                        runs.push((c.clone(), n, f));
                    }
                }
            }
            for (c, n, f) in runs {
                for &t in &threads {
                    let r = mpm::bench::bench(&c, n, t, seconds, repeat.max(1), f);
                    let s = r.shares.map(|x| format!("{:>5.0}%", 100.0 * x)).join("");
                    println!(
                        "{:<34} {:>9} {:>7} {:>7} {:>14.3e} {s}",
                        r.case, r.particles, r.threads, r.steps, r.particle_steps_per_second
                    );
                }
            }
        }
        Command::Mesh { file, json, output } => {
            let t = Instant::now();
            let (mesh, format) = gmsh::read(&file)?;
            let read_s = t.elapsed().as_secs_f64();
            let report = MeshReport::of(&mesh);
            if json {
                let mut v = serde_json::to_value(&report)?;
                v["file"] = file.display().to_string().into();
                v["format"] = serde_json::to_value(&format)?;
                v["read_seconds"] = read_s.into();
                println!("{}", serde_json::to_string_pretty(&v)?);
            } else {
                println!(
                    "{}: MSH {} {}, read in {:.3} s",
                    file.display(),
                    format.version,
                    if format.binary { "binary" } else { "ASCII" },
                    read_s
                );
                print!("{}", report.text());
            }
            if let Some(out) = output {
                let t = Instant::now();
                mpm::vtk::write_vtu(&out, &mpm::output::mesh_grid(&mesh))
                    .with_context(|| format!("{}: cannot write", out.display()))?;
                if !json {
                    println!(
                        "wrote {} in {:.3} s",
                        out.display(),
                        t.elapsed().as_secs_f64()
                    );
                }
            }
        }
        Command::Seed {
            file,
            ppc,
            placement,
            density,
            output,
        } => {
            if !(density > 0.0 && density.is_finite()) {
                bail!("--density {density}: must be a positive number");
            }
            let mesh = read_mesh(&file)?;
            for w in &mesh.warnings {
                eprintln!("warning: {w}");
            }
            let groups = mesh.cell_group_index();
            let rho: Vec<f64> = groups
                .iter()
                .map(|&g| {
                    if g >= 0 || mesh.cell_sets.is_empty() {
                        density
                    } else {
                        0.0
                    }
                })
                .collect();
            let material: Vec<u16> = groups.iter().map(|&g| g.max(0) as u16).collect();
            // each 2D group is a material of its own
            let names: Vec<&str> = mesh.cell_sets.iter().map(|s| s.name.as_str()).collect();
            let t = Instant::now();
            let p = seed::seed(&mesh, placement, ppc, &rho, &material)
                .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
            let dt = t.elapsed().as_secs_f64();
            let vol: f64 = p.volume.iter().sum();
            let seeded: f64 = (0..mesh.n_cells())
                .filter(|&c| rho[c] > 0.0)
                .map(|c| mesh.areas[c])
                .sum();
            println!(
                "{} particles in {} cells ({ppc} per cell, {placement:?}) in {dt:.3} s; volume {vol:.6} of seeded area {seeded:.6}",
                p.len(),
                mesh.n_cells()
            );
            if let Some(out) = output {
                let t = Instant::now();
                mpm::vtk::write_vtu(&out, &mpm::output::seeded_grid(&p, &names))
                    .with_context(|| format!("{}: cannot write", out.display()))?;
                let s = t.elapsed().as_secs_f64();
                let mb = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
                println!(
                    "wrote {} ({mb:.1} MB) in {s:.3} s, {:.0} MB/s",
                    out.display(),
                    mb / s
                );
            }
        }
    }
    Ok(())
}
