//! A rigid body: its particles, its nodal field, and its motion as one,
//! translating and turning (v(x) = v_c + omega x (x - x_c)).

use std::sync::Arc;

use super::law::{Interface, InterfaceLaw, Touch};
use crate::mesh::Mesh;
use crate::solver::locate;

/// How a rigid body moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// At rest, whatever pushes it.
    Held,
    /// A prescribed velocity along this unit vector: the displacement
    /// steps set how far.
    Driven { direction: [f64; 2] },
    /// A prescribed rotation about `pivot`: the displacement steps set how
    /// far the body's point farthest from the pivot moves, its first
    /// motion along `direction` (a wall turning about its toe).
    Turned {
        pivot: [f64; 2],
        direction: [f64; 2],
    },
    /// A prescribed force along this unit vector: the load steps' pressure
    /// times the body's width, applied `eccentricity` m across its
    /// direction from the body's centre of mass; the body moves under it,
    /// its weight and the soil's push.
    Force {
        direction: [f64; 2],
        eccentricity: f64,
    },
    /// Under its weight and the soil's push only.
    Free,
}

impl Motion {
    /// The direction of a driven, turned or loaded body.
    pub fn direction(self) -> Option<[f64; 2]> {
        match self {
            Motion::Driven { direction }
            | Motion::Turned { direction, .. }
            | Motion::Force { direction, .. } => Some(direction),
            _ => None,
        }
    }

    /// Whether the displacement steps move it.
    pub fn prescribed(self) -> bool {
        matches!(self, Motion::Driven { .. } | Motion::Turned { .. })
    }
}

/// A rigid body, as the problem gives it.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySpec {
    pub name: String,
    pub interface: Interface,
    pub motion: Motion,
    /// A free or loaded body turns under the moments on it (a moment
    /// balance); without, it only translates (right for a body cut by a
    /// symmetry plane).
    pub turns: bool,
    /// Its particles: position, volume, mass and cell.
    pub x: Vec<[f64; 2]>,
    pub volume: Vec<f64>,
    pub mass: Vec<f64>,
    pub cell: Vec<u32>,
    /// The mesh follows it (a body driven along y): see [`crate::solver::moving_mesh`].
    pub moving_mesh: bool,
    /// The soil may leave it: no tension crosses. Without, the normal is
    /// bonded (an undrained clay's suction) and only the shear law acts.
    pub separation: bool,
}

/// A rigid body in the solve.
#[derive(Clone, Debug)]
pub struct RigidBody {
    pub name: String,
    pub law: Arc<dyn InterfaceLaw>,
    pub motion: Motion,
    pub turns: bool,
    pub x: Vec<[f64; 2]>,
    pub volume: Vec<f64>,
    pub mass: Vec<f64>,
    pub cell: Vec<u32>,
    pub moving_mesh: bool,
    pub separation: bool,
    pub total_mass: f64,
    /// The polar moment of inertia about the centre of mass, kg m.
    pub inertia: f64,
    /// Its extent across its direction of motion (across y for a free or
    /// held body), m: a driven body's reaction over it is a pressure.
    pub width: f64,
    /// The centre of mass, where it is now.
    pub centre: [f64; 2],
    /// The centre's velocity, and the angular velocity (counter-clockwise).
    pub velocity: [f64; 2],
    pub omega: f64,
    /// Since the stage began: the centre's, and the angle turned.
    pub displacement: [f64; 2],
    pub angle: f64,
    /// The soil's force on the body in the last step, N/m (the impulse of
    /// the acceleration pass, the one that moves momentum), and its moment
    /// about the centre, N.
    pub force: [f64; 2],
    pub moment: f64,
    /// A turned body's signed lever: omega = speed / lever, and the
    /// travel of its farthest point is angle times lever.
    lever: f64,
    /// Per mesh node: the volume gradient where the body has particles,
    /// pointing out of the body, as long as its boundary at the node.
    pub(super) grad: Vec<[f64; 2]>,
    /// Per mesh node where both touch: the contact normal, into the body.
    pub(super) normal: Vec<[f64; 2]>,
    /// Per mesh node: the first pass found it sticking.
    pub(super) stuck: Vec<bool>,
    /// Per mesh node: how far the soil has moved off the body along the
    /// normal since they last touched there, m. Under Newton, negative
    /// where the soil presses: its penalty spring's compression.
    pub(super) gap: Vec<f64>,
    /// Per mesh node, under Newton: the shear force the interface carried
    /// on the soil at the last converged step, along the normal turned
    /// counter-clockwise, N/m.
    pub(super) shear: Vec<f64>,
    pub(super) present: Vec<bool>,
    /// The nodes where `present` is set, and were before the last scatter.
    pub(super) nodes: Vec<u32>,
    was: Vec<u32>,
    /// Where the particles were at the last scatter: a body that has not
    /// moved on a mesh that has not keeps its nodal field.
    scattered_at: Vec<[f64; 2]>,
}

