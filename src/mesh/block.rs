//! The built-in generator of the benchmark block: a W x H rectangle of
//! regular cells carrying the benchmark's physical groups, so that the default
//! case needs no mesh file.

use super::{CellKind, CellSet, EdgeSet, Mesh, NONE, RawMesh};
use serde::{Deserialize, Serialize};

/// A rectangle `[0, width] x [0, height]` meshed with cells of size `h`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    pub width: f64,
    pub height: f64,
    /// Cell size.
    pub h: f64,
    pub cells: CellKind,
    /// Half-width of the footing on the top, from x = 0.
    pub footing: f64,
    /// Height of empty cells above the surface (group `air`), room for the
    /// heave; empty cells cost nothing.
    #[serde(default)]
    pub air: f64,
}

impl Default for Block {
    fn default() -> Self {
        Block {
            width: 5.0,
            height: 5.0,
            h: 0.5,
            cells: CellKind::Quad4,
            footing: 1.0,
            air: 0.0,
        }
    }
}

impl<'de> Deserialize<'de> for CellKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        match s.as_str() {
            "quad" | "quad4" => Ok(CellKind::Quad4),
            "tri" | "tri3" => Ok(CellKind::Tri3),
            _ => Err(serde::de::Error::custom(format!(
                "unknown cell type {s:?}: use \"quad\" or \"tri\""
            ))),
        }
    }
}

