//! The explicit MPM solver: setup here, the time step in [`step`], the
//! quasi-static load stepping in [`quasi_static`].

pub mod evs;
pub mod layout;
pub mod locate;
pub mod par;
pub mod quasi_static;
pub mod reorder;
pub mod step;

use crate::case::{Case, InitialStress, LoadOn, Mode};
use crate::material::Material;
use crate::mesh::Mesh;
use crate::particles::Particles;
use std::fmt;

pub use layout::Layout;

/// Why a run stopped early with an error, with where it happened.
#[derive(Debug, Clone)]
pub enum SolveError {
    /// A particle moved outside the mesh.
    LeftMesh {
        particle: usize,
        x: [f64; 2],
        step: u64,
    },
    /// NaN, infinity or a velocity past physical sense.
    Blowup { step: u64, what: String },
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::LeftMesh { particle, x, step } => write!(
                f,
                "particle {particle} left the mesh at ({:.6}, {:.6}) in time step {step}: enlarge the mesh where the soil goes",
                x[0], x[1]
            ),
            SolveError::Blowup { step, what } => {
                write!(f, "numerical blow-up in time step {step}: {what}")
            }
        }
    }
}

impl std::error::Error for SolveError {}

/// The nodal arrays of the background grid (structure of arrays).
#[derive(Clone, Debug, Default)]
pub struct Grid {
    pub mass: Vec<f64>,
    pub momentum: Vec<[f64; 2]>,
    pub f_int: Vec<[f64; 2]>,
    pub f_ext: Vec<[f64; 2]>,
    pub acc: Vec<[f64; 2]>,
    pub velocity: Vec<[f64; 2]>,
    /// Displacement increment of the current step.
    pub du: Vec<[f64; 2]>,
    /// Sum of the increments since the stage began: in small strain the
    /// nodal displacement of FEM; in large deformation the grid stays put
    /// while the soil moves through it, and the particles carry the
    /// material's displacement.
    pub u: Vec<[f64; 2]>,
    /// The last step's internal force, for adaptive damping (else empty).
    pub f_int_prev: Vec<[f64; 2]>,
    /// Per node and direction: 1.0 where free, 0.0 where fixed.
    pub free: Vec<[f64; 2]>,
    /// Nodal load per unit pressure (loads on nodes, fixed in space).
    pub nodal_load: Vec<[f64; 2]>,
    /// The nodes whose `nodal_load` is not zero.
    pub loaded_nodes: Vec<u32>,
    /// Nodes of cells holding particles.
    pub active: Vec<u32>,
    pub is_active: Vec<bool>,
}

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

/// How dynamic relaxation takes the kinetic energy out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// Local (Cundall) damping: a force -alpha |F| sign(v) at every node.
    Local { alpha: f64 },
    /// Viscous damping -c m v with c = 2 omega, omega the lowest frequency
    /// as a Rayleigh quotient of the current motion (kept when it cannot be
    /// measured), so the slowest mode is damped critically.
    Adaptive { c: f64 },
}

/// Options the time step reads.
#[derive(Clone, Debug)]
pub struct StepOptions {
    pub mode: Mode,
    pub evs: bool,
    pub damping: Damping,
    pub dt: f64,
    pub gravity: [f64; 2],
}

/// Cached shape functions of each particle in its cell.
#[derive(Clone, Debug, Default)]
pub struct ShapeCache {
    pub n: Vec<[f64; 4]>,
    pub grad: Vec<[[f64; 2]; 4]>,
    /// Per mesh cell, its nodes for the hot loops, read through the
    /// particle's cell (particles are in cell order, so these reads are
    /// sequential); a triangle in a mixed mesh repeats its first node with
    /// weight zero.
    pub cell_nodes: Vec<[u32; 4]>,
    /// Inverse Jacobians of the affine cells.
    pub affine: locate::Affine,
}

