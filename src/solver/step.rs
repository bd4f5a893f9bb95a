//! One explicit MPM time step (MUSL), as the paper writes it (Eq. 10-16):
//!
//! 1. particle to grid: lumped mass, momentum, internal and external force (Eq. 10-12)
//! 2. grid update: nodal acceleration with local damping, fixities
//! 3. particle velocities from the nodal accelerations (Eq. 14)
//! 4. nodal velocities re-mapped from the particles, fixities (Eq. 15)
//! 5. nodal displacement increments and particle strain increments (Eq. 16)
//! 6. enhanced volumetric strain (Eq. 17-19), when on
//! 7. stress update (Jaumann rotation in large deformation, then the material)
//! 8. positions, volumes and cells, in large deformation (Eq. 16)

use super::{SolveError, Solver, locate};
use crate::case::Mode;
use crate::material::Material;

/// A speed no soil particle reaches in a quasi-static run; past it the
/// explicit scheme has gone unstable.
const MAX_SPEED: f64 = 1e3;

impl<M: Material, const K: usize> Solver<M, K> {
    /// Advance one time step.
    pub fn step(&mut self) -> Result<(), SolveError> {
        self.particle_to_grid();
        self.grid_update()?;
        self.update_particle_velocities();
        self.remap_nodal_velocities()?;
        self.strain_increments();
        if self.opts.evs {
            self.evs.apply(
                &self.mesh,
                &self.active_cells,
                &self.grid.active,
                &self.p.cell,
                &self.p.volume,
                &mut self.de,
            );
        }
        self.update_stress();
        self.update_positions()?;
        self.steps += 1;
        Ok(())
    }

    /// Eq. 10-12: m_i = sum m_p N_ip, p_i = sum m_p N_ip v_p,
    /// F_int,i = sum B_ip^T sigma_p V_p, F_ext,i = sum N_ip (m_p g + t_p).
    fn particle_to_grid(&mut self) {
        let g = &mut self.grid;
        for &n in &g.active {
            let n = n as usize;
            g.mass[n] = 0.0;
            g.momentum[n] = [0.0; 2];
            g.f_int[n] = [0.0; 2];
            g.f_ext[n] = [0.0; 2];
        }
        let grav = self.opts.gravity;
        let p = &self.p;
        let sh = &self.shape;
        for i in 0..p.len() {
            let (m, v, vol, s) = (p.mass[i], p.velocity[i], p.volume[i], p.stress[i]);
            let n = &sh.n[i];
            let grad = &sh.grad[i];
            let nodes = &sh.nodes[i];
            for a in 0..K {
                let j = nodes[a] as usize;
                let mn = m * n[a];
                g.mass[j] += mn;
                g.momentum[j][0] += mn * v[0];
                g.momentum[j][1] += mn * v[1];
                g.f_int[j][0] += vol * (s[0] * grad[a][0] + s[2] * grad[a][1]);
                g.f_int[j][1] += vol * (s[2] * grad[a][0] + s[1] * grad[a][1]);
                g.f_ext[j][0] += mn * grav[0];
                g.f_ext[j][1] += mn * grav[1];
            }
        }
        let q = self.pressure;
        for lp in &self.loaded {
            for a in 0..K {
                let j = lp.nodes[a] as usize;
                g.f_ext[j][0] += lp.n[a] * q * lp.force[0];
                g.f_ext[j][1] += lp.n[a] * q * lp.force[1];
            }
        }
        if q != 0.0 {
            for &n in &g.active {
                let n = n as usize;
                g.f_ext[n][0] += q * g.nodal_load[n][0];
                g.f_ext[n][1] += q * g.nodal_load[n][1];
            }
        }
    }

    /// a_i = (F_ext - F_int + F_damp) / m_i with F_damp = -alpha |F| sign(v_i),
    /// zero on fixed directions. Also measures the out-of-balance force.
    fn grid_update(&mut self) -> Result<(), SolveError> {
        let g = &mut self.grid;
        let alpha = self.opts.damping;
        let (mut res2, mut ext2) = (0.0, 0.0);
        for &n in &g.active {
            let n = n as usize;
            let m = g.mass[n];
            for d in 0..2 {
                let free = g.free[n][d];
                let f = (g.f_ext[n][d] - g.f_int[n][d]) * free;
                res2 += f * f;
                ext2 += g.f_ext[n][d] * g.f_ext[n][d] * free;
                let v = g.momentum[n][d];
                let damp = if v != 0.0 {
                    -alpha * f.abs() * v.signum()
                } else {
                    0.0
                };
                g.acc[n][d] = if m > 0.0 { (f + damp) / m * free } else { 0.0 };
            }
        }
        if !res2.is_finite() {
            let n = g.active.iter().copied().find(|&n| {
                !(g.f_int[n as usize][0].is_finite() && g.f_int[n as usize][1].is_finite())
            });
            let what = match n {
                Some(n) => format!(
                    "internal force {:?} at node {} ({:?})",
                    g.f_int[n as usize],
                    self.mesh.node_tags[n as usize],
                    self.mesh.nodes[n as usize]
                ),
                None => "a non-finite nodal force".to_string(),
            };
            return Err(SolveError::Blowup {
                step: self.steps,
                what,
            });
        }
        self.residual = res2.sqrt();
        self.f_ext_norm = ext2.sqrt();
        Ok(())
    }

