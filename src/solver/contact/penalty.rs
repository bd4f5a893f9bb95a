//! Contact under Newton (the implicit scheme): a penalty spring across the
//! interface at each node where the soil touches a body, in the body's
//! frame at the node, normal n (into the body) and tangent t (n turned
//! counter-clockwise):
//!
//! ```text
//! rel = du_soil - du_body           (the step's relative displacement)
//! N   = k (rel . n - gap)           pressed if > 0; none if < 0 and the soil may separate
//! S   = S0 - k rel . t,  |S| <= limit(N) (the law's shear force), else it slips
//! f   = -N n + S t                  (on the soil; its opposite on the body)
//! ```
//!
//! The gap is the spring's memory, kept per node from step to step: how
//! far the soil is off the body, negative where it presses, so a pressed
//! node carries its force into the next step and the penetration does not
//! grow step by step; S0 is the shear the last step ended with. A held,
//! driven or turned body's nodal displacement is known. A loaded or free
//! body's motion over the step, q = (its centre's displacement, and the
//! angle it turns if it turns), is solved for with the soil's: du_body =
//! U + R(theta) r - r at a node r from its centre, and its equations are
//!
//! ```text
//! R_q = F_applied + sum_springs J^T (-f),   J = d du_body / d q
//! ```
//!
//! (the applied force: the load steps' pressure times its width, at its
//! eccentricity, and its weight). The tangent is exact in each region
//! (pressed or open, stuck or slipping; Coulomb's slip is not symmetric),
//! with the turning arm's own term.
//!
//! The stiffness is `penalty` times the soil's constrained modulus times
//! the node's boundary length over its cells' least height: a spring
//! `penalty` times as stiff as the soil's column under it, so the soil
//! overlaps the body by 1/penalty of what it compresses.

use super::{Bodies, GAP_CAP, SoilNodes};
use crate::mesh::Mesh;

/// A degree of freedom: a node's, in a direction, or one of the loaded
/// bodies' unknowns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dof {
    Node(u32, usize),
    Body(usize),
}

/// The angle of a body's unknowns `q[at..at + size]`: none unless it turns.
fn turn(q: &[f64], at: usize, size: usize) -> f64 {
    if size == 3 { q[at + 2] } else { 0.0 }
}

/// The penalty factor the implicit scheme uses unless the case says.
pub const PENALTY: f64 = 100.0;

/// One spring: a node where a body touches the soil, for one step.
#[derive(Clone, Copy, Debug)]
pub struct Spring {
    pub node: u32,
    body: usize,
    /// Unit, into the body, the node's fixed directions taken out.
    normal: [f64; 2],
    /// The body's displacement at the node over the step.
    moved: [f64; 2],
    /// A loaded or free body's: its first unknown, how many (2, or 3 if it
    /// turns), and the node's place from its centre at the step's start.
    unknown: Option<(usize, usize)>,
    arm: [f64; 2],
    /// The arm turned with the body at the increment last evaluated.
    turned: [f64; 2],
    /// d moved / d q (columns x, y, angle) at the increment last evaluated.
    jacobian: [[f64; 3]; 2],
    free: [f64; 2],
    k: f64,
    length: f64,
    /// At the increment last evaluated: the force on the soil, N/m, and
    /// -d force / d du_soil, the spring's part of the tangent.
    pub force: [f64; 2],
    pub tangent: [[f64; 2]; 2],
    /// The normal's compression at that increment, m (negative: open).
    closing: f64,
    shear: f64,
}

/// What a step needs of the soil to set its springs up.
pub struct SpringSetup<'a> {
    pub mesh: &'a Mesh,
    pub layout: &'a crate::solver::Layout,
    pub particles: &'a crate::particles::Particles,
    pub shape: &'a crate::solver::state::ShapeCache,
    pub nodes: SoilNodes<'a>,
    /// The soil's constrained modulus (the stiffest material's), Pa.
    pub modulus: f64,
    pub penalty: f64,
    /// Large deformation: a loaded body turns by its angle exactly (in
    /// small strain, by its linearisation, theta k x r).
    pub large: bool,
}

