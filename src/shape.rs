//! Shape functions of the background cells: 3-node triangles and 4-node quads.
//!
//! Every shape works with fixed `[_; 4]` arrays so that the solver's hot loops
//! are generic over the cell type without allocation; a triangle leaves the
//! fourth slot zero and loops stop at [`Shape::NODES`].

/// Corner coordinates of one cell (a triangle ignores the fourth).
pub type Corners = [[f64; 2]; 4];

/// A cell's interpolation: N, dN/dxi, and the map between natural and physical
/// coordinates.
pub trait Shape: Copy + Send + Sync + 'static {
    /// Nodes per cell.
    const NODES: usize;
    /// Shape functions at natural coordinates `xi`.
    fn n(xi: [f64; 2]) -> [f64; 4];
    /// Derivatives dN/dxi, dN/deta at `xi`.
    fn dn_dxi(xi: [f64; 2]) -> [[f64; 2]; 4];
    /// The natural coordinates of a cell's centre.
    const CENTRE: [f64; 2];
    /// Natural coordinates of `p`, or `None` when `p` is outside the cell.
    fn natural(corners: &Corners, p: [f64; 2]) -> Option<[f64; 2]>;

    /// The same, starting an iterative inverse from `guess` (a moving
    /// particle's previous natural coordinates).
    fn natural_near(corners: &Corners, p: [f64; 2], _guess: [f64; 2]) -> Option<[f64; 2]> {
        Self::natural(corners, p)
    }

    /// Physical point at natural coordinates `xi`.
    fn point(corners: &Corners, xi: [f64; 2]) -> [f64; 2] {
        let n = Self::n(xi);
        let mut p = [0.0; 2];
        for a in 0..Self::NODES {
            p[0] += n[a] * corners[a][0];
            p[1] += n[a] * corners[a][1];
        }
        p
    }

    /// Jacobian d(x, y)/d(xi, eta) as `[[dx/dxi, dx/deta], [dy/dxi, dy/deta]]`.
    fn jacobian(corners: &Corners, xi: [f64; 2]) -> [[f64; 2]; 2] {
        let d = Self::dn_dxi(xi);
        let mut j = [[0.0; 2]; 2];
        for a in 0..Self::NODES {
            for r in 0..2 {
                for c in 0..2 {
                    j[r][c] += corners[a][r] * d[a][c];
                }
            }
        }
        j
    }

    /// Shape functions and their physical gradients dN/dx at `xi`, with det J.
    #[inline]
    fn n_and_gradient(corners: &Corners, xi: [f64; 2]) -> ([f64; 4], [[f64; 2]; 4], f64) {
        let j = Self::jacobian(corners, xi);
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let inv = [
            [j[1][1] / det, -j[0][1] / det],
            [-j[1][0] / det, j[0][0] / det],
        ];
        let d = Self::dn_dxi(xi);
        let mut g = [[0.0; 2]; 4];
        for a in 0..Self::NODES {
            // dN/dx_k = dN/dxi_m * dxi_m/dx_k
            g[a][0] = d[a][0] * inv[0][0] + d[a][1] * inv[1][0];
            g[a][1] = d[a][0] * inv[0][1] + d[a][1] * inv[1][1];
        }
        (Self::n(xi), g, det)
    }
}

/// Linear triangle on natural coordinates (xi, eta) with xi, eta >= 0, xi + eta <= 1.
#[derive(Clone, Copy, Debug)]
pub struct Tri3;

/// Bilinear quadrilateral on natural coordinates (xi, eta) in [-1, 1]^2.
#[derive(Clone, Copy, Debug)]
pub struct Quad4;

/// Relative tolerance of the point-in-cell tests: points this close to an edge
/// (relative to the cell size) count as inside, so that a point on a shared
/// edge is found in one of its two cells.
const INSIDE_TOL: f64 = 1e-12;

impl Shape for Tri3 {
    const NODES: usize = 3;
    const CENTRE: [f64; 2] = [1.0 / 3.0, 1.0 / 3.0];

    #[inline]
    fn n(xi: [f64; 2]) -> [f64; 4] {
        [1.0 - xi[0] - xi[1], xi[0], xi[1], 0.0]
    }

    #[inline]
    fn dn_dxi(_xi: [f64; 2]) -> [[f64; 2]; 4] {
        [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]
    }

    fn natural(c: &Corners, p: [f64; 2]) -> Option<[f64; 2]> {
        let (ax, ay) = (c[1][0] - c[0][0], c[1][1] - c[0][1]);
        let (bx, by) = (c[2][0] - c[0][0], c[2][1] - c[0][1]);
        let det = ax * by - ay * bx;
        let (px, py) = (p[0] - c[0][0], p[1] - c[0][1]);
        let xi = (px * by - py * bx) / det;
        let eta = (ax * py - ay * px) / det;
        let tol = INSIDE_TOL;
        (xi >= -tol && eta >= -tol && xi + eta <= 1.0 + tol).then_some([xi, eta])
    }
}

