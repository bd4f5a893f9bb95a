//! How the particles tile the space they occupy. A particle moves with the
//! grid's velocity and its volume follows that velocity's divergence at
//! the particle; nothing keeps the two consistent as material flows across
//! cells, and a deposit can end with particles packed closer than their
//! volumes say, which the stress never felt (docs/dynamic.md, "What the
//! tops stand on").

use super::Solver;
use crate::material::Material;

/// A particle is crowded where its fill passes this.
pub const CROWDED: f64 = 1.2;

/// Per particle, its fill: the particles' volume summed on the nodes
/// (sum_p N_Ip V_p) over each node's share of its cells' area, read back
/// at the particle. 1 inside material whose volumes tile the space (the
/// seeding's quadrature integrates N_I exactly), under 1 at a free
/// surface, over 1 where particles crowd.
pub fn fill<M: Material, const NODES: usize>(s: &Solver<M, NODES>) -> Vec<f64> {
    let mesh = &s.mesh;
    let mut area = vec![0.0; mesh.n_nodes()];
    for c in 0..mesh.n_cells() {
        let k = mesh.kinds[c].nodes();
        for &n in &mesh.cells[c][..k] {
            area[n as usize] += mesh.areas[c] / k as f64;
        }
    }
    let (p, sh) = (&s.particles, &s.shape);
    let mut filled = vec![0.0; mesh.n_nodes()];
    for i in 0..p.len() {
        let nodes = &sh.cell_nodes[p.cell[i] as usize];
        for a in 0..NODES {
            filled[nodes[a] as usize] += sh.n[i][a] * p.volume[i];
        }
    }
    (0..p.len())
        .map(|i| {
            let nodes = &sh.cell_nodes[p.cell[i] as usize];
            (0..NODES)
                .map(|a| {
                    let j = nodes[a] as usize;
                    if area[j] > 0.0 {
                        sh.n[i][a] * filled[j] / area[j]
                    } else {
                        0.0
                    }
                })
                .sum()
        })
        .collect()
}

/// The share of the mass whose fill passes [`CROWDED`].
pub fn crowded_share<M: Material, const NODES: usize>(s: &Solver<M, NODES>) -> f64 {
    let (f, m) = (fill(s), &s.particles.mass);
    let total = m.iter().fold(0.0, |a, m| a + m);
    let crowded = f
        .iter()
        .zip(m)
        .filter(|(f, _)| **f > CROWDED)
        .fold(0.0, |a, (_, m)| a + m);
    if total > 0.0 { crowded / total } else { 0.0 }
}