impl Bodies {
    /// A step's start: each body's nodal field and normals where its
    /// particles are, its motion over the step (`travel` along its
    /// direction, as the displacement steps set it), and a spring at each
    /// node where it touches the soil, in the order of the bodies' names.
    pub fn begin_newton<const NODES: usize>(&mut self, soil: &SpringSetup, travel: f64) {
        let SpringSetup { mesh, nodes, .. } = soil;
        let mesh_moves = self.list.iter().any(|b| b.moving_mesh);
        for b in &mut self.list {
            b.scatter(mesh, mesh_moves);
            b.drive(travel);
            b.force = [0.0; 2];
            b.moment = 0.0;
        }
        self.normals::<NODES>(mesh, soil.layout, soil.particles, soil.shape, nodes.active);
        self.springs.clear();
        self.large = soil.large;
        for &k in &self.order {
            let b = &self.list[k];
            for &n in &b.nodes {
                let n = n as usize;
                if !nodes.active[n] || nodes.mass[n] <= 0.0 {
                    continue;
                }
                let free = nodes.free[n];
                if free == [0.0; 2] {
                    continue;
                }
                let Some(normal) = b
                    .unit_normal(n, free)
                    .or(b.law.tied().then_some([0.0, 1.0]))
                else {
                    continue;
                };
                let length = b.grad[n][0].hypot(b.grad[n][1]);
                let h = mesh
                    .node_cells
                    .row(n)
                    .iter()
                    .map(|&c| mesh.heights[c as usize])
                    .fold(f64::INFINITY, f64::min);
                let x = nodes.x[n];
                self.springs.push(Spring {
                    node: n as u32,
                    body: k,
                    normal,
                    moved: b.displacement_at(x),
                    unknown: self.unknown_of(k),
                    arm: [x[0] - b.centre[0], x[1] - b.centre[1]],
                    turned: [x[0] - b.centre[0], x[1] - b.centre[1]],
                    jacobian: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                    free,
                    k: soil.penalty * soil.modulus * length / h,
                    length,
                    force: [0.0; 2],
                    tangent: [[0.0; 2]; 2],
                    closing: 0.0,
                    shear: 0.0,
                });
            }
        }
    }

    /// A start for the step's increment: the nodes the bodies press on
    /// moved with them, so the springs carry what they carried.
    pub fn start_newton(&self, du: &mut [[f64; 2]]) {
        for s in &self.springs {
            let b = &self.list[s.body];
            if b.gap[s.node as usize] <= 0.0 || b.law.tied() {
                let n = s.node as usize;
                du[n] = [s.moved[0] * s.free[0], s.moved[1] * s.free[1]];
            }
        }
    }

