//! One explicit MPM time step (MUSL), as the paper writes it (Eq. 10-16):
//!
//! 1. particle to grid: lumped mass, momentum, internal and external force (Eq. 10-12)
//! 2. grid update: nodal acceleration with local damping, fixities
//! 3. particle velocities from the nodal accelerations (Eq. 14), and in
//!    the same pass 4. nodal velocities re-mapped from them, fixities (Eq. 15)
//! 5. nodal displacement increments and particle strain increments (Eq. 16)
//! 6. enhanced volumetric strain (Eq. 17-19), when on
//! 7. stress update (Jaumann rotation in large deformation, then the material)
//! 8. positions, volumes and cells, in large deformation (Eq. 16)
//!
//! Particle loops run in parallel chunks; the scatters to the grid run one
//! block colour at a time ([`super::Layout`]), so no two threads touch a
//! node and every sum is taken in the same order whatever the thread count.

use super::par::{Shared, for_chunks, sum_chunks};
use super::{Damping, SolveError, Solver, locate};
use crate::case::Mode;
use crate::material::Material;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// A speed no soil particle reaches in a quasi-static run; past it the
/// explicit scheme has gone unstable.
const MAX_SPEED: f64 = 1e3;

/// Seconds spent in each phase, when timing is on (`mpm bench`).
#[derive(Clone, Debug, Default)]
pub struct PhaseTimes {
    pub p2g: f64,
    pub grid: f64,
    pub g2p: f64,
    pub stress: f64,
    pub relocate: f64,
}

impl<M: Material, const K: usize> Solver<M, K> {
    /// Advance one time step.
    pub fn step(&mut self) -> Result<(), SolveError> {
        let mut clock = self.timing.is_some().then(Instant::now);
        let mut lap = |slot: fn(&mut PhaseTimes) -> &mut f64, t: &mut Option<PhaseTimes>| {
            if let (Some(c), Some(t)) = (clock.as_mut(), t.as_mut()) {
                let now = Instant::now();
                *slot(t) += (now - *c).as_secs_f64();
                *c = now;
            }
        };
        self.particle_to_grid();
        lap(|t| &mut t.p2g, &mut self.timing);
        self.grid_update()?;
        lap(|t| &mut t.grid, &mut self.timing);
        self.update_velocities()?;
        self.strain_increments();
        lap(|t| &mut t.g2p, &mut self.timing);
        if self.opts.evs {
            self.evs.apply(
                &self.mesh,
                &self.layout,
                &self.grid.active,
                &self.p.volume,
                &mut self.de,
            );
        }
        self.update_stress();
        lap(|t| &mut t.stress, &mut self.timing);
        self.update_positions()?;
        lap(|t| &mut t.relocate, &mut self.timing);
        self.steps += 1;
        Ok(())
    }

    /// Eq. 10-12: m_i = sum m_p N_ip, p_i = sum m_p N_ip v_p,
    /// F_int,i = sum B_ip^T sigma_p V_p, F_ext,i = sum N_ip (m_p g + t_p).
    /// Gravity is uniform, so sum N_ip m_p g = m_i g: it needs no scatter.
    fn particle_to_grid(&mut self) {
        let g = &mut self.grid;
        {
            let (mass, mom, fi) = (
                Shared::new(&mut g.mass),
                Shared::new(&mut g.momentum),
                Shared::new(&mut g.f_int),
            );
            let active = &g.active;
            for_chunks(active.len(), |r| {
                for &n in &active[r] {
                    let n = n as usize;
                    // SAFETY: each active node is in one chunk.
                    unsafe {
                        *mass.get(n) = 0.0;
                        *mom.get(n) = [0.0; 2];
                        *fi.get(n) = [0.0; 2];
                    }
                }
            });
            let (p, sh) = (&self.p, &self.shape);
            let cell = &p.cell;
            self.layout.for_particles(|i| {
                let (m, v, vol, s) = (p.mass[i], p.velocity[i], p.volume[i], p.stress[i]);
                let (n, grad, nodes) = (&sh.n[i], &sh.grad[i], &sh.cell_nodes[cell[i] as usize]);
                for a in 0..K {
                    let j = nodes[a] as usize;
                    let mn = m * n[a];
                    // SAFETY: blocks of one colour share no node.
                    unsafe {
                        *mass.get(j) += mn;
                        let mo = mom.get(j);
                        mo[0] += mn * v[0];
                        mo[1] += mn * v[1];
                        let f = fi.get(j);
                        f[0] += vol * (s[0] * grad[a][0] + s[2] * grad[a][1]);
                        f[1] += vol * (s[2] * grad[a][0] + s[1] * grad[a][1]);
                    }
                }
            });
        }
        let grav = self.opts.gravity;
        {
            let (fe, mass, active) = (Shared::new(&mut g.f_ext), &g.mass, &g.active);
            for_chunks(active.len(), |r| {
                for &n in &active[r] {
                    let n = n as usize;
                    // SAFETY: each active node is in one chunk.
                    unsafe { *fe.get(n) = [mass[n] * grav[0], mass[n] * grav[1]] };
                }
            });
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
            for &n in &g.loaded_nodes {
                let n = n as usize;
                if g.is_active[n] {
                    g.f_ext[n][0] += q * g.nodal_load[n][0];
                    g.f_ext[n][1] += q * g.nodal_load[n][1];
                }
            }
        }
    }

