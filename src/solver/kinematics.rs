//! From the nodal displacement increment to the particles, whatever found
//! it (an explicit time step or a Newton iteration): strain increments,
//! enhanced volumetric strain, the stress update, and in large deformation
//! the positions, volumes and cells (Eq. 16-19).

use super::par::{CHUNK, min_chunks};
use super::problem::Mode;
use super::{SolveError, Solver, locate};
use crate::material::Material;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

impl<M: Material, const NODES: usize> Solver<M, NODES> {
    /// Strain, EVS and stress from `grid.du` (Eq. 16-19).
    pub fn strain_and_stress(&mut self) {
        self.strain_increments();
        self.smooth_volumetric_strain();
        self.update_stress();
    }

    /// Eq. 17-19, where the formulation has EVS.
    pub fn smooth_volumetric_strain(&mut self) {
        if self.formulation.evs {
            self.evs.apply(
                &self.mesh,
                &self.layout,
                &self.grid.active,
                &self.particles.volume,
                &mut self.de,
            );
        }
    }

    /// de_p = B_p du and the spin w = (d du_x/dy - d du_y/dx) / 2.
    pub fn strain_increments(&mut self) {
        let (du, sh, cell) = (&self.grid.du, &self.shape, &self.particles.cell);
        let n = self.de.len();
        (
            self.de.par_chunks_mut(CHUNK),
            self.spin.par_chunks_mut(CHUNK),
        )
            .into_par_iter()
            .with_min_len(min_chunks(n))
            .enumerate()
            .for_each(|(k, (de, spin))| {
                for (j, (de, spin)) in de.iter_mut().zip(spin).enumerate() {
                    let i = k * CHUNK + j;
                    let (g, nodes) = (&sh.grad[i], &sh.cell_nodes[cell[i] as usize]);
                    let mut d = [0.0; 3];
                    let mut w = 0.0;
                    for a in 0..NODES {
                        let u = du[nodes[a] as usize];
                        d[0] += g[a][0] * u[0];
                        d[1] += g[a][1] * u[1];
                        d[2] += g[a][1] * u[0] + g[a][0] * u[1];
                        w += 0.5 * (g[a][1] * u[0] - g[a][0] * u[1]);
                    }
                    *de = d;
                    *spin = w;
                }
            });
    }

    /// The Jaumann rotation (large deformation), then the material update.
    pub fn update_stress(&mut self) {
        let large = self.formulation.mode == Mode::Large;
        let p = &mut self.particles;
        let (de, spin, mats, material) = (&self.de, &self.spin, &self.materials, &p.material);
        let n = de.len();
        (
            p.stress.par_chunks_mut(CHUNK),
            p.strain.par_chunks_mut(CHUNK),
            self.state.par_chunks_mut(CHUNK),
        )
            .into_par_iter()
            .with_min_len(min_chunks(n))
            .enumerate()
            .for_each(|(k, (stress, strain, state))| {
                let parts = stress.iter_mut().zip(strain).zip(state);
                for (j, ((s, e), st)) in parts.enumerate() {
                    let i = k * CHUNK + j;
                    if large {
                        let w = spin[i];
                        let (sxx, syy, sxy) = (s[0], s[1], s[2]);
                        s[0] += 2.0 * w * sxy;
                        s[1] -= 2.0 * w * sxy;
                        s[2] += w * (syy - sxx);
                    }
                    let d = de[i];
                    mats[material[i] as usize].update(s, d, st);
                    e[0] += d[0];
                    e[1] += d[1];
                    e[2] += d[2];
                }
            });
    }

    /// Eq. 16: u_p += sum_i N_ip du_i; in large deformation also x_p, V_p and
    /// the particle's cell and shape functions.
    pub fn update_positions(&mut self) -> Result<(), SolveError> {
        let large = self.formulation.mode == Mode::Large;
        let moved = AtomicUsize::new(0);
        let left = std::sync::Mutex::new(None);
        {
            let (du, mesh, de) = (&self.grid.du, &self.mesh, &self.de);
            let sh = &mut self.shape;
            let (affine, cell_nodes) = (&sh.affine, &sh.cell_nodes);
            let p = &mut self.particles;
            let ids = &p.id;
            let n = de.len();
            (
                sh.n.par_chunks_mut(CHUNK),
                sh.grad.par_chunks_mut(CHUNK),
                p.x.par_chunks_mut(CHUNK),
                p.volume.par_chunks_mut(CHUNK),
                p.cell.par_chunks_mut(CHUNK),
                p.xi.par_chunks_mut(CHUNK),
                self.displacement.par_chunks_mut(CHUNK),
            )
                .into_par_iter()
                .with_min_len(min_chunks(n))
                .enumerate()
                .for_each(|(k, (n_s, grad_s, x, vol, cell, xi, u))| {
                    let parts = n_s
                        .iter_mut()
                        .zip(grad_s)
                        .zip(x)
                        .zip(vol)
                        .zip(cell)
                        .zip(xi)
                        .zip(u);
                    for (j, ((((((n, grad), xp), vol), c), xip), ui)) in parts.enumerate() {
                        let i = k * CHUNK + j;
                        let nodes = &cell_nodes[*c as usize];
                        let mut d = [0.0; 2];
                        for a in 0..NODES {
                            let dn = du[nodes[a] as usize];
                            d[0] += n[a] * dn[0];
                            d[1] += n[a] * dn[1];
                        }
                        ui[0] += d[0];
                        ui[1] += d[1];
                        if !large {
                            continue;
                        }
                        xp[0] += d[0];
                        xp[1] += d[1];
                        *vol *= 1.0 + de[i][0] + de[i][1];
                        let cu = *c as usize;
                        let followed = if affine.is_affine[cu] {
                            affine.follow(mesh, cu, *xip, d)
                        } else {
                            locate::follow(mesh, cu, *xp, *xip)
                        };
                        if let Some((new, nn, g)) = followed {
                            // the common case: still in its cell, nodes unchanged
                            *xip = new;
                            *n = nn;
                            *grad = g;
                            continue;
                        }
                        match locate::find_cell(mesh, *c, *xp) {
                            Some((nc, new)) => {
                                *c = nc;
                                *xip = new;
                                moved.fetch_add(1, Ordering::Relaxed);
                            }
                            None => {
                                let mut l = left.lock().expect("no panics hold this lock");
                                // the lowest seed index, whatever the chunk order
                                let id = ids[i];
                                if l.as_ref().is_none_or(|&(j, _)| id < j) {
                                    *l = Some((id, *xp));
                                }
                                continue;
                            }
                        }
                        let (nn, g) = locate::shape_at(mesh, *c as usize, *xip);
                        *n = nn;
                        *grad = g;
                    }
                });
        }
        if let Some((id, x)) = left.into_inner().expect("no panics hold this lock") {
            return Err(SolveError::LeftMesh {
                particle: id as usize,
                x,
                step: self.steps,
            });
        }
        if large {
            let moved = moved.into_inner();
            if moved > 0 {
                self.refresh_active();
                self.note_cell_changes(moved);
            }
            self.refresh_load_points()?;
        }
        Ok(())
    }
}
