//! Gmsh import: the Gmsh-made fixtures in every format give the same mesh,
//! and every kind of bad file ends in its one-line error, never a panic.

use mpm::mesh::gmsh;
use mpm::mesh::{CellKind, Mesh};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn read(name: &str) -> Mesh {
    gmsh::read(fixture(name))
        .unwrap_or_else(|e| panic!("{e}"))
        .0
}

fn err_of(name: &str, bytes: &[u8]) -> String {
    match gmsh::parse(Path::new(name), bytes) {
        Ok(_) => panic!("{name}: accepted"),
        Err(e) => {
            let s = e.to_string();
            assert!(s.starts_with(name), "message must name the file: {s}");
            assert!(!s.contains('\n'), "one line: {s}");
            s
        }
    }
}

/// A mesh as sets of coordinates, independent of tags and order.
type Points = Vec<[i64; 2]>;
type Canonical = (Vec<(CellKind, Points)>, Vec<(String, Points)>);

fn canonical(m: &Mesh) -> Canonical {
    let key = |n: u32| {
        let p = m.nodes[n as usize];
        [(p[0] * 1e9).round() as i64, (p[1] * 1e9).round() as i64]
    };
    let mut cells: Vec<_> = (0..m.n_cells())
        .map(|c| {
            let mut v: Vec<[i64; 2]> = m.cells[c][..m.kinds[c].nodes()]
                .iter()
                .map(|&n| key(n))
                .collect();
            v.sort();
            (m.kinds[c], v)
        })
        .collect();
    cells.sort_by(|a, b| a.1.cmp(&b.1));
    let mut groups: Vec<_> = m
        .group_names()
        .into_iter()
        .map(|(_, name)| {
            let mut v: Vec<[i64; 2]> = m.group_nodes(name).unwrap().into_iter().map(key).collect();
            v.sort();
            (name.to_string(), v)
        })
        .collect();
    groups.sort();
    (cells, groups)
}

#[test]
fn every_format_gives_the_same_mesh() {
    let reference = read("mixed-41-ascii.msh");
    assert_eq!(reference.n_cells(), 35);
    assert_eq!(reference.count(CellKind::Quad4), 9);
    assert_eq!(reference.count(CellKind::Tri3), 26);
    assert_eq!(reference.n_nodes(), 32);
    // sparse tags survive: the 4.1 fixture's tags are 10 t + 7
    assert!(reference.node_tags.iter().all(|t| t % 10 == 7));
    let area: f64 = reference.areas.iter().sum();
    assert!((area - 2.0).abs() < 1e-12);
    assert_eq!(reference.cell_set("clay").unwrap().cells.len(), 26);
    assert_eq!(reference.edge_set("top").unwrap().edges.len(), 6);
    assert_eq!(reference.node_set("corner").unwrap().nodes.len(), 1);
    let want = canonical(&reference);
    for name in [
        "mixed-41-binary.msh",
        "mixed-22-ascii.msh",
        "mixed-22-binary.msh",
    ] {
        let m = read(name);
        assert_eq!(canonical(&m), want, "{name}");
        assert_eq!(m.n_nodes(), 32, "{name}");
    }
}

