//! Rigid bodies and their contact with the soil (Bardenhagen et al. 2000;
//! Huang et al. 2011, explicit form). A rigid body keeps particles of its
//! own, outside the soil's field, and a nodal field of its own: where it
//! has particles, and its volume gradient g_i = sum_p V_p grad N_ip, which
//! points out of the body and is as long as the body's boundary at node i.
//! At a node both the soil and a body touch, the soil's velocity is
//! corrected against the body's where they approach, by the interface's law.
//! Where the soil may separate, each node keeps the gap it opened, and the
//! soil comes back across it freely: a velocity check alone holds it off
//! wherever it turned back, and every bounce widens the gap. In large
//! deformation the soil flows past the nodes and a node's gap goes stale;
//! it is capped at [`GAP_CAP`] of the node's boundary length.
//!
//! The body moves as one (translation only): held, driven along a direction
//! by the displacement steps, pushed by the load steps' force, or free under
//! gravity and the soil's push.

use super::locate;
use crate::mesh::Mesh;

/// The law across an interface in shear. Every one but `Tied` lets the
/// soil separate from the body, unless the body says otherwise
/// ([`BodySpec::separation`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interface {
    /// One velocity: the soil moves with the body, in every direction.
    Tied,
    /// No shear.
    Frictionless,
    /// Shear up to mu times the normal force.
    Coulomb { mu: f64 },
    /// Shear up to `shear` Pa (alpha c of an undrained clay), whatever
    /// the normal force.
    Adhesion { shear: f64 },
}

/// How a rigid body moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// At rest, whatever pushes it.
    Held,
    /// A prescribed velocity along this unit vector: the displacement
    /// steps set how far.
    Driven { direction: [f64; 2] },
    /// A prescribed force along this unit vector: the load steps' pressure
    /// times the body's width; the body moves under it, its weight and
    /// the soil's push.
    Force { direction: [f64; 2] },
    /// Under its weight and the soil's push only.
    Free,
}

impl Motion {
    /// The direction of a driven or loaded body.
    pub fn direction(self) -> Option<[f64; 2]> {
        match self {
            Motion::Driven { direction } | Motion::Force { direction } => Some(direction),
            _ => None,
        }
    }
}

/// A rigid body, as the problem gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySpec {
    pub name: String,
    pub interface: Interface,
    pub motion: Motion,
    /// Its particles: position, volume, mass and cell.
    pub x: Vec<[f64; 2]>,
    pub volume: Vec<f64>,
    pub mass: Vec<f64>,
    pub cell: Vec<u32>,
    /// The mesh follows it (a body driven along y): see [`super::moving_mesh`].
    pub moving_mesh: bool,
    /// The soil may leave it: no tension crosses. Without, the normal is
    /// bonded (an undrained clay's suction) and only the shear law acts.
    pub separation: bool,
}

/// A rigid body in the solve.
#[derive(Clone, Debug)]
pub struct RigidBody {
    pub name: String,
    pub interface: Interface,
    pub motion: Motion,
    pub x: Vec<[f64; 2]>,
    pub volume: Vec<f64>,
    pub mass: Vec<f64>,
    pub cell: Vec<u32>,
    pub moving_mesh: bool,
    pub separation: bool,
    pub total_mass: f64,
    /// Its extent across its direction of motion (across y for a free or
    /// held body), m: a driven body's reaction over it is a pressure.
    pub width: f64,
    pub velocity: [f64; 2],
    /// Since the stage began.
    pub displacement: [f64; 2],
    /// The soil's force on the body in the last step, N/m.
    pub force: [f64; 2],
    /// Per mesh node: the volume gradient where the body has particles.
    grad: Vec<[f64; 2]>,
    /// Per mesh node where both touch: the contact normal, into the body:
    /// the soil's volume gradient or the body's reversed, whichever is
    /// longer, so the flatter side's. Right at a footing's corner (the
    /// soil's flat surface), at a wall's top (the wall's face) and under a
    /// block's corner (the floor); the average of the two tilts at each of
    /// these, and under a sliding block the tilt lifted it (3% more normal
    /// force, and friction, at 45 degrees).
    normal: Vec<[f64; 2]>,
    /// Per mesh node: the first pass found it sticking.
    stuck: Vec<bool>,
    /// Per mesh node: how far the soil has moved off the body along the
    /// normal since they last touched there, m.
    gap: Vec<f64>,
    present: Vec<bool>,
    /// The nodes where `present` is set, and were before the last scatter.
    nodes: Vec<u32>,
    was: Vec<u32>,
}

