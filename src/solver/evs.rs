//! Enhanced volumetric strain (paper Eq. 17-19; Detournay and Dzik's nodal
//! mixed discretisation, in MPM after Jassim et al. 2013): the volumetric
//! strain increment is averaged cell -> node -> cell, and each particle's
//! normal strains are corrected to the smoothed value. Plane strain
//! (de_zz = 0) splits the correction over xx and yy.

use super::Layout;
use super::par::{Shared, for_chunks};
use crate::mesh::{Csr, Mesh, NONE};

/// Scratch arrays, allocated once. Empty when EVS is off.
#[derive(Clone, Debug, Default)]
pub struct Evs {
    /// Per cell: sum of V_p de_v,p, then de_v,e; and sum of V_p.
    pub cell_dv: Vec<f64>,
    pub cell_vol: Vec<f64>,
    /// Per node: sum of de_v,e Omega_e, and sum of Omega_e.
    pub node_dv: Vec<f64>,
    pub node_w: Vec<f64>,
}

impl Evs {
    pub fn new(n_cells: usize, n_nodes: usize) -> Self {
        Evs {
            cell_dv: vec![0.0; n_cells],
            cell_vol: vec![0.0; n_cells],
            node_dv: vec![0.0; n_nodes],
            node_w: vec![0.0; n_nodes],
        }
    }

    /// Smooth the volumetric part of `de` (per particle) over the active cells.
    pub fn apply(
        &mut self,
        mesh: &Mesh,
        layout: &Layout,
        active_nodes: &[u32],
        volume: &[f64],
        de: &mut [[f64; 3]],
    ) {
        let cells = &layout.cells;
        {
            let (cell_dv, cell_vol) = (
                Shared::new(&mut self.cell_dv),
                Shared::new(&mut self.cell_vol),
            );
            let (node_dv, node_w) = (
                Shared::new(&mut self.node_dv),
                Shared::new(&mut self.node_w),
            );
            // 1. the cell's volumetric strain increment: the volume-weighted mean
            //    of its particles' (constant in a triangle)
            layout.for_all_blocks(|slots| {
                for k in slots {
                    let (mut dv, mut v) = (0.0, 0.0);
                    for &i in layout.particles.row(k) {
                        let i = i as usize;
                        dv += volume[i] * (de[i][0] + de[i][1]);
                        v += volume[i];
                    }
                    // SAFETY: each cell is in one block.
                    unsafe { *cell_dv.get(cells[k] as usize) = dv / v };
                    unsafe { *cell_vol.get(cells[k] as usize) = v };
                }
            });
            for_chunks(active_nodes.len(), |r| {
                for &n in &active_nodes[r] {
                    // SAFETY: one chunk per node.
                    unsafe {
                        *node_dv.get(n as usize) = 0.0;
                        *node_w.get(n as usize) = 0.0;
                    }
                }
            });
            // 2. nodal value, weighted by the cell areas Omega_e (Eq. 17); one
            //    colour at a time, as the particle-to-grid scatter
            layout.for_blocks(|slots| {
                for k in slots {
                    let c = cells[k] as usize;
                    // SAFETY: this cell only, written in step 1.
                    let dv = unsafe { *cell_dv.get(c) };
                    let omega = mesh.areas[c];
                    for &n in &mesh.cells[c][..mesh.kinds[c].nodes()] {
                        // SAFETY: blocks of one colour share no node.
                        unsafe {
                            *node_dv.get(n as usize) += dv * omega;
                            *node_w.get(n as usize) += omega;
                        }
                    }
                }
            });
        }
        // 3. the cell's enhanced value, the mean of its nodes' (Eq. 18), and
        // 4. each particle's normal strains corrected to it (Eq. 19)
        //    (blocks share nodes here, so they read them through shared slices)
        let (node_dv, node_w) = (&self.node_dv, &self.node_w);
        let de = Shared::new(de);
        layout.for_all_blocks(|slots| {
            for k in slots {
                let c = cells[k] as usize;
                let nodes = &mesh.cells[c][..mesh.kinds[c].nodes()];
                let sum: f64 = nodes
                    .iter()
                    .map(|&n| node_dv[n as usize] / node_w[n as usize])
                    .sum();
                let bar = sum / nodes.len() as f64;
                for &i in layout.particles.row(k) {
                    // SAFETY: each particle is in one cell, each cell in one block.
                    let d = unsafe { de.get(i as usize) };
                    let corr = 0.5 * (d[0] + d[1] - bar);
                    d[0] -= corr;
                    d[1] -= corr;
                }
            }
        });
    }
}

/// The linearisation of [`Evs::apply`], for the implicit tangent: the
/// smoothed volumetric strain increment of active cell k is linear in the
/// nodal increments, bar_k = sum over m in `ring.row(k)` of h_km . du_m.
/// The ring of a cell is every node of the active cells sharing a node
/// with it (Eq. 17-18 average over them).
#[derive(Clone, Debug, Default)]
pub struct EvsLinear {
    /// Per active cell, its ring, sorted (it holds the cell's own nodes).
    pub ring: Csr,
    /// h_km, aligned with `ring.items`.
    pub h: Vec<[f64; 2]>,
    /// Per active cell, g_ka = sum_p V_p grad N_pa / sum_p V_p over its
    /// padded nodes: its volumetric strain is sum_a g_ka . du_a.
    pub cell_grad: Vec<[[f64; 2]; 4]>,
}

