//! Enhanced volumetric strain (paper Eq. 17-19; Detournay and Dzik's nodal
//! mixed discretisation, in MPM after Jassim et al. 2013): the volumetric
//! strain increment is averaged cell -> node -> cell, and each particle's
//! normal strains are corrected to the smoothed value. Plane strain
//! (de_zz = 0) splits the correction over xx and yy.

use super::Layout;
use super::par::{Shared, for_chunks};
use crate::mesh::Mesh;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::CellKind;
    use crate::mesh::block::Block;

    #[test]
    fn a_uniform_volumetric_strain_is_unchanged() {
        for cells in [CellKind::Quad4, CellKind::Tri3] {
            let mesh = Block {
                cells,
                h: 1.0,
                ..Default::default()
            }
            .mesh()
            .unwrap();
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
}
