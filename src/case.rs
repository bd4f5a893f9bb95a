//! The case file (TOML): mesh, particles, materials, boundaries, loads,
//! solver and output options. Unknown keys, wrong types and bad values are
//! errors naming the file, the line and the key.

use crate::error::InputError;
use crate::mesh::block::Block;
use crate::seed::Placement;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The default case, compiled in: the paper's footing on 0.5 m quads.
pub const DEFAULT_CASE: &str = include_str!("../cases/default.toml");

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    #[serde(default)]
    pub title: String,
    pub mesh: MeshSource,
    #[serde(default)]
    pub particles: ParticleOptions,
    pub materials: Vec<MaterialSpec>,
    #[serde(default)]
    pub fixities: Vec<Fixity>,
    #[serde(default)]
    pub gravity: Gravity,
    pub load: Option<Load>,
    #[serde(default)]
    pub solver: SolverOptions,
    #[serde(default)]
    pub stop: Stop,
    #[serde(default)]
    pub monitor: Monitor,
    #[serde(default)]
    pub output: OutputOptions,
}

/// A Gmsh file (relative to the case file) or the built-in block.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSource {
    pub file: Option<PathBuf>,
    pub block: Option<Block>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParticleOptions {
    pub per_cell: usize,
    pub placement: Placement,
}