/// Why a block cannot be meshed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BlockError {
    #[error("{key} = {value} must be positive")]
    NotPositive { key: &'static str, value: f64 },
    #[error("air = {0} must be zero or positive")]
    Air(f64),
    #[error("{what} {len} is not a whole number of cells of size {h}")]
    NotWhole {
        what: &'static str,
        len: f64,
        h: f64,
    },
    #[error("{what} {len} / cell size {h} gives too many cells")]
    TooMany {
        what: &'static str,
        len: f64,
        h: f64,
    },
    #[error("footing half-width {footing} exceeds the width {width}")]
    FootingTooWide { footing: f64, width: f64 },
    #[error(transparent)]
    Mesh(#[from] super::MeshError),
}

fn divisions(len: f64, h: f64, what: &'static str) -> Result<usize, BlockError> {
    let n = (len / h).round();
    if !(h > 0.0) || !(len > 0.0) || n < 1.0 || ((n * h - len).abs() > 1e-9 * len) {
        return Err(BlockError::NotWhole { what, len, h });
    }
    if n > 1e5 {
        return Err(BlockError::TooMany { what, len, h });
    }
    Ok(n as usize)
}

impl Block {
    /// Groups: `soil` (the cells below the surface), `air` (above it, if
    /// any), `symmetry` (x = 0), `far` (x = W), `bottom` (y = 0), `footing`
    /// (surface, x <= b), `surface` (surface, x >= b).
    pub fn mesh(&self) -> Result<Mesh, BlockError> {
        for (key, v) in [
            ("h", self.h),
            ("width", self.width),
            ("height", self.height),
            ("footing", self.footing),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(BlockError::NotPositive { key, value: v });
            }
        }
        if !(self.air >= 0.0 && self.air.is_finite()) {
            return Err(BlockError::Air(self.air));
        }
        let nx = divisions(self.width, self.h, "width")?;
        let ns = divisions(self.height, self.h, "height")?;
        let na = if self.air > 0.0 {
            divisions(self.air, self.h, "air")?
        } else {
            0
        };
        let ny = ns + na;
        let top = self.height + na as f64 * self.h;
        let nf = divisions(self.footing, self.h, "footing half-width")?;
        if nf > nx {
            return Err(BlockError::FootingTooWide {
                footing: self.footing,
                width: self.width,
            });
        }
        let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
        let mut raw = RawMesh::default();
        for j in 0..=ny {
            for i in 0..=nx {
                let x = if i == nx {
                    self.width
                } else {
                    i as f64 * self.h
                };
                // the surface and the top exactly where asked
                let y = if j == ns {
                    self.height
                } else if j == ny {
                    top
                } else {
                    j as f64 * self.h
                };
                raw.nodes.push([x, y]);
                raw.node_tags.push(raw.nodes.len() as u64);
            }
        }
        for j in 0..ny {
            for i in 0..nx {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                let tag = raw.cells.len() as u64 + 1;
                match self.cells {
                    CellKind::Quad4 => raw.cells.push((CellKind::Quad4, tag, [a, b, c, d])),
                    CellKind::Tri3 => {
                        // Every diagonal the same way, as a regular mesh of
                        // Anura3D-style codes: the mesh that locks without EVS.
                        raw.cells.push((CellKind::Tri3, tag, [a, b, c, NONE]));
                        raw.cells.push((CellKind::Tri3, tag + 1, [a, c, d, NONE]));
                    }
                }
            }
        }
        let per_row = raw.cells.len() / ny;
        let soil_cells = (ns * per_row) as u32;
        raw.cell_sets.push(CellSet {
            name: "soil".into(),
            cells: (0..soil_cells).collect(),
        });
        if na > 0 {
            raw.cell_sets.push(CellSet {
                name: "air".into(),
                cells: (soil_cells..raw.cells.len() as u32).collect(),
            });
        }
        let edges = |name: &str, pts: Vec<u32>| {
            let edges: Vec<[u32; 2]> = pts.windows(2).map(|w| [w[0], w[1]]).collect();
            let mut nodes = pts;
            nodes.sort_unstable();
            EdgeSet {
                name: name.into(),
                edges,
                nodes,
            }
        };
        raw.edge_sets = vec![
            edges("symmetry", (0..=ny).map(|j| id(0, j)).collect()),
            edges("far", (0..=ny).map(|j| id(nx, j)).collect()),
            edges("bottom", (0..=nx).map(|i| id(i, 0)).collect()),
            edges("footing", (0..=nf).map(|i| id(i, ns)).collect()),
            edges("surface", (nf..=nx).map(|i| id(i, ns)).collect()),
        ];
        raw.edge_sets.retain(|s| !s.edges.is_empty());
        Ok(Mesh::new(raw)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn benchmark_block_has_the_groups_and_the_area() {
        for cells in [CellKind::Quad4, CellKind::Tri3] {
            let m = Block {
                cells,
                ..Default::default()
            }
            .mesh()
            .unwrap();
            let per = if cells == CellKind::Quad4 { 1 } else { 2 };
            assert_eq!(m.n_cells(), 100 * per);
            assert_eq!(m.n_nodes(), 121);
            let area: f64 = m.areas.iter().sum();
            assert!((area - 25.0).abs() < 1e-12);
            assert_eq!(m.edge_set("footing").unwrap().nodes.len(), 3);
            assert_eq!(m.edge_set("surface").unwrap().edges.len(), 8);
            assert_eq!(m.edge_set("symmetry").unwrap().nodes.len(), 11);
            assert_eq!(m.cell_set("soil").unwrap().cells.len(), m.n_cells());
            assert!(m.notes.is_empty(), "{:?}", m.notes);
        }
    }

    #[test]
    fn air_above_the_surface_is_its_own_group() {
        let m = Block {
            air: 1.0,
            ..Default::default()
        }
        .mesh()
        .unwrap();
        assert_eq!(m.cell_set("soil").unwrap().cells.len(), 100);
        assert_eq!(m.cell_set("air").unwrap().cells.len(), 20);
        assert!(
            m.edge_set("footing")
                .unwrap()
                .nodes
                .iter()
                .all(|&n| m.nodes[n as usize][1] == 5.0)
        );
        assert_eq!(m.edge_set("symmetry").unwrap().nodes.len(), 13);
        assert_eq!(m.bounding_box()[3], 6.0);
    }

    #[test]
    fn footing_off_the_grid_is_refused() {
        let b = Block {
            footing: 0.75,
            ..Default::default()
        };
        assert!(
            b.mesh()
                .unwrap_err()
                .to_string()
                .contains("footing half-width 0.75")
        );
    }
}
