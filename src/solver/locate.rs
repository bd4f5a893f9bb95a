//! Finding a particle's cell: the natural coordinates in the cell it was in,
//! else a walk across the edges it lies beyond, else a search of all cells.

use crate::mesh::{CellKind, Mesh, NONE};
use crate::shape::{Quad4, Shape, Tri3};

/// Natural coordinates of `x` in cell `c`, if inside.
#[inline]
pub fn natural(mesh: &Mesh, c: usize, x: [f64; 2]) -> Option<[f64; 2]> {
    let corners = mesh.corners(c);
    match mesh.kinds[c] {
        CellKind::Tri3 => Tri3::natural(&corners, x),
        CellKind::Quad4 => Quad4::natural(&corners, x),
    }
}

/// Natural coordinates, N and dN/dx of a particle in its cell.
pub type Followed = ([f64; 2], [f64; 4], [[f64; 2]; 4]);

/// A moving particle still in cell `c`: its natural coordinates (from the
/// previous ones), N and dN/dx, with the cell's corners fetched once.
#[inline]
pub fn follow(mesh: &Mesh, c: usize, x: [f64; 2], guess: [f64; 2]) -> Option<Followed> {
    let corners = mesh.corners(c);
    match mesh.kinds[c] {
        CellKind::Tri3 => {
            let xi = Tri3::natural(&corners, x)?;
            let (n, g, _) = Tri3::n_and_gradient(&corners, xi);
            Some((xi, n, g))
        }
        CellKind::Quad4 => {
            let xi = Quad4::natural_near(&corners, x, guess)?;
            let (n, g, _) = Quad4::n_and_gradient(&corners, xi);
            Some((xi, n, g))
        }
    }
}

/// Cells whose map from natural coordinates is affine (every triangle, and
/// quads that are parallelograms): their inverse Jacobian, so that a particle
/// that stays in its cell moves in natural coordinates by J^-1 dx, exactly,
/// with no inverse map to solve.
#[derive(Clone, Debug, Default)]
pub struct Affine {
    pub jinv: Vec<[[f64; 2]; 2]>,
    pub is_affine: Vec<bool>,
}

impl Affine {
    pub fn new(mesh: &Mesh) -> Self {
        let mut a = Affine {
            jinv: vec![[[0.0; 2]; 2]; mesh.n_cells()],
            is_affine: vec![false; mesh.n_cells()],
        };
        a.refresh(mesh);
        a
    }

    /// Again, in place, after the mesh's nodes moved.
    pub fn refresh(&mut self, mesh: &Mesh) {
        let a = self;
        for c in 0..mesh.n_cells() {
            a.is_affine[c] = false;
            let p = mesh.corners(c);
            let j = match mesh.kinds[c] {
                CellKind::Tri3 => Tri3::jacobian(&p, Tri3::CENTRE),
                CellKind::Quad4 => {
                    // a parallelogram: the diagonals bisect each other, up to
                    // the rounding of the coordinates (far from the origin it
                    // outweighs any fraction of a small cell)
                    let size = (p[2][0] - p[0][0]).abs() + (p[2][1] - p[0][1]).abs();
                    let gap = (p[0][0] + p[2][0] - p[1][0] - p[3][0]).abs()
                        + (p[0][1] + p[2][1] - p[1][1] - p[3][1]).abs();
                    let far = p.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
                    if gap > 1e-12 * size + 16.0 * f64::EPSILON * far {
                        continue;
                    }
                    Quad4::jacobian(&p, Quad4::CENTRE)
                }
            };
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            a.jinv[c] = [
                [j[1][1] / det, -j[0][1] / det],
                [-j[1][0] / det, j[0][0] / det],
            ];
            a.is_affine[c] = true;
        }
    }

    /// A particle of affine cell `c` at `xi` moved by `dx`: its new natural
    /// coordinates, N and dN/dx, if it is still inside.
    #[inline]
    pub fn follow(&self, mesh: &Mesh, c: usize, xi: [f64; 2], dx: [f64; 2]) -> Option<Followed> {
        let ji = &self.jinv[c];
        let new = [
            xi[0] + ji[0][0] * dx[0] + ji[0][1] * dx[1],
            xi[1] + ji[1][0] * dx[0] + ji[1][1] * dx[1],
        ];
        let tol = 1e-12;
        let (n, d) = match mesh.kinds[c] {
            CellKind::Tri3 => {
                if new[0] < -tol || new[1] < -tol || new[0] + new[1] > 1.0 + tol {
                    return None;
                }
                (Tri3::n(new), Tri3::dn_dxi(new))
            }
            CellKind::Quad4 => {
                if new[0].abs() > 1.0 + tol || new[1].abs() > 1.0 + tol {
                    return None;
                }
                (Quad4::n(new), Quad4::dn_dxi(new))
            }
        };
        let mut g = [[0.0; 2]; 4];
        for a in 0..4 {
            g[a][0] = d[a][0] * ji[0][0] + d[a][1] * ji[1][0];
            g[a][1] = d[a][0] * ji[0][1] + d[a][1] * ji[1][1];
        }
        Some((new, n, g))
    }
}