impl RigidBody {
    pub fn new(spec: BodySpec, mesh: &Mesh) -> Self {
        let direction = spec.motion.direction().unwrap_or([0.0, -1.0]);
        let across = [-direction[1], direction[0]];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &c in &spec.cell {
            let k = mesh.kinds[c as usize].nodes();
            for &n in &mesh.cells[c as usize][..k] {
                let p = mesh.nodes[n as usize];
                let s = p[0] * across[0] + p[1] * across[1];
                lo = lo.min(s);
                hi = hi.max(s);
            }
        }
        let n = mesh.n_nodes();
        RigidBody {
            total_mass: spec.mass.iter().sum(),
            width: hi - lo,
            name: spec.name,
            interface: spec.interface,
            motion: spec.motion,
            x: spec.x,
            volume: spec.volume,
            mass: spec.mass,
            cell: spec.cell,
            moving_mesh: spec.moving_mesh,
            separation: spec.separation,
            velocity: [0.0; 2],
            displacement: [0.0; 2],
            force: [0.0; 2],
            grad: vec![[0.0; 2]; n],
            normal: vec![[0.0; 2]; n],
            stuck: vec![false; n],
            gap: vec![0.0; n],
            present: vec![false; n],
            nodes: Vec::with_capacity(n),
            was: Vec::with_capacity(n),
        }
    }

    /// The body's nodal field where its particles are now.
    fn scatter(&mut self, mesh: &Mesh) {
        for &n in &self.nodes {
            self.present[n as usize] = false;
            self.grad[n as usize] = [0.0; 2];
            self.stuck[n as usize] = false;
        }
        std::mem::swap(&mut self.nodes, &mut self.was);
        self.nodes.clear();
        for i in 0..self.x.len() {
            let Some((c, xi)) = locate::find_cell(mesh, self.cell[i], self.x[i]) else {
                continue; // outside the mesh: it touches no soil
            };
            self.cell[i] = c;
            let (_, g) = locate::shape_at(mesh, c as usize, xi);
            let k = mesh.kinds[c as usize].nodes();
            for (a, &n) in mesh.cells[c as usize][..k].iter().enumerate() {
                let n = n as usize;
                if !self.present[n] {
                    self.present[n] = true;
                    self.nodes.push(n as u32);
                }
                self.grad[n][0] += self.volume[i] * g[a][0];
                self.grad[n][1] += self.volume[i] * g[a][1];
            }
        }
        // a node the body has left holds no gap when it comes back
        for &n in &self.was {
            if !self.present[n as usize] {
                self.gap[n as usize] = 0.0;
            }
        }
    }

    /// The unit contact normal at node `n` (into the body), the fixed
    /// directions `free` taken out: a fixed direction is a symmetry plane,
    /// across which the mirrored bodies' gradients cancel. None where
    /// nothing is left.
    fn unit_normal(&self, n: usize, free: [f64; 2]) -> Option<[f64; 2]> {
        let g = self.grad[n];
        let length = g[0].hypot(g[1]);
        let (gx, gy) = (self.normal[n][0] * free[0], self.normal[n][1] * free[1]);
        let norm = gx.hypot(gy);
        (norm > 1e-12 * length).then(|| [gx / norm, gy / norm])
    }

