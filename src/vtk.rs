//! VTK XML output: UnstructuredGrid (`.vtu`) with appended raw little-endian
//! data, and PVD collections. Files are written to a temporary name and
//! renamed, so a reader never sees half a file.

use std::borrow::Cow;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// The values of one data array, borrowed where possible.
pub enum Values<'a> {
    F64(Cow<'a, [f64]>),
    I32(Cow<'a, [i32]>),
    U32(Cow<'a, [u32]>),
    U8(Cow<'a, [u8]>),
    I64(Cow<'a, [i64]>),
    /// `start, start + step, ...`, `n` values, as Int64 (connectivity, offsets).
    I64Seq {
        n: usize,
        start: i64,
        step: i64,
    },
    /// `n` copies of one UInt8 (cell types).
    U8Fill {
        n: usize,
        value: u8,
    },
}

impl Values<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::I32(_) => "Int32",
            Values::U32(_) => "UInt32",
            Values::U8(_) | Values::U8Fill { .. } => "UInt8",
            Values::I64(_) | Values::I64Seq { .. } => "Int64",
        }
    }
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::I32(v) => v.len(),
            Values::U32(v) => v.len(),
            Values::U8(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::I64Seq { n, .. } | Values::U8Fill { n, .. } => *n,
        }
    }
    fn byte_len(&self) -> usize {
        let size = match self {
            Values::F64(_) | Values::I64(_) | Values::I64Seq { .. } => 8,
            Values::I32(_) | Values::U32(_) => 4,
            Values::U8(_) | Values::U8Fill { .. } => 1,
        };
        size * self.len()
    }

    fn write(&self, w: &mut impl Write) -> io::Result<()> {
        // Convert through a fixed buffer: no allocation per array, and the
        // output is little-endian whatever the host.
        let mut buf = [0u8; 1 << 16];
        macro_rules! chunks {
            ($iter:expr, $size:expr) => {{
                let mut k = 0;
                for v in $iter {
                    buf[k..k + $size].copy_from_slice(&v.to_le_bytes());
                    k += $size;
                    if k == buf.len() {
                        w.write_all(&buf)?;
                        k = 0;
                    }
                }
                w.write_all(&buf[..k])
            }};
        }
        match self {
            Values::F64(v) => chunks!(v.iter(), 8),
            Values::I32(v) => chunks!(v.iter(), 4),
            Values::U32(v) => chunks!(v.iter(), 4),
            Values::U8(v) => w.write_all(v),
            Values::I64(v) => chunks!(v.iter(), 8),
            Values::I64Seq { n, start, step } => {
                chunks!((0..*n as i64).map(|i| start + i * step), 8)
            }
            Values::U8Fill { n, value } => {
                let fill = [*value; 4096];
                let mut left = *n;
                while left > 0 {
                    let k = left.min(fill.len());
                    w.write_all(&fill[..k])?;
                    left -= k;
                }
                Ok(())
            }
        }
    }
}

/// A named data array with a number of components per tuple.
pub struct Array<'a> {
    pub name: Cow<'a, str>,
    pub components: usize,
    pub values: Values<'a>,
}

impl<'a> Array<'a> {
    pub fn scalars_f64(name: impl Into<Cow<'a, str>>, v: &'a [f64]) -> Self {
        Array {
            name: name.into(),
            components: 1,
            values: Values::F64(Cow::Borrowed(v)),
        }
    }
    pub fn vectors_f64<const N: usize>(name: impl Into<Cow<'a, str>>, v: &'a [[f64; N]]) -> Self {
        Array {
            name: name.into(),
            components: N,
            values: Values::F64(Cow::Borrowed(v.as_flattened())),
        }
    }
    pub fn owned_f64(name: impl Into<Cow<'a, str>>, components: usize, v: Vec<f64>) -> Self {
        Array {
            name: name.into(),
            components,
            values: Values::F64(Cow::Owned(v)),
        }
    }
    pub fn new(name: impl Into<Cow<'a, str>>, components: usize, values: Values<'a>) -> Self {
        Array {
            name: name.into(),
            components,
            values,
        }
    }
}

