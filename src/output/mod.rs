//! What goes to disk: VTU/PVD files ([`vtk`]), the mesh and seeded
//! particles as VTU, a run's folder ([`folder`]: the table and the frames),
//! its [`summary`], [`progress`] on the terminal, and [`plot`]ted curves.

pub mod folder;
pub mod plot;
pub mod progress;
pub mod summary;
pub mod vtk;

use crate::mesh::{Mesh, NONE};
use crate::particles::Particles;
use std::borrow::Cow;
use vtk::{Array, Values, Vtu, id_names, points_xy};

/// The mesh with its groups: cell data `group` (index of the first 2D group,
/// -1 for none; field data `group:<name>` gives each index its name), `area`
/// and `gmsh_tag`; point data `gmsh_tag` and one 0/1 array per boundary
/// group.
pub fn mesh_grid(mesh: &Mesh) -> Vtu<'_> {
    let mut conn = Vec::with_capacity(4 * mesh.n_cells());
    let mut offsets = Vec::with_capacity(mesh.n_cells());
    for (c, k) in mesh.cells.iter().zip(&mesh.kinds) {
        for &n in &c[..k.nodes()] {
            debug_assert!(n != NONE);
            conn.push(n as i64);
        }
        offsets.push(conn.len() as i64);
    }
    let types: Vec<u8> = mesh.kinds.iter().map(|k| k.vtk_type()).collect();
    let mut point_data = vec![Array::new(
        "gmsh_tag",
        1,
        Values::I64(Cow::Owned(
            mesh.node_tags.iter().map(|&t| t as i64).collect(),
        )),
    )];
    let node_groups = mesh
        .edge_sets
        .iter()
        .map(|s| (&s.name, &s.nodes))
        .chain(mesh.node_sets.iter().map(|s| (&s.name, &s.nodes)));
    for (name, nodes) in node_groups {
        let mut flag = vec![0u8; mesh.n_nodes()];
        for &n in nodes {
            flag[n as usize] = 1;
        }
        point_data.push(Array::new(name.as_str(), 1, Values::U8(Cow::Owned(flag))));
    }
    let cell_data = vec![
        Array::new("group", 1, Values::I32(Cow::Owned(mesh.cell_group_index()))),
        Array::scalars_f64("area", &mesh.areas),
        Array::new(
            "gmsh_tag",
            1,
            Values::I64(Cow::Owned(
                mesh.cell_tags.iter().map(|&t| t as i64).collect(),
            )),
        ),
    ];
    Vtu {
        points: points_xy(&mesh.nodes),
        connectivity: Values::I64(Cow::Owned(conn)),
        offsets: Values::I64(Cow::Owned(offsets)),
        types: Values::U8(Cow::Owned(types)),
        point_data,
        cell_data,
        field_data: id_names(
            "group",
            &mesh
                .cell_sets
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>(),
        ),
        time: None,
    }
}

/// Freshly seeded particles: volume, mass, cell, material and natural
/// coordinates; `materials` names each material id.
pub fn seeded_grid<'a>(p: &'a Particles, materials: &[&str]) -> Vtu<'a> {
    let mut g = Vtu::points_as_vertices(&p.x);
    g.field_data = id_names("material", materials);
    g.point_data = vec![
        Array::scalars_f64("volume", &p.volume),
        Array::scalars_f64("mass", &p.mass),
        Array::new("cell", 1, Values::U32(Cow::Borrowed(&p.cell))),
        Array::new(
            "material",
            1,
            Values::I32(Cow::Owned(p.material.iter().map(|&m| m as i32).collect())),
        ),
        Array::vectors_f64("xi", &p.xi),
    ];
    g
}