    /// The adaptive damping coefficient c = 2 omega. With dF_int = K v dt
    /// over a step, omega^2 = v.K v / v.M v = v.dF_int / (dt v.M v) over the
    /// free nodal dofs. Kept from the last step when the quotient is not
    /// positive (no motion, or softening), and at most 1/dt for stability.
    fn adaptive_viscosity(&mut self) -> f64 {
        let g = &self.grid;
        let (active, mass, mom, fi, prev, free) = (
            &g.active,
            &g.mass,
            &g.momentum,
            &g.f_int,
            &g.f_int_prev,
            &g.free,
        );
        let [vkv, vmv, _] = sum_chunks(active.len(), &mut self.partials, |r| {
            let (mut vkv, mut vmv) = (0.0, 0.0);
            for &n in &active[r] {
                let n = n as usize;
                let m = mass[n];
                if m <= 0.0 {
                    continue;
                }
                for d in 0..2 {
                    let v = mom[n][d] / m * free[n][d];
                    vkv += v * (fi[n][d] - prev[n][d]);
                    vmv += m * v * v;
                }
            }
            [vkv, vmv, 0.0]
        });
        let dt = self.opts.dt;
        let Damping::Adaptive { c } = &mut self.opts.damping else {
            return 0.0;
        };
        let omega2 = vkv / (dt * vmv);
        if omega2 > 0.0 && omega2.is_finite() {
            *c = (2.0 * omega2.sqrt()).min(1.0 / dt);
        }
        *c
    }

