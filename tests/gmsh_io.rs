// TEST GOAL
//   The Gmsh reader (`fpz::mesh::gmsh::read`, MSH 4.1 ASCII and binary, MSH 2.2 ASCII) and
//   writer (`write`, `write_binary`, MSH 4.1) keep nodes, cells and named groups exactly:
//   the three formats of one small mesh give the same `Mesh`; sparse, permuted node tags are
//   mapped through the tags (each cell's coordinates are checked); write → read round trips
//   are exact; malformed files give an `Err` naming the file and the right line (or byte),
//   and no input, truncated or corrupted, makes the reader panic.
//
// SETUP
//   Fixtures in tests/data/ (the same 8-node mesh: 2 quads, 2 triangles, 3 point elements,
//   3 line elements; physical groups load/support (points), ligament + one unnamed (curves),
//   bulk/tip (surfaces, the triangles in both)):
//     gmsh_small_41.msh       hand-written 4.1 ASCII
//     gmsh_small_41_bin.msh   the same, re-saved as 4.1 binary by Gmsh 4.15.2 (Python `gmsh`
//                             package, Mesh.Binary=1), committed bytes; it also holds the
//                             empty node blocks Gmsh writes for point and curve entities
//     gmsh_small_22.msh       hand-written 2.2 ASCII (triangles repeated for the second
//                             physical group, as Gmsh does)
//     gmsh_small_22_by_gmsh.msh  the same mesh saved as 2.2 by Gmsh 4.15.2 (it writes the
//                             triangles before the quads)
//     gmsh_permuted_41.msh    the same geometry with sparse node tags (3 … 100000) listed in
//                             permuted order, element blocks in reverse order
//   Malformed variants are made in the test by editing one line of a fixture, and written to
//   a directory under CARGO_TARGET_TMPDIR.
//
// REFERENCES
//   Gmsh reference manual, section "MSH file format" (4.1, and legacy 2.2); element types
//   1 (2-node line), 2 (3-node triangle), 3 (4-node quadrangle), 9 (6-node triangle),
//   15 (point).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fpz::mesh::gmsh;
use fpz::mesh::{Cell, CellKind, Groups, Mesh};

mod common;
use common::scratch::scratch_dir;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn cell(kind: CellKind, nodes: &[usize]) -> Cell {
    Cell {
        kind,
        nodes: nodes.to_vec(),
    }
}

/// The mesh every `gmsh_small_*` fixture describes (0-based nodes = tags − 1).
fn expected_small() -> Mesh {
    let nodes = vec![
        [0.0, 0.0],
        [1.0, 0.0],
        [2.0, 0.0],
        [0.0, 1.0],
        [1.0, 1.0],
        [2.0, 1.0],
        [3.0, 0.0],
        [3.0, 1.0],
    ];
    let cells = vec![
        cell(CellKind::Quad4, &[0, 1, 4, 3]),
        cell(CellKind::Quad4, &[1, 2, 5, 4]),
        cell(CellKind::Tri3, &[2, 6, 7]),
        cell(CellKind::Tri3, &[2, 7, 5]),
    ];
    let mut groups = Groups::default();
    groups.nodes.insert("load".into(), vec![4]);
    groups.nodes.insert("support".into(), vec![0, 6]);
    groups.edges.insert("ligament".into(), vec![[1, 4]]);
    groups
        .edges
        .insert("physical_4".into(), vec![[0, 1], [1, 2]]);
    groups.cells.insert("bulk".into(), vec![0, 1, 2, 3]);
    groups.cells.insert("tip".into(), vec![2, 3]);
    Mesh {
        nodes,
        cells,
        groups,
    }
}

#[test]
fn three_formats_give_the_same_mesh() {
    let want = expected_small();
    let a41 = gmsh::read(&data("gmsh_small_41.msh")).unwrap();
    let b41 = gmsh::read(&data("gmsh_small_41_bin.msh")).unwrap();
    let a22 = gmsh::read(&data("gmsh_small_22.msh")).unwrap();
    assert_eq!(a41, want, "4.1 ASCII");
    assert_eq!(b41, want, "4.1 binary (written by Gmsh)");
    assert_eq!(a22, want, "2.2 ASCII");
}