/// Cell by cell against Gmsh's own API (`<file>.cells.json`, written by
/// scripts/make_fixtures.py): every cell has the coordinates Gmsh gives
/// its element's nodes, in Gmsh's order or reversed (a clockwise cell is
/// reoriented), and every Gmsh element is a cell.
fn same_cells_as_gmsh(name: &str) {
    let m = read(name);
    let text = std::fs::read_to_string(fixture(&format!("{name}.cells.json"))).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut by_tag = std::collections::HashMap::new();
    let mut polygons = std::collections::HashSet::new();
    for c in json["cells"].as_array().unwrap() {
        let xy: Vec<[f64; 2]> = c["xy"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
            .collect();
        let mut key: Vec<[u64; 2]> = xy
            .iter()
            .map(|p| [p[0].to_bits(), p[1].to_bits()])
            .collect();
        key.sort();
        polygons.insert(key);
        by_tag.insert(c["tag"].as_u64().unwrap(), xy);
    }
    let mut area = 0.0;
    let mut mine = std::collections::HashSet::new();
    for c in 0..m.n_cells() {
        let k = m.kinds[c].nodes();
        let got: Vec<[f64; 2]> = m.cells[c][..k]
            .iter()
            .map(|&n| m.nodes[n as usize])
            .collect();
        let want = by_tag
            .get(&m.cell_tags[c])
            .unwrap_or_else(|| panic!("{name}: cell {} is not a Gmsh element", m.cell_tags[c]));
        let mut reversed = want.clone();
        reversed.reverse();
        // a reoriented cell starts from its last node: compare as cycles
        let cycle =
            |a: &[[f64; 2]], b: &[[f64; 2]]| (0..k).any(|s| (0..k).all(|i| a[i] == b[(i + s) % k]));
        assert!(
            want.len() == k && (cycle(&got, want) || cycle(&got, &reversed)),
            "{name}: cell {} has nodes {got:?}, Gmsh says {want:?}",
            m.cell_tags[c]
        );
        let mut key: Vec<[u64; 2]> = got
            .iter()
            .map(|p| [p[0].to_bits(), p[1].to_bits()])
            .collect();
        key.sort();
        mine.insert(key);
        area += m.areas[c];
    }
    assert_eq!(
        mine, polygons,
        "{name}: the cells are Gmsh's elements, each once"
    );
    assert!((area - 2.0).abs() < 1e-12, "{name}: area {area}");
}

#[test]
fn dense_tags_out_of_file_order_read_as_gmsh_reads_them() {
    for name in [
        "renumbered-41-ascii.msh",
        "renumbered-41-binary.msh",
        "renumbered-tri-41.msh",
        "resaved-41-ascii.msh",
        "resaved-41-binary.msh",
        "meshio-41-ascii.msh",
        "meshio-41-binary.msh",
        "parametric-41.msh",
    ] {
        same_cells_as_gmsh(name);
    }
    // the fixtures do what they are for: tags 1..N, not in file order
    let m = read("renumbered-41-ascii.msh");
    let mut tags = m.node_tags.clone();
    assert!(!tags.is_sorted());
    tags.sort();
    assert_eq!(tags, (1..=m.n_nodes() as u64).collect::<Vec<_>>());
    // a re-saved 2.2 file holds each cell of two groups twice: one cell
    let m = read("resaved-41-ascii.msh");
    assert_eq!(m.n_cells(), 35);
    assert_eq!(m.cell_set("clay").unwrap().cells.len(), 26);
    assert_eq!(m.cell_set("soil").unwrap().cells.len(), 35);
    assert!(
        m.notes.iter().any(|n| n.contains("26 elements repeat")),
        "{:?}",
        m.notes
    );
}

#[test]
fn old_formats_are_named_with_the_command_that_resaves_them() {
    for (name, what) in [
        ("msh1.msh", "MSH 1"),
        ("msh3.msh", "MSH 3"),
        ("msh40.msh", "MSH 4.0"),
    ] {
        let e = err_of(name, &std::fs::read(fixture(name)).unwrap());
        assert!(
            e.contains(&format!("{what} is not supported")) && e.contains("-save -format msh41"),
            "{name}: {e}"
        );
    }
}

#[test]
fn a_parametric_msh22_file_is_named_as_such_with_the_command_that_resaves_it() {
    let e = err_of(
        "parametric-22.msh",
        &std::fs::read(fixture("parametric-22.msh")).unwrap(),
    );
    assert!(
        e.contains("$ParametricNodes")
            && e.contains("Mesh.SaveParametric")
            && e.contains("-setnumber Mesh.SaveParametric 0"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
}

#[test]
fn suspicious_meshes_are_read_with_a_warning() {
    let m = read("saveall-22.msh");
    assert!(m.cell_sets.is_empty() && m.edge_sets.is_empty());
    assert!(
        m.warnings.len() == 1 && m.warnings[0].contains("Mesh.SaveAll"),
        "{:?}",
        m.warnings
    );
    let m = read("seam-41.msh");
    assert!(
        m.warnings.len() == 1 && m.warnings[0].contains("not fragmented"),
        "{:?}",
        m.warnings
    );
    // the seam is the line x = 1: 4 edges on the left, 5 on the right
    assert!(
        m.warnings[0].starts_with("9 cell edges"),
        "{}",
        m.warnings[0]
    );
    for name in [
        "mixed-41-ascii.msh",
        "mixed-22-binary.msh",
        "renumbered-41-ascii.msh",
    ] {
        assert!(read(name).warnings.is_empty(), "{name}");
    }
}

#[test]
fn adjacency_of_an_imported_mesh_is_consistent() {
    let m = read("mixed-22-binary.msh");
    let mut boundary = 0.0;
    for c in 0..m.n_cells() {
        let k = m.kinds[c].nodes();
        for e in 0..k {
            let nb = m.neighbours[c][e];
            if nb == mpm::mesh::NONE {
                let (a, b) = (
                    m.nodes[m.cells[c][e] as usize],
                    m.nodes[m.cells[c][(e + 1) % k] as usize],
                );
                boundary += (b[0] - a[0]).hypot(b[1] - a[1]);
                continue;
            }
            assert!(m.neighbours[nb as usize].contains(&(c as u32)));
        }
    }
    // the edges without a neighbour are exactly the perimeter of the 2 x 1 block
    assert!((boundary - 6.0f64).abs() < 1e-12, "{boundary}");
    for n in 0..m.n_nodes() {
        for &c in m.node_cells.row(n) {
            assert!(m.cells[c as usize].contains(&(n as u32)));
        }
    }
}

#[test]
fn unsupported_meshes_are_refused_with_what_is_supported() {
    let cases = [
        (
            "tri6-41.msh",
            "9-node quadrangle (quad9): supported 2D cells are 3-node triangles and 4-node quads",
        ),
        ("quad8-22.msh", "6-node triangle (tri6): supported 2D cells"),
        ("tet-41.msh", "this is a 3D mesh"),
        ("tilted-41.msh", "z is not constant"),
        ("partitioned-41.msh", "partitioned meshes are not supported"),
        ("partitioned-22.msh", "partitioned meshes are not supported"),
    ];
    for (name, want) in cases {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let e = err_of(name, &bytes);
        assert!(e.contains(want), "{name}: {e}");
    }
}

fn text(name: &str) -> String {
    std::fs::read_to_string(fixture(name)).unwrap()
}

#[test]
fn empty_and_garbage_files_are_errors() {
    assert!(err_of("e.msh", b"").contains("empty file"));
    assert!(err_of("e.msh", b"\n  \n").contains("empty file"));
    assert!(err_of("g.msh", b"hello world\n").contains("no $MeshFormat"));
    assert!(err_of("v.msh", b"$MeshFormat\n3.0 0 8\n$EndMeshFormat\n").contains("MSH 3"));
    assert!(
        err_of("v.msh", b"$MeshFormat\n5.2 0 8\n$EndMeshFormat\n")
            .contains("unsupported MSH version")
    );
    for name in ["mixed-41-ascii.msh", "mixed-22-ascii.msh"] {
        // a garbage token in place of a coordinate
        let t = text(name);
        let at = t.find("$Nodes").unwrap();
        let nodes_end = t.find("$EndNodes").unwrap();
        let mut bad = t.clone();
        let pos = at + (nodes_end - at) / 2;
        let pos = pos + bad[pos..].find(' ').unwrap() + 1;
        bad.replace_range(pos..pos + 1, "x@");
        let e = err_of(name, bad.as_bytes());
        assert!(e.contains("line"), "{name}: {e}");
    }
}

/// Found by tests/fuzz.rs: mshio panicked on these headers.
#[test]
fn headers_that_crashed_mshio_are_errors() {
    let t = text("mixed-41-ascii.msh");
    for bad in ["4.1 0 88", "4.1 0 3", "4.1 1 16", "4.1 0 999999999999"] {
        let e = err_of("h.msh", t.replacen("4.1 0 8", bad, 1).as_bytes());
        assert!(e.contains("data size"), "{bad}: {e}");
    }
}

#[test]
fn truncated_files_are_errors_at_every_length() {
    for name in [
        "mixed-41-ascii.msh",
        "mixed-41-binary.msh",
        "mixed-22-ascii.msh",
        "mixed-22-binary.msh",
    ] {
        let bytes = std::fs::read(fixture(name)).unwrap();
        let end = bytes.len() - b"$EndElements\n".len();
        // every cut up to the end of the elements must fail, none may panic
        for cut in (1..end).step_by(7) {
            let r = gmsh::parse(Path::new(name), &bytes[..cut]);
            if let Ok((m, _)) = r {
                panic!(
                    "{name} cut at {cut}/{}: accepted with {} cells",
                    bytes.len(),
                    m.n_cells()
                );
            }
        }
    }
}

#[test]
fn missing_node_references_are_errors_naming_both_tags() {
    // 4.1: a triangle's node 137 becomes 99999
    let t = text("mixed-41-ascii.msh");
    let els = t.find("$Elements").unwrap();
    let tri_block = els + t[els..].find("2 2 2 ").unwrap();
    let line_start = tri_block + t[tri_block..].find('\n').unwrap() + 1;
    let line_end = line_start + t[line_start..].find('\n').unwrap();
    let line = &t[line_start..line_end];
    let mut parts: Vec<&str> = line.split_whitespace().collect();
    let elem = parts[0].to_string();
    parts[2] = "99999";
    let mut bad = t.clone();
    bad.replace_range(line_start..line_end, &parts.join(" "));
    let e = err_of("m41.msh", bad.as_bytes());
    assert!(
        e.contains(&format!("element {elem} references node 99999")),
        "{e}"
    );

    let t = text("mixed-22-ascii.msh");
    let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
    let i = lines
        .iter()
        .position(|l| l.split_whitespace().nth(1) == Some("2") && l.split_whitespace().count() == 8)
        .unwrap();
    let mut parts: Vec<String> = lines[i].split_whitespace().map(str::to_string).collect();
    parts[6] = "4242".into();
    let elem = parts[0].clone();
    lines[i] = parts.join(" ");
    let e = err_of("m22.msh", lines.join("\n").as_bytes());
    assert!(
        e.contains(&format!("element {elem} references node 4242")),
        "{e}"
    );
}

#[test]
fn header_counts_larger_than_the_data_are_errors() {
    // 4.1: the node section header claims one more node
    let t = text("mixed-41-ascii.msh");
    let bad = t.replacen("$Nodes\n15 32 17 327", "$Nodes\n15 33 17 327", 1);
    assert_ne!(bad, t);
    let e = err_of("n41.msh", bad.as_bytes());
    assert!(e.contains("header says 33 nodes"), "{e}");
    let els = t.find("$Elements\n").unwrap() + "$Elements\n".len();
    let line_end = els + t[els..].find('\n').unwrap();
    let mut parts: Vec<String> = t[els..line_end]
        .split_whitespace()
        .map(str::to_string)
        .collect();
    parts[1] = (parts[1].parse::<u64>().unwrap() + 5).to_string();
    let mut bad = t.clone();
    bad.replace_range(els..line_end, &parts.join(" "));
    let e = err_of("e41.msh", bad.as_bytes());
    assert!(e.contains("elements, the blocks hold"), "{e}");

    // 2.2: counts larger than the data run into the end tag
    let t = text("mixed-22-ascii.msh");
    let bad = t.replacen("$Nodes\n32\n", "$Nodes\n40\n", 1);
    let e = err_of("n22.msh", bad.as_bytes());
    assert!(e.contains("$Nodes") && e.contains("$EndNodes"), "{e}");
    let bad = t.replacen("$Elements\n71\n", "$Elements\n90\n", 1);
    assert_ne!(bad, t);
    let e = err_of("e22.msh", bad.as_bytes());
    assert!(e.contains("$Elements"), "{e}");
}

#[test]
fn physical_names_are_read_and_unnamed_groups_get_their_number() {
    let t = text("mixed-22-ascii.msh");
    let start = t.find("$PhysicalNames").unwrap();
    let end = t.find("$EndPhysicalNames").unwrap() + "$EndPhysicalNames\n".len();
    let mut bare = t.clone();
    bare.replace_range(start..end, "");
    let (m, _) = gmsh::parse(Path::new("bare.msh"), bare.as_bytes()).unwrap();
    let names: Vec<&str> = m.group_names().into_iter().map(|g| g.1).collect();
    assert!(names.iter().all(|n| n.parse::<u32>().is_ok()), "{names:?}");
    assert_eq!(names.len(), 5);
    let named = read("mixed-22-ascii.msh");
    assert!(named.cell_set("soil").is_some() && named.edge_set("symmetry").is_some());
}