    /// Each spring's force and tangent at the soil's increment `du` and
    /// the loaded bodies' motion `q`, the forces summed into `force` (on the
    /// soil, per node; zero elsewhere where it was set before).
    pub fn spring_forces(&mut self, du: &[[f64; 2]], q: &[f64], force: &mut [[f64; 2]]) {
        for s in &self.springs {
            force[s.node as usize] = [0.0; 2];
        }
        for s in &mut self.springs {
            let b = &self.list[s.body];
            let n = s.node as usize;
            if let Some((at, size)) = s.unknown {
                let angle = turn(q, at, size);
                let r = s.arm;
                s.turned = if self.large {
                    let (sin, cos) = angle.sin_cos();
                    [cos * r[0] - sin * r[1], sin * r[0] + cos * r[1]]
                } else {
                    r
                };
                let spin = [-angle * s.turned[1], angle * s.turned[0]];
                s.moved = if self.large {
                    [q[at] + s.turned[0] - r[0], q[at + 1] + s.turned[1] - r[1]]
                } else {
                    [q[at] + spin[0], q[at + 1] + spin[1]]
                };
                // d (R r) / d angle (k x r in small strain)
                s.jacobian[0][2] = -s.turned[1];
                s.jacobian[1][2] = s.turned[0];
            }
            let (nn, t) = (s.normal, [-s.normal[1], s.normal[0]]);
            let rel = [
                (du[n][0] - s.moved[0]) * s.free[0],
                (du[n][1] - s.moved[1]) * s.free[1],
            ];
            let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
            s.closing = dot(rel, nn) - b.gap[n];
            // touching counts (a block set on a floor has its stiffness)
            let pressed = s.closing >= 0.0 || !b.separation || b.law.tied();
            // dN / drel = kn n, dS / drel = ks n + kt t
            let (normal, kn) = if pressed {
                (s.k * s.closing, s.k)
            } else {
                (0.0, 0.0)
            };
            let trial = b.shear[n] - s.k * dot(rel, t);
            let limit = b.law.shear_force(normal, s.length);
            // a law that never carries shear never sticks; friction sticks
            // where it touches unpressed and has not moved
            let never = limit == 0.0 && b.law.friction() == 0.0;
            let (shear, ks, kt) = if trial.abs() <= limit && !never {
                (trial, 0.0, -s.k)
            } else {
                let sign = trial.signum();
                let slope = if normal > 0.0 { b.law.friction() } else { 0.0 };
                (sign * limit, sign * slope * kn, 0.0)
            };
            s.shear = shear;
            s.force = [
                (-normal * nn[0] + shear * t[0]) * s.free[0],
                (-normal * nn[1] + shear * t[1]) * s.free[1],
            ];
            // -df/drel = n (dN/drel)^T - t (dS/drel)^T
            for r in 0..2 {
                for c in 0..2 {
                    s.tangent[r][c] = nn[r] * kn * nn[c] - t[r] * (ks * nn[c] + kt * t[c]);
                }
            }
            force[n][0] += s.force[0];
            force[n][1] += s.force[1];
        }
    }

    /// The first unknown of body `k` and how many it has, if it is loaded
    /// or free.
    fn unknown_of(&self, k: usize) -> Option<(usize, usize)> {
        let mut at = 0;
        for &j in &self.order {
            let size = self.list[j].unknowns();
            if j == k {
                return (size > 0).then_some((at, size));
            }
            at += size;
        }
        None
    }

    /// How many unknowns the loaded and free bodies' motions add.
    pub fn unknowns(&self) -> usize {
        self.list.iter().map(|b| b.unknowns()).sum()
    }

    /// Per loaded or free body (name order), its unknowns and the nodes its
    /// springs couple them to.
    pub fn coupling(&self) -> Vec<(usize, Vec<u32>)> {
        self.order
            .iter()
            .filter(|&&k| self.list[k].unknowns() > 0)
            .map(|&k| {
                let nodes = self.springs.iter().filter(|s| s.body == k).map(|s| s.node);
                (self.list[k].unknowns(), nodes.collect())
            })
            .collect()
    }

    /// The loaded and free bodies' equations at the springs' last
    /// evaluation, into `out`: each body's applied force and moment (its
    /// `pressure` load, its weight under `gravity`) and the springs' push
    /// on it. Returns the sum of their squares, a moment counting as a
    /// force at the body's radius of gyration.
    pub fn body_residual(
        &self,
        q: &[f64],
        pressure: f64,
        gravity: [f64; 2],
        out: &mut [f64],
    ) -> f64 {
        out.fill(0.0);
        for (k, b) in self.list.iter().enumerate() {
            if let Some((at, size)) = self.unknown_of(k) {
                let angle = if self.large {
                    b.angle + turn(q, at, size)
                } else {
                    0.0
                };
                let (force, torque) = b.applied_turned(pressure, gravity, angle);
                out[at] += force[0];
                out[at + 1] += force[1];
                if size == 3 {
                    out[at + 2] += torque;
                }
            }
        }
        for s in &self.springs {
            if let Some((at, size)) = s.unknown {
                for (j, o) in out[at..at + size].iter_mut().enumerate() {
                    *o -= s.jacobian[0][j] * s.force[0] + s.jacobian[1][j] * s.force[1];
                }
            }
        }
        let mut sum = 0.0;
        for (k, b) in self.list.iter().enumerate() {
            if let Some((at, size)) = self.unknown_of(k) {
                sum += out[at].powi(2) + out[at + 1].powi(2);
                if size == 3 {
                    sum += (out[at + 2] / b.gyration()).powi(2);
                }
            }
        }
        sum
    }