#[test]
fn gmsh_written_22_merges_repeated_cells_into_several_groups() {
    // Gmsh writes the triangles first, each twice (once per physical group, new tags).
    let m = gmsh::read(&data("gmsh_small_22_by_gmsh.msh")).unwrap();
    let mut want = expected_small();
    want.cells.rotate_left(2);
    want.groups.cells.insert("tip".into(), vec![0, 1]);
    assert_eq!(m, want);
}

#[test]
fn permuted_sparse_tags_give_the_right_connectivity() {
    let m = gmsh::read(&data("gmsh_permuted_41.msh")).unwrap();
    // Nodes keep file order: tags 77 3 907 5000 8 100000 12 41.
    assert_eq!(
        m.nodes,
        vec![
            [1.0, 1.0],
            [0.0, 1.0],
            [0.0, 0.0],
            [2.0, 0.0],
            [3.0, 1.0],
            [2.0, 1.0],
            [1.0, 0.0],
            [3.0, 0.0]
        ]
    );
    let coords = |c: &Cell| -> Vec<[f64; 2]> { c.nodes.iter().map(|&n| m.nodes[n]).collect() };
    // Element blocks are in reverse order in the file: triangles first.
    let want: Vec<(CellKind, Vec<[f64; 2]>)> = vec![
        (CellKind::Tri3, vec![[2.0, 0.0], [3.0, 0.0], [3.0, 1.0]]),
        (CellKind::Tri3, vec![[2.0, 0.0], [3.0, 1.0], [2.0, 1.0]]),
        (
            CellKind::Quad4,
            vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        ),
        (
            CellKind::Quad4,
            vec![[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]],
        ),
    ];
    assert_eq!(m.cells.len(), want.len());
    for (i, (c, (kind, xy))) in m.cells.iter().zip(&want).enumerate() {
        assert_eq!(c.kind, *kind, "cell {i}");
        assert_eq!(&coords(c), xy, "cell {i} coordinates");
    }
    let at = |n: usize| m.nodes[n];
    assert_eq!(
        m.groups.nodes["load"]
            .iter()
            .map(|&n| at(n))
            .collect::<Vec<_>>(),
        vec![[1.0, 1.0]]
    );
    assert_eq!(
        m.groups.nodes["support"]
            .iter()
            .map(|&n| at(n))
            .collect::<Vec<_>>(),
        vec![[3.0, 0.0], [0.0, 0.0]]
    );
    let edges = |g: &str| -> Vec<[[f64; 2]; 2]> {
        m.groups.edges[g]
            .iter()
            .map(|&[a, b]| [at(a), at(b)])
            .collect()
    };
    assert_eq!(edges("ligament"), vec![[[1.0, 0.0], [1.0, 1.0]]]);
    assert_eq!(
        edges("physical_4"),
        vec![[[0.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [2.0, 0.0]]]
    );
    assert_eq!(m.groups.cells["bulk"], vec![0, 1, 2, 3]);
    assert_eq!(m.groups.cells["tip"], vec![0, 1]);
}

/// A mesh exercising the writer: interleaved kinds, overlapping cell blocks, a cell in no
/// block, an empty group of each dimension, a node in two node sets, awkward numbers.
fn rich_mesh() -> Mesh {
    let nodes = vec![
        [0.0, 0.0],
        [0.1, 0.0],
        [1.0 / 3.0, 1e-300],
        [0.0, 2.5e17],
        [-0.0, -7.125],
        [123456.789, 1e-7],
    ];
    let cells = vec![
        cell(CellKind::Tri3, &[0, 1, 3]),
        cell(CellKind::Quad4, &[0, 1, 2, 3]),
        cell(CellKind::Quad4, &[1, 2, 5, 4]),
        cell(CellKind::Tri3, &[4, 5, 3]),
        cell(CellKind::Tri3, &[2, 4, 0]),
        cell(CellKind::Tri3, &[5, 3, 1]),
    ];
    let mut groups = Groups::default();
    groups.nodes.insert("a".into(), vec![3, 1]);
    groups.nodes.insert("b".into(), vec![1]);
    groups.nodes.insert("empty nodes".into(), vec![]);
    groups
        .edges
        .insert("crack path".into(), vec![[0, 1], [1, 2], [2, 1]]);
    groups.edges.insert("none".into(), vec![]);
    groups.cells.insert("all".into(), vec![0, 1, 2, 3, 5]);
    groups.cells.insert("tris".into(), vec![0, 3, 5]);
    groups.cells.insert("nothing".into(), vec![]);
    Mesh {
        nodes,
        cells,
        groups,
    }
}

#[test]
fn write_read_round_trip_ascii_and_binary() {
    let dir = scratch_dir("round_trip");
    for mesh in [expected_small(), rich_mesh(), Mesh::default()] {
        for binary in [false, true] {
            let p = dir.join(if binary { "rt_bin.msh" } else { "rt.msh" });
            if binary {
                gmsh::write_binary(&p, &mesh).unwrap();
            } else {
                gmsh::write(&p, &mesh).unwrap();
            }
            let back = gmsh::read(&p).unwrap();
            assert_eq!(back, mesh, "binary = {binary}");
            // Bitwise, not just ==: -0.0 and subnormal-ish values survive.
            for (a, b) in back.nodes.iter().zip(&mesh.nodes) {
                assert_eq!(a[0].to_bits(), b[0].to_bits());
                assert_eq!(a[1].to_bits(), b[1].to_bits());
            }
        }
    }
    // Written, then read, then written again: the same bytes.
    let p1 = dir.join("one.msh");
    let p2 = dir.join("two.msh");
    gmsh::write(&p1, &rich_mesh()).unwrap();
    gmsh::write(&p2, &gmsh::read(&p1).unwrap()).unwrap();
    assert_eq!(std::fs::read(&p1).unwrap(), std::fs::read(&p2).unwrap());
    // The atomic write leaves no temporary file behind.
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["one.msh", "rt.msh", "rt_bin.msh", "two.msh"]);
}

