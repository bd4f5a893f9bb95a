//! Our own MSH 4.1 reader, ASCII and binary.
//!
//! Every node tag is read from the file and kept with its node: a 4.1 file
//! need not list its nodes in tag order, even when the tags are exactly
//! 1..N (Gmsh after `renumberNodes`, a 2.2 file re-saved as 4.1, meshio's
//! writer). Physical groups come from `$Entities`; parametric coordinates
//! (`Mesh.SaveParametric = 1`) are read and dropped.

use super::cursor::{Cursor, Fault};
use super::gmsh::{GmshData, element_info, find_line};
use std::collections::HashMap;

/// Physical tags of each geometric entity, keyed by (dimension, entity tag).
type Physicals = HashMap<(i32, i32), Vec<i32>>;

pub(super) fn parse(bytes: &[u8], binary: bool) -> Result<GmshData, Fault> {
    if find_line(bytes, b"$PartitionedEntities", 0).is_some() {
        return Err(Fault::new(
            "$PartitionedEntities",
            "partitioned meshes are not supported: save the mesh unpartitioned (Mesh.PartitionSplitMeshFiles = 0, no partitioning)",
        ));
    }
    let mut fmt = Cursor::section(bytes, "MeshFormat", 0, false)?;
    if binary {
        fmt.next_line();
        let one = fmt.i32("the endianness check")?;
        if one != 1 {
            return Err(fmt.fault("big-endian binary files are not supported"));
        }
    }
    let (physicals, at) = match find_line(bytes, b"$Entities", fmt.pos) {
        Some(_) => entities(Cursor::section(bytes, "Entities", fmt.pos, binary)?)?,
        None => (Physicals::new(), fmt.pos),
    };
    let mut d = GmshData::default();
    let at = nodes(&mut d, Cursor::section(bytes, "Nodes", at, binary)?)?;
    elements(
        &mut d,
        &physicals,
        Cursor::section(bytes, "Elements", at, binary)?,
    )?;
    Ok(d)
}

/// The section's end tag, after its last number; returns where it ends.
fn end(c: &mut Cursor, tag: &str, counted: &str) -> Result<usize, Fault> {
    c.expect(tag, counted)?;
    Ok(c.pos)
}

/// `$Entities`: the physical tags of each entity. Returns them and where
/// the section ends.
fn entities(mut c: Cursor) -> Result<(Physicals, usize), Fault> {
    let counts = [
        c.count("the number of points", 4)?,
        c.count("the number of curves", 4)?,
        c.count("the number of surfaces", 4)?,
        c.count("the number of volumes", 4)?,
    ];
    let mut out = Physicals::new();
    for (dim, &n) in counts.iter().enumerate() {
        for _ in 0..n {
            let tag = c.int("an entity tag")?;
            // a point has its coordinates, the others their bounding box
            for _ in 0..if dim == 0 { 3 } else { 6 } {
                c.double("an entity's coordinates")?;
            }
            let np = c.count("the number of physical tags", 4)?;
            let mut phys = Vec::with_capacity(np);
            for _ in 0..np {
                phys.push(c.int("a physical tag")?);
            }
            if dim > 0 {
                let nb = c.count("the number of bounding entities", 4)?;
                for _ in 0..nb {
                    c.int("a bounding entity tag")?;
                }
            }
            if !phys.is_empty() {
                out.insert((dim as i32, tag), phys);
            }
        }
    }
    Ok((out, end(&mut c, "$EndEntities", "the entities")?))
}

/// `$Nodes`: blocks of tags, then their coordinates. Returns where the
/// section ends.
fn nodes(d: &mut GmshData, mut c: Cursor) -> Result<usize, Fault> {
    let blocks = c.count("the number of node blocks", 4)?;
    let total = c.size("the number of nodes")?;
    let _min = c.size("the smallest node tag")?;
    let _max = c.size("the largest node tag")?;
    let reserve = (total as usize).min(c.b.len() / 8);
    d.node_tags.reserve(reserve);
    d.coords.reserve(reserve);
    for b in 0..blocks {
        let what = format!("node block {} of {blocks}", b + 1);
        let dim = c.int(&what)?;
        let _entity = c.int(&what)?;
        let parametric = c.int(&what)?;
        let n = c.count("the number of nodes in a block", 8)?;
        let extra = match (parametric, dim) {
            (0, _) => 0,
            (1, 0..=3) => dim as usize,
            _ => {
                return Err(c.fault(format!(
                    "{what}: bad parametric flag {parametric} for an entity of dimension {dim}"
                )));
            }
        };
        let first = d.node_tags.len();
        for _ in 0..n {
            let tag = c.size("a node tag")?;
            if tag == 0 {
                return Err(c.fault("node tag 0: Gmsh tags start at 1"));
            }
            d.node_tags.push(tag);
        }
        for k in 0..n {
            let xyz = [c.double("x")?, c.double("y")?, c.double("z")?];
            for _ in 0..extra {
                c.double("a parametric coordinate")?;
            }
            if xyz.iter().any(|v| !v.is_finite()) {
                return Err(c.fault(format!(
                    "node {} has a non-finite coordinate",
                    d.node_tags[first + k]
                )));
            }
            d.coords.push(xyz);
        }
    }
    if d.node_tags.len() as u64 != total {
        return Err(Fault::new(
            "$Nodes",
            format!(
                "header says {total} nodes, the blocks hold {}",
                d.node_tags.len()
            ),
        ));
    }
    end(&mut c, "$EndNodes", &format!("{blocks} node blocks"))
}

fn elements(d: &mut GmshData, physicals: &Physicals, mut c: Cursor) -> Result<(), Fault> {
    let blocks = c.count("the number of element blocks", 4)?;
    let total = c.size("the number of elements")?;
    let _min = c.size("the smallest element tag")?;
    let _max = c.size("the largest element tag")?;
    let mut nodes = Vec::with_capacity(32);
    let mut read = 0u64;
    for b in 0..blocks {
        let what = format!("element block {} of {blocks}", b + 1);
        let dim = c.int(&what)?;
        let entity = c.int(&what)?;
        let etype = c.int(&what)?;
        let n = c.count("the number of elements in a block", 8)?;
        let (nn, edim, _) = element_info(etype)
            .ok_or_else(|| c.fault(format!("{what}: unknown Gmsh element type {etype}")))?;
        if edim != dim {
            return Err(c.fault(format!(
                "{what}: element type {etype} is {edim}D in a {dim}D entity"
            )));
        }
        let phys = physicals
            .get(&(dim, entity))
            .map(Vec::as_slice)
            .unwrap_or(&[]);
        for _ in 0..n {
            let tag = c.size("an element tag")?;
            nodes.clear();
            for _ in 0..nn {
                nodes.push(c.size("a node tag")?);
            }
            let e = d.push_element(etype, tag, &nodes);
            for &p in phys {
                d.groups.entry((dim, p.abs())).or_default().push(e);
            }
        }
        read += n as u64;
    }
    if read != total {
        return Err(Fault::new(
            "$Elements",
            format!("header says {total} elements, the blocks hold {read}"),
        ));
    }
    end(&mut c, "$EndElements", &format!("{blocks} element blocks")).map(|_| ())
}