/// The solver state. `K` is the number of nodes per cell the hot loops run
/// over (3 for triangle meshes, 4 for quad and mixed meshes), `M` the
/// material model.
pub struct Solver<M: Material, const K: usize> {
    pub mesh: Mesh,
    pub p: Particles,
    /// Total displacement of each particle (the settlement comes from it).
    pub u: Vec<[f64; 2]>,
    pub shape: ShapeCache,
    pub grid: Grid,
    pub materials: Vec<M>,
    pub opts: StepOptions,
    /// Particles carrying a traction force.
    pub loaded: Vec<LoadPoint>,
    pub pressure: f64,
    /// Strain increment and spin of the current step, per particle.
    pub de: Vec<[f64; 3]>,
    pub spin: Vec<f64>,
    pub evs: evs::Evs,
    /// Which cells and nodes hold material, and the particles of each cell.
    pub layout: Layout,
    pub reorder: reorder::Reorder,
    /// Chunk sums of the parallel reductions, kept between steps.
    pub partials: Vec<[f64; 3]>,
    /// Seconds per phase, when asked for (`mpm bench`).
    pub timing: Option<step::PhaseTimes>,
    /// Time steps taken.
    pub steps: u64,
    /// Work of the external forces since the stage began.
    pub w_ext: f64,
    /// The last step's residuals: |F_ext - F_int|, |F_ext| over free dofs,
    /// and the kinetic energy.
    pub residual: f64,
    pub f_ext_norm: f64,
    pub e_kin: f64,
    /// The monitored particle.
    pub monitor: usize,
}

/// The smallest cell height over the cells that hold material.
pub fn critical_time_step<M: Material>(
    mesh: &Mesh,
    p: &Particles,
    materials: &[M],
    courant: f64,
) -> f64 {
    let mut h = f64::INFINITY;
    let mut seen = vec![false; mesh.n_cells()];
    for &c in &p.cell {
        if !seen[c as usize] {
            seen[c as usize] = true;
            h = h.min(mesh.heights[c as usize]);
        }
    }
    // c_d = sqrt(E_oed / rho): the fastest wave in any material (Eq. 13).
    let mut cd: f64 = 0.0;
    for (i, m) in materials.iter().enumerate() {
        let rho = p
            .material
            .iter()
            .zip(&p.mass)
            .zip(&p.volume)
            .find(|((mat, _), _)| **mat as usize == i)
            .map(|((_, m), v)| m / v);
        if let Some(rho) = rho {
            cd = cd.max((m.elastic().oedometric() / rho).sqrt());
        }
    }
    courant * h / cd
}

impl<M: Material, const K: usize> Solver<M, K> {
    /// Build the solver for seeded particles. `density` and `materials` come
    /// from the case; fixities and loads are resolved against the mesh groups
    /// (checked by the caller).
    pub fn new(mesh: Mesh, p: Particles, materials: Vec<M>, case: &Case) -> Result<Self, String> {
        let n_nodes = mesh.n_nodes();
        let n_p = p.len();
        if n_p == 0 {
            return Err("no particles: no cell belongs to a material group".into());
        }
        let mut grid = Grid {
            mass: vec![0.0; n_nodes],
            momentum: vec![[0.0; 2]; n_nodes],
            f_int: vec![[0.0; 2]; n_nodes],
            f_ext: vec![[0.0; 2]; n_nodes],
            acc: vec![[0.0; 2]; n_nodes],
            velocity: vec![[0.0; 2]; n_nodes],
            du: vec![[0.0; 2]; n_nodes],
            u: vec![[0.0; 2]; n_nodes],
            f_int_prev: if case.solver.adaptive_damping {
                vec![[0.0; 2]; n_nodes]
            } else {
                Vec::new()
            },
            free: vec![[1.0; 2]; n_nodes],
            nodal_load: vec![[0.0; 2]; n_nodes],
            loaded_nodes: Vec::new(),
            active: Vec::new(),
            is_active: vec![false; n_nodes],
        };
        for f in &case.fixities {
            let nodes = mesh
                .group_nodes(&f.group)
                .ok_or(format!("fixities: no group {:?} in the mesh", f.group))?;
            for n in nodes {
                if f.x {
                    grid.free[n as usize][0] = 0.0;
                }
                if f.y {
                    grid.free[n as usize][1] = 0.0;
                }
            }
        }
        let dt = critical_time_step(&mesh, &p, &materials, case.solver.courant);
        let gravity = if case.gravity.enabled {
            [0.0, -case.gravity.g]
        } else {
            [0.0, 0.0]
        };
        let monitor = (0..n_p)
            .min_by(|&a, &b| {
                let d = |i: usize| {
                    let x = p.x[i];
                    (x[0] - case.monitor.point[0]).hypot(x[1] - case.monitor.point[1])
                };
                d(a).total_cmp(&d(b))
            })
            .expect("particles exist");
        let n_cells = mesh.n_cells();
        let mut s = Solver {
            u: vec![[0.0; 2]; n_p],
            shape: ShapeCache {
                n: vec![[0.0; 4]; n_p],
                grad: vec![[[0.0; 2]; 4]; n_p],
                cell_nodes: (0..n_cells)
                    .map(|c| locate::padded_nodes(&mesh, c))
                    .collect(),
                affine: locate::Affine::new(&mesh),
            },
            grid,
            materials,
            opts: StepOptions {
                mode: case.solver.mode,
                evs: case.solver.evs,
                damping: if case.solver.adaptive_damping {
                    Damping::Adaptive { c: 0.0 }
                } else {
                    Damping::Local {
                        alpha: case.solver.damping,
                    }
                },
                dt,
                gravity,
            },
            loaded: Vec::new(),
            pressure: 0.0,
            de: vec![[0.0; 3]; n_p],
            spin: vec![0.0; n_p],
            evs: evs::Evs::new(
                if case.solver.evs { n_cells } else { 0 },
                if case.solver.evs { n_nodes } else { 0 },
            ),
            layout: Layout::empty(&mesh),
            reorder: reorder::Reorder::new(n_p),
            partials: Vec::new(),
            timing: None,
            steps: 0,
            w_ext: 0.0,
            residual: 0.0,
            f_ext_norm: 0.0,
            e_kin: 0.0,
            monitor,
            mesh,
            p,
        };
        // Room for every cell and node to become active: the step never grows a Vec.
        s.layout.reserve(&s.mesh, n_p);
        s.grid.active.reserve(n_nodes);
        for i in 0..n_p {
            s.refresh_shape(i);
        }
        s.refresh_active();
        if let Some(load) = &case.load {
            s.setup_load(&load.group, load.on)?;
        }
        if case.gravity.enabled && case.gravity.initial_stress == InitialStress::K0 {
            s.geostatic_stress(case.gravity.g);
        }
        Ok(s)
    }