    /// Eq. 14: v_p += dt sum_i N_ip a_i.
    fn update_particle_velocities(&mut self) {
        let dt = self.opts.dt;
        let acc = &self.grid.acc;
        let sh = &self.shape;
        for (i, v) in self.p.velocity.iter_mut().enumerate() {
            let (n, nodes) = (&sh.n[i], &sh.nodes[i]);
            for a in 0..K {
                let j = nodes[a] as usize;
                v[0] += dt * n[a] * acc[j][0];
                v[1] += dt * n[a] * acc[j][1];
            }
        }
    }

    /// Eq. 15: m_i v_i = sum_p m_p N_ip v_p, then the fixities; Eq. 16:
    /// du_i = dt v_i. Also the kinetic energy and the external work.
    fn remap_nodal_velocities(&mut self) -> Result<(), SolveError> {
        let g = &mut self.grid;
        for &n in &g.active {
            g.momentum[n as usize] = [0.0; 2];
        }
        let p = &self.p;
        let sh = &self.shape;
        for i in 0..p.len() {
            let (m, v) = (p.mass[i], p.velocity[i]);
            for a in 0..K {
                let j = sh.nodes[i][a] as usize;
                let mn = m * sh.n[i][a];
                g.momentum[j][0] += mn * v[0];
                g.momentum[j][1] += mn * v[1];
            }
        }
        let dt = self.opts.dt;
        let (mut ek, mut work) = (0.0, 0.0);
        let (mut vmax, mut at) = (0.0f64, 0usize);
        for &n in &g.active {
            let n = n as usize;
            let m = g.mass[n];
            for d in 0..2 {
                let v = if m > 0.0 {
                    g.momentum[n][d] / m * g.free[n][d]
                } else {
                    0.0
                };
                g.velocity[n][d] = v;
                g.du[n][d] = dt * v;
                ek += 0.5 * m * v * v;
                work += g.f_ext[n][d] * dt * v;
                if !(v.abs() <= vmax) {
                    vmax = v.abs();
                    at = n;
                }
            }
        }
        self.e_kin = ek;
        self.w_ext += work;
        if !(vmax < MAX_SPEED) {
            return Err(SolveError::Blowup {
                step: self.steps,
                what: format!(
                    "nodal speed {vmax:.3e} m/s at node {} ({:?}): the time step is too large for this material and mesh",
                    self.mesh.node_tags[at], self.mesh.nodes[at]
                ),
            });
        }
        Ok(())
    }

    /// de_p = B_p du and the spin w = (d du_x/dy - d du_y/dx) / 2.
    fn strain_increments(&mut self) {
        let du = &self.grid.du;
        let sh = &self.shape;
        for i in 0..self.de.len() {
            let (g, nodes) = (&sh.grad[i], &sh.nodes[i]);
            let mut d = [0.0; 3];
            let mut w = 0.0;
            for a in 0..K {
                let u = du[nodes[a] as usize];
                d[0] += g[a][0] * u[0];
                d[1] += g[a][1] * u[1];
                d[2] += g[a][1] * u[0] + g[a][0] * u[1];
                w += 0.5 * (g[a][1] * u[0] - g[a][0] * u[1]);
            }
            self.de[i] = d;
            self.spin[i] = w;
        }
    }

    /// The Jaumann rotation (large deformation), then the material update.
    fn update_stress(&mut self) {
        let large = self.opts.mode == Mode::Large;
        let p = &mut self.p;
        for i in 0..p.len() {
            let s = &mut p.stress[i];
            if large {
                let w = self.spin[i];
                let (sxx, syy, sxy) = (s[0], s[1], s[2]);
                s[0] += 2.0 * w * sxy;
                s[1] -= 2.0 * w * sxy;
                s[2] += w * (syy - sxx);
            }
            let de = self.de[i];
            self.materials[p.material[i] as usize].update(s, de, &mut p.eps_p[i]);
            p.strain[i][0] += de[0];
            p.strain[i][1] += de[1];
            p.strain[i][2] += de[2];
        }
    }

    /// Eq. 16: u_p += sum_i N_ip du_i; in large deformation also x_p, V_p and
    /// the particle's cell.
    fn update_positions(&mut self) -> Result<(), SolveError> {
        let large = self.opts.mode == Mode::Large;
        let du = &self.grid.du;
        let mut moved_cell = false;
        for i in 0..self.p.len() {
            let (n, nodes) = (&self.shape.n[i], &self.shape.nodes[i]);
            let mut d = [0.0; 2];
            for a in 0..K {
                let u = du[nodes[a] as usize];
                d[0] += n[a] * u[0];
                d[1] += n[a] * u[1];
            }
            self.u[i][0] += d[0];
            self.u[i][1] += d[1];
            if large {
                let x = &mut self.p.x[i];
                x[0] += d[0];
                x[1] += d[1];
                self.p.volume[i] *= 1.0 + self.de[i][0] + self.de[i][1];
            }
        }
        if large {
            for i in 0..self.p.len() {
                let c = self.p.cell[i];
                let x = self.p.x[i];
                if let Some(xi) = locate::natural(&self.mesh, c as usize, x) {
                    self.p.xi[i] = xi;
                } else {
                    let (nc, xi) =
                        locate::find_cell(&self.mesh, c, x).ok_or(SolveError::LeftMesh {
                            particle: i,
                            x,
                            step: self.steps,
                        })?;
                    self.p.cell[i] = nc;
                    self.p.xi[i] = xi;
                    moved_cell = true;
                }
                self.refresh_shape(i);
            }
            if moved_cell {
                self.refresh_active();
            }
            self.refresh_load_points()?;
        }
        Ok(())
    }
}
