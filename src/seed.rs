//! Seeding material points in every cell at a chosen density.
//!
//! Points are placed in natural coordinates and carry the exact volume of the
//! part of the cell they stand for, so a cell's volumes sum to its area.

use crate::mesh::{CellKind, Mesh};
use crate::particles::Particles;
use crate::shape::{Quad4, Shape, Tri3};
use serde::{Deserialize, Serialize};

/// Where the points go inside a cell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Placement {
    /// Centres of equal sub-cells (n x n for n^2 points; 10 as rows of 3-4-3 on
    /// quads and 1-3-6 bands on triangles; 3 as the centroid fan of a triangle).
    #[default]
    Uniform,
    /// Gauss points, with the Gauss weights as volumes.
    Gauss,
}

/// What `mpm seed --help` and the error for an unsupported count list.
pub const SUPPORTED: &str = "uniform: 1, 4, 9, 10, 16, 25, 36 on both cell types, and 3 on triangles; gauss: 1, 4, 9, 16 on quads, 1, 3, 6 on triangles";

/// Natural coordinates and weights (fractions of the cell in natural space).
pub type Rule = Vec<([f64; 2], f64)>;

/// A count of particles per cell that a placement cannot make.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{per_cell} particles per cell is not supported for {placement} placement on {kind}; supported: {SUPPORTED}"
)]
pub struct Unsupported {
    pub per_cell: usize,
    pub placement: &'static str,
    pub kind: &'static str,
}

/// The rule for a cell kind, or an error listing what is supported.
pub fn rule(kind: CellKind, placement: Placement, per_cell: usize) -> Result<Rule, Unsupported> {
    let r = match (kind, placement) {
        (CellKind::Quad4, Placement::Uniform) => quad_uniform(per_cell),
        (CellKind::Tri3, Placement::Uniform) => tri_uniform(per_cell),
        (CellKind::Quad4, Placement::Gauss) => quad_gauss(per_cell),
        (CellKind::Tri3, Placement::Gauss) => tri_gauss(per_cell),
    };
    r.ok_or_else(|| {
        let kind = match kind {
            CellKind::Quad4 => "quads",
            CellKind::Tri3 => "triangles",
        };
        let placement = match placement {
            Placement::Uniform => "uniform",
            Placement::Gauss => "gauss",
        };
        Unsupported {
            per_cell,
            placement,
            kind,
        }
    })
}

fn square(n: usize) -> Option<usize> {
    (1..=6).find(|k| k * k == n)
}

/// Quads, natural square [-1, 1]^2: weights are fractions of its area 4.
fn quad_uniform(n: usize) -> Option<Rule> {
    let rows: Vec<(f64, usize)> = if n == 10 {
        vec![(0.3, 3), (0.4, 4), (0.3, 3)]
    } else {
        let k = square(n)?;
        vec![(1.0 / k as f64, k); k]
    };
    let mut r = Vec::with_capacity(n);
    let mut y0 = 0.0;
    for (h, k) in rows {
        for i in 0..k {
            let x = (i as f64 + 0.5) / k as f64;
            let y = y0 + 0.5 * h;
            r.push(([2.0 * x - 1.0, 2.0 * y - 1.0], h / k as f64));
        }
        y0 += h;
    }
    Some(r)
}

/// Triangles, natural (0,0), (1,0), (0,1): weights are fractions of the area.
fn tri_uniform(n: usize) -> Option<Rule> {
    if n == 3 {
        let g = [1.0 / 3.0; 2];
        let v = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        return Some(
            (0..3)
                .map(|a| {
                    let b = (a + 1) % 3;
                    (
                        [
                            (g[0] + v[a][0] + v[b][0]) / 3.0,
                            (g[1] + v[a][1] + v[b][1]) / 3.0,
                        ],
                        1.0 / 3.0,
                    )
                })
                .collect(),
        );
    }
    if n == 10 {
        // Bands around vertex 0 of area 1, 3 and 6 tenths, each cut by a fan
        // from that vertex into equal pieces.
        let mut r = Vec::with_capacity(10);
        let bands = [
            (0.0, 0.1f64.sqrt(), 1),
            (0.1f64.sqrt(), 0.4f64.sqrt(), 3),
            (0.4f64.sqrt(), 1.0, 6),
        ];
        for (t1, t2, k) in bands {
            // radial centroid of the band: int t^2 dt / int t dt
            let tc = (2.0 / 3.0) * (t2 * t2 * t2 - t1 * t1 * t1) / (t2 * t2 - t1 * t1);
            for m in 0..k {
                let s = (m as f64 + 0.5) / k as f64;
                r.push(([tc * s, tc * (1.0 - s)], 0.1));
            }
        }
        return Some(r);
    }
    let k = square(n)?;
    let h = 1.0 / k as f64;
    let mut r = Vec::with_capacity(n);
    for j in 0..k {
        for i in 0..k - j {
            let (x, y) = (i as f64 * h, j as f64 * h);
            r.push(([x + h / 3.0, y + h / 3.0], h * h));
            if i + j + 1 < k {
                r.push(([x + 2.0 * h / 3.0, y + 2.0 * h / 3.0], h * h));
            }
        }
    }
    Some(r)
}

