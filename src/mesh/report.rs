//! `mpm mesh`: what is in a mesh, and whether it is fit to compute on.

use super::{CellKind, Mesh};
use serde::Serialize;

#[derive(Serialize, Debug)]
pub struct GroupReport {
    pub name: String,
    pub dim: usize,
    /// Cells (2D), edges (1D) or points (0D).
    pub entities: usize,
    pub nodes: usize,
}

#[derive(Serialize, Debug)]
pub struct MeshReport {
    pub nodes: usize,
    pub cells: usize,
    pub tri3: usize,
    pub quad4: usize,
    pub groups: Vec<GroupReport>,
    pub area: f64,
    /// `[xmin, ymin, xmax, ymax]`
    pub bounding_box: [f64; 4],
    pub min_height: f64,
    pub min_angle_deg: f64,
    pub max_angle_deg: f64,
    pub notes: Vec<String>,
    /// Things that may spoil a run (also printed by `mpm run`).
    pub warnings: Vec<String>,
    /// Problems that would stop or spoil a run.
    pub problems: Vec<String>,
    pub fit: bool,
}

impl MeshReport {
    pub fn of(mesh: &Mesh) -> MeshReport {
        let mut groups = Vec::new();
        for s in &mesh.cell_sets {
            let nodes = mesh.group_nodes(&s.name).map_or(0, |v| v.len());
            groups.push(GroupReport {
                name: s.name.clone(),
                dim: 2,
                entities: s.cells.len(),
                nodes,
            });
        }
        for s in &mesh.edge_sets {
            groups.push(GroupReport {
                name: s.name.clone(),
                dim: 1,
                entities: s.edges.len(),
                nodes: s.nodes.len(),
            });
        }
        for s in &mesh.node_sets {
            groups.push(GroupReport {
                name: s.name.clone(),
                dim: 0,
                entities: s.nodes.len(),
                nodes: s.nodes.len(),
            });
        }
        let (mut amin, mut amax) = (180.0f64, 0.0f64);
        for c in 0..mesh.n_cells() {
            let k = mesh.kinds[c].nodes();
            let p = mesh.corners(c);
            for a in 0..k {
                let (u, v) = (p[(a + k - 1) % k], p[(a + 1) % k]);
                let d1 = [u[0] - p[a][0], u[1] - p[a][1]];
                let d2 = [v[0] - p[a][0], v[1] - p[a][1]];
                let cos =
                    (d1[0] * d2[0] + d1[1] * d2[1]) / (d1[0].hypot(d1[1]) * d2[0].hypot(d2[1]));
                let ang = cos.clamp(-1.0, 1.0).acos().to_degrees();
                amin = amin.min(ang);
                amax = amax.max(ang);
            }
        }
        let mut problems = Vec::new();
        if mesh.cell_sets.is_empty() {
            problems.push(
                "no 2D physical group: a case cannot assign a material by group name".to_string(),
            );
        } else {
            let g = mesh.cell_group_index();
            let orphans = g.iter().filter(|&&i| i < 0).count();
            if orphans > 0 {
                problems.push(format!(
                    "{orphans} cells are in no 2D physical group and will get no particles"
                ));
            }
        }
        if mesh.edge_sets.is_empty() && mesh.node_sets.is_empty() {
            problems.push("no 1D or 0D physical group: no boundary can be named".to_string());
        }
        if amin < 5.0 {
            problems.push(format!(
                "a cell angle of {amin:.2} degrees: slivers make the time step tiny"
            ));
        }
        MeshReport {
            nodes: mesh.n_nodes(),
            cells: mesh.n_cells(),
            tri3: mesh.count(CellKind::Tri3),
            quad4: mesh.count(CellKind::Quad4),
            groups,
            area: mesh.areas.iter().sum(),
            bounding_box: mesh.bounding_box(),
            min_height: mesh.min_height(),
            min_angle_deg: amin,
            max_angle_deg: amax,
            notes: mesh.notes.clone(),
            warnings: mesh.warnings.clone(),
            fit: problems.is_empty(),
            problems,
        }
    }

    /// The human-readable form.
    pub fn text(&self) -> String {
        let mut s = format!(
            "nodes {}\ncells {} ({} triangles, {} quads)\narea {:.6}\nbounding box x {} .. {}, y {} .. {}\nsmallest cell height {:.6}\ncell angles {:.1} .. {:.1} degrees\ngroups:\n",
            self.nodes,
            self.cells,
            self.tri3,
            self.quad4,
            self.area,
            self.bounding_box[0],
            self.bounding_box[2],
            self.bounding_box[1],
            self.bounding_box[3],
            self.min_height,
            self.min_angle_deg,
            self.max_angle_deg
        );
        for g in &self.groups {
            let what = ["points", "edges", "cells"][g.dim];
            s.push_str(&format!(
                "  {:<16} {}D  {} {what}, {} nodes\n",
                g.name, g.dim, g.entities, g.nodes
            ));
        }
        for n in &self.notes {
            s.push_str(&format!("note: {n}\n"));
        }
        for w in &self.warnings {
            s.push_str(&format!("warning: {w}\n"));
        }
        for p in &self.problems {
            s.push_str(&format!("problem: {p}\n"));
        }
        s.push_str(if self.fit {
            "fit to compute: yes\n"
        } else {
            "fit to compute: no\n"
        });
        s
    }
}
