//! Our own MSH 2.2 reader, ASCII and binary (mshio reads only 4.1).
//!
//! In 2.2 an element in several physical groups is written once per group,
//! under a new tag each time; copies (same type, same nodes) are merged into
//! one element, which keeps the first tag.

use super::gmsh::{GmshData, element_info, find_line};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

type Fault = (String, String);

struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    section: &'static str,
}

impl<'a> Cursor<'a> {
    fn line_no(&self) -> usize {
        self.b[..self.pos.min(self.b.len())]
            .iter()
            .filter(|&&c| c == b'\n')
            .count()
            + 1
    }
    fn fault(&self, what: impl Into<String>) -> Fault {
        (
            format!("{} (line {})", self.section, self.line_no()),
            what.into(),
        )
    }
    fn token(&mut self) -> Option<&'a str> {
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
    fn parse<T: std::str::FromStr>(&mut self, what: &str) -> Result<T, Fault> {
        match self.token() {
            Some(t) => t
                .parse()
                .map_err(|_| self.fault(format!("expected {what}, found {t:?}"))),
            None => Err(self.fault(format!("unexpected end of file: expected {what}"))),
        }
    }
    /// Skip to just past the end of the current line (before binary data).
    fn next_line(&mut self) {
        while self.pos < self.b.len() && self.b[self.pos] != b'\n' {
            self.pos += 1;
        }
        self.pos = (self.pos + 1).min(self.b.len());
    }
    fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8], Fault> {
        if self.pos + n > self.b.len() {
            return Err(self.fault(format!("file truncated in {what}")));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn i32(&mut self, what: &str) -> Result<i32, Fault> {
        Ok(i32::from_le_bytes(
            self.bytes(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    fn f64(&mut self, what: &str) -> Result<f64, Fault> {
        Ok(f64::from_le_bytes(
            self.bytes(8, what)?.try_into().expect("8 bytes"),
        ))
    }
    fn expect(&mut self, tag: &str, counted: &str) -> Result<(), Fault> {
        match self.token() {
            Some(t) if t == tag => Ok(()),
            Some(t) => Err(self.fault(format!("expected {tag} after {counted}, found {t:?}: the header count is larger or smaller than the data"))),
            None => Err(self.fault(format!("file truncated: no {tag}"))),
        }
    }
}

fn section<'a>(bytes: &'a [u8], name: &'static str, from: usize) -> Result<Cursor<'a>, Fault> {
    let at = find_line(bytes, format!("${name}").as_bytes(), from)
        .ok_or((format!("${name}"), format!("no ${name} section")))?;
    let mut c = Cursor {
        b: bytes,
        pos: at,
        section: name,
    };
    c.next_line();
    Ok(c)
}

pub(super) fn parse(bytes: &[u8], binary: bool) -> Result<GmshData, Fault> {
    let mut fmt = section(bytes, "MeshFormat", 0)?;
    fmt.section = "$MeshFormat";
    let _version = fmt.token();
    let _file_type = fmt.token();
    let size: usize = fmt.parse("data size")?;
    if binary {
        if size != 8 {
            return Err(fmt.fault(format!(
                "binary data size {size} is not supported (only 8-byte doubles)"
            )));
        }
        fmt.next_line();
        let one = fmt.i32("the endianness check")?;
        if one != 1 {
            return Err(fmt.fault("big-endian binary files are not supported"));
        }
    }
    let mut d = GmshData::default();
    let mut c = section(bytes, "Nodes", fmt.pos)?;
    c.section = "$Nodes";
    let n: usize = c.parse("the number of nodes")?;
    d.node_tags.reserve(n.min(bytes.len()));
    d.coords.reserve(n.min(bytes.len()));
    if binary {
        c.next_line();
        for i in 0..n {
            let what = format!("node {} of {n}", i + 1);
            let tag = c.i32(&what)?;
            let xyz = [c.f64(&what)?, c.f64(&what)?, c.f64(&what)?];
            push_node(&mut c, &mut d, tag as i64, xyz)?;
        }
    } else {
        for _ in 0..n {
            let tag: i64 = c.parse("a node tag")?;
            let xyz = [c.parse("x")?, c.parse("y")?, c.parse("z")?];
            push_node(&mut c, &mut d, tag, xyz)?;
        }
    }
    c.expect("$EndNodes", &format!("{n} nodes"))?;

    let mut c = section(bytes, "Elements", c.pos)?;
    c.section = "$Elements";
    let n: usize = c.parse("the number of elements")?;
    let mut seen: HashMap<(i32, [u64; 4]), u32, BuildHasherDefault<FastHash>> =
        HashMap::with_capacity_and_hasher(n.min(bytes.len()), Default::default());
    let mut nodes = Vec::with_capacity(32);
    let mut tags = Vec::with_capacity(8);
    let mut add = |d: &mut GmshData,
                   c: &Cursor,
                   etype: i32,
                   tag: i64,
                   tags: &[i64],
                   nodes: &[u64]|
     -> Result<(), Fault> {
        if tag <= 0 {
            return Err(c.fault(format!("bad element tag {tag}")));
        }
        if tags.len() >= 3 && tags[2] > 0 {
            return Err(c.fault(format!(
                "element {tag} belongs to mesh partitions: partitioned meshes are not supported, save the mesh unpartitioned"
            )));
        }
        let (_, dim, _) = element_info(etype)
            .ok_or_else(|| c.fault(format!("element {tag}: unknown Gmsh element type {etype}")))?;
        let e = if nodes.len() <= 4 {
            let mut key = [0u64; 4];
            key[..nodes.len()].copy_from_slice(nodes);
            *seen
                .entry((etype, key))
                .or_insert_with(|| d.push_element(etype, tag as u64, nodes))
        } else {
            d.push_element(etype, tag as u64, nodes)
        };
        if let Some(&phys) = tags.first().filter(|&&p| p != 0) {
            let g = d.groups.entry((dim, phys as i32)).or_default();
            if g.last() != Some(&e) {
                g.push(e);
            }
        }
        Ok(())
    };
    if binary {
        c.next_line();
        let mut read = 0usize;
        while read < n {
            let etype = c.i32("an element block header")?;
            let count = c.i32("an element block header")?;
            let ntags = c.i32("an element block header")?;
            let (nn, _, _) = element_info(etype)
                .ok_or_else(|| c.fault(format!("unknown Gmsh element type {etype}")))?;
            if count <= 0 || ntags < 0 || read + count as usize > n {
                return Err(c.fault(format!(
                    "bad element block header ({etype} {count} {ntags})"
                )));
            }
            for _ in 0..count {
                let what = format!("element {} of {n}", read + 1);
                let tag = c.i32(&what)? as i64;
                tags.clear();
                for _ in 0..ntags {
                    tags.push(c.i32(&what)? as i64);
                }
                nodes.clear();
                for _ in 0..nn {
                    nodes.push(c.i32(&what)? as u64);
                }
                add(&mut d, &c, etype, tag, &tags, &nodes)?;
                read += 1;
            }
        }
    } else {
        for _ in 0..n {
            let tag: i64 = c.parse("an element tag")?;
            let etype: i32 = c.parse("an element type")?;
            let ntags: usize = c.parse("the number of element tags")?;
            if ntags > 64 {
                return Err(c.fault(format!("element {tag}: {ntags} tags")));
            }
            tags.clear();
            for _ in 0..ntags {
                tags.push(c.parse("an element tag")?);
            }
            let (nn, _, _) = element_info(etype).ok_or_else(|| {
                c.fault(format!("element {tag}: unknown Gmsh element type {etype}"))
            })?;
            nodes.clear();
            for _ in 0..nn {
                nodes.push(c.parse("a node tag")?);
            }
            add(&mut d, &c, etype, tag, &tags, &nodes)?;
        }
    }
    c.expect("$EndElements", &format!("{n} elements"))?;
    Ok(d)
}

fn push_node(c: &mut Cursor, d: &mut GmshData, tag: i64, xyz: [f64; 3]) -> Result<(), Fault> {
    if tag <= 0 {
        return Err(c.fault(format!("bad node tag {tag}")));
    }
    if xyz.iter().any(|v| !v.is_finite()) {
        return Err(c.fault(format!("node {tag} has a non-finite coordinate")));
    }
    d.node_tags.push(tag as u64);
    d.coords.push(xyz);
    Ok(())
}

/// A multiply-rotate hash for the element keys: several times faster than
/// SipHash, and these keys come from a file, not from an attacker.
#[derive(Default)]
struct FastHash(u64);

impl Hasher for FastHash {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    fn write_u32(&mut self, x: u32) {
        self.write_u64(x as u64);
    }
    fn write_i32(&mut self, x: i32) {
        self.write_u64(x as u32 as u64);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}
