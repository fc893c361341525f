//! TEST GOAL: VTK input and output round-trip. `output::vtk::write_vtu` writes a mesh with point
//! and cell fields that `mesh::vtk::read` reads back with the same nodes, cells and cell groups;
//! `mesh::vtk::read` reads the VTK flavours listed in its module docs (legacy ASCII 4.2 and 5.1,
//! legacy binary big-endian, XML ascii, XML inline binary with UInt32/UInt64 headers, XML appended
//! base64, XML zlib) and rejects malformed files with an error naming the file and never a panic;
//! a failed write leaves neither the target nor a temporary file behind; `write_pvd` writes a
//! ParaView collection.
//!
//! SETUP: every test writes into its own fresh directory under the system temp dir. Files other
//! than fpz's own output are built byte by byte in the test (a small base64 encoder is included)
//! or read from the hand-written fixture `tests/data/legacy_ascii_groups.vtk`.
//!
//! REFERENCES: VTK file formats, <https://docs.vtk.org/en/latest/design_documents/VTKFileFormats.html>
//! (legacy layout, XML DataArray binary header `[n bytes]` and compressed header
//! `[nb][nu][np][nc_1..nc_nb]`, cell type codes: vertex 1, line 3, triangle 5, quad 9,
//! quadratic triangle 22); ParaView collection (`.pvd`) format, as read by ParaView's
//! `vtkPVDReader`. The meshio side is checked by `validation/io/meshio_read.py`.

use std::fs;
use std::path::Path;

use fpz::error::Error;
use fpz::mesh::{vtk::read, Cell, CellKind, Groups, Mesh};
use fpz::output::vtk::{group_ids, write_pvd, write_vtu, Attribute, Field};

mod common;
use common::scratch::scratch_dir;

fn dir_entries(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn cell(kind: CellKind, nodes: &[usize]) -> Cell {
    Cell {
        kind,
        nodes: nodes.to_vec(),
    }
}

/// Two triangles and a quad, split along x = 1 by an interface cell with twin nodes 6, 7
/// (twins of 1, 4); one triangle is in no block.
///
/// ```text
///  3 ---- 4|7 ---- 5
///  |  T  / | |  Q  |
///  | / T   | |     |
///  0 ---- 1|6 ---- 2
/// ```
fn sample_mesh() -> Mesh {
    let nodes = vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [2.0, 0.0],
        [0.0, 1.0],
        [1.0, 1.0],
        [2.0, 1.0],
        [1.0, 0.0],
        [1.0, 1.0],
    ];
    let cells = vec![
        cell(CellKind::Tri3, &[0, 1, 4]),
        cell(CellKind::Tri3, &[0, 4, 3]),
        cell(CellKind::Quad4, &[6, 2, 5, 7]),
        // minus face 1 → 4, plus face 6 → 7 (twins of 1 and 4)
        cell(CellKind::Interface4, &[1, 4, 6, 7]),
    ];
    let mut groups = Groups::default();
    groups.cells.insert("bulk_left".into(), vec![0]);
    groups.cells.insert("bulk_right".into(), vec![2]);
    groups.cells.insert("crack path".into(), vec![3]);
    Mesh {
        nodes,
        cells,
        groups,
    }
}

fn sample_fields(m: &Mesh) -> (Vec<Field>, Vec<Field>) {
    let n = m.nodes.len();
    let c = m.cells.len();
    let point = vec![
        Field::new(
            "displacement",
            Attribute::Vectors((0..n).map(|i| [i as f64 * 0.1, -(i as f64)]).collect()),
        ),
        Field::new("temperature", Attribute::Scalars(vec![20.5; n])),
    ];
    let cell = vec![
        Field::new(
            "damage",
            Attribute::Scalars((0..c).map(|i| i as f64 / 4.0).collect()),
        ),
        Field::new(
            "stress",
            Attribute::Tensor2((0..c).map(|i| [i as f64, 2.0, -0.5]).collect()),
        ),
        Field::new("material", Attribute::Ints(vec![7; c])),
    ];
    (point, cell)
}