    /// The soil's velocity change at a node of soil mass `m`, trial
    /// velocity `v` and free directions `free`, or None where there is no
    /// contact. `dt` turns an adhesion into a velocity. The first pass
    /// (on the accelerations) decides whether the node sticks; the second
    /// (on the re-mapped velocities) keeps that decision: it takes out any
    /// approach again, and a stuck node's slip, but adds no friction of its
    /// own (over-counting it slowed a block on a 45 degree incline by 6%).
    fn correction(
        &mut self,
        n: usize,
        v: [f64; 2],
        m: f64,
        free: [f64; 2],
        dt: f64,
        first: bool,
    ) -> Option<[f64; 2]> {
        if !self.present[n] || m <= 0.0 {
            return None;
        }
        let rel = [v[0] - self.velocity[0], v[1] - self.velocity[1]];
        if self.interface == Interface::Tied {
            return Some([-rel[0] * free[0], -rel[1] * free[1]]);
        }
        if first {
            self.stuck[n] = false;
        }
        let length = self.grad[n][0].hypot(self.grad[n][1]);
        let normal = self.unit_normal(n, free)?;
        let vn = rel[0] * normal[0] + rel[1] * normal[1];
        let tangential = [rel[0] - vn * normal[0], rel[1] - vn * normal[1]];
        let vt = tangential[0].hypot(tangential[1]);
        // the soil first closes its gap freely (a bonded node has none)
        let closing = vn - self.gap[n] / dt;
        let touches = closing > 0.0 || !self.separation;
        // the share of the tangential velocity taken out
        let stick = if first {
            if !touches {
                return None;
            }
            let limit = match self.interface {
                Interface::Tied => f64::INFINITY,
                Interface::Frictionless => 0.0,
                // pulled on a bonded interface, it carries no friction
                Interface::Coulomb { mu } => mu * closing.max(0.0),
                Interface::Adhesion { shear } => shear * length * dt / m,
            };
            self.stuck[n] = vt <= limit;
            if vt > 0.0 { (limit / vt).min(1.0) } else { 0.0 }
        } else if self.stuck[n] {
            1.0
        } else if touches {
            0.0
        } else {
            return None;
        };
        let vn = if self.separation {
            closing.max(0.0)
        } else {
            closing
        };
        Some([
            (-vn * normal[0] - stick * tangential[0]) * free[0],
            (-vn * normal[1] - stick * tangential[1]) * free[1],
        ])
    }
}

/// Every rigid body, and the contact force on the soil per node.
#[derive(Clone, Debug, Default)]
pub struct Bodies {
    pub list: Vec<RigidBody>,
    /// The bodies' force on the soil at each node in the last step, N/m.
    pub contact_force: Vec<[f64; 2]>,
    touched: Vec<u32>,
}

/// What the soil's grid gives the contact: per node its mass, whether it is active, and its
/// free directions.
pub struct SoilNodes<'a> {
    pub mass: &'a [f64],
    pub free: &'a [[f64; 2]],
    pub active: &'a [bool],
}