impl EvsLinear {
    /// The rings of the active cells.
    pub fn rings(mesh: &Mesh, layout: &Layout) -> Csr {
        let mut ring = Csr::default();
        ring.offsets.push(0);
        let mut row: Vec<u32> = Vec::new();
        for &c in &layout.cells {
            row.clear();
            for &n in cell_nodes_of(mesh, c as usize) {
                for &d in mesh.node_cells.row(n as usize) {
                    if layout.slot[d as usize] != NONE {
                        row.extend_from_slice(cell_nodes_of(mesh, d as usize));
                    }
                }
            }
            row.sort_unstable();
            row.dedup();
            ring.items.extend_from_slice(&row);
            ring.offsets.push(ring.items.len() as u32);
        }
        ring
    }

    /// h for the particles where they are now: `grad` and `cell_nodes` as
    /// in the shape cache, `volume` per particle.
    pub fn update(
        &mut self,
        mesh: &Mesh,
        layout: &Layout,
        grad: &[[[f64; 2]; 4]],
        cell_nodes: &[[u32; 4]],
        volume: &[f64],
    ) {
        let cells = &layout.cells;
        self.cell_grad.resize(cells.len(), [[0.0; 2]; 4]);
        self.h.resize(self.ring.items.len(), [0.0; 2]);
        {
            let g = Shared::new(&mut self.cell_grad);
            layout.for_all_blocks(|slots| {
                for k in slots {
                    let (mut sum, mut v) = ([[0.0; 2]; 4], 0.0);
                    for &i in layout.particles.row(k) {
                        let i = i as usize;
                        for a in 0..4 {
                            sum[a][0] += volume[i] * grad[i][a][0];
                            sum[a][1] += volume[i] * grad[i][a][1];
                        }
                        v += volume[i];
                    }
                    for s in &mut sum {
                        s[0] /= v;
                        s[1] /= v;
                    }
                    // SAFETY: each slot is in one block.
                    unsafe { *g.get(k) = sum };
                }
            });
        }
        let (ring, cell_grad) = (&self.ring, &self.cell_grad);
        let h = Shared::new(&mut self.h);
        layout.for_all_blocks(|slots| {
            for k in slots {
                let row = ring.row(k);
                let start = ring.offsets[k] as usize;
                for j in 0..row.len() {
                    // SAFETY: slot k's range of h is its own.
                    unsafe { *h.get(start + j) = [0.0; 2] };
                }
                let own = cell_nodes_of(mesh, cells[k] as usize);
                let per_node = 1.0 / own.len() as f64;
                for &n in own {
                    // Eq. 17: the node's weights, the areas of its active cells
                    let around = || {
                        mesh.node_cells
                            .row(n as usize)
                            .iter()
                            .filter(|&&d| layout.slot[d as usize] != NONE)
                    };
                    let w: f64 = around().map(|&d| mesh.areas[d as usize]).sum();
                    for &d in around() {
                        let s = per_node * mesh.areas[d as usize] / w;
                        let gd = &cell_grad[layout.slot[d as usize] as usize];
                        let nodes = &cell_nodes[d as usize];
                        for (a, &m) in nodes
                            .iter()
                            .enumerate()
                            .take(cell_nodes_of(mesh, d as usize).len())
                        {
                            let j = row
                                .binary_search(&m)
                                .expect("a neighbour's node is in the ring");
                            // SAFETY: as above.
                            let hj = unsafe { h.get(start + j) };
                            hj[0] += s * gd[a][0];
                            hj[1] += s * gd[a][1];
                        }
                    }
                }
            }
        });
    }
}

