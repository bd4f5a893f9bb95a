//! A read position in a `.msh` file, shared by the 4.1 and 2.2 readers:
//! ASCII tokens, little-endian binary numbers, and faults that name the
//! section and the line.

/// Where in the file, and what is wrong there.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{place}: {what}")]
pub(super) struct Fault {
    pub place: String,
    pub what: String,
}

impl Fault {
    pub fn new(place: impl Into<String>, what: impl Into<String>) -> Self {
        Fault {
            place: place.into(),
            what: what.into(),
        }
    }
}

pub(super) struct Cursor<'a> {
    pub b: &'a [u8],
    pub pos: usize,
    pub section: &'static str,
    /// Numbers are binary (little-endian) rather than ASCII tokens.
    pub binary: bool,
}

impl<'a> Cursor<'a> {
    /// A cursor just past the line that starts `$name`, searching from `from`.
    pub fn section(
        bytes: &'a [u8],
        name: &'static str,
        from: usize,
        binary: bool,
    ) -> Result<Self, Fault> {
        let at = super::gmsh::find_line(bytes, format!("${name}").as_bytes(), from)
            .ok_or_else(|| Fault::new(format!("${name}"), format!("no ${name} section")))?;
        let mut c = Cursor {
            b: bytes,
            pos: at,
            section: name,
            binary,
        };
        c.next_line();
        Ok(c)
    }

    fn line_no(&self) -> usize {
        self.b[..self.pos.min(self.b.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count()
            + 1
    }

    pub fn fault(&self, what: impl Into<String>) -> Fault {
        Fault::new(format!("${} (line {})", self.section, self.line_no()), what)
    }

    pub fn token(&mut self) -> Option<&'a str> {
        while self.pos < self.b.len() && self.b[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.b.len() && !self.b[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        (self.pos > start)
            .then(|| std::str::from_utf8(&self.b[start..self.pos]).unwrap_or("\u{fffd}"))
    }

    pub fn parse<T: std::str::FromStr>(&mut self, what: &str) -> Result<T, Fault> {
        match self.token() {
            Some(t) => t
                .parse()
                .map_err(|_| self.fault(format!("expected {what}, found {t:?}"))),
            None => Err(self.fault(format!("unexpected end of file: expected {what}"))),
        }
    }

    /// Skip to just past the end of the current line (before binary data).
    pub fn next_line(&mut self) {
        while self.pos < self.b.len() && self.b[self.pos] != b'\n' {
            self.pos += 1;
        }
        self.pos = (self.pos + 1).min(self.b.len());
    }

    pub fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8], Fault> {
        if n > self.b.len() - self.pos.min(self.b.len()) {
            return Err(self.fault(format!("file truncated in {what}")));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    pub fn i32(&mut self, what: &str) -> Result<i32, Fault> {
        Ok(i32::from_le_bytes(
            self.bytes(4, what)?.try_into().expect("4 bytes"),
        ))
    }

    pub fn u64(&mut self, what: &str) -> Result<u64, Fault> {
        Ok(u64::from_le_bytes(
            self.bytes(8, what)?.try_into().expect("8 bytes"),
        ))
    }

    pub fn f64(&mut self, what: &str) -> Result<f64, Fault> {
        Ok(f64::from_le_bytes(
            self.bytes(8, what)?.try_into().expect("8 bytes"),
        ))
    }

    /// A Gmsh `int`: 4 bytes in binary files.
    pub fn int(&mut self, what: &str) -> Result<i32, Fault> {
        if self.binary {
            self.i32(what)
        } else {
            self.parse(what)
        }
    }

    /// A Gmsh `size_t`: 8 bytes in binary files (the data size, checked).
    pub fn size(&mut self, what: &str) -> Result<u64, Fault> {
        if self.binary {
            self.u64(what)
        } else {
            self.parse(what)
        }
    }

    /// A Gmsh `double`.
    pub fn double(&mut self, what: &str) -> Result<f64, Fault> {
        if self.binary {
            self.f64(what)
        } else {
            self.parse(what)
        }
    }

    /// A count from a header, bounded by what the rest of the file could
    /// hold at `min_bytes` each, so that a corrupt count cannot reserve
    /// gigabytes.
    pub fn count(&mut self, what: &str, min_bytes: usize) -> Result<usize, Fault> {
        let n = self.size(what)?;
        let left = (self.b.len() - self.pos.min(self.b.len())) / min_bytes.max(1);
        if n > left as u64 {
            return Err(self.fault(format!(
                "{what} is {n}, more than the rest of the file can hold: the file is truncated or corrupt"
            )));
        }
        Ok(n as usize)
    }

    /// The section's end tag must come next: anything else means a header
    /// count that does not match the data.
    pub fn expect(&mut self, tag: &str, counted: &str) -> Result<(), Fault> {
        match self.token() {
            Some(t) if t == tag => Ok(()),
            Some(t) => Err(self.fault(format!("expected {tag} after {counted}, found {t:?}: the header count is larger or smaller than the data"))),
            None => Err(self.fault(format!("file truncated: no {tag}"))),
        }
    }
}