fn gauss_legendre(n: usize) -> Option<Vec<(f64, f64)>> {
    Some(match n {
        1 => vec![(0.0, 2.0)],
        2 => {
            let a = 1.0 / 3f64.sqrt();
            vec![(-a, 1.0), (a, 1.0)]
        }
        3 => {
            let a = 0.6f64.sqrt();
            vec![(-a, 5.0 / 9.0), (0.0, 8.0 / 9.0), (a, 5.0 / 9.0)]
        }
        4 => {
            let a = (3.0 / 7.0 - 2.0 / 7.0 * 1.2f64.sqrt()).sqrt();
            let b = (3.0 / 7.0 + 2.0 / 7.0 * 1.2f64.sqrt()).sqrt();
            let wa = (18.0 + 30f64.sqrt()) / 36.0;
            let wb = (18.0 - 30f64.sqrt()) / 36.0;
            vec![(-b, wb), (-a, wa), (a, wa), (b, wb)]
        }
        _ => return None,
    })
}

fn quad_gauss(n: usize) -> Option<Rule> {
    let k = square(n)?;
    let g = gauss_legendre(k)?;
    let mut r = Vec::with_capacity(n);
    for &(y, wy) in &g {
        for &(x, wx) in &g {
            r.push(([x, y], wx * wy / 4.0));
        }
    }
    Some(r)
}

fn tri_gauss(n: usize) -> Option<Rule> {
    Some(match n {
        1 => vec![([1.0 / 3.0, 1.0 / 3.0], 1.0)],
        3 => vec![
            ([1.0 / 6.0, 1.0 / 6.0], 1.0 / 3.0),
            ([2.0 / 3.0, 1.0 / 6.0], 1.0 / 3.0),
            ([1.0 / 6.0, 2.0 / 3.0], 1.0 / 3.0),
        ],
        6 => {
            // Dunavant, degree 4
            let (a, wa) = (0.445_948_490_915_965, 0.223_381_589_678_011);
            let (b, wb) = (0.091_576_213_509_771, 0.109_951_743_655_322);
            let mut r = Vec::new();
            for (p, w) in [(a, wa), (b, wb)] {
                r.push(([p, p], w));
                r.push(([1.0 - 2.0 * p, p], w));
                r.push(([p, 1.0 - 2.0 * p], w));
            }
            r
        }
        _ => return None,
    })
}