    /// a_i = (F_ext - F_int + F_damp) / m_i with F_damp = -alpha |F| sign(v_i)
    /// (local) or -c m_i v_i (adaptive), zero on fixed directions. Also measures the out-of-balance force.
    fn grid_update(&mut self) -> Result<(), SolveError> {
        let (alpha, c) = match self.opts.damping {
            Damping::Local { alpha } => (alpha, 0.0),
            Damping::Adaptive { .. } => (0.0, self.adaptive_viscosity()),
        };
        let g = &mut self.grid;
        let keep = !g.f_int_prev.is_empty();
        let (acc, prev) = (Shared::new(&mut g.acc), Shared::new(&mut g.f_int_prev));
        let (active, mass, mom, fe, fi, free) =
            (&g.active, &g.mass, &g.momentum, &g.f_ext, &g.f_int, &g.free);
        let [res2, ext2, _] = sum_chunks(active.len(), &mut self.partials, |r| {
            let (mut res2, mut ext2) = (0.0, 0.0);
            for &n in &active[r] {
                let n = n as usize;
                let m = mass[n];
                // SAFETY: each active node is in one chunk.
                let a = unsafe { acc.get(n) };
                for d in 0..2 {
                    let free = free[n][d];
                    let f = (fe[n][d] - fi[n][d]) * free;
                    res2 += f * f;
                    ext2 += fe[n][d] * fe[n][d] * free;
                    let v = mom[n][d];
                    let damp = if v != 0.0 {
                        -alpha * f.abs() * v.signum() - c * v
                    } else {
                        0.0
                    };
                    a[d] = if m > 0.0 { (f + damp) / m * free } else { 0.0 };
                }
                if keep {
                    // SAFETY: each active node is in one chunk.
                    unsafe { *prev.get(n) = fi[n] };
                }
            }
            [res2, ext2, 0.0]
        });
        if !res2.is_finite() {
            let n = active
                .iter()
                .copied()
                .find(|&n| !(fi[n as usize][0].is_finite() && fi[n as usize][1].is_finite()));
            let what = match n {
                Some(n) => format!(
                    "internal force {:?} at node {} ({:?})",
                    fi[n as usize], self.mesh.node_tags[n as usize], self.mesh.nodes[n as usize]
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

    /// Eq. 14: v_p += dt sum_i N_ip a_i, and in the same pass Eq. 15:
    /// m_i v_i = sum_p m_p N_ip v_p, then the fixities; Eq. 16: du_i = dt v_i.
    /// Also the kinetic energy and the external work.
    fn update_velocities(&mut self) -> Result<(), SolveError> {
        let dt = self.opts.dt;
        let g = &mut self.grid;
        {
            let mom = Shared::new(&mut g.momentum);
            let active = &g.active;
            for_chunks(active.len(), |r| {
                for &n in &active[r] {
                    // SAFETY: each active node is in one chunk.
                    unsafe { *mom.get(n as usize) = [0.0; 2] };
                }
            });
            let (acc, sh, mass, cell) = (&g.acc, &self.shape, &self.p.mass, &self.p.cell);
            let vel = Shared::new(&mut self.p.velocity);
            self.layout.for_particles(|i| {
                let (n, nodes) = (&sh.n[i], &sh.cell_nodes[cell[i] as usize]);
                // SAFETY: particle i is in one block only.
                let v = unsafe { vel.get(i) };
                for a in 0..K {
                    let j = nodes[a] as usize;
                    v[0] += dt * n[a] * acc[j][0];
                    v[1] += dt * n[a] * acc[j][1];
                }
                let m = mass[i];
                for a in 0..K {
                    let mn = m * n[a];
                    // SAFETY: as in particle_to_grid.
                    let mo = unsafe { mom.get(nodes[a] as usize) };
                    mo[0] += mn * v[0];
                    mo[1] += mn * v[1];
                }
            });
        }
        let (vel, du, un) = (
            Shared::new(&mut g.velocity),
            Shared::new(&mut g.du),
            Shared::new(&mut g.u),
        );
        let (active, mass, mom, fe, free) = (&g.active, &g.mass, &g.momentum, &g.f_ext, &g.free);
        let [ek, work, too_fast] = sum_chunks(active.len(), &mut self.partials, |r| {
            let (mut ek, mut work, mut fast) = (0.0, 0.0, 0.0);
            for &n in &active[r] {
                let n = n as usize;
                let m = mass[n];
                // SAFETY: each active node is in one chunk.
                let (vn, dn, un) = unsafe { (vel.get(n), du.get(n), un.get(n)) };
                for d in 0..2 {
                    let v = if m > 0.0 {
                        mom[n][d] / m * free[n][d]
                    } else {
                        0.0
                    };
                    vn[d] = v;
                    dn[d] = dt * v;
                    un[d] += dt * v;
                    ek += 0.5 * m * v * v;
                    work += fe[n][d] * dt * v;
                    if !(v.abs() < MAX_SPEED) {
                        fast += 1.0;
                    }
                }
            }
            [ek, work, fast]
        });
        self.e_kin = ek;
        self.w_ext += work;
        if too_fast > 0.0 {
            let n = active
                .iter()
                .map(|&n| n as usize)
                .max_by(|&a, &b| {
                    let s = |n: usize| g.velocity[n][0].hypot(g.velocity[n][1]);
                    s(a).total_cmp(&s(b))
                })
                .expect("active nodes");
            return Err(SolveError::Blowup {
                step: self.steps,
                what: format!(
                    "nodal velocity {:?} m/s at node {} ({:?}): the time step is too large for this material and mesh",
                    g.velocity[n], self.mesh.node_tags[n], self.mesh.nodes[n]
                ),
            });
        }
        Ok(())
    }

    /// de_p = B_p du and the spin w = (d du_x/dy - d du_y/dx) / 2.
    fn strain_increments(&mut self) {
        let (du, sh, cell) = (&self.grid.du, &self.shape, &self.p.cell);
        let (de, spin) = (Shared::new(&mut self.de), Shared::new(&mut self.spin));
        for_chunks(sh.n.len(), |r| {
            for i in r {
                let (g, nodes) = (&sh.grad[i], &sh.cell_nodes[cell[i] as usize]);
                let mut d = [0.0; 3];
                let mut w = 0.0;
                for a in 0..K {
                    let u = du[nodes[a] as usize];
                    d[0] += g[a][0] * u[0];
                    d[1] += g[a][1] * u[1];
                    d[2] += g[a][1] * u[0] + g[a][0] * u[1];
                    w += 0.5 * (g[a][1] * u[0] - g[a][0] * u[1]);
                }
                // SAFETY: particle i belongs to this chunk only.
                unsafe {
                    *de.get(i) = d;
                    *spin.get(i) = w;
                }
            }
        });
    }

    /// The Jaumann rotation (large deformation), then the material update.
    fn update_stress(&mut self) {
        let large = self.opts.mode == Mode::Large;
        let p = &mut self.p;
        let (stress, strain, eps_p) = (
            Shared::new(&mut p.stress),
            Shared::new(&mut p.strain),
            Shared::new(&mut p.eps_p),
        );
        let (de, spin, mats, material) = (&self.de, &self.spin, &self.materials, &p.material);
        for_chunks(de.len(), |r| {
            for i in r {
                // SAFETY: particle i belongs to this chunk only.
                let (s, e, ep) = unsafe { (stress.get(i), strain.get(i), eps_p.get(i)) };
                if large {
                    let w = spin[i];
                    let (sxx, syy, sxy) = (s[0], s[1], s[2]);
                    s[0] += 2.0 * w * sxy;
                    s[1] -= 2.0 * w * sxy;
                    s[2] += w * (syy - sxx);
                }
                let d = de[i];
                mats[material[i] as usize].update(s, d, ep);
                e[0] += d[0];
                e[1] += d[1];
                e[2] += d[2];
            }
        });
    }

    /// Eq. 16: u_p += sum_i N_ip du_i; in large deformation also x_p, V_p and
    /// the particle's cell and shape functions.
    fn update_positions(&mut self) -> Result<(), SolveError> {
        let large = self.opts.mode == Mode::Large;
        let moved = AtomicUsize::new(0);
        let left = std::sync::Mutex::new(None);
        {
            let (du, mesh, de) = (&self.grid.du, &self.mesh, &self.de);
            let sh = &mut self.shape;
            let (affine, cell_nodes) = (&sh.affine, &sh.cell_nodes);
            let (n_s, grad_s) = (Shared::new(&mut sh.n), Shared::new(&mut sh.grad));
            let p = &mut self.p;
            let ids = &p.id;
            let (x, vol, cell, xi) = (
                Shared::new(&mut p.x),
                Shared::new(&mut p.volume),
                Shared::new(&mut p.cell),
                Shared::new(&mut p.xi),
            );
            let u = Shared::new(&mut self.u);
            for_chunks(de.len(), |r| {
                for i in r {
                    // SAFETY: particle i belongs to this chunk only.
                    let (n, c) = unsafe { (n_s.get(i), cell.get(i)) };
                    let nodes = &cell_nodes[*c as usize];
                    let mut d = [0.0; 2];
                    for a in 0..K {
                        let dn = du[nodes[a] as usize];
                        d[0] += n[a] * dn[0];
                        d[1] += n[a] * dn[1];
                    }
                    let ui = unsafe { u.get(i) };
                    ui[0] += d[0];
                    ui[1] += d[1];
                    if !large {
                        continue;
                    }
                    let (xp, xip) = unsafe { (x.get(i), xi.get(i)) };
                    xp[0] += d[0];
                    xp[1] += d[1];
                    unsafe { *vol.get(i) *= 1.0 + de[i][0] + de[i][1] };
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
                        unsafe { *grad_s.get(i) = g };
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
                    unsafe { *grad_s.get(i) = g };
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