impl RigidBody {
    /// What moves and what the contact remembers, for a checkpoint.
    pub fn save_words(&self, w: &mut crate::solver::checkpoint::Words) {
        w.fs(&self.x);
        w.us(&self.cell);
        for v in [
            self.centre[0],
            self.centre[1],
            self.velocity[0],
            self.velocity[1],
            self.omega,
            self.displacement[0],
            self.displacement[1],
            self.angle,
            self.force[0],
            self.force[1],
            self.moment,
        ] {
            w.f(v);
        }
        w.f1(&self.gap);
        w.f1(&self.shear);
        w.us(&self.nodes);
    }

    pub fn load_words(
        &mut self,
        r: &mut crate::solver::checkpoint::Reader,
    ) -> Result<(), crate::solver::checkpoint::CheckpointError> {
        r.fs(&mut self.x)?;
        r.u32s(&mut self.cell)?;
        let mut v = [0.0; 11];
        for x in v.iter_mut() {
            *x = r.f()?;
        }
        self.centre = [v[0], v[1]];
        self.velocity = [v[2], v[3]];
        self.omega = v[4];
        self.displacement = [v[5], v[6]];
        self.angle = v[7];
        self.force = [v[8], v[9]];
        self.moment = v[10];
        r.f1(&mut self.gap)?;
        r.f1(&mut self.shear)?;
        let n = r.any_len()?;
        self.nodes.clear();
        for _ in 0..n {
            let k = r.u()? as usize;
            if k >= self.present.len() {
                return Err(crate::solver::checkpoint::CheckpointError::Damaged(
                    "a body's node out of range",
                ));
            }
            self.nodes.push(k as u32);
        }
        self.present.fill(false);
        for &k in &self.nodes {
            self.present[k as usize] = true;
        }
        Ok(())
    }
}

fn cross(r: [f64; 2], f: [f64; 2]) -> f64 {
    r[0] * f[1] - r[1] * f[0]
}

impl RigidBody {
    pub fn new(spec: BodySpec, mesh: &Mesh) -> Self {
        let direction = spec.motion.direction().unwrap_or([0.0, -1.0]);
        let across = [-direction[1], direction[0]];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut lever = 0.0f64;
        for &c in &spec.cell {
            let k = mesh.kinds[c as usize].nodes();
            for &n in &mesh.cells[c as usize][..k] {
                let p = mesh.nodes[n as usize];
                let s = p[0] * across[0] + p[1] * across[1];
                lo = lo.min(s);
                hi = hi.max(s);
                if let Motion::Turned { pivot, direction } = spec.motion {
                    let r = [p[0] - pivot[0], p[1] - pivot[1]];
                    let arm = r[0].hypot(r[1]);
                    if arm > lever.abs() {
                        // omega x r along the direction: its sign
                        let along = -r[1] * direction[0] + r[0] * direction[1];
                        lever = if along >= 0.0 { arm } else { -arm };
                    }
                }
            }
        }
        let total_mass: f64 = spec.mass.iter().sum();
        let mut centre = [0.0; 2];
        for (x, m) in spec.x.iter().zip(&spec.mass) {
            centre[0] += m * x[0] / total_mass;
            centre[1] += m * x[1] / total_mass;
        }
        let inertia = spec
            .x
            .iter()
            .zip(&spec.mass)
            .map(|(x, m)| m * ((x[0] - centre[0]).powi(2) + (x[1] - centre[1]).powi(2)))
            .sum();
        let n = mesh.n_nodes();
        RigidBody {
            total_mass,
            inertia,
            width: hi - lo,
            centre,
            lever,
            name: spec.name,
            law: spec.interface.law(),
            motion: spec.motion,
            turns: spec.turns,
            x: spec.x,
            volume: spec.volume,
            mass: spec.mass,
            cell: spec.cell,
            moving_mesh: spec.moving_mesh,
            separation: spec.separation,
            velocity: [0.0; 2],
            omega: 0.0,
            displacement: [0.0; 2],
            angle: 0.0,
            force: [0.0; 2],
            moment: 0.0,
            grad: vec![[0.0; 2]; n],
            normal: vec![[0.0; 2]; n],
            stuck: vec![false; n],
            gap: vec![0.0; n],
            shear: vec![0.0; n],
            present: vec![false; n],
            nodes: Vec::with_capacity(n),
            was: Vec::with_capacity(n),
            scattered_at: Vec::new(),
        }
    }

