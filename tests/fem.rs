//! Both solvers against an independent linear FEM solve of the same
//! problem, for each cell size the hot loops are compiled for: 3-node
//! triangles with one particle at each centroid, and 4-node quads with
//! particles at the 2 x 2 Gauss points. In small strain, with no EVS, the
//! particles are the quadrature points of FEM, so dynamic relaxation must
//! end at FEM's nodal displacements, to its tolerance, and Newton's method
//! at them to rounding, on a block and on Gmsh's meshes.

use mpm::case::Case;
use mpm::material::{Elastic, Material};
use mpm::solver::{Driver, Newton, NewtonSettings, Solver, Stage};
mod common;

/// A 4 x 2 m block under self-weight and a pressure on the footing, fixed at
/// the bottom, rollers on the sides.
fn case(cells: &str, per_cell: usize, placement: &str) -> Case {
    let mesh = format!(
        r#"[mesh.block]
width = 4.0
height = 2.0
h = 0.25
cells = "{cells}"
footing = 1.0"#
    );
    case_on(&mesh, per_cell, placement)
}

/// The same problem on the mesh `mesh` (a `[mesh]` table).
fn case_on(mesh: &str, per_cell: usize, placement: &str) -> Case {
    let text = format!(
        r#"
{mesh}
[particles]
per_cell = {per_cell}
placement = "{placement}"
[[materials]]
group = "soil"
model = "elastic"
E = 10e6
nu = 0.3
density = 2000.0
[[fixities]]
group = "symmetry"
x = true
[[fixities]]
group = "far"
x = true
[[fixities]]
group = "bottom"
x = true
y = true
[gravity]
enabled = true
[load]
group = "footing"
on = "nodes"
increment = 50e3
max = 50e3
[solver]
mode = "small"
evs = false
"#
    );
    Case::parse(std::path::Path::new("fem.toml"), &text, &[]).unwrap()
}

/// Solve K u = f by Cholesky, K dense and symmetric positive definite.
fn cholesky_solve(mut k: Vec<Vec<f64>>, mut f: Vec<f64>) -> Vec<f64> {
    let n = f.len();
    for j in 0..n {
        let d = (k[j][j] - (0..j).map(|m| k[j][m] * k[j][m]).sum::<f64>()).sqrt();
        assert!(d > 0.0, "K is not positive definite");
        k[j][j] = d;
        for i in j + 1..n {
            let s: f64 = (0..j).map(|m| k[i][m] * k[j][m]).sum();
            k[i][j] = (k[i][j] - s) / d;
        }
    }
    for i in 0..n {
        f[i] = (f[i] - (0..i).map(|m| k[i][m] * f[m]).sum::<f64>()) / k[i][i];
    }
    for i in (0..n).rev() {
        f[i] = (f[i] - (i + 1..n).map(|m| k[m][i] * f[m]).sum::<f64>()) / k[i][i];
    }
    f
}

/// FEM's nodal displacements for the solver's quadrature points (its
/// particles) and its external forces: the free dofs and their values.
pub fn fem_solve<M: Material, const NODES: usize>(s: &Solver<M, NODES>) -> (Vec<usize>, Vec<f64>) {
    // FEM: K = sum V_p B_p^T D B_p over the quadrature points, f = the same
    // nodal forces the solver applies (m_i g, the consistent pressure load)
    let n = s.mesh.n_nodes();
    let mut k = vec![vec![0.0; 2 * n]; 2 * n];
    for i in 0..s.particles.len() {
        let d = s.materials[s.particles.material[i] as usize]
            .elastic()
            .matrix();
        let nodes = s.shape.cell_nodes[s.particles.cell[i] as usize];
        let g = s.shape.grad[i];
        let v = s.particles.volume[i];
        // B columns for node a: [dN/dx, 0, dN/dy] and [0, dN/dy, dN/dx]
        let b = |a: usize, dof: usize| -> [f64; 3] {
            if dof == 0 {
                [g[a][0], 0.0, g[a][1]]
            } else {
                [0.0, g[a][1], g[a][0]]
            }
        };
        for a in 0..NODES {
            for da in 0..2 {
                let ba = b(a, da);
                for c in 0..NODES {
                    for dc in 0..2 {
                        let bc = b(c, dc);
                        let mut kac = 0.0;
                        for r in 0..3 {
                            for q in 0..3 {
                                kac += ba[r] * d[r][q] * bc[q];
                            }
                        }
                        k[2 * nodes[a] as usize + da][2 * nodes[c] as usize + dc] += v * kac;
                    }
                }
            }
        }
    }
    let free: Vec<usize> = (0..2 * n)
        .filter(|&q| s.grid.is_active[q / 2] && s.grid.free[q / 2][q % 2] == 1.0)
        .collect();
    let kf: Vec<Vec<f64>> = free
        .iter()
        .map(|&i| free.iter().map(|&j| k[i][j]).collect())
        .collect();
    let ff: Vec<f64> = free.iter().map(|&q| s.grid.f_ext[q / 2][q % 2]).collect();
    assert!(ff.iter().any(|&f| f != 0.0));
    let u = cholesky_solve(kf, ff);
    (free, u)
}

/// The largest difference of the solver's nodal displacements from FEM's,
/// over the largest displacement; the fixed dofs must not have moved.
pub fn against_fem_solve<M: Material, const NODES: usize>(s: &Solver<M, NODES>) -> f64 {
    let (free, u) = fem_solve(s);
    let scale = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for (idx, &q) in free.iter().enumerate() {
        let mpm = s.grid.u[q / 2][q % 2];
        worst = worst.max((mpm - u[idx]).abs());
    }
    for q in 0..2 * s.mesh.n_nodes() {
        if s.grid.free[q / 2][q % 2] == 0.0 {
            assert_eq!(s.grid.u[q / 2][q % 2], 0.0);
        }
    }
    worst / scale
}