fn cell_nodes_of(mesh: &Mesh, c: usize) -> &[u32] {
    &mesh.cells[c][..mesh.kinds[c].nodes()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::CellKind;
    use crate::mesh::block::Block;

    fn block(cells: CellKind) -> Mesh {
        Block {
            cells,
            h: 1.0,
            ..Default::default()
        }
        .mesh()
        .unwrap()
    }

    #[test]
    fn a_uniform_volumetric_strain_is_unchanged() {
        for cells in [CellKind::Quad4, CellKind::Tri3] {
            let mesh = block(cells);
            let n = mesh.n_cells();
            let cell: Vec<u32> = (0..n as u32).flat_map(|c| [c, c]).collect();
            let volume = vec![0.3; 2 * n];
            let mut de: Vec<[f64; 3]> = (0..2 * n)
                .map(|i| {
                    [
                        1e-3 + 1e-4 * (i % 3) as f64,
                        5e-4 - 1e-4 * (i % 3) as f64,
                        2e-4 * i as f64,
                    ]
                })
                .collect();
            let before = de.clone();
            let layout = Layout::new(&mesh, &cell);
            let active_nodes: Vec<u32> = (0..mesh.n_nodes() as u32).collect();
            let mut e = Evs::new(n, mesh.n_nodes());
            e.apply(&mesh, &layout, &active_nodes, &volume, &mut de);
            for (a, b) in de.iter().zip(&before) {
                assert!((a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15 && a[2] == b[2]);
            }
        }
    }

    #[test]
    fn a_checkerboard_of_volumetric_strain_is_smoothed() {
        let mesh = Block {
            h: 1.0,
            ..Default::default()
        }
        .mesh()
        .unwrap();
        let n = mesh.n_cells();
        let cell: Vec<u32> = (0..n as u32).collect();
        let volume = vec![1.0; n];
        // +1e-3 / -1e-3 alternating: the locking pattern
        let mut de: Vec<[f64; 3]> = (0..n)
            .map(|c| {
                let s = if (c % 5 + c / 5) % 2 == 0 {
                    1e-3
                } else {
                    -1e-3
                };
                [0.5 * s, 0.5 * s, 0.0]
            })
            .collect();
        let layout = Layout::new(&mesh, &cell);
        let active_nodes: Vec<u32> = (0..mesh.n_nodes() as u32).collect();
        let mut e = Evs::new(n, mesh.n_nodes());
        e.apply(&mesh, &layout, &active_nodes, &volume, &mut de);
        // an interior cell's neighbours cancel: far smaller than 1e-3
        let c = 2 * 5 + 2;
        assert!((de[c][0] + de[c][1]).abs() < 0.3e-3, "{:?}", de[c]);
    }

    #[test]
    fn the_linearisation_gives_what_apply_does() {
        use crate::solver::locate;
        for cells in [CellKind::Quad4, CellKind::Tri3] {
            let mesh = block(cells);
            // two particles in most cells, at uneven places; some cells empty
            let mut cell = Vec::new();
            let mut xi = Vec::new();
            for c in 0..mesh.n_cells() as u32 {
                if c % 7 == 3 {
                    continue;
                }
                for j in 0..2 {
                    cell.push(c);
                    let t = 0.1 + 0.3 * j as f64 + 0.01 * (c % 5) as f64;
                    xi.push(if cells == CellKind::Tri3 {
                        [t, 0.5 * t]
                    } else {
                        [2.0 * t - 1.0, 0.3 - t]
                    });
                }
            }
            let n_p = cell.len();
            let volume: Vec<f64> = (0..n_p).map(|i| 0.2 + 0.01 * (i % 4) as f64).collect();
            let cell_nodes: Vec<[u32; 4]> = (0..mesh.n_cells())
                .map(|c| locate::padded_nodes(&mesh, c))
                .collect();
            let grad: Vec<[[f64; 2]; 4]> = (0..n_p)
                .map(|i| locate::shape_at(&mesh, cell[i] as usize, xi[i]).1)
                .collect();
            let du: Vec<[f64; 2]> = (0..mesh.n_nodes())
                .map(|n| {
                    [
                        1e-3 * ((n * 7 % 11) as f64 - 5.0),
                        1e-3 * ((n * 3 % 7) as f64 - 3.0),
                    ]
                })
                .collect();
            let b_du = |i: usize| {
                let mut d = [0.0; 3];
                for a in 0..4 {
                    let u = du[cell_nodes[cell[i] as usize][a] as usize];
                    d[0] += grad[i][a][0] * u[0];
                    d[1] += grad[i][a][1] * u[1];
                    d[2] += grad[i][a][1] * u[0] + grad[i][a][0] * u[1];
                }
                d
            };
            let mut de: Vec<[f64; 3]> = (0..n_p).map(b_du).collect();
            let layout = Layout::new(&mesh, &cell);
            let active: Vec<u32> = (0..mesh.n_nodes() as u32).collect();
            let mut e = Evs::new(mesh.n_cells(), mesh.n_nodes());
            e.apply(&mesh, &layout, &active, &volume, &mut de);
            let mut lin = EvsLinear {
                ring: EvsLinear::rings(&mesh, &layout),
                ..Default::default()
            };
            lin.update(&mesh, &layout, &grad, &cell_nodes, &volume);
            for k in 0..layout.cells.len() {
                let bar: f64 = lin
                    .ring
                    .row(k)
                    .iter()
                    .zip(&lin.h[lin.ring.offsets[k] as usize..])
                    .map(|(&m, h)| h[0] * du[m as usize][0] + h[1] * du[m as usize][1])
                    .sum();
                for &i in layout.particles.row(k) {
                    let i = i as usize;
                    let d = b_du(i);
                    let corr = 0.5 * (d[0] + d[1] - bar);
                    let want = [d[0] - corr, d[1] - corr, d[2]];
                    for j in 0..3 {
                        assert!(
                            (de[i][j] - want[j]).abs() < 1e-15,
                            "{cells:?} {i}: {:?} vs {want:?}",
                            de[i]
                        );
                    }
                }
            }
        }
    }
}