/// Cell `c`'s nodes for the hot loops, four of them: a triangle repeats its
/// first node, which gets weight zero.
#[inline]
pub fn padded_nodes(mesh: &Mesh, c: usize) -> [u32; 4] {
    let conn = mesh.cells[c];
    let mut nodes = [conn[0]; 4];
    let k = mesh.kinds[c].nodes();
    nodes[..k].copy_from_slice(&conn[..k]);
    nodes
}

/// N and dN/dx of cell `c` at natural coordinates `xi`.
#[inline]
pub fn shape_at(mesh: &Mesh, c: usize, xi: [f64; 2]) -> ([f64; 4], [[f64; 2]; 4]) {
    let corners = mesh.corners(c);
    let (n, g, _) = match mesh.kinds[c] {
        CellKind::Tri3 => Tri3::n_and_gradient(&corners, xi),
        CellKind::Quad4 => Quad4::n_and_gradient(&corners, xi),
    };
    (n, g)
}

/// The cell holding `x`, starting from `start`, with its natural coordinates.
pub fn find_cell(mesh: &Mesh, start: u32, x: [f64; 2]) -> Option<(u32, [f64; 2])> {
    let mut c = start as usize;
    for _ in 0..64 {
        if let Some(xi) = natural(mesh, c, x) {
            return Some((c as u32, xi));
        }
        // Cross the edge the point is farthest beyond.
        let k = mesh.kinds[c].nodes();
        let p = mesh.corners(c);
        let mut best = (f64::INFINITY, NONE);
        for e in 0..k {
            let (a, b) = (p[e], p[(e + 1) % k]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let d = (ex * (x[1] - a[1]) - ey * (x[0] - a[0])) / ex.hypot(ey);
            if d < best.0 {
                best = (d, mesh.neighbours[c][e]);
            }
        }
        if best.1 == NONE {
            break;
        }
        c = best.1 as usize;
    }
    // Non-convex domains can end the walk at a boundary: search them all.
    (0..mesh.n_cells()).find_map(|c| natural(mesh, c, x).map(|xi| (c as u32, xi)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::block::Block;

    #[test]
    fn affine_follow_matches_the_inverse_map() {
        for cells in [CellKind::Quad4, CellKind::Tri3] {
            let m = Block {
                cells,
                ..Default::default()
            }
            .mesh()
            .unwrap();
            let aff = Affine::new(&m);
            assert!(aff.is_affine.iter().all(|&a| a));
            let c = 7;
            let corners = m.corners(c);
            let xi0 = match cells {
                CellKind::Quad4 => [0.2, -0.3],
                CellKind::Tri3 => [0.2, 0.3],
            };
            let x0 = match cells {
                CellKind::Quad4 => Quad4::point(&corners, xi0),
                CellKind::Tri3 => Tri3::point(&corners, xi0),
            };
            let dx = [0.013, -0.021];
            let (xi, n, g) = aff.follow(&m, c, xi0, dx).unwrap();
            let (xi_ref, n_ref, g_ref) =
                follow(&m, c, [x0[0] + dx[0], x0[1] + dx[1]], xi0).unwrap();
            for k in 0..2 {
                assert!((xi[k] - xi_ref[k]).abs() < 1e-12);
            }
            for a in 0..4 {
                assert!((n[a] - n_ref[a]).abs() < 1e-12);
                assert!(
                    (g[a][0] - g_ref[a][0]).abs() < 1e-10 && (g[a][1] - g_ref[a][1]).abs() < 1e-10
                );
            }
            assert!(aff.follow(&m, c, xi0, [1.0, 0.0]).is_none());
        }
        // a trapezoid is not affine
        let raw = crate::mesh::RawMesh {
            nodes: vec![[0.0, 0.0], [2.0, 0.0], [1.5, 1.0], [0.5, 1.0]],
            node_tags: vec![1, 2, 3, 4],
            cells: vec![(CellKind::Quad4, 1, [0, 1, 2, 3])],
            ..Default::default()
        };
        assert!(!Affine::new(&Mesh::new(raw).unwrap()).is_affine[0]);
        // fine rectangles far from the origin, whose coordinates round: still
        // parallelograms (the 1e6-particle benchmark column)
        let fine = Block {
            width: 10.0,
            height: 10.0,
            h: 0.02,
            footing: 0.02,
            ..Default::default()
        }
        .mesh()
        .unwrap();
        assert!(Affine::new(&fine).is_affine.iter().all(|&a| a));
    }

    #[test]
    fn walk_finds_the_cell_from_far_away() {
        for cells in [CellKind::Quad4, CellKind::Tri3] {
            let m = Block {
                cells,
                ..Default::default()
            }
            .mesh()
            .unwrap();
            for &x in &[[4.9, 4.9], [0.01, 0.01], [2.5, 2.5], [5.0, 5.0]] {
                let (c, xi) = find_cell(&m, 0, x).expect("inside");
                let back = natural(&m, c as usize, x).unwrap();
                assert_eq!(back, xi);
            }
            assert!(find_cell(&m, 0, [5.1, 2.0]).is_none());
            assert!(find_cell(&m, 0, [2.0, -0.01]).is_none());
        }
    }
}