/// One UnstructuredGrid piece.
pub struct Grid<'a> {
    /// Point coordinates, 3 per point.
    pub points: Array<'a>,
    pub connectivity: Values<'a>,
    pub offsets: Values<'a>,
    pub types: Values<'a>,
    pub point_data: Vec<Array<'a>>,
    pub cell_data: Vec<Array<'a>>,
    /// Written as the `TimeValue` field, which ParaView shows as the time.
    pub time: Option<f64>,
}

impl<'a> Grid<'a> {
    /// Points as VTK vertex cells, the usual way to show particles.
    pub fn points_as_vertices(xy: &[[f64; 2]]) -> Self {
        let n = xy.len();
        Grid {
            points: points_xy(xy),
            connectivity: Values::I64Seq {
                n,
                start: 0,
                step: 1,
            },
            offsets: Values::I64Seq {
                n,
                start: 1,
                step: 1,
            },
            types: Values::U8Fill { n, value: 1 },
            point_data: Vec::new(),
            cell_data: Vec::new(),
            time: None,
        }
    }
}

/// 2D points as VTK's 3-component points, z = 0.
pub fn points_xy<'a>(xy: &[[f64; 2]]) -> Array<'a> {
    let mut v = Vec::with_capacity(3 * xy.len());
    for p in xy {
        v.extend_from_slice(&[p[0], p[1], 0.0]);
    }
    Array::owned_f64("Points", 3, v)
}

fn n_tuples(a: &Array) -> usize {
    a.values.len() / a.components.max(1)
}

fn header_line(out: &mut String, a: &Array, offset: &mut usize) {
    use std::fmt::Write as _;
    let _ = writeln!(
        out,
        "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{}\"/>",
        a.values.vtk_type(),
        xml_escape(&a.name),
        a.components,
        *offset
    );
    *offset += 8 + a.values.byte_len();
}

fn xml_escape(s: &str) -> Cow<'_, str> {
    if s.contains(['&', '<', '>', '"']) {
        Cow::Owned(
            s.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
                .replace('"', "&quot;"),
        )
    } else {
        Cow::Borrowed(s)
    }
}

/// Write `grid` to `path` as a `.vtu` file, atomically.
pub fn write_vtu(path: &Path, grid: &Grid) -> io::Result<()> {
    let n_points = n_tuples(&grid.points);
    let n_cells = grid.types.len();
    for a in &grid.point_data {
        if n_tuples(a) != n_points {
            return Err(io::Error::other(format!(
                "point array {} has {} tuples for {n_points} points",
                a.name,
                n_tuples(a)
            )));
        }
    }
    for a in &grid.cell_data {
        if n_tuples(a) != n_cells {
            return Err(io::Error::other(format!(
                "cell array {} has {} tuples for {n_cells} cells",
                a.name,
                n_tuples(a)
            )));
        }
    }
    let time = grid.time.map(|t| Array::owned_f64("TimeValue", 1, vec![t]));
    let mut xml = String::with_capacity(4096);
    xml.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n");
    let mut offset = 0usize;
    let mut order: Vec<&Array> = Vec::new();
    let mut conn_arrays = [
        Array::new("connectivity", 1, clone_ref(&grid.connectivity)),
        Array::new("offsets", 1, clone_ref(&grid.offsets)),
        Array::new("types", 1, clone_ref(&grid.types)),
    ];
    if let Some(t) = &time {
        xml.push_str("    <FieldData>\n");
        header_line(&mut xml, t, &mut offset);
        xml = xml.replace(
            "NumberOfComponents=\"1\" format",
            "NumberOfTuples=\"1\" format",
        );
        xml.push_str("    </FieldData>\n");
        order.push(t);
    }
    xml.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">\n"
    ));
    xml.push_str("      <PointData>\n");
    for a in &grid.point_data {
        header_line(&mut xml, a, &mut offset);
        order.push(a);
    }
    xml.push_str("      </PointData>\n      <CellData>\n");
    for a in &grid.cell_data {
        header_line(&mut xml, a, &mut offset);
        order.push(a);
    }
    xml.push_str("      </CellData>\n      <Points>\n");
    header_line(&mut xml, &grid.points, &mut offset);
    order.push(&grid.points);
    xml.push_str("      </Points>\n      <Cells>\n");
    for a in conn_arrays.iter_mut() {
        header_line(&mut xml, a, &mut offset);
    }
    for a in conn_arrays.iter() {
        order.push(a);
    }
    xml.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _");
    write_atomic(path, |w| {
        w.write_all(xml.as_bytes())?;
        for a in &order {
            w.write_all(&(a.values.byte_len() as u64).to_le_bytes())?;
            a.values.write(w)?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    })
}