fn against_fem<const NODES: usize>(cells: &str, per_cell: usize, placement: &str) {
    let case = case(cells, per_cell, placement);
    let (mut s, mut dr): (Solver<Elastic, NODES>, _) = common::solver(&case);
    dr.force_tolerance = 1e-11;
    dr.energy_tolerance = 1e-20;
    dr.max_steps = 2_000_000;
    s.loads.pressure = 50e3;
    let r = dr.equilibrate(&mut s, Stage::Gravity, &|| false).unwrap();
    assert!(r.converged, "no equilibrium in {} steps", r.iterations);
    let error = against_fem_solve(&s);
    assert!(
        error < 1e-10,
        "{cells}: nodal displacements differ from FEM by {error:e} of the largest"
    );
    eprintln!(
        "{cells}: {} steps, |u_mpm - u_fem| / |u| = {error:.1e}",
        r.iterations
    );
}

#[test]
fn triangles_with_one_particle_at_the_centroid_are_linear_fem() {
    against_fem::<3>("tri", 1, "uniform");
}

#[test]
fn quads_with_particles_at_the_gauss_points_are_linear_fem() {
    against_fem::<4>("quad", 4, "gauss");
}

/// Newton's method from rest, one stage: the self-weight and the pressure.
fn newton_against_fem<const NODES: usize>(case: &Case, what: &str) {
    let (mut s, _): (Solver<Elastic, NODES>, _) = common::solver(case);
    let mut newton = Newton::new(&s, NewtonSettings::default());
    s.loads.pressure = 50e3;
    let r = newton
        .equilibrate(&mut s, Stage::Gravity, &|| false)
        .unwrap();
    assert!(
        r.converged,
        "{what}: Newton did not converge: {:?}",
        newton.residuals
    );
    // linear: one correction, and a second finds nothing left to correct
    assert!(
        r.iterations <= 2,
        "{what}: {} iterations for a linear problem",
        r.iterations
    );
    let error = against_fem_solve(&s);
    assert!(
        error < 1e-10,
        "{what}: nodal displacements differ from FEM by {error:e} of the largest"
    );
    eprintln!(
        "{what}: {} iterations, |u_mpm - u_fem| / |u| = {error:.1e}",
        r.iterations
    );
}

#[test]
fn newton_is_linear_fem_on_gmsh_triangles_and_quads() {
    let mesh = |name: &str| {
        let f = common::root().join("meshes").join(name);
        format!("[mesh]\nfile = {:?}", f.to_str().unwrap())
    };
    newton_against_fem::<3>(
        &case_on(&mesh("footing-tri-0.5.msh"), 1, "uniform"),
        "Gmsh triangles",
    );
    newton_against_fem::<4>(
        &case_on(&mesh("footing-quad-0.5.msh"), 4, "gauss"),
        "Gmsh quads",
    );
    newton_against_fem::<3>(&case("tri", 1, "uniform"), "block triangles");
}

/// An elastic concrete footing (E = 30 GPa) as a deformable body, tied to
/// elastic soil, under a pressure on its top: Gmsh's quads with particles at
/// the Gauss points, so FEM of the same two-material mesh is the answer.
/// Dynamic relaxation across a 3000-fold stiffness contrast must still end
/// at FEM's settlement.
#[test]
fn an_elastic_footing_tied_to_elastic_soil_settles_as_fem_says() {
    let mesh = common::root().join("meshes/footing-body-quad-0.2.msh");
    let text = format!(
        r#"
[mesh]
file = "{}"
[particles]
per_cell = 4
placement = "gauss"
[[materials]]
group = "soil"
model = "elastic"
E = 10e6
nu = 0.3
density = 2000.0
[[materials]]
group = "footing"
model = "elastic"
E = 30e9
nu = 0.2
density = 2400.0
[[bodies]]
group = "footing"
type = "deformable"
[[fixities]]
group = "symmetry"
x = true
[[fixities]]
group = "far"
x = true
[[fixities]]
group = "bottom"
x = true
y = true
[load]
group = "top"
on = "nodes"
increment = 100e3
max = 100e3
[solver]
mode = "small"
evs = false
"#,
        mesh.display()
    );
    let case = Case::parse(std::path::Path::new("footing.toml"), &text, &[]).unwrap();
    let (mut s, mut dr): (Solver<Elastic, 4>, _) = common::solver(&case);
    dr.force_tolerance = 1e-6;
    dr.energy_tolerance = 1e-12;
    dr.max_steps = 2_000_000;
    s.loads.pressure = 100e3;
    let r = dr.equilibrate(&mut s, Stage::Gravity, &|| false).unwrap();
    assert!(r.converged, "no equilibrium in {} steps", r.iterations);
    let (free, u) = fem_solve(&s);
    // the settlement of the footing's top centre, node (0, 5.4)
    let top = (0..s.mesh.n_nodes())
        .find(|&n| (s.mesh.nodes[n][0]).abs() < 1e-9 && (s.mesh.nodes[n][1] - 5.4).abs() < 1e-9)
        .unwrap();
    let k = free.iter().position(|&q| q == 2 * top + 1).unwrap();
    let (mpm, fem) = (s.grid.u[top][1], u[k]);
    eprintln!(
        "{} steps: settlement {mpm:.6e} m, FEM {fem:.6e} m",
        r.iterations
    );
    assert!(
        fem < 0.0 && (mpm / fem - 1.0).abs() < 0.02,
        "{mpm} against {fem}"
    );
    let error = against_fem_solve(&s);
    assert!(
        error < 0.02,
        "nodal displacements differ from FEM by {error:e}"
    );
}