#[test]
fn write_of_the_read_fixture_reads_back_like_the_fixture() {
    let dir = scratch_dir("fixture_rewrite");
    let m = gmsh::read(&data("gmsh_permuted_41.msh")).unwrap();
    let p = dir.join("permuted_rewritten.msh");
    gmsh::write(&p, &m).unwrap();
    assert_eq!(gmsh::read(&p).unwrap(), m);
}

#[test]
fn interface_cells_are_not_written_and_blocks_are_renumbered() {
    let dir = scratch_dir("interface");
    let mut m = expected_small();
    // Duplicate nodes 1 and 4 and put an interface cell between the quads, at index 1.
    m.nodes.push(m.nodes[1]);
    m.nodes.push(m.nodes[4]);
    m.cells.insert(1, cell(CellKind::Interface4, &[1, 4, 8, 9]));
    m.groups.cells.insert("bulk".into(), vec![0, 2, 3, 4]);
    m.groups.cells.insert("tip".into(), vec![3, 4]);
    m.groups.cells.insert("cohesive".into(), vec![1]);
    let p = dir.join("with_interface.msh");
    gmsh::write(&p, &m).unwrap();
    let back = gmsh::read(&p).unwrap();
    let mut want = expected_small();
    want.nodes = m.nodes.clone();
    want.groups.cells.insert("cohesive".into(), vec![]);
    assert_eq!(back, want);
}

#[test]
fn writer_rejects_what_it_cannot_write() {
    let dir = scratch_dir("writer_errors");
    let p = dir.join("bad.msh");
    let mut m = expected_small();
    m.nodes[2][0] = f64::NAN;
    assert!(gmsh::write(&p, &m).is_err());
    let mut m = expected_small();
    m.cells[0].nodes[0] = 99;
    assert!(gmsh::write(&p, &m).is_err());
    let mut m = expected_small();
    m.groups.cells.insert("bad\"name".into(), vec![0]);
    assert!(gmsh::write(&p, &m).is_err());
    let mut m = expected_small();
    m.groups.cells.insert("x".into(), vec![17]);
    assert!(gmsh::write(&p, &m).is_err());
    assert!(!p.exists(), "nothing is written on error");
}

