//! `--set key.path=value`: overrides of any key of a case, array entries
//! included (`materials.0.cohesion`).

use crate::error::InputError;
use std::path::Path;

/// The case text with every override applied, as TOML.
pub fn apply(file: &Path, text: &str, overrides: &[String]) -> Result<String, InputError> {
    let mut value: toml::Table =
        toml::from_str(text).map_err(|e| super::validate::toml_error(file, text, &e, None))?;
    for o in overrides {
        apply_override(&mut value, o).map_err(|w| InputError::at(file, format!("--set {o}"), w))?;
    }
    toml::to_string(&value)
        .map_err(|e| InputError::new(file, format!("cannot write the case back: {e}")))
}

/// `materials.0.nu` as validation names it: `materials[0].nu`.
pub fn dotted(key: &str) -> String {
    let mut s = String::new();
    for k in key.split('.').map(str::trim) {
        if k.chars().all(|c| c.is_ascii_digit()) && !k.is_empty() {
            s.push_str(&format!("[{k}]"));
        } else {
            if !s.is_empty() {
                s.push('.');
            }
            s.push_str(k);
        }
    }
    s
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
