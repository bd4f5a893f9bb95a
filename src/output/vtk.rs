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
    /// Names ParaView shows for the components (`ComponentName0`, ...).
    pub component_names: &'static [&'static str],
}

/// VTK's order of a symmetric tensor's six components, which ParaView's
/// tensor filters (eigenvalues, glyphs) expect.
pub const SYMMETRIC_TENSOR: &[&str] = &["XX", "YY", "ZZ", "XY", "YZ", "XZ"];

impl<'a> Array<'a> {
    /// Name the components, as ParaView shows them.
    pub fn named(mut self, names: &'static [&'static str]) -> Self {
        debug_assert_eq!(names.len(), self.components);
        self.component_names = names;
        self
    }
    pub fn scalars_f64(name: impl Into<Cow<'a, str>>, v: &'a [f64]) -> Self {
        Array::new(name, 1, Values::F64(Cow::Borrowed(v)))
    }
    pub fn vectors_f64<const N: usize>(name: impl Into<Cow<'a, str>>, v: &'a [[f64; N]]) -> Self {
        Array::new(name, N, Values::F64(Cow::Borrowed(v.as_flattened())))
    }
    pub fn owned_f64(name: impl Into<Cow<'a, str>>, components: usize, v: Vec<f64>) -> Self {
        Array::new(name, components, Values::F64(Cow::Owned(v)))
    }
    pub fn new(name: impl Into<Cow<'a, str>>, components: usize, values: Values<'a>) -> Self {
        Array {
            name: name.into(),
            components,
            values,
            component_names: &[],
        }
    }
}

/// The content of a `.vtu` file: one UnstructuredGrid piece.
pub struct Vtu<'a> {
    /// Point coordinates, 3 per point.
    pub points: Array<'a>,
    pub connectivity: Values<'a>,
    pub offsets: Values<'a>,
    pub types: Values<'a>,
    pub point_data: Vec<Array<'a>>,
    pub cell_data: Vec<Array<'a>>,
    /// Arrays of the whole dataset, any number of tuples (names of ids).
    pub field_data: Vec<Array<'a>>,
    /// Written as the `TimeValue` field, which ParaView shows as the time.
    pub time: Option<f64>,
}

impl<'a> Vtu<'a> {
    /// Points as VTK vertex cells, the usual way to show particles.
    pub fn points_as_vertices(xy: &[[f64; 2]]) -> Self {
        let n = xy.len();
        Vtu {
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
            field_data: Vec::new(),
            time: None,
        }
    }
}

