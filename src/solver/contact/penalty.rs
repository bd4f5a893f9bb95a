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
//! grow step by step; S0 is the shear the last step ended with. A body's
//! motion is prescribed (held, driven, turned): its nodal displacement is
//! known, and the tangent -df/du is the spring's, exact in each region
//! (pressed or open, stuck or slipping; Coulomb's slip is not symmetric).
//!
//! The stiffness is `penalty` times the soil's constrained modulus times
//! the node's boundary length over its cells' least height: a spring
//! `penalty` times as stiff as the soil's column under it, so the soil
//! overlaps the body by 1/penalty of what it compresses.

use super::{Bodies, GAP_CAP, SoilNodes};
use crate::mesh::Mesh;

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
}

impl Bodies {
    /// A step's start: each body's nodal field and normals where its
    /// particles are, its motion over the step (`travel` along its
    /// direction, as the displacement steps set it), and a spring at each
    /// node where it touches the soil, in the order of the bodies' names.
    pub fn begin_newton<const NODES: usize>(&mut self, soil: &SpringSetup, travel: f64) {
        let SpringSetup { mesh, nodes, .. } = soil;
        for b in &mut self.list {
            b.scatter(mesh);
            b.drive(travel);
            b.force = [0.0; 2];
            b.moment = 0.0;
        }
        self.normals::<NODES>(mesh, soil.layout, soil.particles, soil.shape, nodes.active);
        self.springs.clear();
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
                self.springs.push(Spring {
                    node: n as u32,
                    body: k,
                    normal,
                    moved: b.displacement_at(nodes.x[n]),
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

    /// Each spring's force and tangent at the soil's increment `du`, the
    /// forces summed into `force` (on the soil, per node; zero elsewhere
    /// where it was set before).
    pub fn spring_forces(&mut self, du: &[[f64; 2]], force: &mut [[f64; 2]]) {
        for s in &self.springs {
            force[s.node as usize] = [0.0; 2];
        }
        for s in &mut self.springs {
            let b = &self.list[s.body];
            let n = s.node as usize;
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

    /// The step converged at the increment the springs were last
    /// evaluated at: each keeps its gap and shear, the bodies take the
    /// springs' forces and move.
    pub fn commit_newton(&mut self, x: &[[f64; 2]], large: bool) {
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
            b.push([-s.force[0], -s.force[1]], x[n]);
            let c = &mut self.contact_force[n];
            if *c == [0.0; 2] {
                self.forced.push(n as u32);
            }
            c[0] += s.force[0];
            c[1] += s.force[1];
        }
        for b in &mut self.list {
            b.move_by(1.0, large);
        }
    }

    /// The springs of this step.
    pub fn springs(&self) -> &[Spring] {
        &self.springs
    }
}
