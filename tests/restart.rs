//! `mpm run --resume` of quasi-static runs: the load steps go on from the
//! last checkpoint with the bits of a run that never stopped, under both
//! schemes and on either thread count.

mod common;

use common::root;
use std::path::Path;

/// `mpm run` of the 1 m footing in large deformation, 20 kPa steps, a
/// frame (and a checkpoint) every 5 steps; into `out`, or resumed there.
fn mpm(sets: &[String], out: &Path, resume: bool) -> std::process::Output {
    let case = root().join("cases/footing-fig6-quad-1.0.toml");
    let mut all: Vec<String> = Vec::new();
    if !resume {
        all.extend(
            [
                "load.increment=20e3",
                "output.every=5",
                "solver.mode=\"large\"",
            ]
            .map(String::from),
        );
    }
    all.extend_from_slice(sets);
    let o = common::mpm(&case, &all, out, resume);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn read(dir: &Path, f: &str) -> Vec<u8> {
    std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(f).display()))
}

#[test]
fn a_resumed_loading_gives_the_bits_of_one_that_never_stopped() {
    for scheme in ["explicit", "implicit"] {
        for threads in [1, 2] {
            let sch = format!("solver.scheme=\"{scheme}\"");
            let th = format!("solver.threads={threads}");
            let name = format!("{scheme}-{threads}");
            // to the collapse (about 5.6 c: cut steps, plastic flow)
            let whole = common::out_dir(&format!("restart-whole-{name}"));
            mpm(&[sch.clone(), th.clone()], &whole, false);
            // stopped at 400 kPa (a finished run: a killed one leaves its
            // last frame's checkpoint the same way), then resumed to 700 kPa
            // on the other thread count
            let parts = common::out_dir(&format!("restart-parts-{name}"));
            mpm(&[sch, th, "load.max=400e3".into()], &parts, false);
            let before = String::from_utf8(read(&parts, "load_displacement.csv")).unwrap();
            let all = String::from_utf8(read(&whole, "load_displacement.csv")).unwrap();
            assert!(
                all.starts_with(&before),
                "the first 20 steps are the whole run's"
            );
            let other = format!("solver.threads={}", 3 - threads);
            mpm(&["load.max=700e3".into(), other], &parts, true);
            let after = String::from_utf8(read(&parts, "load_displacement.csv")).unwrap();
            assert!(after.len() > before.len() + 200, "{after}");
            assert!(
                all == after,
                "{name}: the resumed curve differs from the whole run's"
            );
            for f in [
                "reactions.csv",
                "particles.pvd",
                "grid.pvd",
                "particles_0004.vtu",
                "particles_0006.vtu",
                "grid_0006.vtu",
            ] {
                assert!(read(&whole, f) == read(&parts, f), "{f} differs ({name})");
            }
            let summary = |d: &Path| -> serde_json::Value {
                serde_json::from_slice(&read(d, "summary.json")).unwrap()
            };
            let (a, b) = (summary(&whole), summary(&parts));
            for key in [
                "qu_kpa",
                "qu_bracket_kpa",
                "stop",
                "load_steps",
                "settlement_m",
            ] {
                assert_eq!(a[key], b[key], "{key} ({name})");
            }
            assert!(a["qu_kpa"].as_f64().unwrap() > 500.0, "{}", a["qu_kpa"]);
        }
    }
}

#[test]
fn a_loading_resumes_only_the_case_it_checkpointed() {
    let out = common::out_dir("restart-refused");
    mpm(&["load.max=100e3".into()], &out, false);
    let o = common::mpm(&out, &["materials.0.cohesion=90e3".into()], &out, true);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("checkpoint.mpm") && err.contains("made for another case"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn a_strength_reduction_is_not_resumed_but_said_why() {
    // the slope's case as a run's folder holds it, its mesh path absolute
    let out = common::tmp("restart-strength");
    let text = std::fs::read_to_string(root().join("cases/slope.toml"))
        .unwrap()
        .replace(
            "../meshes/",
            &format!("{}/", root().join("meshes").display()),
        );
    std::fs::write(out.join("case.toml"), text).unwrap();
    let o = common::mpm(&out, &[], &out, true);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("case.toml") && err.contains("analysis.type"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