#[test]
fn vtu_roundtrip_nodes_cells_groups() {
    let d = scratch_dir("roundtrip");
    let p = d.join("out.vtu");
    let m = sample_mesh();
    let (pf, cf) = sample_fields(&m);
    write_vtu(&p, &m, &pf, &cf).unwrap();
    assert_eq!(dir_entries(&d), vec!["out.vtu".to_string()]);

    let back = read(&p).unwrap();
    assert_eq!(
        back.nodes, m.nodes,
        "coordinates are written as Float64: exact"
    );
    assert_eq!(back.cells.len(), 4);
    assert_eq!(back.cells[0], m.cells[0]);
    assert_eq!(back.cells[1], m.cells[1]);
    assert_eq!(back.cells[2], m.cells[2]);
    // Interface4 [m0, m1, p0, p1] is written as the quad [m0, m1, p1, p0], read back as Quad4.
    assert_eq!(back.cells[3], cell(CellKind::Quad4, &[1, 4, 7, 6]));
    // Block names survive through the fpz:group_names comment; cell 1 is in no block.
    assert_eq!(back.groups.cells, m.groups.cells);
    assert!(back.groups.edges.is_empty() && back.groups.nodes.is_empty());
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn vtu_is_zlib_binary_with_expected_arrays() {
    let d = scratch_dir("arrays");
    let p = d.join("out.vtu");
    let m = sample_mesh();
    let (pf, cf) = sample_fields(&m);
    write_vtu(&p, &m, &pf, &cf).unwrap();
    let s = fs::read_to_string(&p).unwrap();
    assert!(s.contains("type=\"UnstructuredGrid\""));
    assert!(s.contains("compressor=\"vtkZLibDataCompressor\""));
    assert!(!s.contains("LZ4"));
    assert!(!s.contains("format=\"ascii\"") && !s.contains("appended"));
    let array = |name: &str| -> String {
        let i = s
            .find(&format!("Name=\"{name}\""))
            .unwrap_or_else(|| panic!("no array {name}"));
        let start = s[..i].rfind("<DataArray").unwrap();
        let end = i + s[i..].find('>').unwrap();
        s[start..end].to_string()
    };
    assert!(array("displacement").contains("NumberOfComponents=\"3\""));
    assert!(array("displacement").contains("Float64"));
    assert!(array("stress").contains("NumberOfComponents=\"9\""));
    assert!(array("material").contains("Int32"));
    assert!(array("group_id").contains("Int32"));
    assert!(!array("damage").contains("NumberOfComponents"));
    assert!(s.contains("<!-- fpz:group_names 0=bulk_left 1=bulk_right 2=crack%20path -->"));
    let (ids, names) = group_ids(&m);
    assert_eq!(ids, vec![0, -1, 1, 2]);
    assert_eq!(names, vec!["bulk_left", "bulk_right", "crack path"]);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn vtu_large_mesh_roundtrip_multi_block_and_block_multiple() {
    // 4096 nodes → 98304 point bytes = 3 × 32 KiB exactly: three full blocks, "last block
    // size" 0 as the VTK format defines it; 4097 nodes → a partial last block.
    for n in [4096usize, 4097] {
        let d = scratch_dir("large");
        let p = d.join("big.vtu");
        let nodes: Vec<[f64; 2]> = (0..n).map(|i| [i as f64, (i % 7) as f64 * 0.5]).collect();
        let cells = (0..n - 2)
            .map(|i| cell(CellKind::Tri3, &[i, i + 1, i + 2]))
            .collect();
        let m = Mesh {
            nodes,
            cells,
            groups: Groups::default(),
        };
        let u = Field::new("u", Attribute::Vectors(vec![[1.0, 2.0]; n]));
        write_vtu(&p, &m, &[u], &[]).unwrap();
        let s = fs::read_to_string(&p).unwrap();
        assert!(s.contains("vtkZLibDataCompressor"), "n = {n}");
        let back = read(&p).unwrap();
        assert_eq!(back.nodes, m.nodes);
        assert_eq!(back.cells, m.cells);
        fs::remove_dir_all(&d).unwrap();
    }
}

#[test]
fn empty_mesh_roundtrip() {
    let d = scratch_dir("empty");
    let p = d.join("empty.vtu");
    write_vtu(&p, &Mesh::default(), &[], &[]).unwrap();
    assert_eq!(read(&p).unwrap(), Mesh::default());
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn wrong_field_length_is_error_and_leaves_no_file() {
    let d = scratch_dir("wronglen");
    let p = d.join("bad.vtu");
    let m = sample_mesh();
    let short = Field::new("u", Attribute::Vectors(vec![[0.0, 0.0]; 3]));
    match write_vtu(&p, &m, &[short], &[]) {
        Err(Error::Input(msg)) => {
            assert!(msg.contains("bad.vtu") && msg.contains("`u`"), "{msg}");
            assert!(msg.contains('3') && msg.contains('8'), "{msg}");
        }
        other => panic!("expected Error::Input, got {other:?}"),
    }
    let long = Field::new("d", Attribute::Scalars(vec![0.0; 5]));
    assert!(matches!(
        write_vtu(&p, &m, &[], &[long]),
        Err(Error::Input(_))
    ));
    assert!(!p.exists());
    assert!(
        dir_entries(&d).is_empty(),
        "left behind: {:?}",
        dir_entries(&d)
    );

    // A failed write over an existing file leaves the old file intact.
    write_vtu(&p, &m, &[], &[]).unwrap();
    let before = fs::read(&p).unwrap();
    let bad = Field::new("d", Attribute::Ints(vec![1]));
    assert!(write_vtu(&p, &m, &[], &[bad]).is_err());
    assert_eq!(fs::read(&p).unwrap(), before);
    assert_eq!(dir_entries(&d), vec!["bad.vtu".to_string()]);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn legacy_ascii_fixture_reads_with_groups() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/legacy_ascii_groups.vtk");
    let m = read(&p).unwrap();
    assert_eq!(m.nodes.len(), 6);
    assert_eq!(m.nodes[5], [2.0, 1.0]);
    assert_eq!(
        m.cells,
        vec![
            cell(CellKind::Tri3, &[0, 1, 4]),
            cell(CellKind::Tri3, &[0, 4, 3]),
            cell(CellKind::Quad4, &[1, 2, 5, 4]),
        ]
    );
    assert_eq!(m.groups.cells.get("group_1"), Some(&vec![0, 1]));
    assert_eq!(m.groups.cells.get("group_2"), Some(&vec![2]));
    assert_eq!(m.groups.edges.get("group_10"), Some(&vec![[0, 1], [1, 2]]));
    assert_eq!(m.groups.nodes.get("group_20"), Some(&vec![5]));
    assert_eq!(
        m.groups.cells.len() + m.groups.edges.len() + m.groups.nodes.len(),
        4
    );
}

#[test]
fn legacy_ascii_v51_offsets_connectivity_reads() {
    let d = scratch_dir("v51");
    let p = d.join("v51.vtk");
    fs::write(
        &p,
        "# vtk DataFile Version 5.1\nv5.1 layout as VTK 9 writes it\nASCII\n\
         DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n0 0 0 1 0 0 1 1 0 0 1 0\n\
         CELLS 3 4\nOFFSETS vtktypeint64\n0 3 4\nCONNECTIVITY vtktypeint64\n0 1 2 3\n\
         CELL_TYPES 2\n5\n1\n",
    )
    .unwrap();
    let m = read(&p).unwrap();
    assert_eq!(m.nodes.len(), 4);
    assert_eq!(m.cells, vec![cell(CellKind::Tri3, &[0, 1, 2])]);
    assert_eq!(m.groups.nodes.get("vertices"), Some(&vec![3]));

    // As meshio 5.3.5 writes it: cell data as a FIELD array typed `vtktypeint64`.
    let p = d.join("meshio51.vtk");
    fs::write(
        &p,
        "# vtk DataFile Version 5.1\nwritten by meshio v5.3.5\nASCII\n\
         DATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n0 0 0 1 0 0 1 1 0 0 1 0\n\
         CELLS 4 6\nOFFSETS vtktypeint64\n0\n3\n5\n6\nCONNECTIVITY vtktypeint64\n0\n1\n2\n0\n1\n3\n\
         CELL_TYPES 3\n5\n3\n1\n\
         POINT_DATA 4\nFIELD FieldData 1\nu 3 4 double\n0 0 0 0 0 0 0 0 0 0 0 0\n\
         CELL_DATA 3\nFIELD FieldData 1\ngmsh:physical 1 3 vtktypeint64\n4 5 6\n",
    )
    .unwrap();
    let m = read(&p).unwrap();
    assert_eq!(m.cells, vec![cell(CellKind::Tri3, &[0, 1, 2])]);
    assert_eq!(m.groups.cells.get("group_4"), Some(&vec![0]));
    assert_eq!(m.groups.edges.get("group_5"), Some(&vec![[0, 1]]));
    assert_eq!(m.groups.nodes.get("group_6"), Some(&vec![3]));
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn legacy_binary_big_endian_reads() {
    let d = scratch_dir("legbin");
    let p = d.join("bin.vtk");
    let mut b: Vec<u8> = Vec::new();
    b.extend_from_slice(
        b"# vtk DataFile Version 3.0\nbinary big-endian\nBINARY\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n",
    );
    for v in [
        0.0f64, 0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 1.5, 0.0, 0.0, 1.5, 0.0,
    ] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    b.extend_from_slice(b"\nCELLS 1 5\n");
    for v in [4i32, 0, 1, 2, 3] {
        b.extend_from_slice(&v.to_be_bytes());
    }
    b.extend_from_slice(b"\nCELL_TYPES 1\n");
    b.extend_from_slice(&9i32.to_be_bytes());
    b.extend_from_slice(b"\nCELL_DATA 1\nSCALARS CellEntityIds int 1\nLOOKUP_TABLE default\n");
    b.extend_from_slice(&3i32.to_be_bytes());
    b.push(b'\n');
    fs::write(&p, &b).unwrap();
    let m = read(&p).unwrap();
    assert_eq!(
        m.nodes,
        vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.5], [0.0, 1.5]]
    );
    assert_eq!(m.cells, vec![cell(CellKind::Quad4, &[0, 1, 2, 3])]);
    assert_eq!(m.groups.cells.get("group_3"), Some(&vec![0]));
    fs::remove_dir_all(&d).unwrap();
}

// ---- hand-built XML flavours ------------------------------------------------------------

fn b64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for ch in data.chunks(3) {
        let n = ch.len();
        let v = (ch[0] as u32) << 16
            | (*ch.get(1).unwrap_or(&0) as u32) << 8
            | *ch.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= n {
                s.push(T[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

fn le_f64(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn le_i64(v: &[i64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// One triangle; `arrays` renders (points, connectivity, offsets, types) `DataArray` elements.
fn unit_triangle_vtu(header: &str, extra: &str, arrays: [String; 4]) -> String {
    let [pts, conn, offs, types] = arrays;
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
         byte_order=\"LittleEndian\" {header}>\n<UnstructuredGrid>\n\
         <Piece NumberOfPoints=\"3\" NumberOfCells=\"1\">\n<Points>\n{pts}\n</Points>\n\
         <Cells>\n{conn}\n{offs}\n{types}\n</Cells>\n</Piece>\n</UnstructuredGrid>\n{extra}</VTKFile>\n"
    )
}

const TRI_XYZ: [f64; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

fn expect_unit_triangle(p: &Path) {
    let m = read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert_eq!(m.nodes, vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    assert_eq!(m.cells, vec![cell(CellKind::Tri3, &[0, 1, 2])]);
}

fn ascii_arrays(conn: &str, types: &str) -> [String; 4] {
    [
        "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 0</DataArray>".into(),
        format!("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">{conn}</DataArray>"),
        "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">3</DataArray>".into(),
        format!("<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">{types}</DataArray>"),
    ]
}

#[test]
fn xml_ascii_reads() {
    let d = scratch_dir("xmlascii");
    let p = d.join("a.vtu");
    fs::write(&p, unit_triangle_vtu("", "", ascii_arrays("0 1 2", "5"))).unwrap();
    expect_unit_triangle(&p);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn xml_inline_binary_uncompressed_uint32_and_uint64_headers_read() {
    let d = scratch_dir("xmlbin");
    for (hdr, hsize) in [
        ("header_type=\"UInt32\"", 4usize),
        ("header_type=\"UInt64\"", 8),
    ] {
        let enc = |payload: Vec<u8>| {
            let mut v = (payload.len() as u64).to_le_bytes()[..hsize].to_vec();
            v.extend(payload);
            b64(&v)
        };
        let arrays = [
            format!(
                "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">{}</DataArray>",
                enc(le_f64(&TRI_XYZ))
            ),
            format!(
                "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">{}</DataArray>",
                enc(le_i64(&[0, 1, 2]))
            ),
            format!(
                "<DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">{}</DataArray>",
                enc(le_i64(&[3]))
            ),
            format!(
                "<DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">{}</DataArray>",
                enc(vec![5u8])
            ),
        ];
        let p = d.join(format!("b{hsize}.vtu"));
        fs::write(&p, unit_triangle_vtu(hdr, "", arrays)).unwrap();
        expect_unit_triangle(&p);
    }
    fs::remove_dir_all(&d).unwrap();
}

/// Appended data: `(header attributes, AppendedData element, per-array offsets)`.
fn appended(raw: bool) -> String {
    let blocks: Vec<Vec<u8>> = vec![
        le_f64(&TRI_XYZ),
        le_i64(&[0, 1, 2]),
        le_i64(&[3]),
        vec![5u8],
    ];
    let mut data: Vec<u8> = Vec::new();
    let mut offsets = Vec::new();
    let mut text = String::new();
    for blk in &blocks {
        let mut v = (blk.len() as u64).to_le_bytes().to_vec();
        v.extend_from_slice(blk);
        if raw {
            offsets.push(data.len());
            data.extend(v);
        } else {
            offsets.push(text.len());
            text.push_str(&b64(&v));
        }
    }
    let payload = if raw {
        String::from_utf8_lossy(&data).into_owned()
    } else {
        text
    };
    let enc = if raw { "raw" } else { "base64" };
    let arrays = [
        format!("<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/>", offsets[0]),
        format!("<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>", offsets[1]),
        format!("<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>", offsets[2]),
        format!("<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/>", offsets[3]),
    ];
    unit_triangle_vtu(
        "header_type=\"UInt64\"",
        &format!("<AppendedData encoding=\"{enc}\">\n_{payload}\n</AppendedData>\n"),
        arrays,
    )
}

#[test]
fn xml_appended_base64_reads() {
    let d = scratch_dir("appb64");
    let p = d.join("app.vtu");
    fs::write(&p, appended(false)).unwrap();
    expect_unit_triangle(&p);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn xml_appended_raw_is_an_error_not_a_panic() {
    let d = scratch_dir("appraw");
    let p = d.join("raw.vtu");
    fs::write(&p, appended(true)).unwrap();
    let e = read(&p).unwrap_err().to_string();
    assert!(e.contains("raw.vtu"), "{e}");
    fs::remove_dir_all(&d).unwrap();
}

// ---- malformed files ----------------------------------------------------------------------

fn assert_err_names_file(p: &Path, also: &[&str]) -> String {
    let e = match read(p) {
        Ok(m) => panic!("{} read as {m:?}", p.display()),
        Err(e) => e.to_string(),
    };
    assert!(e.contains(&p.display().to_string()), "{e}");
    for a in also {
        assert!(e.contains(a), "`{a}` missing in: {e}");
    }
    e
}

#[test]
fn truncated_xml_is_error_naming_file() {
    let d = scratch_dir("trunc");
    let good = d.join("good.vtu");
    let m = sample_mesh();
    let (pf, cf) = sample_fields(&m);
    write_vtu(&good, &m, &pf, &cf).unwrap();
    let bytes = fs::read(&good).unwrap();
    for frac in [0.3, 0.5, 0.9] {
        let p = d.join(format!("trunc{}.vtu", (frac * 10.0) as u32));
        fs::write(&p, &bytes[..(bytes.len() as f64 * frac) as usize]).unwrap();
        assert_err_names_file(&p, &[]);
    }
    // Truncated inside a base64 payload of a zlib array, but with the XML closed again.
    let s = String::from_utf8(bytes).unwrap();
    let i = s.find("format=\"binary\"").unwrap();
    let j = i + s[i..].find('>').unwrap() + 1;
    let k = j + s[j..].find('<').unwrap();
    let cut = format!("{}{}{}", &s[..j], &s[j..j + (k - j) / 3], &s[k..]);
    let p = d.join("cutb64.vtu");
    fs::write(&p, cut).unwrap();
    assert_err_names_file(&p, &[]);
    let p = d.join("empty.vtu");
    fs::write(&p, "").unwrap();
    assert_err_names_file(&p, &[]);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn out_of_range_node_is_error_naming_file_and_cell() {
    let d = scratch_dir("oor");
    let p = d.join("oor.vtu");
    fs::write(&p, unit_triangle_vtu("", "", ascii_arrays("0 1 7", "5"))).unwrap();
    assert_err_names_file(&p, &["cell 0", "node 7"]);
    let p = d.join("oor.vtk");
    fs::write(
        &p,
        "# vtk DataFile Version 2.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 float\n\
         0 0 0 1 0 0 0 1 0\nCELLS 2 8\n3 0 1 2\n3 0 2 3\nCELL_TYPES 2\n5 5\n",
    )
    .unwrap();
    assert_err_names_file(&p, &["cell 1", "node 3"]);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn unknown_cell_type_22_is_error_naming_file_cell_and_type() {
    let d = scratch_dir("type22");
    let p = d.join("quadtri.vtk");
    fs::write(
        &p,
        "# vtk DataFile Version 2.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 6 float\n\
         0 0 0 1 0 0 0 1 0 0.5 0 0 0.5 0.5 0 0 0.5 0\nCELLS 2 10\n2 0 1\n6 0 1 2 3 4 5\n\
         CELL_TYPES 2\n3\n22\n",
    )
    .unwrap();
    assert_err_names_file(&p, &["cell 1", "22"]);
    let p = d.join("quadtri.vtu");
    let mut a = ascii_arrays("0 1 2", "22");
    a[2] = "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">3</DataArray>".into();
    fs::write(&p, unit_triangle_vtu("", "", a)).unwrap();
    assert_err_names_file(&p, &["cell 0", "22"]);
    fs::remove_dir_all(&d).unwrap();
}

#[test]
fn nan_coordinates_wrong_counts_and_garbage_are_errors() {
    let d = scratch_dir("misc");
    let p = d.join("nan.vtk");
    fs::write(
        &p,
        "# vtk DataFile Version 2.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 double\n\
         0 0 0 nan 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n5\n",
    )
    .unwrap();
    let e = read(&p).unwrap_err().to_string();
    assert!(e.contains("nan.vtk"), "{e}");

    // NaN in an XML file, which vtkio parses: rejected by fpz with the point index.
    let p = d.join("nan.vtu");
    let mut a = ascii_arrays("0 1 2", "5");
    a[0] = "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 NaN 0</DataArray>".into();
    fs::write(&p, unit_triangle_vtu("", "", a)).unwrap();
    assert_err_names_file(&p, &["point 2"]);

    // POINTS says 4 but only 3 are given.
    let p = d.join("count.vtk");
    fs::write(
        &p,
        "# vtk DataFile Version 2.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n\
         0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n5\n",
    )
    .unwrap();
    assert_err_names_file(&p, &[]);

    // CELL_TYPES count differs from CELLS count.
    let p = d.join("types.vtk");
    fs::write(
        &p,
        "# vtk DataFile Version 2.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 float\n\
         0 0 0 1 0 0 0 1 0\nCELLS 1 4\n3 0 1 2\nCELL_TYPES 2\n5\n5\n",
    )
    .unwrap();
    assert_err_names_file(&p, &[]);

    // A triangle with 4 nodes.
    let p = d.join("tri4.vtu");
    let mut a = ascii_arrays("0 1 2 0", "5");
    a[2] = "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">4</DataArray>".into();
    fs::write(&p, unit_triangle_vtu("", "", a)).unwrap();
    assert_err_names_file(&p, &["cell 0"]);

    // Not VTK at all; a file that does not exist.
    let p = d.join("junk.vtk");
    fs::write(&p, "hello\n").unwrap();
    assert!(matches!(read(&p), Err(Error::Parse { .. })));
    let p = d.join("missing.vtu");
    assert!(matches!(read(&p), Err(Error::Io { .. })));
    fs::remove_dir_all(&d).unwrap();
}

// ---- pvd --------------------------------------------------------------------------------

#[test]
fn pvd_lists_entries_in_order_atomically() {
    let d = scratch_dir("pvd");
    let p = d.join("run.pvd");
    let entries = vec![
        (0.0, "run_0000.vtu".to_string()),
        (0.5, "steps/run_0001.vtu".to_string()),
        (1.0, "a&b.vtu".to_string()),
    ];
    write_pvd(&p, &entries).unwrap();
    let s = fs::read_to_string(&p).unwrap();
    assert!(s.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""));
    let lines: Vec<&str> = s.lines().filter(|l| l.contains("<DataSet")).collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[0].contains("timestep=\"0\"") && lines[0].contains("file=\"run_0000.vtu\""));
    assert!(lines[1].contains("timestep=\"0.5\"") && lines[1].contains("steps/run_0001.vtu"));
    assert!(lines[2].contains("file=\"a&amp;b.vtu\""));
    assert!(s.trim_end().ends_with("</VTKFile>"));
    assert_eq!(dir_entries(&d), vec!["run.pvd".to_string()]);
    assert!(write_pvd(&p, &[(f64::NAN, "x.vtu".into())]).is_err());
    assert_eq!(fs::read_to_string(&p).unwrap(), s);
    assert_eq!(dir_entries(&d), vec!["run.pvd".to_string()]);
    fs::remove_dir_all(&d).unwrap();
}