    /// The springs' tangent at their last evaluation, entry by entry into
    /// `add(row, column, value)`, and the loaded bodies' own: -dR/du for
    /// the nodes' and the bodies' unknowns.
    pub fn spring_tangent(&self, q: &[f64], pressure: f64, mut add: impl FnMut(Dof, Dof, f64)) {
        for s in &self.springs {
            let n = s.node;
            let t = s.tangent;
            for r in 0..2 {
                for c in 0..2 {
                    add(Dof::Node(n, r), Dof::Node(n, c), t[r][c]);
                }
            }
            let Some((at, size)) = s.unknown else {
                continue;
            };
            let jac = s.jacobian;
            // K_sq = -T J, K_qs = -J^T T, K_qq = J^T T J - (d J / d angle)^T f
            for j in 0..size {
                let tj = [
                    t[0][0] * jac[0][j] + t[0][1] * jac[1][j],
                    t[1][0] * jac[0][j] + t[1][1] * jac[1][j],
                ];
                for r in 0..2 {
                    add(Dof::Node(n, r), Dof::Body(at + j), -tj[r]);
                    let jt = jac[0][j] * t[0][r] + jac[1][j] * t[1][r];
                    add(Dof::Body(at + j), Dof::Node(n, r), -jt);
                }
                for i in 0..size {
                    let v = jac[0][i] * tj[0] + jac[1][i] * tj[1];
                    add(Dof::Body(at + i), Dof::Body(at + j), v);
                }
            }
            if size == 3 && self.large {
                // d^2 moved / d angle^2 = -(R r)
                let rr = s.turned;
                let v = -(rr[0] * s.force[0] + rr[1] * s.force[1]);
                add(Dof::Body(at + 2), Dof::Body(at + 2), v);
            }
        }
        for (k, b) in self.list.iter().enumerate() {
            if let (true, Some((at, 3))) = (self.large, self.unknown_of(k)) {
                // the load's point turns with the body: -d torque / d angle
                let slope = b.torque_slope(pressure, b.angle + q[at + 2]);
                add(Dof::Body(at + 2), Dof::Body(at + 2), -slope);
            }
        }
    }

    /// The step converged at the increment the springs were last
    /// evaluated at: each keeps its gap and shear, the bodies take the
    /// springs' forces and move.
    pub fn commit_newton(&mut self, x: &[[f64; 2]], q: &[f64], large: bool) {
        for &n in &self.forced {
            self.contact_force[n as usize] = [0.0; 2];
        }
        self.forced.clear();
        for s in &self.springs {
            let b = &mut self.list[s.body];
            let n = s.node as usize;
            let gap = -s.closing;
            b.gap[n] = if b.separation && !b.law.tied() && gap > 0.0 {
                gap.min(GAP_CAP * s.length)
            } else {
                gap
            };
            b.shear[n] = s.shear;
            // at the node where the body's point went: its arm turned
            let at = [b.centre[0] + s.turned[0], b.centre[1] + s.turned[1]];
            let at = if s.unknown.is_some() { at } else { x[n] };
            b.push([-s.force[0], -s.force[1]], at);
            let c = &mut self.contact_force[n];
            if *c == [0.0; 2] {
                self.forced.push(n as u32);
            }
            c[0] += s.force[0];
            c[1] += s.force[1];
        }
        for k in 0..self.list.len() {
            if let Some((at, size)) = self.unknown_of(k) {
                let b = &mut self.list[k];
                b.velocity = [q[at], q[at + 1]];
                b.omega = turn(q, at, size);
            }
            self.list[k].move_by(1.0, large);
        }
    }
}
