//! Helpers shared by the integration tests.
#![allow(dead_code)]

use mpm::case::{Case, ModelKind};
use mpm::run::{RunOptions, run};
use std::path::{Path, PathBuf};

/// A fresh output folder for one test run.
pub fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mpm-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The elastic settlement of the default footing under one 20 kPa step in
/// small strain, equilibrated to the force tolerance `ftol` (the energy
/// tolerance is `ftol^2`).
pub fn elastic_footing_settlement(nu: f64, evs: bool, ftol: f64) -> f64 {
    let sets = [
        format!("solver.evs={evs}"),
        "solver.mode=small".to_string(),
        "gravity.enabled=false".into(),
        "load.increment=20e3".into(),
        "load.max=20e3".into(),
        format!("solver.force_tolerance={ftol:e}"),
        format!("solver.energy_tolerance={:e}", ftol * ftol),
        "solver.max_steps_per_load_step=400000".into(),
        "output.particles=false".into(),
        "output.grid=false".into(),
    ];
    let mut case = Case::default_case(&sets).unwrap();
    case.materials[0].nu = nu;
    case.materials[0].model = ModelKind::Elastic;
    case.materials[0].cohesion = None;
    let out = out_dir(&format!("elastic-footing-{nu}-{evs}-{ftol:e}"));
    let s = run(
        &case,
        Path::new("default"),
        &RunOptions {
            out,
            progress: false,
        },
    )
    .unwrap();
    assert!(s.settlement_m.is_finite() && s.settlement_m > 0.0);
    s.settlement_m
}
