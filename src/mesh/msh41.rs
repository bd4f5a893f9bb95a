//! MSH 4.1 through mshio, plus the checks mshio leaves out: header counts
//! larger than the data, partitioned meshes, and errors as one line.

use super::gmsh::{GmshData, find_line};
use mshio::MshParserError;

type Fault = (String, String);

pub(super) fn parse(bytes: &[u8], _binary: bool) -> Result<GmshData, Fault> {
    if find_line(bytes, b"$PartitionedEntities", 0).is_some() {
        return Err((
            "$PartitionedEntities".into(),
            "partitioned meshes are not supported: save the mesh unpartitioned (Mesh.PartitionSplitMeshFiles = 0, no partitioning)".into(),
        ));
    }
    // mshio can panic on some malformed input; a panic must never reach the user.
    let parsed =
        std::panic::catch_unwind(|| mshio::parse_msh_bytes(bytes).map_err(|e| describe(bytes, &e)));
    let msh = match parsed {
        Ok(r) => r?,
        Err(_) => {
            return Err((
                "MSH 4.1".into(),
                "malformed file (the 4.1 parser gave up)".into(),
            ));
        }
    };
    let mut d = GmshData::default();
    let nodes = msh
        .data
        .nodes
        .ok_or(("$Nodes".to_string(), "no $Nodes section".to_string()))?;
    let mut next_tag = nodes.min_node_tag;
    for block in &nodes.node_blocks {
        let mut tags: Vec<u64> = Vec::new();
        if let Some(map) = &block.node_tags {
            tags = vec![0; block.nodes.len()];
            for (&t, &i) in map {
                tags[i] = t;
            }
        } else {
            // mshio keeps no tags when they are contiguous: Gmsh writes them in order.
            for _ in 0..block.nodes.len() {
                tags.push(next_tag);
                next_tag += 1;
            }
        }
        for (n, t) in block.nodes.iter().zip(tags) {
            d.node_tags.push(t);
            d.coords.push([n.x, n.y, n.z]);
        }
    }
    if (d.node_tags.len() as u64) < nodes.num_nodes {
        return Err((
            "$Nodes".into(),
            format!(
                "header says {} nodes, the blocks hold {}",
                nodes.num_nodes,
                d.node_tags.len()
            ),
        ));
    }
    let elements = msh
        .data
        .elements
        .ok_or(("$Elements".to_string(), "no $Elements section".to_string()))?;
    let physicals = |dim: i32, tag: i32| -> Vec<i32> {
        let Some(ent) = &msh.data.entities else {
            return vec![];
        };
        match dim {
            0 => ent
                .points
                .iter()
                .find(|p| p.tag == tag)
                .map(|p| p.physical_tags.clone()),
            1 => ent
                .curves
                .iter()
                .find(|p| p.tag == tag)
                .map(|p| p.physical_tags.clone()),
            2 => ent
                .surfaces
                .iter()
                .find(|p| p.tag == tag)
                .map(|p| p.physical_tags.clone()),
            _ => ent
                .volumes
                .iter()
                .find(|p| p.tag == tag)
                .map(|p| p.physical_tags.clone()),
        }
        .unwrap_or_default()
    };
    let mut total = 0u64;
    for block in &elements.element_blocks {
        let phys = physicals(block.entity_dim, block.entity_tag);
        let etype = block.element_type as i32;
        for el in &block.elements {
            let e = d.push_element(etype, el.element_tag, &el.nodes);
            for &p in &phys {
                d.groups
                    .entry((block.entity_dim, p.abs()))
                    .or_default()
                    .push(e);
            }
            total += 1;
        }
    }
    if total < elements.num_elements {
        return Err((
            "$Elements".into(),
            format!(
                "header says {} elements, the blocks hold {total}",
                elements.num_elements
            ),
        ));
    }
    Ok(d)
}

/// mshio's error backtrace as one line, with the line number where it stopped.
fn describe(bytes: &[u8], e: &MshParserError<&[u8]>) -> Fault {
    let trace = e.filtered_backtrace();
    let Some((rest, first)) = trace.first() else {
        return ("MSH 4.1".into(), "malformed file".into());
    };
    let offset = bytes.len().saturating_sub(rest.len());
    let line = bytes[..offset].iter().filter(|&&b| b == b'\n').count() + 1;
    let mut ctx: Vec<String> = trace[1..]
        .iter()
        .rev()
        .map(|(_, k)| {
            k.context()
                .map(str::to_string)
                .unwrap_or_else(|| k.to_string())
        })
        .collect();
    ctx.dedup();
    let what = first
        .context()
        .map(str::to_string)
        .unwrap_or_else(|| first.to_string());
    let place = format!("line {line}");
    if ctx.is_empty() {
        (place, what)
    } else {
        (place, format!("{}: {what}", ctx.join(", ")))
    }
}
