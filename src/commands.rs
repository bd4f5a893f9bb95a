//! The bodies of `mpm mesh`, `mpm seed` and `mpm plot`: each takes its
//! arguments and returns what it prints, so that `main` only parses and
//! prints.

use crate::error::InputError;
use crate::mesh::gmsh;
use crate::mesh::report::MeshReport;
use crate::output::{mesh_grid, plot, seeded_grid, vtk};
use crate::seed::{self, Placement};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a command can fail on, said once on one line.
#[derive(Debug, thiserror::Error)]
pub enum CommandError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error("{path}: cannot write: {error}", path = path.display())]
    Write {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{0}")]
    Other(String),
}

fn cannot_write(path: &Path) -> impl FnOnce(std::io::Error) -> CommandError {
    let path = path.to_path_buf();
    move |error| CommandError::Write { path, error }
}

/// `mpm mesh FILE [--json] [-o mesh.vtu]`: what is in the mesh, its
/// warnings among it.
pub fn mesh(file: &Path, json: bool, vtu: Option<&Path>) -> Result<String, CommandError> {
    let t = Instant::now();
    let (mesh, format) = gmsh::read(file)?;
    let read_s = t.elapsed().as_secs_f64();
    let report = MeshReport::of(&mesh);
    let mut out = if json {
        let mut v = serde_json::to_value(&report).expect("the report serialises");
        v["file"] = file.display().to_string().into();
        v["format"] = serde_json::to_value(&format).expect("the format serialises");
        v["read_seconds"] = read_s.into();
        serde_json::to_string_pretty(&v).expect("json") + "\n"
    } else {
        format!(
            "{}: MSH {} {}, read in {:.3} s\n{}",
            file.display(),
            format.version,
            if format.binary { "binary" } else { "ASCII" },
            read_s,
            report.text()
        )
    };
    if let Some(vtu) = vtu {
        let t = Instant::now();
        vtk::write_vtu(vtu, &mesh_grid(&mesh)).map_err(cannot_write(vtu))?;
        if !json {
            out.push_str(&format!(
                "wrote {} in {:.3} s\n",
                vtu.display(),
                t.elapsed().as_secs_f64()
            ));
        }
    }
    Ok(out)
}

/// `mpm seed FILE`: particles in every cell of a 2D group (every cell if the
/// mesh has none), each 2D group a material of its own. Returns the report
/// and the mesh's warnings.
pub fn seed(
    file: &Path,
    ppc: usize,
    placement: Placement,
    density: f64,
    vtu: Option<&Path>,
) -> Result<(String, Vec<String>), CommandError> {
    if !(density > 0.0 && density.is_finite()) {
        return Err(CommandError::Other(format!(
            "--density {density}: must be a positive number"
        )));
    }
    let (mesh, _) = gmsh::read(file)?;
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
    let names: Vec<&str> = mesh.cell_sets.iter().map(|s| s.name.as_str()).collect();
    let t = Instant::now();
    let p = seed::seed(&mesh, placement, ppc, &rho, &material)
        .map_err(|e| InputError::new(file, e.to_string()))?;
    let dt = t.elapsed().as_secs_f64();
    let vol: f64 = p.volume.iter().sum();
    let seeded: f64 = (0..mesh.n_cells())
        .filter(|&c| rho[c] > 0.0)
        .map(|c| mesh.areas[c])
        .sum();
    let mut out = format!(
        "{} particles in {} cells ({ppc} per cell, {placement:?}) in {dt:.3} s; volume {vol:.6} of seeded area {seeded:.6}\n",
        p.len(),
        mesh.n_cells()
    );
    if let Some(vtu) = vtu {
        let t = Instant::now();
        vtk::write_vtu(vtu, &seeded_grid(&p, &names)).map_err(cannot_write(vtu))?;
        let s = t.elapsed().as_secs_f64();
        let mb = std::fs::metadata(vtu).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
        out.push_str(&format!(
            "wrote {} ({mb:.1} MB) in {s:.3} s, {:.0} MB/s\n",
            vtu.display(),
            mb / s
        ));
    }
    Ok((out, mesh.warnings.clone()))
}

/// `mpm plot RUN...`: the runs' load-displacement curves in one PNG.
pub fn plot_runs(
    runs: &[PathBuf],
    png: &Path,
    title: &str,
    xmax: Option<f64>,
) -> Result<String, CommandError> {
    let curves = runs
        .iter()
        .map(|r| plot::read_curve(r))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| CommandError::Other(e.to_string()))?;
    plot::plot(&curves, title, xmax, png).map_err(cannot_write(png))?;
    Ok(format!("wrote {}\n", png.display()))
}