// ---------------------------------------------------------------------------------------
// Malformed input
// ---------------------------------------------------------------------------------------

/// The 1-based line number of the `nth` (0-based) line equal to `line` in `text`.
fn line_no(text: &str, line: &str, nth: usize) -> usize {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == line)
        .nth(nth)
        .unwrap_or_else(|| panic!("fixture has no line {line:?} #{nth}"))
        .0
        + 1
}

/// `text` with its line number `n` (1-based) replaced by `new`.
fn replace_line(text: &str, n: usize, new: &str) -> String {
    let mut out: Vec<&str> = text.lines().collect();
    out[n - 1] = new;
    out.join("\n") + "\n"
}

/// Writes `bytes` as `name` and reads it; the error must contain `name:line:` (and `extra`).
fn expect_error(dir: &Path, name: &str, bytes: &[u8], line: usize, extra: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    let err = match gmsh::read(&p) {
        Ok(_) => panic!("{name}: read succeeded, an error was expected"),
        Err(e) => e.to_string(),
    };
    let at = format!("{name}:{line}: ");
    assert!(
        err.contains(&at),
        "{name}: error {err:?} does not contain {at:?}"
    );
    assert!(
        err.contains(extra),
        "{name}: error {err:?} does not contain {extra:?}"
    );
    err
}

#[test]
fn malformed_41_ascii_files_name_file_and_line() {
    let dir = scratch_dir("malformed_41");
    let good = std::fs::read_to_string(data("gmsh_small_41.msh")).unwrap();

    // Truncated inside the node coordinates: the error is at the last line of the file.
    let cut = line_no(&good, "1 1 0", 0);
    let text: String = good.lines().take(cut).collect::<Vec<_>>().join("\n") + "\n";
    expect_error(&dir, "truncated.msh", text.as_bytes(), cut, "end of file");

    // A node block announcing 7 nodes where it lists 6 tags: the first coordinate line is
    // read as a 7th tag.
    let n = line_no(&good, "2 1 0 6", 0);
    let text = replace_line(&good, n, "2 1 0 7");
    expect_error(&dir, "wrong_block_count.msh", text.as_bytes(), n + 7, "");

    // The element header announcing 11 elements where the blocks hold 10.
    let n = line_no(&good, "7 10 1 10", 0);
    let text = replace_line(&good, n, "7 11 1 10");
    expect_error(&dir, "wrong_total.msh", text.as_bytes(), n, "11");

    // A header announcing 6 element blocks where there are 7: the blocks read hold 8
    // elements, not 10.
    let text = replace_line(&good, n, "6 10 1 10");
    expect_error(&dir, "too_few_blocks.msh", text.as_bytes(), n, "hold 8");
    // … and with a matching total: $EndElements is expected where the 7th block starts.
    let text = replace_line(&good, n, "6 8 1 10");
    let end_n = line_no(&good, "2 2 2 2", 0);
    expect_error(
        &dir,
        "too_few_blocks_2.msh",
        text.as_bytes(),
        end_n,
        "$EndElements",
    );

    // Unknown element type 9 (6-node triangle), at the block header.
    let n = line_no(&good, "2 2 2 2", 0);
    let text = replace_line(&good, n, "2 2 9 2");
    let err = expect_error(
        &dir,
        "type9.msh",
        text.as_bytes(),
        n,
        "element type 9 (6-node triangle)",
    );
    assert!(err.contains("not supported"), "{err}");

    // NaN and infinite coordinates.
    let n = line_no(&good, "2 1 0", 0);
    let text = replace_line(&good, n, "2 NaN 0");
    expect_error(&dir, "nan.msh", text.as_bytes(), n, "finite");
    let text = replace_line(&good, n, "2 1 inf");
    expect_error(&dir, "inf.msh", text.as_bytes(), n, "finite");

    // An element referring to node tag 66, which does not exist.
    let n = line_no(&good, "10 3 8 6", 0);
    let text = replace_line(&good, n, "10 3 8 66");
    expect_error(&dir, "unknown_node.msh", text.as_bytes(), n, "66");

    // Node tag 3 listed twice (the second time in block 2): the error is at that tag.
    let n = line_no(&good, "7", 0);
    let text = replace_line(&good, n, "3");
    expect_error(
        &dir,
        "duplicate_tag.msh",
        text.as_bytes(),
        n,
        "appears twice",
    );

    // Text in a number field.
    let n = line_no(&good, "7 1 2 5 4", 0);
    let text = replace_line(&good, n, "7 1 two 5 4");
    expect_error(&dir, "text_in_number.msh", text.as_bytes(), n, "'two'");
    let n2 = line_no(&good, "1 0 0", 0);
    let text = replace_line(&good, n2, "1 0,5 0");
    expect_error(&dir, "comma_decimal.msh", text.as_bytes(), n2, "'0,5'");

    // A quad with three nodes.
    let n = line_no(&good, "8 2 3 6 5", 0);
    let text = replace_line(&good, n, "8 2 3 6");
    expect_error(&dir, "short_quad.msh", text.as_bytes(), n, "needs 4");

    // A physical name that no entity carries.
    let n = line_no(&good, "2 6 \"tip\"", 0);
    let count_n = line_no(&good, "$PhysicalNames", 0) + 1;
    let text = replace_line(&good, count_n, "6");
    let text = replace_line(&text, n, "2 6 \"tip\"\n2 9 \"ghost\"");
    expect_error(&dir, "ghost_name.msh", text.as_bytes(), n + 1, "ghost");

    // An unsupported version.
    let text = replace_line(&good, 2, "4.0 0 8");
    expect_error(&dir, "version40.msh", text.as_bytes(), 2, "4.0");

    // Not a Gmsh file at all.
    expect_error(
        &dir,
        "not_gmsh.msh",
        b"# vtk DataFile Version 2.0\n",
        1,
        "$MeshFormat",
    );
    expect_error(&dir, "empty.msh", b"", 1, "empty");
}

