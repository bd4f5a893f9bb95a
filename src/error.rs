//! The one error type users see: the file, the place in it, and what is wrong.

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input: printed on one line as `file: place: what`.
#[derive(Debug, Clone, PartialEq)]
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

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.file.display())?;
        if let Some(p) = &self.place {
            write!(f, "{p}: ")?;
        }
        // Keep it to one line whatever the source message held.
        write!(f, "{}", self.what.replace('\n', " "))
    }
}

impl std::error::Error for InputError {}