/// Seed every cell whose `density` is positive. `material[c]` is stored on the
/// cell's particles. Particles come out in cell order.
pub fn seed(
    mesh: &Mesh,
    placement: Placement,
    per_cell: usize,
    density: &[f64],
    material: &[u16],
) -> Result<Particles, Unsupported> {
    // a rule for each kind of cell that gets particles (empty ones need none)
    let mut rules = [None, None];
    for kind in [CellKind::Tri3, CellKind::Quad4] {
        if (0..mesh.n_cells()).any(|c| mesh.kinds[c] == kind && density[c] > 0.0) {
            rules[kind as usize] = Some(rule(kind, placement, per_cell)?);
        }
    }
    let filled = density.iter().filter(|&&d| d > 0.0).count();
    let mut p = Particles::with_capacity(filled * per_cell);
    for c in 0..mesh.n_cells() {
        let rho = density[c];
        if !(rho > 0.0) {
            continue;
        }
        let kind = mesh.kinds[c];
        let corners = mesh.corners(c);
        let rule = rules[kind as usize]
            .as_ref()
            .expect("rule made for every kind seeded");
        // Weights are fractions of the natural cell; scale by its natural area.
        for &(xi, w) in rule {
            let (x, vol) = match kind {
                CellKind::Quad4 => {
                    let j = Quad4::jacobian(&corners, xi);
                    (
                        Quad4::point(&corners, xi),
                        4.0 * w * (j[0][0] * j[1][1] - j[0][1] * j[1][0]),
                    )
                }
                CellKind::Tri3 => (Tri3::point(&corners, xi), w * mesh.areas[c]),
            };
            p.push(x, vol, rho * vol, c as u32, xi, material[c]);
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::block::Block;
    use crate::mesh::{NONE, RawMesh};

    fn distorted_mixed_mesh() -> Mesh {
        let raw = RawMesh {
            nodes: vec![[0.0, 0.0], [1.3, 0.1], [1.1, 1.2], [-0.2, 0.9], [2.4, 0.8]],
            node_tags: vec![1, 2, 3, 4, 5],
            cells: vec![
                (CellKind::Quad4, 1, [0, 1, 2, 3]),
                (CellKind::Tri3, 2, [1, 4, 2, NONE]),
            ],
            ..Default::default()
        };
        Mesh::new(raw).unwrap()
    }

    #[test]
    fn volumes_sum_to_cell_areas_and_points_lie_inside() {
        let mesh = distorted_mixed_mesh();
        let rho = [1800.0, 1800.0];
        let mat = [0, 0];
        for placement in [Placement::Uniform, Placement::Gauss] {
            for n in [1, 3, 4, 6, 9, 10, 16, 25, 36] {
                let (Ok(rq), Ok(rt)) = (
                    rule(CellKind::Quad4, placement, n),
                    rule(CellKind::Tri3, placement, n),
                ) else {
                    continue;
                };
                assert_eq!((rq.len(), rt.len()), (n, n));
                let p = seed(&mesh, placement, n, &rho, &mat).unwrap();
                assert_eq!(p.len(), 2 * n);
                for c in 0..2 {
                    let idx: Vec<usize> = (0..p.len()).filter(|&i| p.cell[i] == c as u32).collect();
                    assert_eq!(idx.len(), n, "{placement:?} {n}: count in cell {c}");
                    let v: f64 = idx.iter().map(|&i| p.volume[i]).sum();
                    assert!(
                        (v - mesh.areas[c]).abs() < 1e-13 * mesh.areas[c],
                        "{placement:?} {n}: {v} vs {}",
                        mesh.areas[c]
                    );
                    for &i in &idx {
                        assert!(p.volume[i] > 0.0);
                        assert!((p.mass[i] - 1800.0 * p.volume[i]).abs() < 1e-9);
                        let corners = mesh.corners(c);
                        let back = match mesh.kinds[c] {
                            CellKind::Quad4 => Quad4::natural(&corners, p.x[i]),
                            CellKind::Tri3 => Tri3::natural(&corners, p.x[i]),
                        }
                        .expect("particle outside its cell");
                        assert!(
                            (back[0] - p.xi[i][0]).abs() < 1e-10
                                && (back[1] - p.xi[i][1]).abs() < 1e-10
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn uniform_points_have_equal_volumes_on_regular_cells() {
        let mesh = Block::default().mesh().unwrap();
        let rho = vec![1.0; mesh.n_cells()];
        let mat = vec![0; mesh.n_cells()];
        for n in [1, 4, 9, 10, 16] {
            let p = seed(&mesh, Placement::Uniform, n, &rho, &mat).unwrap();
            let v = 0.25 / n as f64;
            assert!(p.volume.iter().all(|&x| (x - v).abs() < 1e-14), "{n}");
        }
        let tri = Block {
            cells: CellKind::Tri3,
            ..Default::default()
        }
        .mesh()
        .unwrap();
        for n in [1, 3, 4, 9, 10, 16] {
            let rho = vec![1.0; tri.n_cells()];
            let p = seed(&tri, Placement::Uniform, n, &rho, &vec![0; tri.n_cells()]).unwrap();
            let v = 0.125 / n as f64;
            assert!(p.volume.iter().all(|&x| (x - v).abs() < 1e-14), "{n}");
        }
    }

    /// Every Gauss count on each cell type: the rule integrates the
    /// polynomials of its degree exactly over the natural cell, and seeding
    /// a distorted cell gives volumes that sum to its area.
    #[test]
    fn gauss_rules_are_exact_to_their_degree_at_every_count() {
        // quads: n x n points are exact to degree 2n - 1 in each variable;
        // triangles: 1, 3 and 6 points to total degree 1, 2 and 4
        let quad = [(1, 1), (4, 3), (9, 5), (16, 7)];
        let tri = [(1, 1), (3, 2), (6, 4)];
        // int over [-1, 1] of x^a: 2 / (a + 1) for even a, 0 for odd
        let line = |a: i32| {
            if a % 2 == 0 {
                2.0 / (a as f64 + 1.0)
            } else {
                0.0
            }
        };
        for (n, degree) in quad {
            let r = rule(CellKind::Quad4, Placement::Gauss, n).unwrap();
            assert_eq!(r.len(), n);
            for a in 0..=degree {
                for b in 0..=degree {
                    let exact = line(a) * line(b) / 4.0;
                    let got: f64 = r.iter().map(|(x, w)| w * x[0].powi(a) * x[1].powi(b)).sum();
                    assert!(
                        (got - exact).abs() < 1e-14,
                        "quad {n}: x^{a} y^{b}: {got} vs {exact}"
                    );
                }
            }
            // one degree more in x is no longer exact
            let a = degree + 1;
            let got: f64 = r.iter().map(|(x, w)| w * x[0].powi(a)).sum();
            assert!(
                (got - line(a) * 2.0 / 4.0).abs() > 1e-6,
                "quad {n} is exact past its degree"
            );
        }
        // int over the unit triangle of x^a y^b = a! b! / (a + b + 2)!
        let fact = |k: i32| (1..=k).map(f64::from).product::<f64>();
        for (n, degree) in tri {
            let r = rule(CellKind::Tri3, Placement::Gauss, n).unwrap();
            assert_eq!(r.len(), n);
            for a in 0..=degree {
                for b in 0..=degree - a {
                    // as a fraction of the area 1/2
                    let exact = 2.0 * fact(a) * fact(b) / fact(a + b + 2);
                    let got: f64 = r.iter().map(|(x, w)| w * x[0].powi(a) * x[1].powi(b)).sum();
                    assert!(
                        (got - exact).abs() < 1e-14,
                        "tri {n}: x^{a} y^{b}: {got} vs {exact}"
                    );
                }
            }
        }
        let mesh = distorted_mixed_mesh();
        for (kind, counts) in [
            (CellKind::Quad4, vec![1, 4, 9, 16]),
            (CellKind::Tri3, vec![1, 3, 6]),
        ] {
            let c = mesh.kinds.iter().position(|&k| k == kind).unwrap();
            let mut rho = [0.0, 0.0];
            rho[c] = 1.0;
            for n in counts {
                let p = seed(&mesh, Placement::Gauss, n, &rho, &[0, 0]).unwrap();
                assert_eq!(p.len(), n);
                let v: f64 = p.volume.iter().sum();
                assert!(
                    (v - mesh.areas[c]).abs() < 1e-13,
                    "{kind:?} {n}: {v} vs {}",
                    mesh.areas[c]
                );
                assert!(p.volume.iter().all(|&v| v > 0.0));
            }
        }
    }

    #[test]
    fn unsupported_counts_list_the_supported_ones() {
        let e = rule(CellKind::Quad4, Placement::Uniform, 5)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("5 particles per cell") && e.contains(SUPPORTED),
            "{e}"
        );
        assert!(rule(CellKind::Quad4, Placement::Gauss, 6).is_err());
        assert!(rule(CellKind::Tri3, Placement::Gauss, 6).is_ok());
    }

    #[test]
    fn empty_cells_get_no_particles() {
        let mesh = distorted_mixed_mesh();
        let p = seed(&mesh, Placement::Uniform, 4, &[0.0, 2000.0], &[0, 1]).unwrap();
        assert_eq!(p.len(), 4);
        assert!(p.cell.iter().all(|&c| c == 1) && p.material.iter().all(|&m| m == 1));
    }
}