#[test]
fn malformed_22_files_name_file_and_line() {
    let dir = scratch_dir("malformed_22");
    let good = std::fs::read_to_string(data("gmsh_small_22.msh")).unwrap();

    let n = line_no(&good, "9 2 2 5 2 3 7 8", 0);
    let text = replace_line(&good, n, "9 9 2 5 2 3 7 8 1 2 3");
    expect_error(
        &dir,
        "type9_22.msh",
        text.as_bytes(),
        n,
        "element type 9 (6-node triangle)",
    );

    let text = replace_line(&good, n, "9 2 2 5 2 3 7");
    expect_error(&dir, "short_22.msh", text.as_bytes(), n, "element 9");

    let n = line_no(&good, "6 2 1 0", 0);
    let text = replace_line(&good, n, "6 2 one 0");
    expect_error(&dir, "text_22.msh", text.as_bytes(), n, "'one'");

    let text = replace_line(&good, n, "5 2 1 0");
    expect_error(&dir, "dup_22.msh", text.as_bytes(), n, "appears twice");

    let n = line_no(&good, "8", 0);
    let text = replace_line(&good, n, "9");
    expect_error(&dir, "count_22.msh", text.as_bytes(), n + 9, "");

    let n = line_no(&good, "1 3 \"ligament\"", 0);
    let text = replace_line(&good, n, "1 7 \"ligament\"");
    expect_error(&dir, "ghost_22.msh", text.as_bytes(), n, "ligament");
}