fn clone_ref<'b>(v: &'b Values) -> Values<'b> {
    match v {
        Values::F64(x) => Values::F64(Cow::Borrowed(x)),
        Values::I32(x) => Values::I32(Cow::Borrowed(x)),
        Values::U32(x) => Values::U32(Cow::Borrowed(x)),
        Values::U8(x) => Values::U8(Cow::Borrowed(x)),
        Values::I64(x) => Values::I64(Cow::Borrowed(x)),
        Values::I64Seq { n, start, step } => Values::I64Seq {
            n: *n,
            start: *start,
            step: *step,
        },
        Values::U8Fill { n, value } => Values::U8Fill {
            n: *n,
            value: *value,
        },
    }
}

/// Write a file through a temporary sibling and rename it into place.
pub fn write_atomic(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let result = (|| {
        let mut w = BufWriter::with_capacity(1 << 20, File::create(&tmp)?);
        body(&mut w)?;
        // No fsync: a killed run must leave whole files, which the rename
        // gives; surviving a power cut is not worth a frame's write time.
        w.flush()
    })();
    match result {
        Ok(()) => std::fs::rename(&tmp, path),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// A PVD collection, rewritten (atomically) after every frame so that it is
/// valid whenever the run stops.
#[derive(Debug, Clone)]
pub struct Pvd {
    pub path: PathBuf,
    pub entries: Vec<(f64, String)>,
}

impl Pvd {
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Pvd {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// Add a frame file (relative to the PVD's folder) at `time`, and rewrite.
    pub fn push(&mut self, time: f64, file: impl Into<String>) -> io::Result<()> {
        self.entries.push((time, file.into()));
        self.write()
    }

    pub fn write(&self) -> io::Result<()> {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            s.push_str(&format!(
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                xml_escape(f)
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        write_atomic(&self.path, |w| w.write_all(s.as_bytes()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appended_offsets_and_sizes_are_consistent() {
        let dir = std::env::temp_dir().join(format!("mpm-vtk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let xy = [[0.0, 0.0], [1.0, 2.0], [3.0, 4.0]];
        let vol = [0.5, 0.25, 0.125];
        let mut g = Grid::points_as_vertices(&xy);
        g.point_data.push(Array::scalars_f64("volume", &vol));
        g.time = Some(2.0);
        let path = dir.join("p.vtu");
        write_vtu(&path, &g).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("NumberOfPoints=\"3\" NumberOfCells=\"3\""));
        // TimeValue 8+8, volume 8+24, points 8+72, connectivity 8+24, offsets 8+24, types 8+3
        assert!(text.contains(
            "Name=\"volume\" NumberOfComponents=\"1\" format=\"appended\" offset=\"16\""
        ));
        assert!(text.contains(
            "Name=\"types\" NumberOfComponents=\"1\" format=\"appended\" offset=\"192\""
        ));
        let marker = b"encoding=\"raw\">\n   _";
        let start = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .unwrap()
            + marker.len();
        let vol_at = start + 16;
        assert_eq!(
            u64::from_le_bytes(bytes[vol_at..vol_at + 8].try_into().unwrap()),
            24
        );
        assert_eq!(
            f64::from_le_bytes(bytes[vol_at + 16..vol_at + 24].try_into().unwrap()),
            0.25
        );
        assert!(!dir.join("p.vtu.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
