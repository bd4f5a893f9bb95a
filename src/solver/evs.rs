//! Enhanced volumetric strain (paper Eq. 17-19; Detournay and Dzik's nodal
//! mixed discretisation, in MPM after Jassim et al. 2013): the volumetric
//! strain increment is averaged cell -> node -> cell, and each particle's
//! normal strains are corrected to the smoothed value. Plane strain
//! (de_zz = 0) splits the correction over xx and yy.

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
    /// Scratch for the active-cell search.
    pub cell_seen: Vec<bool>,
}

impl Evs {
    pub fn new(n_cells: usize, n_nodes: usize) -> Self {
        Evs {
            cell_dv: vec![0.0; n_cells],
            cell_vol: vec![0.0; n_cells],
            node_dv: vec![0.0; n_nodes],
            node_w: vec![0.0; n_nodes],
            cell_seen: Vec::new(),
        }
    }

    /// Smooth the volumetric part of `de` (per particle, in `cell`).
    pub fn apply(
        &mut self,
        mesh: &Mesh,
        active_cells: &[u32],
        active_nodes: &[u32],
        cell: &[u32],
        volume: &[f64],
        de: &mut [[f64; 3]],
    ) {
        for &c in active_cells {
            self.cell_dv[c as usize] = 0.0;
            self.cell_vol[c as usize] = 0.0;
        }
        // 1. the cell's volumetric strain increment: the volume-weighted mean
        //    of its particles' (constant in a triangle)
        for ((&c, &v), d) in cell.iter().zip(volume).zip(de.iter()) {
            self.cell_dv[c as usize] += v * (d[0] + d[1]);
            self.cell_vol[c as usize] += v;
        }
        for &n in active_nodes {
            self.node_dv[n as usize] = 0.0;
            self.node_w[n as usize] = 0.0;
        }
        // 2. nodal value, weighted by the cell areas Omega_e (Eq. 17)
        for &c in active_cells {
            let c = c as usize;
            let dv = self.cell_dv[c] / self.cell_vol[c];
            let omega = mesh.areas[c];
            for &n in &mesh.cells[c][..mesh.kinds[c].nodes()] {
                self.node_dv[n as usize] += dv * omega;
                self.node_w[n as usize] += omega;
            }
        }
        // 3. the cell's enhanced value, the mean of its nodes' (Eq. 18)
        for &c in active_cells {
            let c = c as usize;
            let nodes = &mesh.cells[c][..mesh.kinds[c].nodes()];
            let sum: f64 = nodes
                .iter()
                .map(|&n| self.node_dv[n as usize] / self.node_w[n as usize])
                .sum();
            self.cell_dv[c] = sum / nodes.len() as f64;
        }
        // 4. correct each particle's normal strains (Eq. 19)
        for (&c, d) in cell.iter().zip(de.iter_mut()) {
            let corr = 0.5 * (d[0] + d[1] - self.cell_dv[c as usize]);
            d[0] -= corr;
            d[1] -= corr;
        }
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
            let active_cells: Vec<u32> = (0..n as u32).collect();
            let active_nodes: Vec<u32> = (0..mesh.n_nodes() as u32).collect();
            let mut e = Evs::new(n, mesh.n_nodes());
            e.apply(&mesh, &active_cells, &active_nodes, &cell, &volume, &mut de);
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
        let active_cells: Vec<u32> = (0..n as u32).collect();
        let active_nodes: Vec<u32> = (0..mesh.n_nodes() as u32).collect();
        let mut e = Evs::new(n, mesh.n_nodes());
        e.apply(&mesh, &active_cells, &active_nodes, &cell, &volume, &mut de);
        // an interior cell's neighbours cancel: far smaller than 1e-3
        let c = 2 * 5 + 2;
        assert!((de[c][0] + de[c][1]).abs() < 0.3e-3, "{:?}", de[c]);
    }
}
