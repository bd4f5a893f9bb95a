//! External forces: self-weight, and a surface pressure carried either by
//! the particles nearest the loaded edge or by its nodes.

use super::problem::{LoadOn, SurfaceLoad};
use super::{SetupError, SolveError, Solver, locate};
use crate::material::Material;

/// A particle carrying part of a surface pressure. The force acts at the
/// point of the boundary the particle stands for (its position plus its
/// offset to the loaded edge), so the load stays on the surface as in FEM,
/// and moves with the particle.
#[derive(Clone, Debug)]
pub struct LoadPoint {
    pub particle: u32,
    /// Force per unit pressure, N/m per Pa.
    pub force: [f64; 2],
    pub offset: [f64; 2],
    /// Shape functions and nodes at the surface point.
    pub n: [f64; 4],
    pub nodes: [u32; 4],
}

/// The loads and their level.
#[derive(Clone, Debug, Default)]
pub struct Loads {
    /// The surface pressure now, Pa: the loading sets it.
    pub pressure: f64,
    /// Body force per unit mass, m/s2.
    pub gravity: [f64; 2],
    /// Particles carrying the pressure.
    pub points: Vec<LoadPoint>,
    /// Nodal load per unit pressure (loads on nodes, fixed in space).
    pub nodal: Vec<[f64; 2]>,
    /// The nodes whose `nodal` is not zero.
    pub loaded_nodes: Vec<u32>,
    /// Scratch per node for [`Solver::load_per_pressure`], zero between calls.
    pub unit: Vec<[f64; 2]>,
    /// Displacement control: the nodes pushed down, the settlement they
    /// are at now (m, downward positive), and the width it acts over.
    pub prescribed: Vec<u32>,
    pub settlement: f64,
    pub width: f64,
    /// A constant pressure's nodal forces, and the pressure, Pa.
    pub surcharge: Vec<(u32, [f64; 2])>,
    pub surcharge_pressure: f64,
}

impl Loads {
    /// What the load steps raise: the pressure, or the settlement.
    pub fn level(&mut self, driven: super::Driven) -> &mut f64 {
        match driven {
            super::Driven::Pressure => &mut self.pressure,
            super::Driven::Settlement => &mut self.settlement,
        }
    }

    pub fn new(n_nodes: usize, g: Option<f64>) -> Self {
        Loads {
            gravity: [0.0, -g.unwrap_or(0.0)],
            nodal: vec![[0.0; 2]; n_nodes],
            unit: vec![[0.0; 2]; n_nodes],
            ..Default::default()
        }
    }
}

/// A loaded edge, oriented: in cell `c`, from `a` to `b`.
struct Edge {
    c: usize,
    a: u32,
    b: u32,
    len: f64,
    inward: [f64; 2],
}

impl<M: Material, const NODES: usize> Solver<M, NODES> {
    /// F_ext,i = m_i g + sum N_ip t_p (Eq. 12): gravity is uniform, so
    /// sum N_ip m_p g = m_i g needs no scatter. The nodal mass must be current.
    pub fn external_forces(&mut self) {
        use super::par::{Shared, for_chunks};
        let g = &mut self.grid;
        let grav = self.loads.gravity;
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
        let q = self.loads.pressure;
        for lp in &self.loads.points {
            for a in 0..NODES {
                let j = lp.nodes[a] as usize;
                g.f_ext[j][0] += lp.n[a] * q * lp.force[0];
                g.f_ext[j][1] += lp.n[a] * q * lp.force[1];
            }
        }
        for &(n, f) in &self.loads.surcharge {
            if g.is_active[n as usize] {
                g.f_ext[n as usize][0] += f[0];
                g.f_ext[n as usize][1] += f[1];
            }
        }
        if q != 0.0 {
            for &n in &self.loads.loaded_nodes {
                let n = n as usize;
                if g.is_active[n] {
                    g.f_ext[n][0] += q * self.loads.nodal[n][0];
                    g.f_ext[n][1] += q * self.loads.nodal[n][1];
                }
            }
        }
    }