impl Default for ParticleOptions {
    fn default() -> Self {
        ParticleOptions {
            per_cell: 4,
            placement: Placement::Uniform,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    Elastic,
    Tresca,
}

/// A material on a 2D physical group. SI units: Pa, kg/m3.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub group: String,
    pub model: ModelKind,
    #[serde(rename = "E")]
    pub e: f64,
    pub nu: f64,
    pub density: f64,
    /// Undrained shear strength c (Tresca).
    pub cohesion: Option<f64>,
}

/// Zero displacement in x and/or y on the nodes of a group.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fixity {
    pub group: String,
    #[serde(default)]
    pub x: bool,
    #[serde(default)]
    pub y: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitialStress {
    /// Start unstressed and let the self-weight load the soil.
    None,
    /// Start from the geostatic stress, K0 = nu / (1 - nu), then equilibrate.
    K0,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gravity {
    pub enabled: bool,
    pub g: f64,
    pub initial_stress: InitialStress,
}

impl Default for Gravity {
    fn default() -> Self {
        Gravity {
            enabled: false,
            g: 9.81,
            initial_stress: InitialStress::None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LoadOn {
    /// Traction forces carried by the particles nearest the edge; they move.
    Particles,
    /// Consistent nodal forces on the edge's nodes, fixed in space.
    Nodes,
}

/// A pressure on a 1D group, raised in steps.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    pub group: String,
    pub on: LoadOn,
    /// Pressure increment per load step, Pa.
    pub increment: f64,
    /// Largest pressure, Pa.
    pub max: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Particle positions are not updated (the paper's Fig. 3).
    Small,
    /// Positions, volumes and stresses follow the deformation.
    Large,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverOptions {
    pub mode: Mode,
    /// Enhanced volumetric strain against locking (paper Eq. 17-19).
    pub evs: bool,
    /// Courant number C of dt = C h_min / c_d (Eq. 13).
    pub courant: f64,
    /// Local damping alpha.
    pub damping: f64,
    /// Viscous damping at twice the lowest frequency, estimated every time
    /// step from a Rayleigh quotient, in place of the local damping.
    pub adaptive_damping: bool,
    pub force_tolerance: f64,
    pub energy_tolerance: f64,
    /// Time steps allowed per load step before it counts as not converged.
    pub max_steps_per_load_step: usize,
    /// Rayon threads; 0 for all cores.
    pub threads: usize,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            mode: Mode::Large,
            evs: true,
            courant: 0.9,
            damping: 0.75,
            adaptive_damping: false,
            force_tolerance: 0.01,
            energy_tolerance: 0.01,
            max_steps_per_load_step: 20_000,
            threads: 0,
        }
    }
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stop {
    /// Stop when the monitored settlement exceeds this, m.
    pub max_settlement: Option<f64>,
    /// Stop this many load steps after the tangent ultimate load is found:
    /// the headline answer is then known, and the run past collapse (most of
    /// its time steps) is skipped.
    pub steps_after_collapse: Option<usize>,
}

/// The particle nearest this point is the monitored one.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Monitor {
    pub point: [f64; 2],
}

impl Default for Monitor {
    fn default() -> Self {
        Monitor { point: [0.0, 5.0] }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputOptions {
    /// A frame every this many load steps (and the last); 0 for the last only.
    pub every: usize,
    pub particles: bool,
    pub grid: bool,
    /// Particle fields to write; empty for all of them.
    pub fields: Vec<String>,
}

impl Default for OutputOptions {
    fn default() -> Self {
        OutputOptions {
            every: 10,
            particles: true,
            grid: true,
            fields: Vec::new(),
        }
    }
}

/// The particle fields a frame can hold.
pub const PARTICLE_FIELDS: &[&str] = &[
    "displacement",
    "velocity",
    "stress",
    "strain",
    "eps_p",
    "mean_stress",
    "deviatoric_stress",
    "volume",
    "mass",
    "cell",
    "material",
];

impl Case {
    /// Parse a case from text; `file` names it in messages and resolves a
    /// relative mesh path. `overrides` are `key.path=value` pairs.
    pub fn parse(file: &Path, text: &str, overrides: &[String]) -> Result<Case, InputError> {
        let mut value: toml::Table =
            toml::from_str(text).map_err(|e| toml_error(file, text, &e))?;
        for o in overrides {
            apply_override(&mut value, o)
                .map_err(|w| InputError::at(file, format!("--set {o}"), w))?;
        }
        let case: Case = if overrides.is_empty() {
            toml::from_str(text).map_err(|e| toml_error(file, text, &e))?
        } else {
            let merged =
                toml::to_string(&value).map_err(|e| InputError::new(file, e.to_string()))?;
            toml::from_str(&merged).map_err(|e| {
                let mut err = toml_error(file, &merged, &e);
                err.place = Some(format!("after --set {}", overrides.join(" ")));
                err
            })?
        };
        case.validate(file, text)?;
        Ok(case)
    }

    /// Read a case file.
    pub fn read(file: &Path, overrides: &[String]) -> Result<Case, InputError> {
        let text = std::fs::read_to_string(file)
            .map_err(|e| InputError::new(file, format!("cannot read: {e}")))?;
        let mut case = Case::parse(file, &text, overrides)?;
        // A mesh file from the case is relative to it; one from --set, to
        // where the user is.
        let from_set = overrides
            .iter()
            .any(|o| o.trim_start().starts_with("mesh.file"));
        if let Some(f) = &case.mesh.file
            && f.is_relative()
            && !from_set
        {
            let dir = file.parent().unwrap_or(Path::new("."));
            case.mesh.file = Some(dir.join(f));
        }
        Ok(case)
    }

    /// The compiled-in default case.
    pub fn default_case(overrides: &[String]) -> Result<Case, InputError> {
        Case::parse(Path::new("<default case>"), DEFAULT_CASE, overrides)
    }

    fn validate(&self, file: &Path, text: &str) -> Result<(), InputError> {
        let bad = |section: &str, index: usize, key: &str, what: String| {
            let place = match line_of(text, section, index, key) {
                Some(l) => format!("line {l}: {section}.{key}"),
                None => format!("{section}.{key}"),
            };
            Err(InputError::at(file, place, what))
        };
        match (&self.mesh.file, &self.mesh.block) {
            (Some(_), Some(_)) => {
                return bad(
                    "mesh",
                    0,
                    "file",
                    "give either mesh.file or mesh.block, not both".into(),
                );
            }
            (None, None) => return bad("mesh", 0, "file", "give mesh.file or mesh.block".into()),
            _ => {}
        }
        if self.materials.is_empty() {
            return bad(
                "materials",
                0,
                "group",
                "no materials: add a [[materials]] table".into(),
            );
        }
        for (i, m) in self.materials.iter().enumerate() {
            if !(m.e > 0.0 && m.e.is_finite()) {
                return bad("materials", i, "E", format!("E = {} must be positive", m.e));
            }
            if !(m.nu > -1.0 && m.nu < 0.5) {
                return bad(
                    "materials",
                    i,
                    "nu",
                    format!("nu = {} must be in (-1, 0.5)", m.nu),
                );
            }
            if !(m.density > 0.0 && m.density.is_finite()) {
                return bad(
                    "materials",
                    i,
                    "density",
                    format!("density = {} must be positive", m.density),
                );
            }
            match (m.model, m.cohesion) {
                (ModelKind::Tresca, None) => {
                    return bad(
                        "materials",
                        i,
                        "model",
                        "a tresca material needs cohesion".into(),
                    );
                }
                (ModelKind::Tresca, Some(c)) if !(c > 0.0 && c.is_finite()) => {
                    return bad(
                        "materials",
                        i,
                        "cohesion",
                        format!("cohesion = {c} must be positive"),
                    );
                }
                (ModelKind::Elastic, Some(_)) => {
                    return bad(
                        "materials",
                        i,
                        "cohesion",
                        "an elastic material takes no cohesion".into(),
                    );
                }
                _ => {}
            }
        }
        let s = &self.solver;
        if !(s.courant > 0.0 && s.courant <= 1.0) {
            return bad(
                "solver",
                0,
                "courant",
                format!(
                    "courant = {} must be in (0, 1]: above 1 the explicit scheme is unstable",
                    s.courant
                ),
            );
        }
        if !(0.0..1.0).contains(&s.damping) {
            return bad(
                "solver",
                0,
                "damping",
                format!("damping = {} must be in [0, 1)", s.damping),
            );
        }
        for (key, v) in [
            ("force_tolerance", s.force_tolerance),
            ("energy_tolerance", s.energy_tolerance),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return bad("solver", 0, key, format!("{key} = {v} must be in (0, 1)"));
            }
        }
        if s.max_steps_per_load_step == 0 {
            return bad(
                "solver",
                0,
                "max_steps_per_load_step",
                "must be at least 1".into(),
            );
        }
        if let Some(l) = &self.load {
            if !(l.increment > 0.0 && l.increment.is_finite()) {
                return bad(
                    "load",
                    0,
                    "increment",
                    format!("increment = {} must be positive", l.increment),
                );
            }
            if !(l.max >= l.increment && l.max.is_finite()) {
                return bad(
                    "load",
                    0,
                    "max",
                    format!("max = {} must be at least the increment", l.max),
                );
            }
            if l.max / l.increment > 1e6 {
                return bad("load", 0, "max", "more than a million load steps".into());
            }
        }
        if self.gravity.enabled && !(self.gravity.g > 0.0 && self.gravity.g.is_finite()) {
            return bad(
                "gravity",
                0,
                "g",
                format!("g = {} must be positive", self.gravity.g),
            );
        }
        if let Some(m) = self.stop.max_settlement
            && !(m > 0.0)
        {
            return bad(
                "stop",
                0,
                "max_settlement",
                format!("max_settlement = {m} must be positive"),
            );
        }
        for f in &self.output.fields {
            if !PARTICLE_FIELDS.contains(&f.as_str()) {
                return bad(
                    "output",
                    0,
                    "fields",
                    format!(
                        "unknown field {f:?}; fields are {}",
                        PARTICLE_FIELDS.join(", ")
                    ),
                );
            }
        }
        if self.particles.per_cell == 0 {
            return bad("particles", 0, "per_cell", "must be at least 1".into());
        }
        Ok(())
    }

    /// The case as run, defaults filled in, as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_default()
    }
}

fn toml_error(file: &Path, text: &str, e: &toml::de::Error) -> InputError {
    let place = e.span().map(|s| {
        let start = s.start.min(text.len());
        let line = text[..start].matches('\n').count() + 1;
        // Name the key too: the `key =` on that line, in its [section].
        let src = text.lines().nth(line - 1).unwrap_or("");
        let section = text[..start]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
        match (src.split_once('='), section) {
            (Some((k, _)), Some(sec)) if !src.trim_start().starts_with('[') => {
                format!("line {line}: {sec}.{}", k.trim())
            }
            (Some((k, _)), None) => format!("line {line}: {}", k.trim()),
            _ => format!("line {line}"),
        }
    });
    InputError {
        file: file.to_path_buf(),
        place,
        what: e.message().trim().to_string(),
    }
}

/// Line of `key` in the `index`-th `[section]` or `[[section]]` table.
fn line_of(text: &str, section: &str, index: usize, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut count: i64 = -1;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            let name = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            if name == section {
                count += 1;
            }
            current = name;
            continue;
        }
        if current == section
            && count == index as i64
            && let Some((k, _)) = t.split_once('=')
            && k.trim() == key
        {
            return Some(i + 1);
        }
    }
    None
}

/// Set `a.b.c = value` in a table; the value is TOML (`true`, `4`, `"x"`), or
/// a bare string. A number indexes an array: `materials.0.E`.
fn apply_override(table: &mut toml::Table, o: &str) -> Result<(), String> {
    let (path, raw) = o.split_once('=').ok_or("expected key.path=value")?;
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t.remove("v").expect("parsed v"),
        Err(_) => toml::Value::String(raw.trim().to_string()),
    };
    let keys: Vec<&str> = path.trim().split('.').map(str::trim).collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(format!("{:?} is not a key path", path.trim()));
    }
    set_path(table, &keys, value, "")
}

