//! A random strength field end to end: the case key, the particles'
//! strengths in the frames, and the limits any Monte Carlo study rests on:
//! a zero COV is the deterministic case, and an infinite scale of
//! fluctuation scales the whole soil's strength, so q_u / c_p is the
//! deterministic N_c.

use mpm::case::Case;
use std::path::Path;
mod common;

fn footing(name: &str, field: &[String]) -> (mpm::output::summary::Summary, std::path::PathBuf) {
    let mut sets = vec![
        "solver.scheme=implicit".to_string(),
        "load.increment=20e3".into(),
        "output.every=0".into(),
    ];
    sets.extend(field.iter().cloned());
    let case = Case::default_case(&sets).unwrap();
    common::run_quietly(&case, Path::new("default"), name)
}

fn field(cov: f64, theta: &str, seed: u64) -> Vec<String> {
    vec![
        "random_field.group=soil".into(),
        format!("random_field.cov={cov}"),
        format!("random_field.theta=[{theta}, {theta}]"),
        format!("random_field.seed={seed}"),
    ]
}

/// Whether the first frame holds the particles' cohesion (scripts/interop.py
/// reads every array of the frames with VTK and meshio).
fn strengths_written(out: &Path) -> bool {
    let text = std::fs::read(out.join("particles_0000.vtu")).unwrap();
    String::from_utf8_lossy(&text).contains("Name=\"cohesion\"")
}

#[test]
fn a_zero_cov_is_the_deterministic_footing() {
    let (plain, a) = footing("rf-none", &[]);
    let (zero, b) = footing("rf-zero", &field(0.0, "1.0", 5));
    assert_eq!(plain.qu_over_c, zero.qu_over_c);
    let table = |d: &Path| std::fs::read(d.join("load_displacement.csv")).unwrap();
    assert!(table(&a) == table(&b), "the tables differ");
    assert!(strengths_written(&b) && !strengths_written(&a));
}

#[test]
fn an_infinite_scale_scales_the_strength_and_keeps_n_c() {
    let (plain, _) = footing("rf-det", &[]);
    let nc = plain.qu_over_c.unwrap();
    let mut seen = Vec::new();
    for seed in [1, 2, 3] {
        let (s, out) = footing(&format!("rf-inf-{seed}"), &field(0.3, "inf", seed));
        assert!(strengths_written(&out));
        // every particle has one strength, c_p; q_u / c_p is N_c
        let text = std::fs::read_to_string(out.join("case.toml")).unwrap();
        assert!(
            text.contains("random_field"),
            "the case as run keeps the field"
        );
        let q = s.qu_over_c.unwrap() * s.cohesion.unwrap();
        let cp = particle_strength(seed);
        seen.push(cp);
        assert!(
            (q / cp / nc - 1.0).abs() < 0.01,
            "seed {seed}: q_u / c_p = {} against {nc}",
            q / cp
        );
    }
    assert!(seen[0] != seen[1] && seen[1] != seen[2], "{seen:?}");
}

/// The one strength of a uniform realisation: theta infinite draws one
/// value per seed, the same at every particle.
fn particle_strength(seed: u64) -> f64 {
    let f = mpm::random_field::Lognormal {
        cov: 0.3,
        theta: [f64::INFINITY; 2],
        correlation: mpm::random_field::Correlation::Markov,
        seed,
        spacing: None,
    };
    let extent = [[0.0, 0.0], [1.0, 1.0]];
    100e3
        * mpm::random_field::lognormal_factors(&[[0.0, 0.0]], &[1.0], extent, &f)
            .unwrap()
            .factors[0]
}

#[test]
fn a_random_field_on_a_model_without_strength_is_refused() {
    let text = mpm::case::DEFAULT_CASE
        .replace("model = \"tresca\"", "model = \"elastic\"")
        .replace("cohesion = 100e3\n", "")
        .replace("reference = \"prandtl\"\n", "")
        + "\n[random_field]\ngroup = \"soil\"\ncov = 0.3\ntheta = [1.0, 1.0]\n";
    let case = Case::parse(Path::new("elastic.toml"), &text, &[]).unwrap();
    let e = mpm::case::problem::setup(&case, Path::new("elastic.toml"))
        .err()
        .unwrap();
    assert!(
        e.to_string()
            .contains("\"elastic\", which has no strength to vary"),
        "{e}"
    );
    let bad = Case::default_case(&[
        "random_field.group=clay".into(),
        "random_field.cov=0.3".into(),
        "random_field.theta=[1.0, 1.0]".into(),
    ])
    .err()
    .unwrap();
    assert!(
        bad.to_string()
            .contains("not the group of any of the [[materials]]"),
        "{bad}"
    );
}

#[test]
fn a_seed_gives_the_same_run_on_one_and_two_threads() {
    let mut one = field(0.5, "1.0", 11);
    one.push("solver.threads=1".into());
    let mut two = field(0.5, "1.0", 11);
    two.push("solver.threads=2".into());
    let (_, a) = footing("rf-threads-1", &one);
    let (_, b) = footing("rf-threads-2", &two);
    for f in ["load_displacement.csv", "particles_0000.vtu"] {
        let read = |d: &Path| std::fs::read(d.join(f)).unwrap();
        assert!(read(&a) == read(&b), "{f} differs between 1 and 2 threads");
    }
}

/// The field is defined in space: the built-in block and Gmsh's mesh of
/// the same soil (other numbering, other particle order) give every
/// particle at a place the same strength.
#[test]
fn a_seed_gives_the_same_soil_on_two_meshes_of_it() {
    let field = "random_field.cov=0.5";
    let sets = |mesh: Option<&str>| {
        let mut v = vec![
            field.to_string(),
            "random_field.group=soil".into(),
            "random_field.theta=[1.0, 1.0]".into(),
            "random_field.seed=5".into(),
        ];
        if let Some(m) = mesh {
            v.push(format!("mesh.file={m}"));
        }
        v
    };
    let strengths = |case: &Case| {
        let s = mpm::case::problem::setup(case, Path::new("case.toml")).unwrap();
        let f = s.problem.strength.expect("a field");
        let mut by_place: Vec<([i64; 2], f64)> = s
            .problem
            .particles
            .x
            .iter()
            .zip(f)
            .map(|(x, f)| {
                (
                    [(x[0] * 1e9).round() as i64, (x[1] * 1e9).round() as i64],
                    f,
                )
            })
            .collect();
        by_place.sort_by_key(|p| p.0);
        by_place
    };
    let block = strengths(&Case::default_case(&sets(None)).unwrap());
    let gmsh_file = common::root().join("cases/footing-fig6-quad-0.5.toml");
    let mesh = common::root().join("meshes/footing-quad-0.5.msh");
    let gmsh = strengths(&Case::read(&gmsh_file, &sets(Some(mesh.to_str().unwrap()))).unwrap());
    assert_eq!(block.len(), gmsh.len());
    for (a, b) in block.iter().zip(&gmsh) {
        assert_eq!(a.0, b.0, "particle places differ");
        assert!(
            (a.1 / b.1 - 1.0).abs() < 1e-12,
            "at {:?}: {} and {}",
            a.0,
            a.1,
            b.1
        );
    }
    assert!(block.iter().any(|p| (p.1 - block[0].1).abs() > 0.05));
}