impl Quad4 {
    /// Newton iterations for the inverse bilinear map from `xi`. Converges for
    /// any convex quad and any point inside it; from the previous natural
    /// coordinates of a moving particle it takes one or two iterations.
    fn newton(c: &Corners, p: [f64; 2], mut xi: [f64; 2]) -> Option<[f64; 2]> {
        // Stop at 1e-12 of the cell size, well above the rounding of
        // coordinates far from the origin (which would never let it finish).
        let scale = (c[2][0] - c[0][0]).abs() + (c[2][1] - c[0][1]).abs();
        for _ in 0..30 {
            let x = Self::point(c, xi);
            let r = [p[0] - x[0], p[1] - x[1]];
            if r[0].abs() + r[1].abs() <= 1e-12 * scale {
                return Some(xi);
            }
            let j = Self::jacobian(c, xi);
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            if det.abs() < f64::MIN_POSITIVE {
                return None;
            }
            let d = [
                (j[1][1] * r[0] - j[0][1] * r[1]) / det,
                (-j[1][0] * r[0] + j[0][0] * r[1]) / det,
            ];
            xi[0] += d[0];
            xi[1] += d[1];
            if (d[0].abs() + d[1].abs()) < 1e-13 {
                return Some(xi);
            }
        }
        Some(xi)
    }

    /// Whether `p` is inside the convex counter-clockwise cell (edges count).
    fn inside(c: &Corners, p: [f64; 2]) -> bool {
        let size = (c[2][0] - c[0][0]).hypot(c[2][1] - c[0][1])
            + (c[3][0] - c[1][0]).hypot(c[3][1] - c[1][1]);
        (0..4).all(|a| {
            let b = (a + 1) % 4;
            let (ex, ey) = (c[b][0] - c[a][0], c[b][1] - c[a][1]);
            let cross = ex * (p[1] - c[a][1]) - ey * (p[0] - c[a][0]);
            cross >= -INSIDE_TOL * size * ex.hypot(ey)
        })
    }
}

impl Shape for Quad4 {
    const NODES: usize = 4;
    const CENTRE: [f64; 2] = [0.0, 0.0];

    #[inline]
    fn n(xi: [f64; 2]) -> [f64; 4] {
        let (s, t) = (xi[0], xi[1]);
        [
            0.25 * (1.0 - s) * (1.0 - t),
            0.25 * (1.0 + s) * (1.0 - t),
            0.25 * (1.0 + s) * (1.0 + t),
            0.25 * (1.0 - s) * (1.0 + t),
        ]
    }

    #[inline]
    fn dn_dxi(xi: [f64; 2]) -> [[f64; 2]; 4] {
        let (s, t) = (xi[0], xi[1]);
        [
            [-0.25 * (1.0 - t), -0.25 * (1.0 - s)],
            [0.25 * (1.0 - t), -0.25 * (1.0 + s)],
            [0.25 * (1.0 + t), 0.25 * (1.0 + s)],
            [-0.25 * (1.0 + t), 0.25 * (1.0 - s)],
        ]
    }

    /// The inside test is geometric (the point against each edge of the convex,
    /// counter-clockwise cell), so it holds on distorted cells where Newton
    /// alone could converge to a spurious root outside [-1, 1]^2.
    fn natural(c: &Corners, p: [f64; 2]) -> Option<[f64; 2]> {
        if !Self::inside(c, p) {
            return None;
        }
        let xi = Self::newton(c, p, Self::CENTRE)?;
        Some([xi[0].clamp(-1.0, 1.0), xi[1].clamp(-1.0, 1.0)])
    }

    fn natural_near(c: &Corners, p: [f64; 2], guess: [f64; 2]) -> Option<[f64; 2]> {
        // A convex quad's bilinear map is one-to-one on [-1, 1]^2: a root
        // inside the square is the answer, and no geometric test is needed.
        if let Some(xi) = Self::newton(c, p, guess)
            && xi[0].abs() <= 1.0
            && xi[1].abs() <= 1.0
        {
            return Some(xi);
        }
        if !Self::inside(c, p) {
            return None;
        }
        let xi = Self::newton(c, p, Self::CENTRE)?;
        Some([xi[0].clamp(-1.0, 1.0), xi[1].clamp(-1.0, 1.0)])
    }
}