    /// The body's velocity at `x`.
    pub fn velocity_at(&self, x: [f64; 2]) -> [f64; 2] {
        let r = [x[0] - self.centre[0], x[1] - self.centre[1]];
        [
            self.velocity[0] - self.omega * r[1],
            self.velocity[1] + self.omega * r[0],
        ]
    }

    /// Take the soil's force `f` at `x` (on the body).
    pub(super) fn push(&mut self, f: [f64; 2], x: [f64; 2]) {
        self.force[0] += f[0];
        self.force[1] += f[1];
        self.moment += cross([x[0] - self.centre[0], x[1] - self.centre[1]], f);
    }

    /// The body's nodal field where its particles are now (`mesh_moves`:
    /// a body carries the mesh with it, so no field can be kept).
    pub(super) fn scatter(&mut self, mesh: &Mesh, mesh_moves: bool) {
        if !mesh_moves && self.x == self.scattered_at {
            // the same cells and the same gradients: only the step's
            // decisions start afresh
            for &n in &self.nodes {
                self.stuck[n as usize] = false;
            }
            return;
        }
        self.scattered_at.clone_from(&self.x);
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
                self.shear[n as usize] = 0.0;
            }
        }
    }

    /// The unit contact normal at node `n` (into the body), the fixed
    /// directions `free` taken out: a fixed direction is a symmetry plane,
    /// across which the mirrored bodies' gradients cancel. None where
    /// nothing is left.
    pub(super) fn unit_normal(&self, n: usize, free: [f64; 2]) -> Option<[f64; 2]> {
        let g = self.grad[n];
        let length = g[0].hypot(g[1]);
        let (gx, gy) = (self.normal[n][0] * free[0], self.normal[n][1] * free[1]);
        let norm = gx.hypot(gy);
        (norm > 1e-12 * length).then(|| [gx / norm, gy / norm])
    }

    /// The soil's velocity change at node `n` (at `x`) of soil mass `m`,
    /// trial velocity `v` and free directions `free`, or None where there
    /// is no contact. The first pass (on the accelerations) decides whether
    /// the node sticks; the second (on the re-mapped velocities) keeps that
    /// decision: it takes out any approach again, and a stuck node's slip,
    /// but adds no friction of its own: the first pass spent the step's
    /// normal impulse on it.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn correction(
        &mut self,
        n: usize,
        x: [f64; 2],
        v: [f64; 2],
        m: f64,
        free: [f64; 2],
        dt: f64,
        first: bool,
    ) -> Option<[f64; 2]> {
        if !self.present[n] || m <= 0.0 {
            return None;
        }
        let vb = self.velocity_at(x);
        let rel = [v[0] - vb[0], v[1] - vb[1]];
        if self.law.tied() {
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
            let limit = self.law.shear_limit(&Touch {
                closing,
                length,
                mass: m,
                dt,
            });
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

    /// The gap at node `n` (at `x`) after the soil moved at `v` over the step.
    pub(super) fn open_gap(&mut self, n: usize, x: [f64; 2], v: [f64; 2], free: [f64; 2], dt: f64) {
        let Some(normal) = self.unit_normal(n, free) else {
            return;
        };
        let vb = self.velocity_at(x);
        let rel = [v[0] - vb[0], v[1] - vb[1]];
        let vn = rel[0] * normal[0] + rel[1] * normal[1];
        self.gap[n] = next_gap(self.gap[n], vn, dt, self.grad[n][0].hypot(self.grad[n][1]));
    }

    /// A prescribed body's velocity for this step: its travel at `speed`.
    pub(super) fn drive(&mut self, speed: f64) {
        match self.motion {
            Motion::Driven { direction } => {
                self.velocity = [speed * direction[0], speed * direction[1]];
            }
            Motion::Turned { pivot, .. } => {
                self.omega = speed / self.lever;
                let r = [self.centre[0] - pivot[0], self.centre[1] - pivot[1]];
                self.velocity = [-self.omega * r[1], self.omega * r[0]];
            }
            Motion::Held => {
                self.velocity = [0.0; 2];
                self.omega = 0.0;
            }
            Motion::Force { .. } | Motion::Free => {}
        }
    }

    /// Where the point at `x` goes when the body moves over a unit of time
    /// at its velocity (after [`RigidBody::drive`]): a turned body's about
    /// its pivot on the circle, as [`RigidBody::move_by`] moves it.
    pub(super) fn displacement_at(&self, x: [f64; 2]) -> [f64; 2] {
        let centre = match self.motion {
            Motion::Turned { pivot, .. } => pivot,
            _ if self.omega == 0.0 => return self.velocity,
            _ => self.centre,
        };
        let (s, c) = self.omega.sin_cos();
        let r = [x[0] - centre[0], x[1] - centre[1]];
        let turned = [c * r[0] - s * r[1] - r[0], s * r[0] + c * r[1] - r[1]];
        if let Motion::Turned { .. } = self.motion {
            return turned;
        }
        [turned[0] + self.velocity[0], turned[1] + self.velocity[1]]
    }

    /// How many unknowns its motion adds under Newton: a loaded or free
    /// body's centre, and its angle if it turns.
    pub fn unknowns(&self) -> usize {
        match self.motion {
            Motion::Force { .. } | Motion::Free => 2 + self.turns as usize,
            _ => 0,
        }
    }

    /// d torque / d angle of the load, its point turned by `angle` from
    /// where the case put it (large deformation: it turns with the body,
    /// its direction does not).
    pub(super) fn torque_slope(&self, pressure: f64, angle: f64) -> f64 {
        let Motion::Force {
            direction,
            eccentricity,
        } = self.motion
        else {
            return 0.0;
        };
        let f = [
            pressure * self.width * direction[0],
            pressure * self.width * direction[1],
        ];
        let (s, c) = angle.sin_cos();
        let e = [-direction[1] * eccentricity, direction[0] * eccentricity];
        // d (R e) / d angle
        let dr = [-s * e[0] - c * e[1], c * e[0] - s * e[1]];
        cross(dr, f)
    }

    /// The forces on a loaded or free body, and its moment: `pressure`
    /// times its width along its direction, its weight, the soil's push.
    /// In large deformation the load's point turns with the body; in small
    /// strain it stays where the case put it.
    pub(super) fn applied(&self, pressure: f64, gravity: [f64; 2], large: bool) -> ([f64; 2], f64) {
        self.applied_turned(pressure, gravity, if large { self.angle } else { 0.0 })
    }

    /// The same with the load's point turned by `angle` from where the
    /// case put it.
    pub(super) fn applied_turned(
        &self,
        pressure: f64,
        gravity: [f64; 2],
        angle: f64,
    ) -> ([f64; 2], f64) {
        let m = self.total_mass;
        let weight = [m * gravity[0], m * gravity[1]];
        match self.motion {
            Motion::Force {
                direction,
                eccentricity,
            } => {
                let f = [
                    pressure * self.width * direction[0],
                    pressure * self.width * direction[1],
                ];
                let (s, c) = angle.sin_cos();
                let e = [-direction[1] * eccentricity, direction[0] * eccentricity];
                let r = [c * e[0] - s * e[1], s * e[0] + c * e[1]];
                ([f[0] + weight[0], f[1] + weight[1]], cross(r, f))
            }
            _ => (weight, 0.0),
        }
    }

    /// Move over the step: the particles in large deformation only.
    pub(super) fn move_by(&mut self, dt: f64, large: bool) {
        let dtheta = dt * self.omega;
        let mut d = [dt * self.velocity[0], dt * self.velocity[1]];
        if let Motion::Turned { pivot, .. } = self.motion {
            // the centre on its circle about the pivot
            let (s, c) = dtheta.sin_cos();
            let r = [self.centre[0] - pivot[0], self.centre[1] - pivot[1]];
            d = [c * r[0] - s * r[1] - r[0], s * r[0] + c * r[1] - r[1]];
        }
        self.displacement[0] += d[0];
        self.displacement[1] += d[1];
        self.angle += dtheta;
        if large && dtheta == 0.0 {
            for x in &mut self.x {
                x[0] += d[0];
                x[1] += d[1];
            }
            self.centre[0] += d[0];
            self.centre[1] += d[1];
        } else if large {
            let (s, c) = dtheta.sin_cos();
            for x in &mut self.x {
                let r = [x[0] - self.centre[0], x[1] - self.centre[1]];
                x[0] = self.centre[0] + c * r[0] - s * r[1] + d[0];
                x[1] = self.centre[1] + s * r[0] + c * r[1] + d[1];
            }
            self.centre[0] += d[0];
            self.centre[1] += d[1];
        }
    }

    /// How far it has moved along its direction (down for a free one); a
    /// turned body's farthest point.
    pub fn travel(&self) -> f64 {
        if let Motion::Turned { .. } = self.motion {
            return self.angle * self.lever;
        }
        let d = self.motion.direction().unwrap_or([0.0, -1.0]);
        self.displacement[0] * d[0] + self.displacement[1] * d[1]
    }

    /// The soil's push against its direction of motion, N/m.
    pub fn reaction(&self) -> f64 {
        let d = self.motion.direction().unwrap_or([0.0, -1.0]);
        -(self.force[0] * d[0] + self.force[1] * d[1])
    }

    /// The radius of gyration, m: a moment over it is a force.
    pub fn gyration(&self) -> f64 {
        (self.inertia / self.total_mass).sqrt()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1 m x 2 m block of unit-density particles on a 1 m grid, its
    /// motion `motion`.
    fn block(motion: Motion) -> RigidBody {
        let mesh = crate::mesh::block::Block {
            width: 1.0,
            height: 2.0,
            h: 1.0,
            footing: 1.0,
            ..Default::default()
        }
        .mesh()
        .unwrap();
        let x = vec![[0.25, 0.5], [0.75, 0.5], [0.25, 1.5], [0.75, 1.5]];
        let spec = BodySpec {
            name: "block".into(),
            interface: Interface::Frictionless,
            motion,
            turns: true,
            volume: vec![0.5; 4],
            mass: vec![0.5; 4],
            cell: vec![0, 0, 1, 1],
            x,
            moving_mesh: false,
            separation: true,
        };
        RigidBody::new(spec, &mesh)
    }

    #[test]
    fn a_turned_body_turns_about_its_pivot_its_farthest_point_travelling_as_told() {
        let pivot = [1.0, 0.0];
        let mut b = block(Motion::Turned {
            pivot,
            direction: [1.0, 0.0],
        });
        b.drive(0.01);
        // the pivot is at rest; the farthest point, (0, 2), moves along +x
        // at the speed (clockwise)
        let v = b.velocity_at(pivot);
        assert!(v[0].abs() < 1e-15 && v[1].abs() < 1e-15, "{v:?}");
        let far = b.velocity_at([0.0, 2.0]);
        assert!(b.omega < 0.0);
        assert!((far[0].hypot(far[1]) - 0.01).abs() < 1e-15, "{far:?}");
        assert!(far[0] > 0.0);
        // in large deformation the particles keep their distances to the pivot
        let before: Vec<f64> =
            b.x.iter()
                .map(|x| (x[0] - pivot[0]).hypot(x[1] - pivot[1]))
                .collect();
        for _ in 0..100 {
            b.move_by(0.1, true);
        }
        for (x, r) in b.x.iter().zip(&before) {
            assert!(((x[0] - pivot[0]).hypot(x[1] - pivot[1]) - r).abs() < 1e-12);
        }
        // the travel is the farthest point's arc: 100 x 0.1 s x 0.01 m/s
        assert!((b.travel() - 0.1).abs() < 1e-12, "{}", b.travel());
    }

    #[test]
    fn an_eccentric_force_turns_a_free_body_at_its_moment_over_its_inertia() {
        let b = block(Motion::Force {
            direction: [0.0, -1.0],
            eccentricity: 0.25,
        });
        // I = sum m r^2 about the centre (0.5, 1): 4 x 0.5 x (0.25^2 + 0.5^2)
        assert!((b.inertia - 0.625).abs() < 1e-15);
        let (f, torque) = b.applied(1.0, [0.0; 2], true);
        // 1 Pa over the 1 m width, down, 0.25 m right of the centre: clockwise
        assert_eq!(f, [0.0, -1.0]);
        assert!((torque + 0.25).abs() < 1e-15);
        let mut bodies = super::super::Bodies {
            list: vec![b],
            ..Default::default()
        };
        bodies.advance(1e-3, [0.0; 2], 1.0, (0.0, 0.0), false);
        let b = &bodies.list[0];
        assert!(
            (b.omega - 1e-3 * -0.25 / 0.625).abs() < 1e-15,
            "{}",
            b.omega
        );
        assert!((b.velocity[1] + 1e-3 / 2.0).abs() < 1e-15);
    }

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
