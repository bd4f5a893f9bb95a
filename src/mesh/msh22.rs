//! Our own MSH 2.2 reader, ASCII and binary.
//!
//! In 2.2 an element in several physical groups is written once per group,
//! under a new tag each time; [`super::gmsh`] merges the copies of a cell.

use super::cursor::{Cursor, Fault};
use super::gmsh::{GmshData, element_info};

pub(super) fn parse(bytes: &[u8], binary: bool) -> Result<GmshData, Fault> {
    let mut fmt = Cursor::section(bytes, "MeshFormat", 0, false)?;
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
    let mut c = Cursor::section(bytes, "Nodes", fmt.pos, false)?;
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

    let mut c = Cursor::section(bytes, "Elements", c.pos, false)?;
    let n: usize = c.parse("the number of elements")?;
    let mut nodes = Vec::with_capacity(32);
    let mut tags = Vec::with_capacity(8);
    let add = |d: &mut GmshData,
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
        let e = d.push_element(etype, tag as u64, nodes);
        if let Some(&phys) = tags.first().filter(|&&p| p != 0) {
            d.groups.entry((dim, phys as i32)).or_default().push(e);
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