impl Bodies {
    pub fn new(specs: Vec<BodySpec>, mesh: &Mesh) -> Self {
        let list: Vec<RigidBody> = specs.into_iter().map(|b| RigidBody::new(b, mesh)).collect();
        let n = if list.is_empty() { 0 } else { mesh.n_nodes() };
        Bodies {
            list,
            contact_force: vec![[0.0; 2]; n],
            touched: Vec::with_capacity(n),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The body the displacement or load steps move, if any.
    pub fn driven(&self) -> Option<&RigidBody> {
        self.list.iter().find(|b| b.motion.direction().is_some())
    }

    /// Each body's nodal field where its particles are now.
    pub fn scatter(&mut self, mesh: &Mesh) {
        for b in &mut self.list {
            b.scatter(mesh);
        }
    }

    /// Each contact normal: the soil's volume gradient at the body's nodes,
    /// gathered from the soil particles of the cells around each node
    /// (no scatter over the whole soil), minus the body's.
    pub fn normals<const NODES: usize>(
        &mut self,
        mesh: &Mesh,
        layout: &super::Layout,
        soil: &crate::particles::Particles,
        shape: &super::state::ShapeCache,
        active: &[bool],
    ) {
        for b in &mut self.list {
            for &n in &b.nodes {
                let n = n as usize;
                if !active[n] {
                    continue;
                }
                let mut g = [0.0; 2];
                for &c in mesh.node_cells.row(n) {
                    let slot = layout.slot[c as usize];
                    if slot == crate::mesh::NONE {
                        continue;
                    }
                    let nodes = &shape.cell_nodes[c as usize];
                    let a = (0..NODES)
                        .find(|&a| nodes[a] as usize == n)
                        .expect("node of its cell");
                    for &i in layout.particles.row(slot as usize) {
                        let i = i as usize;
                        g[0] += soil.volume[i] * shape.grad[i][a][0];
                        g[1] += soil.volume[i] * shape.grad[i][a][1];
                    }
                }
                // the longer gradient is the flatter side's: a corner's is
                // shorter (by about 1/sqrt 2) than a flat face's
                let own = b.grad[n];
                b.normal[n] = if g[0].hypot(g[1]) >= own[0].hypot(own[1]) {
                    g
                } else {
                    [-own[0], -own[1]]
                };
            }
        }
    }

    /// A driven body's velocity for this step: `speed` along its direction.
    pub fn drive(&mut self, speed: f64) {
        for b in &mut self.list {
            match b.motion {
                Motion::Driven { direction } => {
                    b.velocity = [speed * direction[0], speed * direction[1]];
                }
                Motion::Held => b.velocity = [0.0; 2],
                _ => {}
            }
        }
    }

    /// Contact on the grid's accelerations: the soil's trial velocity
    /// p_i / m_i + dt a_i is corrected, the force that takes, m_i dv / dt,
    /// is the contact force, and its opposite is summed on each body.
    /// Returns the change of |F_ext - F_int|^2 at the contact nodes, the
    /// contact force counting with the external ones.
    pub fn on_accelerations(
        &mut self,
        soil: &SoilNodes,
        out_of_balance: impl Fn(usize) -> [f64; 2],
        momentum: &[[f64; 2]],
        acc: &mut [[f64; 2]],
        dt: f64,
    ) -> f64 {
        for &n in &self.touched {
            self.contact_force[n as usize] = [0.0; 2];
        }
        self.touched.clear();
        let mut change = 0.0;
        for b in &mut self.list {
            b.force = [0.0; 2];
            for k in 0..b.nodes.len() {
                let n = b.nodes[k] as usize;
                let m = soil.mass[n];
                if !soil.active[n] || m <= 0.0 {
                    continue;
                }
                let v = [
                    momentum[n][0] / m + dt * acc[n][0],
                    momentum[n][1] / m + dt * acc[n][1],
                ];
                let Some(dv) = b.correction(n, v, m, soil.free[n], dt, true) else {
                    continue;
                };
                let f = [m * dv[0] / dt, m * dv[1] / dt];
                acc[n][0] += dv[0] / dt;
                acc[n][1] += dv[1] / dt;
                b.force[0] -= f[0];
                b.force[1] -= f[1];
                let c = &mut self.contact_force[n];
                if *c == [0.0; 2] {
                    self.touched.push(n as u32);
                }
                // the out-of-balance force before and after this body's push
                let r = out_of_balance(n);
                let before = [r[0] + c[0], r[1] + c[1]];
                c[0] += f[0];
                c[1] += f[1];
                let after = [r[0] + c[0], r[1] + c[1]];
                change +=
                    (after[0].powi(2) + after[1].powi(2)) - (before[0].powi(2) + before[1].powi(2));
            }
        }
        change
    }

    /// Contact on the nodal velocities re-mapped from the particles (MUSL):
    /// the same correction, with the displacement increments that follow.
    pub fn on_velocities(
        &mut self,
        soil: &SoilNodes,
        velocity: &mut [[f64; 2]],
        du: &mut [[f64; 2]],
        u: &mut [[f64; 2]],
        dt: f64,
    ) {
        for b in &mut self.list {
            for k in 0..b.nodes.len() {
                let n = b.nodes[k] as usize;
                if !soil.active[n] {
                    continue;
                }
                if let Some(dv) =
                    b.correction(n, velocity[n], soil.mass[n], soil.free[n], dt, false)
                {
                    for d in 0..2 {
                        velocity[n][d] += dv[d];
                        du[n][d] += dt * dv[d];
                        u[n][d] += dt * dv[d];
                    }
                }
                if b.separation && soil.mass[n] > 0.0 {
                    b.open_gap(n, velocity[n], soil.free[n], dt);
                }
            }
        }
    }

    /// Move each body over the step. A loaded or free body accelerates under
    /// `load` (the loads' pressure, times its width along its direction), its
    /// weight and the soil's push, with the soil's damping (`viscosity` c,
    /// or the local `alpha`). Positions follow in large deformation only.
    /// Returns the squares of the bodies' out-of-balance and applied forces.
    pub fn advance(
        &mut self,
        dt: f64,
        gravity: [f64; 2],
        pressure: f64,
        (viscosity, alpha): (f64, f64),
        large: bool,
    ) -> (f64, f64) {
        let (mut res2, mut ext2) = (0.0, 0.0);
        for b in &mut self.list {
            let applied = match b.motion {
                Motion::Force { direction } => [
                    pressure * b.width * direction[0],
                    pressure * b.width * direction[1],
                ],
                Motion::Free => [0.0; 2],
                Motion::Held | Motion::Driven { .. } => {
                    b.move_by(dt, large);
                    continue;
                }
            };
            let m = b.total_mass;
            let f = [
                applied[0] + m * gravity[0] + b.force[0],
                applied[1] + m * gravity[1] + b.force[1],
            ];
            for d in 0..2 {
                let v = b.velocity[d];
                let damp = if v != 0.0 {
                    -alpha * f[d].abs() * v.signum() - viscosity * m * v
                } else {
                    0.0
                };
                b.velocity[d] += dt * (f[d] + damp) / m;
                res2 += f[d] * f[d];
                let e = applied[d] + m * gravity[d];
                ext2 += e * e;
            }
            b.move_by(dt, large);
        }
        (res2, ext2)
    }

    /// A new stage: displacements from zero.
    pub fn reset_stage(&mut self) {
        for b in &mut self.list {
            b.displacement = [0.0; 2];
        }
    }
}

/// A node's gap is at most this share of its boundary length (a quarter
/// cell): soil that has moved off by more has flowed on past the node, and
/// a gap it left there would let a body run unresisted into the soil that
/// came in its place. A quarter cell is a particle spacing at 4 per cell.
pub const GAP_CAP: f64 = 0.25;

/// The gap after the soil moved off the body at normal speed `vn` (into the
/// body positive) over `dt`, from `gap`, capped for a node of boundary
/// length `length`.
fn next_gap(gap: f64, vn: f64, dt: f64, length: f64) -> f64 {
    (gap - vn * dt).clamp(0.0, GAP_CAP * length)
}

impl RigidBody {
    /// The gap at node `n` after the soil moved at `v` over the step.
    fn open_gap(&mut self, n: usize, v: [f64; 2], free: [f64; 2], dt: f64) {
        let Some(normal) = self.unit_normal(n, free) else {
            return;
        };
        let rel = [v[0] - self.velocity[0], v[1] - self.velocity[1]];
        let vn = rel[0] * normal[0] + rel[1] * normal[1];
        self.gap[n] = next_gap(self.gap[n], vn, dt, self.grad[n][0].hypot(self.grad[n][1]));
    }

    fn move_by(&mut self, dt: f64, large: bool) {
        let d = [dt * self.velocity[0], dt * self.velocity[1]];
        self.displacement[0] += d[0];
        self.displacement[1] += d[1];
        if large {
            for x in &mut self.x {
                x[0] += d[0];
                x[1] += d[1];
            }
        }
    }

    /// How far it has moved along its direction (down for a free one).
    pub fn travel(&self) -> f64 {
        let d = self.motion.direction().unwrap_or([0.0, -1.0]);
        self.displacement[0] * d[0] + self.displacement[1] * d[1]
    }

    /// The soil's push against its direction of motion, N/m.
    pub fn reaction(&self) -> f64 {
        let d = self.motion.direction().unwrap_or([0.0, -1.0]);
        -(self.force[0] * d[0] + self.force[1] * d[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gap_opens_as_the_soil_leaves_closes_as_it_comes_back_and_stops_at_a_quarter_cell() {
        let (dt, length) = (1e-3, 0.2);
        // leaving at 10 mm/s for a step: 10 um apart
        let g = next_gap(0.0, -10e-3, dt, length);
        assert!((g - 10e-6).abs() < 1e-18);
        // coming back closes it, and no further
        assert_eq!(next_gap(g, 20e-3, dt, length), 0.0);
        // however fast the soil leaves, a quarter of the node's length
        assert_eq!(next_gap(0.0, -1e3, dt, length), GAP_CAP * length);
    }
}
