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