/// Field data naming each id of an integer array: one single-value Int32
/// array `<prefix>:<name>` holding the id. A string array would say it
/// more directly, but meshio cannot read VTK's String arrays at all.
pub fn id_names<'a>(prefix: &str, names: &[&str]) -> Vec<Array<'a>> {
    names
        .iter()
        .enumerate()
        .map(|(id, name)| {
            Array::new(
                format!("{prefix}:{name}"),
                1,
                Values::I32(Cow::Owned(vec![id as i32])),
            )
        })
        .collect()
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

/// The DataArray element of `a`, which sits at `offset` in the appended data.
fn header_line(out: &mut String, a: &Array, tuples_attr: bool, offset: usize) {
    use std::fmt::Write as _;
    let count = if tuples_attr {
        format!("NumberOfTuples=\"{}\"", n_tuples(a))
    } else {
        format!("NumberOfComponents=\"{}\"", a.components)
    };
    let _ = write!(
        out,
        "        <DataArray type=\"{}\" Name=\"{}\" {count}",
        a.values.vtk_type(),
        xml_escape(&a.name),
    );
    for (i, c) in a.component_names.iter().enumerate() {
        let _ = write!(out, " ComponentName{i}=\"{}\"", xml_escape(c));
    }
    let _ = writeln!(out, " format=\"appended\" offset=\"{offset}\"/>");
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
///
/// The appended data holds the arrays in the reverse of their order in the
/// XML. meshio (5.3) re-encodes raw appended data by looking each array up
/// by its offset and rewriting that offset in place; when a rewritten
/// offset equals an array's raw offset further on, its next lookup finds
/// the rewritten array first and swaps the two (`stress_xx` read as
/// `stress_xy`). In reverse order every array still to be looked up comes
/// before all rewritten ones in the XML, so each lookup finds its own.
pub fn write_vtu(path: &Path, grid: &Vtu) -> io::Result<()> {
    let n_points = n_tuples(&grid.points);
    let n_cells = grid.types.len();
    for (what, arrays, n) in [
        ("point", &grid.point_data, n_points),
        ("cell", &grid.cell_data, n_cells),
    ] {
        for a in arrays {
            if n_tuples(a) != n {
                return Err(io::Error::other(format!(
                    "{what} array {} has {} tuples for {n} {what}s",
                    a.name,
                    n_tuples(a)
                )));
            }
        }
    }
    let time = grid.time.map(|t| Array::owned_f64("TimeValue", 1, vec![t]));
    let field: Vec<&Array> = time.iter().chain(&grid.field_data).collect();
    let cells = [
        Array::new("connectivity", 1, clone_ref(&grid.connectivity)),
        Array::new("offsets", 1, clone_ref(&grid.offsets)),
        Array::new("types", 1, clone_ref(&grid.types)),
    ];
    let sections: [(&str, &str, Vec<&Array>); 5] = [
        ("    ", "FieldData", field),
        ("      ", "PointData", grid.point_data.iter().collect()),
        ("      ", "CellData", grid.cell_data.iter().collect()),
        ("      ", "Points", vec![&grid.points]),
        ("      ", "Cells", cells.iter().collect()),
    ];
    // Every array in XML order; offsets in appended order, its reverse.
    let doc: Vec<&Array> = sections.iter().flat_map(|s| s.2.iter().copied()).collect();
    let mut offsets = vec![0usize; doc.len()];
    let mut at = 0usize;
    for (i, a) in doc.iter().enumerate().rev() {
        offsets[i] = at;
        at += 8 + a.values.byte_len();
    }
    let mut xml = String::with_capacity(4096);
    xml.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n");
    let mut i = 0;
    for (indent, name, arrays) in &sections {
        if *name == "FieldData" && arrays.is_empty() {
            continue;
        }
        if *name == "PointData" {
            xml.push_str(&format!(
                "    <Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">\n"
            ));
        }
        xml.push_str(&format!("{indent}<{name}>\n"));
        for a in arrays {
            header_line(&mut xml, a, *name == "FieldData", offsets[i]);
            i += 1;
        }
        xml.push_str(&format!("{indent}</{name}>\n"));
    }
    xml.push_str("    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _");
    write_atomic(path, |w| {
        w.write_all(xml.as_bytes())?;
        for a in doc.iter().rev() {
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

    /// (name, offset) of every DataArray, in XML order.
    fn offsets(text: &str) -> Vec<(String, usize)> {
        text.lines()
            .filter(|l| l.contains("<DataArray"))
            .map(|l| {
                let attr = |k: &str| {
                    let at = l.find(&format!("{k}=\"")).unwrap() + k.len() + 2;
                    l[at..at + l[at..].find('"').unwrap()].to_string()
                };
                (attr("Name"), attr("offset").parse().unwrap())
            })
            .collect()
    }

    #[test]
    fn appended_data_runs_in_reverse_xml_order_and_each_offset_finds_its_array() {
        let dir = tempfile::tempdir().unwrap();
        let xy = [[0.0, 0.0], [1.0, 2.0], [3.0, 4.0]];
        let vol = [0.5, 0.25, 0.125];
        let mut g = Vtu::points_as_vertices(&xy);
        g.point_data.push(Array::scalars_f64("volume", &vol));
        g.point_data.push(
            Array::owned_f64("stress", 6, (0..18).map(f64::from).collect()).named(SYMMETRIC_TENSOR),
        );
        g.field_data = id_names("group", &["soil", "air"]);
        g.time = Some(2.0);
        let path = dir.path().join("p.vtu");
        write_vtu(&path, &g).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("NumberOfPoints=\"3\" NumberOfCells=\"3\""));
        assert!(text.contains("Name=\"group:air\" NumberOfTuples=\"1\""));
        assert!(text.contains("ComponentName0=\"XX\" ComponentName1=\"YY\" ComponentName2=\"ZZ\" ComponentName3=\"XY\""));
        let arrays = offsets(&text);
        let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "TimeValue",
                "group:soil",
                "group:air",
                "volume",
                "stress",
                "Points",
                "connectivity",
                "offsets",
                "types"
            ]
        );
        // the last array in the XML is first in the data, and so on back
        assert_eq!(arrays.last().unwrap().1, 0);
        assert!(arrays.windows(2).all(|w| w[0].1 > w[1].1), "{arrays:?}");
        let marker = b"encoding=\"raw\">\n   _";
        let start = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .unwrap()
            + marker.len();
        let block = |name: &str| {
            let at = start + arrays.iter().find(|(n, _)| n == name).unwrap().1;
            let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
            &bytes[at + 8..at + 8 + len]
        };
        let f64s = |b: &[u8]| -> Vec<f64> {
            b.chunks(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        assert_eq!(f64s(block("volume")), vol);
        assert_eq!(f64s(block("TimeValue")), [2.0]);
        assert_eq!(f64s(block("stress"))[17], 17.0);
        assert_eq!(block("types"), [1, 1, 1]);
        assert_eq!(block("group:air"), 1i32.to_le_bytes());
        assert!(!dir.path().join("p.vtu.tmp").exists());
    }
}