    /// Recompute particle `i`'s shape functions in its cell.
    #[inline]
    pub fn refresh_shape(&mut self, i: usize) {
        let c = self.p.cell[i] as usize;
        let (n, g) = locate::shape_at(&self.mesh, c, self.p.xi[i]);
        self.shape.n[i] = n;
        self.shape.grad[i] = g;
    }

    /// Rebuild the active cells and nodes, the particles of each cell and the
    /// colour lists after particles changed cell. Touches only the cells and
    /// nodes that were or are active: empty parts of the mesh cost nothing.
    pub fn refresh_active(&mut self) {
        let g = &mut self.grid;
        for &n in &g.active {
            let n = n as usize;
            g.is_active[n] = false;
            g.mass[n] = 0.0;
            g.momentum[n] = [0.0; 2];
            g.f_int[n] = [0.0; 2];
            g.f_ext[n] = [0.0; 2];
            g.velocity[n] = [0.0; 2];
            g.acc[n] = [0.0; 2];
            g.du[n] = [0.0; 2];
            if let Some(f) = g.f_int_prev.get_mut(n) {
                *f = [0.0; 2];
            }
        }
        g.active.clear();
        let l = &mut self.layout;
        l.rebuild(&self.mesh, &self.p.cell, &self.p.id);
        for &c in &l.cells {
            let kind = self.mesh.kinds[c as usize].nodes();
            for &n in &self.mesh.cells[c as usize][..kind] {
                if !g.is_active[n as usize] {
                    g.is_active[n as usize] = true;
                    g.active.push(n);
                }
            }
        }
        g.active.sort_unstable();
    }

