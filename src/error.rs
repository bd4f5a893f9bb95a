//! The one error type users see for bad input: the file, the place in it,
//! and what is wrong.

use std::path::{Path, PathBuf};

/// Bad input: printed on one line as `file: place: what`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {}{}", file.display(), place.as_ref().map_or(String::new(), |p| format!("{p}: ")), what.replace('\n', " "))]
pub struct InputError {
    pub file: PathBuf,
    /// Where in the file (a line, a section, a key, a Gmsh tag), if known.
    pub place: Option<String>,
    pub what: String,
}

impl InputError {
    pub fn new(file: impl AsRef<Path>, what: impl Into<String>) -> Self {
        Self {
            file: file.as_ref().to_path_buf(),
            place: None,
            what: what.into(),
        }
    }

    pub fn at(file: impl AsRef<Path>, place: impl Into<String>, what: impl Into<String>) -> Self {
        Self {
            file: file.as_ref().to_path_buf(),
            place: Some(place.into()),
            what: what.into(),
        }
    }
}