/// Signed area of a cell's polygon (positive when counter-clockwise).
pub fn signed_area(c: &[[f64; 2]]) -> f64 {
    let n = c.len();
    let mut a = 0.0;
    for i in 0..n {
        let j = (i + 1) % n;
        a += c[i][0] * c[j][1] - c[j][0] * c[i][1];
    }
    0.5 * a
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distorted_quad() -> Corners {
        [[0.0, 0.0], [2.0, 0.3], [2.4, 1.9], [-0.3, 1.2]]
    }
    fn tri() -> Corners {
        [[0.1, 0.2], [1.7, 0.4], [0.5, 1.3], [0.0, 0.0]]
    }

    fn check_unity_and_gradients<S: Shape>(c: &Corners, samples: &[[f64; 2]]) {
        for &xi in samples {
            let (n, g, det) = S::n_and_gradient(c, xi);
            assert!(det > 0.0);
            let sum: f64 = n[..S::NODES].iter().sum();
            assert!((sum - 1.0).abs() < 1e-14, "partition of unity: {sum}");
            // gradients sum to zero and reproduce x exactly (linear completeness)
            let mut gx = [[0.0; 2]; 2];
            for a in 0..S::NODES {
                for k in 0..2 {
                    for m in 0..2 {
                        gx[k][m] += c[a][k] * g[a][m];
                    }
                }
            }
            assert!((gx[0][0] - 1.0).abs() < 1e-12 && gx[0][1].abs() < 1e-12);
            assert!(gx[1][0].abs() < 1e-12 && (gx[1][1] - 1.0).abs() < 1e-12);
            // dN/dx against central finite differences in physical space
            let x = S::point(c, xi);
            let h = 1e-6;
            for dim in 0..2 {
                let mut xp = x;
                let mut xm = x;
                xp[dim] += h;
                xm[dim] -= h;
                let np = S::n(S::natural(c, xp).expect("interior sample"));
                let nm = S::n(S::natural(c, xm).expect("interior sample"));
                for a in 0..S::NODES {
                    let fd = (np[a] - nm[a]) / (2.0 * h);
                    assert!(
                        (fd - g[a][dim]).abs() < 1e-7,
                        "node {a} dim {dim}: {fd} vs {}",
                        g[a][dim]
                    );
                }
            }
        }
    }

    #[test]
    fn tri3_partition_of_unity_and_gradients() {
        check_unity_and_gradients::<Tri3>(
            &tri(),
            &[[0.2, 0.3], [1.0 / 3.0, 1.0 / 3.0], [0.6, 0.1]],
        );
    }

    #[test]
    fn quad4_partition_of_unity_and_gradients_on_distorted_cell() {
        check_unity_and_gradients::<Quad4>(
            &distorted_quad(),
            &[[0.0, 0.0], [0.5, -0.3], [-0.7, 0.8], [0.9, 0.9]],
        );
    }

    #[test]
    fn quad4_inverse_map_round_trip_on_distorted_cells() {
        let cells = [
            distorted_quad(),
            [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
            // strongly tapered, almost a triangle
            [[0.0, 0.0], [4.0, 0.0], [2.05, 1.0], [1.95, 1.0]],
            // long thin and sheared
            [[0.0, 0.0], [10.0, 1.0], [10.5, 1.4], [0.5, 0.4]],
        ];
        for c in &cells {
            for i in 0..=10 {
                for j in 0..=10 {
                    let xi = [-1.0 + 0.2 * i as f64, -1.0 + 0.2 * j as f64];
                    let p = Quad4::point(c, xi);
                    let back = Quad4::natural(c, p).expect("inside point found outside");
                    assert!(
                        (back[0] - xi[0]).abs() < 1e-10 && (back[1] - xi[1]).abs() < 1e-10,
                        "{xi:?} -> {back:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn tri3_inverse_map_round_trip() {
        let c = tri();
        for &xi in &[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.25, 0.5], [0.5, 0.5]] {
            let back = Tri3::natural(&c, Tri3::point(&c, xi)).unwrap();
            assert!((back[0] - xi[0]).abs() < 1e-12 && (back[1] - xi[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn points_outside_are_found_outside() {
        let q = distorted_quad();
        // Just beyond each edge midpoint, and far away
        for a in 0..4 {
            let b = (a + 1) % 4;
            let mid = [(q[a][0] + q[b][0]) / 2.0, (q[a][1] + q[b][1]) / 2.0];
            let (ex, ey) = (q[b][0] - q[a][0], q[b][1] - q[a][1]);
            let len = ex.hypot(ey);
            let out = [mid[0] + 1e-6 * ey / len, mid[1] - 1e-6 * ex / len];
            assert!(Quad4::natural(&q, out).is_none(), "edge {a}");
        }
        assert!(Quad4::natural(&q, [10.0, 10.0]).is_none());
        // A point where Newton on the bilinear map has a root outside the cell
        let taper = [[0.0, 0.0], [4.0, 0.0], [2.05, 1.0], [1.95, 1.0]];
        assert!(Quad4::natural(&taper, [2.0, 1.5]).is_none());
        let t = tri();
        assert!(Tri3::natural(&t, [1.7, 1.3]).is_none());
        assert!(Tri3::natural(&t, [0.0, 0.0]).is_none());
    }

    #[test]
    fn signed_area_of_unit_square() {
        assert_eq!(
            signed_area(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
            1.0
        );
        assert_eq!(signed_area(&[[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]]), -0.5);
    }
}