    /// Traction on the particles nearest each loaded edge, or consistent
    /// forces on its nodes; both per unit pressure, into the soil.
    fn setup_load(&mut self, group: &str, on: LoadOn) -> Result<(), String> {
        let set = self
            .mesh
            .edge_set(group)
            .ok_or(format!("load: {group:?} is not a 1D group of the mesh"))?
            .clone();
        // Particles per cell, for the nearest-row search.
        let mut by_cell: Vec<Vec<u32>> = vec![Vec::new(); self.mesh.n_cells()];
        for (i, &c) in self.p.cell.iter().enumerate() {
            by_cell[c as usize].push(i as u32);
        }
        let mut force = vec![[0.0f64; 2]; self.p.len()];
        let mut offset = vec![[0.0f64; 2]; self.p.len()];
        for &[a, b] in &set.edges {
            let cell = self
                .mesh
                .node_cells
                .row(a as usize)
                .iter()
                .copied()
                .find(|&c| {
                    let k = self.mesh.kinds[c as usize].nodes();
                    self.mesh.cells[c as usize][..k].contains(&b) && !by_cell[c as usize].is_empty()
                })
                .ok_or(format!(
                    "load: edge {a}-{b} of {group:?} is not an edge of a cell holding material"
                ))?;
            let c = cell as usize;
            let k = self.mesh.kinds[c].nodes();
            let conn = &self.mesh.cells[c][..k];
            // Orient the edge as the counter-clockwise cell does: its left is inside.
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
            let inward = [-ey / len, ex / len];
            match on {
                LoadOn::Nodes => {
                    for n in [a, b] {
                        self.grid.nodal_load[n as usize][0] += 0.5 * len * inward[0];
                        self.grid.nodal_load[n as usize][1] += 0.5 * len * inward[1];
                    }
                }
                LoadOn::Particles => {
                    let dist = |i: u32| {
                        let x = self.p.x[i as usize];
                        (x[0] - pa[0]) * inward[0] + (x[1] - pa[1]) * inward[1]
                    };
                    let ps = &by_cell[c];
                    let dmin = ps.iter().map(|&i| dist(i)).fold(f64::INFINITY, f64::min);
                    let row: Vec<u32> = ps
                        .iter()
                        .copied()
                        .filter(|&i| dist(i) <= dmin + 1e-6 * len)
                        .collect();
                    // Each particle of the row stands for an equal part of the edge,
                    // in order along it, and carries that part's force at its middle:
                    // in small strain this is exactly the consistent nodal load.
                    let along = |i: u32| {
                        let x = self.p.x[i as usize];
                        (x[0] - pa[0]) * ex + (x[1] - pa[1]) * ey
                    };
                    let mut row = row;
                    row.sort_by(|&i, &j| along(i).total_cmp(&along(j)));
                    let n = row.len() as f64;
                    for (k, &i) in row.iter().enumerate() {
                        let i = i as usize;
                        let t = (k as f64 + 0.5) / n;
                        let target = [pa[0] + t * ex, pa[1] + t * ey];
                        if force[i] == [0.0; 2] {
                            offset[i] = [target[0] - self.p.x[i][0], target[1] - self.p.x[i][1]];
                        }
                        force[i][0] += len / n * inward[0];
                        force[i][1] += len / n * inward[1];
                    }
                }
            }
        }
        self.grid.loaded_nodes = (0..self.mesh.n_nodes() as u32)
            .filter(|&n| self.grid.nodal_load[n as usize] != [0.0; 2])
            .collect();
        self.loaded = force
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
        self.refresh_load_points().map_err(|e| e.to_string())
    }

    /// Find each load point's cell and shape functions at its surface point.
    pub fn refresh_load_points(&mut self) -> Result<(), SolveError> {
        for lp in &mut self.loaded {
            let i = lp.particle as usize;
            let x = [self.p.x[i][0] + lp.offset[0], self.p.x[i][1] + lp.offset[1]];
            // the surface point is on the particle's cell's edge, or near it
            let (mut c, mut xi) =
                locate::find_cell(&self.mesh, self.p.cell[i], x).ok_or(SolveError::LeftMesh {
                    particle: self.p.id[i] as usize,
                    x,
                    step: self.steps,
                })?;
            let k = self.mesh.kinds[c as usize].nodes();
            if self.mesh.cells[c as usize][..k]
                .iter()
                .any(|&n| !self.grid.is_active[n as usize])
            {
                // The surface point drifted into an empty cell: load the particle itself.
                c = self.p.cell[i];
                xi = self.p.xi[i];
            }
            let (n, _) = locate::shape_at(&self.mesh, c as usize, xi);
            lp.n = n;
            lp.nodes = locate::padded_nodes(&self.mesh, c as usize);
        }
        Ok(())
    }

    /// The geostatic stress under a horizontal surface at the top of the
    /// material, K0 = nu / (1 - nu).
    fn geostatic_stress(&mut self, g: f64) {
        let mut top = f64::NEG_INFINITY;
        for c in &self.layout.cells {
            let k = self.mesh.kinds[*c as usize].nodes();
            for &n in &self.mesh.cells[*c as usize][..k] {
                top = top.max(self.mesh.nodes[n as usize][1]);
            }
        }
        for i in 0..self.p.len() {
            let m = &self.materials[self.p.material[i] as usize];
            let nu = m.elastic().nu;
            let rho = self.p.mass[i] / self.p.volume[i];
            let syy = -rho * g * (top - self.p.x[i][1]);
            let k0 = nu / (1.0 - nu);
            self.p.stress[i] = [k0 * syy, syy, 0.0, k0 * syy];
        }
    }

    /// Settlement of the monitored particle (downward positive).
    pub fn settlement(&self) -> f64 {
        -self.u[self.monitor][1]
    }

    /// Start a new stage: displacements and external work from zero.
    pub fn reset_stage(&mut self) {
        for u in self.u.iter_mut().chain(&mut self.grid.u) {
            *u = [0.0; 2];
        }
        self.w_ext = 0.0;
    }
}
