//! Cells that overlap without sharing an edge: a cell floating on others,
//! two meshes laid over each other, a fan that wraps a node twice. The
//! neighbour search refuses overlaps across shared edges; these it cannot
//! see. Any such overlap folds a boundary over the mesh: just outside some
//! boundary edge there is a cell. So each boundary edge's outside, a hair
//! beyond it at three points along it, must lie in no cell, except along a
//! seam (surfaces meshed apart, warned about), where the other surface is
//! meant to be.

use super::{CellKind, MeshError, NONE};

/// The first boundary edge with a cell just outside it, as an error naming
/// both elements. `skip[c][e]`: edge e of cell c is on a seam.
pub(super) fn find(
    nodes: &[[f64; 2]],
    cells: &[[u32; 4]],
    kinds: &[CellKind],
    neighbours: &[[u32; 4]],
    skip: &[[bool; 4]],
    cell_tags: &[u64],
) -> Result<(), MeshError> {
    let n = cells.len();
    // cells bucketed by their centroids on a grid of the largest cell's
    // size: a cell that holds a point has its centroid in the point's
    // bucket or one next to it
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut size = 0.0f64;
    let mut centre = Vec::with_capacity(n);
    for c in 0..n {
        let k = kinds[c].nodes();
        let mut b = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut m = [0.0; 2];
        for &v in &cells[c][..k] {
            let p = nodes[v as usize];
            b = [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ];
            m = [m[0] + p[0] / k as f64, m[1] + p[1] / k as f64];
        }
        lo = [lo[0].min(b[0]), lo[1].min(b[1])];
        hi = [hi[0].max(b[2]), hi[1].max(b[3])];
        size = size.max(b[2] - b[0]).max(b[3] - b[1]);
        centre.push(m);
    }
    if !(size > 0.0) {
        return Ok(());
    }
    // at most about 4 buckets a cell
    let span = [(hi[0] - lo[0]).max(size), (hi[1] - lo[1]).max(size)];
    let mut s = size;
    while (span[0] / s).ceil() * (span[1] / s).ceil() > 4.0 * n as f64 + 16.0 {
        s *= 2.0;
    }
    let (nx, ny) = (
        (span[0] / s).ceil() as usize + 1,
        (span[1] / s).ceil() as usize + 1,
    );
    let at = |x: f64, y: f64| {
        let i = (((x - lo[0]) / s).floor().max(0.0) as usize).min(nx - 1);
        let j = (((y - lo[1]) / s).floor().max(0.0) as usize).min(ny - 1);
        (i, j)
    };
    let mut start = vec![0u32; nx * ny + 1];
    let bucket_of: Vec<u32> = centre
        .iter()
        .map(|m| {
            let (i, j) = at(m[0], m[1]);
            (j * nx + i) as u32
        })
        .collect();
    for &b in &bucket_of {
        start[b as usize + 1] += 1;
    }
    for b in 0..nx * ny {
        start[b + 1] += start[b];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; n];
    for (c, &b) in bucket_of.iter().enumerate() {
        items[fill[b as usize] as usize] = c as u32;
        fill[b as usize] += 1;
    }
    // strictly inside a convex counter-clockwise cell, by more than `tol`
    let inside = |c: usize, p: [f64; 2], tol: f64| {
        let k = kinds[c].nodes();
        (0..k).all(|e| {
            let a = nodes[cells[c][e] as usize];
            let b = nodes[cells[c][(e + 1) % k] as usize];
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = ex.hypot(ey);
            (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / len > tol
        })
    };
    for c in 0..n {
        let k = kinds[c].nodes();
        for e in 0..k {
            if neighbours[c][e] != NONE || skip[c][e] {
                continue;
            }
            let a = nodes[cells[c][e] as usize];
            let b = nodes[cells[c][(e + 1) % k] as usize];
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = ex.hypot(ey);
            // the outward normal of a counter-clockwise cell is to the right;
            // three points along the edge, so that no symmetry hides a fold
            let d = 1e-3 * len;
            for t in [0.25, 0.5, 0.75] {
                let p = [a[0] + t * ex + d * ey / len, a[1] + t * ey - d * ex / len];
                let (i, j) = at(p[0], p[1]);
                for bj in j.saturating_sub(1)..=(j + 1).min(ny - 1) {
                    for bi in i.saturating_sub(1)..=(i + 1).min(nx - 1) {
                        let bucket = bj * nx + bi;
                        for &o in &items[start[bucket] as usize..start[bucket + 1] as usize] {
                            let o = o as usize;
                            if o != c && inside(o, p, 1e-2 * d) {
                                return Err(MeshError::Covered {
                                    a: cell_tags[c],
                                    b: cell_tags[o],
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    Ok(())
}