    /// The loaded surface's mean settlement (downward positive), each part
    /// weighted by the force it carries: the settlement the load works
    /// through. A driven or loaded body's travel; prescribed nodes'
    /// settlement; None without a surface load.
    pub fn footing_settlement(&self) -> Option<f64> {
        if let Some(b) = self.bodies.driven() {
            return Some(b.travel());
        }
        if !self.loads.prescribed.is_empty() {
            return Some(self.loads.settlement);
        }
        let (mut work, mut force) = (0.0, 0.0);
        for lp in &self.loads.points {
            let f = lp.force[0].hypot(lp.force[1]);
            work -= f * self.displacement[lp.particle as usize][1];
            force += f;
        }
        for &n in &self.loads.loaded_nodes {
            let f = self.loads.nodal[n as usize];
            let f = f[0].hypot(f[1]);
            work -= f * self.grid.u[n as usize][1];
            force += f;
        }
        (force > 0.0).then(|| work / force)
    }

    /// The width the surface pressure acts over now, where particles carry
    /// it: the span of their points, each standing for an equal part (in
    /// large deformation it moves with the soil). None otherwise.
    pub fn loaded_width(&self) -> Option<f64> {
        let n = self.loads.points.len();
        if n < 2 {
            return None;
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for lp in &self.loads.points {
            let x = self.particles.x[lp.particle as usize][0] + lp.offset[0];
            lo = lo.min(x);
            hi = hi.max(x);
        }
        Some((hi - lo) * n as f64 / (n - 1) as f64)
    }

    /// The largest upward displacement of any particle since the stage
    /// began, m: the heave beside a footing.
    pub fn heave(&self) -> f64 {
        self.displacement.iter().fold(0.0f64, |h, u| h.max(u[1]))
    }

    /// The pressure the pushed-down nodes carry: the soil's push back up on
    /// them, F_ext - F_int vertically, over the loaded width, Pa.
    pub fn reaction_pressure(&self) -> f64 {
        if let Some(b) = self.bodies.driven() {
            return b.reaction() / b.width;
        }
        let g = &self.grid;
        let r: f64 = self
            .loads
            .prescribed
            .iter()
            .map(|&n| n as usize)
            .filter(|&n| g.is_active[n])
            .map(|n| g.f_ext[n][1] - g.f_int[n][1])
            .sum();
        r / self.loads.width
    }

    /// |dF_ext / dq| over the free dofs: the nodal force of a unit pressure
    /// where it acts now, the measure of a load increment. Sums into
    /// `loads.unit` (zero between calls) and clears it again: no allocation.
    pub fn load_per_pressure(&mut self) -> f64 {
        let l = &mut self.loads;
        let is_active = &self.grid.is_active;
        for lp in &l.points {
            for a in 0..NODES {
                let u = &mut l.unit[lp.nodes[a] as usize];
                u[0] += lp.n[a] * lp.force[0];
                u[1] += lp.n[a] * lp.force[1];
            }
        }
        for &n in &l.loaded_nodes {
            if is_active[n as usize] {
                let u = &mut l.unit[n as usize];
                u[0] += l.nodal[n as usize][0];
                u[1] += l.nodal[n as usize][1];
            }
        }
        let free = &self.grid.free;
        let mut sum2 = 0.0;
        let nodes = l
            .points
            .iter()
            .flat_map(|lp| &lp.nodes[..NODES])
            .chain(&l.loaded_nodes);
        for &n in nodes {
            let n = n as usize;
            let t = std::mem::take(&mut l.unit[n]);
            sum2 += (t[0] * free[n][0]).powi(2) + (t[1] * free[n][1]).powi(2);
        }
        for b in &self.bodies.list {
            if let super::contact::Motion::Force { .. } = b.motion {
                sum2 += b.width * b.width;
            }
        }
        sum2.sqrt()
    }

    /// The nodal force of a unit pressure, on the active nodes.
    pub(super) fn unit_load(&self, out: &mut [[f64; 2]]) {
        out.fill([0.0; 2]);
        let l = &self.loads;
        for lp in &l.points {
            for a in 0..NODES {
                let u = &mut out[lp.nodes[a] as usize];
                u[0] += lp.n[a] * lp.force[0];
                u[1] += lp.n[a] * lp.force[1];
            }
        }
        for &n in &l.loaded_nodes {
            if self.grid.is_active[n as usize] {
                out[n as usize][0] += l.nodal[n as usize][0];
                out[n as usize][1] += l.nodal[n as usize][1];
            }
        }
    }

    /// Traction on the particles nearest each loaded edge, or consistent
    /// forces on its nodes; both per unit pressure, into the soil.
    pub(super) fn setup_load(&mut self, load: &SurfaceLoad) -> Result<(), SetupError> {
        let p = &self.particles;
        // Particles per cell, for the nearest-row search.
        let mut by_cell: Vec<Vec<u32>> = vec![Vec::new(); self.mesh.n_cells()];
        for (i, &c) in p.cell.iter().enumerate() {
            by_cell[c as usize].push(i as u32);
        }
        let mut force = vec![[0.0f64; 2]; p.len()];
        let mut offset = vec![[0.0f64; 2]; p.len()];
        for &[a, b] in &load.edges {
            let edge = self.oriented_edge(a, b, |c| !by_cell[c as usize].is_empty(), load)?;
            let Edge {
                c,
                a,
                b,
                len,
                inward,
            } = edge;
            let (pa, pb) = (self.mesh.nodes[a as usize], self.mesh.nodes[b as usize]);
            let (ex, ey) = (pb[0] - pa[0], pb[1] - pa[1]);
            match load.on {
                LoadOn::Nodes => {
                    for n in [a, b] {
                        self.loads.nodal[n as usize][0] += 0.5 * len * inward[0];
                        self.loads.nodal[n as usize][1] += 0.5 * len * inward[1];
                    }
                }
                LoadOn::Particles => {
                    let dist = |i: u32| {
                        let x = p.x[i as usize];
                        (x[0] - pa[0]) * inward[0] + (x[1] - pa[1]) * inward[1]
                    };
                    let ps = &by_cell[c];
                    let dmin = ps.iter().map(|&i| dist(i)).fold(f64::INFINITY, f64::min);
                    let mut row: Vec<u32> = ps
                        .iter()
                        .copied()
                        .filter(|&i| dist(i) <= dmin + 1e-6 * len)
                        .collect();
                    // Each particle of the row stands for an equal part of the edge,
                    // in order along it, and carries that part's force at its middle:
                    // in small strain this is exactly the consistent nodal load.
                    let along = |i: u32| {
                        let x = p.x[i as usize];
                        (x[0] - pa[0]) * ex + (x[1] - pa[1]) * ey
                    };
                    row.sort_by(|&i, &j| along(i).total_cmp(&along(j)));
                    let n = row.len() as f64;
                    for (k, &i) in row.iter().enumerate() {
                        let i = i as usize;
                        let t = (k as f64 + 0.5) / n;
                        let target = [pa[0] + t * ex, pa[1] + t * ey];
                        if force[i] == [0.0; 2] {
                            offset[i] = [target[0] - p.x[i][0], target[1] - p.x[i][1]];
                        }
                        force[i][0] += len / n * inward[0];
                        force[i][1] += len / n * inward[1];
                    }
                }
            }
        }
        self.loads.loaded_nodes = (0..self.mesh.n_nodes() as u32)
            .filter(|&n| self.loads.nodal[n as usize] != [0.0; 2])
            .collect();
        self.loads.points = force
            .into_iter()
            .enumerate()
            .filter(|(_, f)| f[0] != 0.0 || f[1] != 0.0)
            .map(|(i, f)| LoadPoint {
                particle: i as u32,
                force: f,
                offset: offset[i],
                n: [0.0; 4],
                nodes: [0; 4],
            })
            .collect();
        self.refresh_load_points()
            .map_err(|e| SetupError::Load(e.to_string()))
    }

    /// The edge a-b of a cell that `holds` as that cell's counter-clockwise
    /// order runs it (its left is inside), its length and inward normal.
    fn oriented_edge(
        &self,
        a: u32,
        b: u32,
        holds: impl Fn(u32) -> bool,
        load: &SurfaceLoad,
    ) -> Result<Edge, SetupError> {
        let cell = self
            .mesh
            .node_cells
            .row(a as usize)
            .iter()
            .copied()
            .find(|&c| {
                let k = self.mesh.kinds[c as usize].nodes();
                self.mesh.cells[c as usize][..k].contains(&b) && holds(c)
            })
            .ok_or_else(|| SetupError::LoadEdge {
                group: load.name.clone(),
                a: self.mesh.node_tags[a as usize],
                b: self.mesh.node_tags[b as usize],
            })?;
        let c = cell as usize;
        let k = self.mesh.kinds[c].nodes();
        let conn = &self.mesh.cells[c][..k];
        let ia = conn
            .iter()
            .position(|&n| n == a)
            .expect("edge node in cell");
        let (a, b) = if conn[(ia + 1) % k] == b {
            (a, b)
        } else {
            (b, a)
        };
        let (pa, pb) = (self.mesh.nodes[a as usize], self.mesh.nodes[b as usize]);
        let (ex, ey) = (pb[0] - pa[0], pb[1] - pa[1]);
        let len = ex.hypot(ey);
        Ok(Edge {
            c,
            a,
            b,
            len,
            inward: [-ey / len, ex / len],
        })
    }

    /// The surcharge's consistent nodal forces: `pressure` on each edge,
    /// half of it to each of its nodes.
    pub(super) fn setup_surcharge(
        &mut self,
        load: &SurfaceLoad,
        pressure: f64,
    ) -> Result<(), SetupError> {
        let mut force = vec![[0.0f64; 2]; self.mesh.n_nodes()];
        for &[a, b] in &load.edges {
            let Edge {
                a, b, len, inward, ..
            } = self.oriented_edge(a, b, |_| true, load)?;
            for n in [a, b] {
                force[n as usize][0] += 0.5 * len * pressure * inward[0];
                force[n as usize][1] += 0.5 * len * pressure * inward[1];
            }
        }
        self.loads.surcharge = (0..self.mesh.n_nodes() as u32)
            .filter(|&n| force[n as usize] != [0.0; 2])
            .map(|n| (n, force[n as usize]))
            .collect();
        self.loads.surcharge_pressure = pressure;
        Ok(())
    }

    /// Find each load point's cell and shape functions at its surface point.
    pub fn refresh_load_points(&mut self) -> Result<(), SolveError> {
        let (p, step) = (&self.particles, self.steps);
        for lp in &mut self.loads.points {
            let i = lp.particle as usize;
            let x = [p.x[i][0] + lp.offset[0], p.x[i][1] + lp.offset[1]];
            // the surface point is on the particle's cell's edge, or near it
            let (mut c, mut xi) =
                locate::find_cell(&self.mesh, p.cell[i], x).ok_or(SolveError::LeftMesh {
                    particle: p.id[i] as usize,
                    x,
                    step,
                })?;
            let k = self.mesh.kinds[c as usize].nodes();
            if self.mesh.cells[c as usize][..k]
                .iter()
                .any(|&n| !self.grid.is_active[n as usize])
            {
                // The surface point drifted into an empty cell: load the particle itself.
                c = p.cell[i];
                xi = p.xi[i];
            }
            let (n, _) = locate::shape_at(&self.mesh, c as usize, xi);
            lp.n = n;
            lp.nodes = locate::padded_nodes(&self.mesh, c as usize);
        }
        Ok(())
    }
}