#[test]
fn malformed_binary_files_name_the_byte() {
    let dir = scratch_dir("malformed_bin");
    let good = std::fs::read(data("gmsh_small_41_bin.msh")).unwrap();
    let find = |pat: &[u8]| good.windows(pat.len()).position(|w| w == pat).unwrap();
    let nodes_at = find(b"$Nodes\n") + 7;

    // Truncated inside the node data.
    let p = dir.join("cut_bin.msh");
    std::fs::write(&p, &good[..nodes_at + 100]).unwrap();
    let err = gmsh::read(&p).unwrap_err().to_string();
    assert!(
        err.contains("cut_bin.msh:") && err.contains("byte "),
        "{err}"
    );

    // The endianness check integer is not 1.
    let mut bad = good.clone();
    let one = find(b"4.1 1 8\n") + 8;
    bad[one..one + 4].copy_from_slice(&7i32.to_le_bytes());
    let p = dir.join("endian_bin.msh");
    std::fs::write(&p, &bad).unwrap();
    let err = gmsh::read(&p).unwrap_err().to_string();
    assert!(err.contains(&format!("byte {one}")), "{err}");

    // A node count of 2^60 in the section header: no huge allocation, a clean error.
    let mut bad = good.clone();
    bad[nodes_at + 8..nodes_at + 16].copy_from_slice(&(1u64 << 60).to_le_bytes());
    let p = dir.join("huge_count_bin.msh");
    std::fs::write(&p, &bad).unwrap();
    assert!(gmsh::read(&p).is_err());
    // … and in a block header (the first block's count, after 4 size_t and 3 int).
    let mut bad = good.clone();
    let block_n = nodes_at + 32 + 12;
    bad[block_n..block_n + 8].copy_from_slice(&(1u64 << 60).to_le_bytes());
    let p = dir.join("huge_block_bin.msh");
    std::fs::write(&p, &bad).unwrap();
    let err = gmsh::read(&p).unwrap_err().to_string();
    assert!(err.contains(&format!("byte {}", block_n + 8)), "{err}");

    // A NaN coordinate written by our own binary writer.
    let mut m = expected_small();
    let p = dir.join("nan_bin.msh");
    m.nodes[3][1] = 0.25;
    gmsh::write_binary(&p, &m).unwrap();
    let mut bytes = std::fs::read(&p).unwrap();
    let at = bytes
        .windows(8)
        .position(|w| w == 0.25f64.to_le_bytes())
        .unwrap();
    bytes[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    std::fs::write(&p, &bytes).unwrap();
    let err = gmsh::read(&p).unwrap_err().to_string();
    assert!(
        err.contains("finite") && err.contains(&format!("byte {}", at - 8)),
        "{err}"
    );
}

/// Every prefix of every fixture, and every fixture with any one byte changed, is read
/// without a panic; a prefix shorter than the file's content is an error.
#[test]
fn truncated_and_corrupted_input_never_panics() {
    for name in [
        "gmsh_small_41.msh",
        "gmsh_small_41_bin.msh",
        "gmsh_small_22.msh",
        "gmsh_permuted_41.msh",
    ] {
        let good = std::fs::read(data(name)).unwrap();
        let content = good.trim_ascii_end().len();
        for len in 0..good.len() {
            let r = gmsh::read_bytes(Path::new(name), &good[..len]);
            if len < content {
                let e = r.expect_err("a truncated file must not read");
                assert!(e.to_string().starts_with(name), "{e}");
            }
        }
        for i in 0..good.len() {
            for v in [0u8, b'9', b'-', 0xff] {
                let mut bad = good.clone();
                bad[i] = v;
                let _ = gmsh::read_bytes(Path::new(name), &bad);
            }
        }
    }
}

#[test]
fn unnamed_physical_groups_and_unused_nodes() {
    // A 2.2 file without $PhysicalNames; node 9 is used by nothing.
    let text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 5\n3 0 1 0\n9 7 7 0\n$EndNodes\n\
                $Elements\n2\n1 2 2 11 1 1 2 3\n2 1 2 12 1 1 2\n$EndElements\n";
    let m = gmsh::read_bytes(Path::new("unnamed.msh"), text.as_bytes()).unwrap();
    assert_eq!(m.nodes.len(), 4);
    assert_eq!(m.nodes[1], [1.0, 0.0], "z is ignored");
    let mut want = BTreeMap::new();
    want.insert("physical_11".to_string(), vec![0usize]);
    assert_eq!(m.groups.cells, want);
    assert_eq!(m.groups.edges["physical_12"], vec![[0, 1]]);
}

/// A one-triangle MSH 4.1 binary file in the given byte order and `size_t` width, with
/// sparse node tags (30, 10, 20) and a named surface.
fn binary_triangle(le: bool, size: usize) -> Vec<u8> {
    fn int(o: &mut Vec<u8>, le: bool, v: i32) {
        o.extend_from_slice(&if le { v.to_le_bytes() } else { v.to_be_bytes() });
    }
    fn real(o: &mut Vec<u8>, le: bool, v: f64) {
        o.extend_from_slice(&if le { v.to_le_bytes() } else { v.to_be_bytes() });
    }
    fn sz(o: &mut Vec<u8>, le: bool, size: usize, v: u64) {
        if size == 8 {
            o.extend_from_slice(&if le { v.to_le_bytes() } else { v.to_be_bytes() });
        } else {
            let v = v as u32;
            o.extend_from_slice(&if le { v.to_le_bytes() } else { v.to_be_bytes() });
        }
    }
    let mut o = format!("$MeshFormat\n4.1 1 {size}\n").into_bytes();
    int(&mut o, le, 1);
    o.extend_from_slice(b"\n$EndMeshFormat\n$PhysicalNames\n1\n2 7 \"plate\"\n$EndPhysicalNames\n");
    o.extend_from_slice(b"$Entities\n");
    for n in [0, 0, 1, 0] {
        sz(&mut o, le, size, n);
    }
    int(&mut o, le, 3);
    for v in [0.0, 0.0, 0.0, 1.0, 1.0, 0.0] {
        real(&mut o, le, v);
    }
    sz(&mut o, le, size, 1);
    int(&mut o, le, 7);
    sz(&mut o, le, size, 0);
    o.extend_from_slice(b"\n$EndEntities\n$Nodes\n");
    for n in [1, 3, 10, 30] {
        sz(&mut o, le, size, n);
    }
    for v in [2, 3, 0] {
        int(&mut o, le, v);
    }
    sz(&mut o, le, size, 3);
    for t in [30, 10, 20] {
        sz(&mut o, le, size, t);
    }
    for v in [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        real(&mut o, le, v);
    }
    o.extend_from_slice(b"\n$EndNodes\n$Elements\n");
    for n in [1, 1, 5, 5] {
        sz(&mut o, le, size, n);
    }
    for v in [2, 3, 2] {
        int(&mut o, le, v);
    }
    for n in [1, 5, 30, 10, 20] {
        sz(&mut o, le, size, n);
    }
    o.extend_from_slice(b"\n$EndElements\n");
    o
}

#[test]
fn binary_honours_byte_order_and_size_t_width() {
    let mut want = Mesh {
        nodes: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        cells: vec![cell(CellKind::Tri3, &[0, 1, 2])],
        groups: Groups::default(),
    };
    want.groups.cells.insert("plate".into(), vec![0]);
    for le in [true, false] {
        for size in [8, 4] {
            let bytes = binary_triangle(le, size);
            let m = gmsh::read_bytes(Path::new("tri.msh"), &bytes)
                .unwrap_or_else(|e| panic!("le = {le}, size_t = {size}: {e}"));
            assert_eq!(m, want, "le = {le}, size_t = {size}");
        }
    }
    // A data size that is neither 8 nor 4 is refused at the format line.
    let bytes = String::from_utf8_lossy(&binary_triangle(true, 8)).replace("4.1 1 8", "4.1 1 2");
    let e = gmsh::read_bytes(Path::new("tri.msh"), bytes.as_bytes()).unwrap_err();
    assert!(e.to_string().starts_with("tri.msh:2: "), "{e}");
    // MSH 2.2 binary is refused, at the format line.
    let text = "$MeshFormat\n2.2 1 8\n";
    let e = gmsh::read_bytes(Path::new("b22.msh"), text.as_bytes()).unwrap_err();
    assert!(e.to_string().starts_with("b22.msh:2: "), "{e}");
}

#[test]
fn crlf_line_ends_read_the_same() {
    for name in ["gmsh_small_41.msh", "gmsh_small_22.msh"] {
        let text = std::fs::read_to_string(data(name)).unwrap();
        let crlf = text.replace('\n', "\r\n");
        let m = gmsh::read_bytes(Path::new(name), crlf.as_bytes()).unwrap();
        assert_eq!(m, expected_small(), "{name}");
    }
}