/// Set `keys = value` below the table `t`, which messages call `at`.
fn set_path(
    t: &mut toml::Table,
    keys: &[&str],
    value: toml::Value,
    at: &str,
) -> Result<(), String> {
    let (k, rest) = keys.split_first().expect("a key path is not empty");
    if rest.is_empty() {
        // A mesh is a file or a block: choosing one drops the other.
        if at == "mesh" {
            match *k {
                "file" => t.remove("block"),
                "block" => t.remove("file"),
                _ => None,
            };
        }
        t.insert(k.to_string(), value);
        return Ok(());
    }
    let here = if at.is_empty() {
        k.to_string()
    } else {
        format!("{at}.{k}")
    };
    match t
        .entry(k.to_string())
        .or_insert_with(|| toml::Value::Table(Default::default()))
    {
        toml::Value::Table(inner) => set_path(inner, rest, value, &here),
        toml::Value::Array(items) => {
            let (i, rest) = rest.split_first().expect("rest is not empty");
            let n = items.len();
            let tail: String = rest.iter().map(|r| format!(".{r}")).collect();
            let index: usize = i
                .parse()
                .map_err(|_| format!("{here} is an array: give an index, as {here}.0.{i}{tail}"))?;
            let item = items.get_mut(index).ok_or(format!(
                "{here} has {n} {}: there is no index {index}",
                if n == 1 { "entry" } else { "entries" }
            ))?;
            let here = format!("{here}.{index}");
            match item {
                _ if rest.is_empty() => {
                    *item = value;
                    Ok(())
                }
                toml::Value::Table(inner) => set_path(inner, rest, value, &here),
                _ => Err(format!("{here} is a value, not a table")),
            }
        }
        _ => Err(format!("{here} is a value, not a table")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Case, InputError> {
        Case::parse(Path::new("c.toml"), text, &[])
    }

    #[test]
    fn the_default_case_parses_and_takes_overrides() {
        let c = Case::default_case(&[]).unwrap();
        assert_eq!(c.particles.per_cell, 4);
        assert!(c.solver.evs);
        let c = Case::default_case(&["solver.evs=false".into(), "particles.per_cell=1".into()])
            .unwrap();
        assert!(!c.solver.evs);
        assert_eq!(c.particles.per_cell, 1);
        // the case as run parses back to the same thing
        let again = parse(&c.to_toml()).unwrap();
        assert_eq!(again.to_toml(), c.to_toml());
    }

    #[test]
    fn bad_cases_name_the_line_and_the_key() {
        let base = DEFAULT_CASE;
        let e = parse(&base.replace("nu = 0.495", "nu = 0.5"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.toml: line") && e.contains("materials.nu") && e.contains("0.5"),
            "{e}"
        );
        let e = parse(&base.replace("E = 200e6", "E = -1.0"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("materials.E"), "{e}");
        let e = parse(&base.replace("courant = 0.9", "courant = 1.5"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("solver.courant") && e.contains("unstable"),
            "{e}"
        );
        let e = parse(&base.replace("[solver]", "[solver]\nbogus = 3"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field `bogus`") && e.contains("line"),
            "{e}"
        );
        let e = parse(&base.replace("evs = true", "evs = \"yes\""))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line") && e.contains("bool"), "{e}");
        let e = Case::default_case(&["solver.courant=2".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("courant"), "{e}");
        assert!(!e.contains('\n'));
    }
}
