//! The XML serialisation of a `.vtu` (VTK XML UnstructuredGrid, version 1.0): binary arrays,
//! zlib-compressed in 32 KiB blocks (`compressor="vtkZLibDataCompressor"`, `header_type="UInt64"`),
//! base64-encoded inline, as meshio, VTK and ParaView read them.
//!
//! Each array is the base64 of the header [n_blocks, block_size, last_block_size, c_1 … c_nb]
//! (UInt64, little endian; last_block_size = 0 when the last block is full) followed by the
//! base64 of the concatenated zlib streams of the blocks. fpz writes this itself: vtkio's writer
//! feeds the compressor a few bytes at a time, and flate2 zero-fills its 32 KiB output buffer on
//! every call — measured: two thirds of a whole fracture run went to that `memset`.

use base64::engine::general_purpose::STANDARD;
use base64::Engine;
use flate2::write::ZlibEncoder;
use flate2::Compression;
use std::fmt::Write as _;
use std::io::Write as _;

use crate::output::xml::escape;

const BLOCK: usize = 32 * 1024;

/// One data array: its XML attributes and little-endian bytes.
pub struct Array<'a> {
    pub name: &'a str,
    /// VTK type name: `Float64`, `Int32`, `Int64`, `UInt8`.
    pub vtk_type: &'static str,
    /// Components per tuple (1 = scalar; written only when > 1).
    pub components: usize,
    pub bytes: Vec<u8>,
}

pub fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
pub fn i32_bytes(v: &[i32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
pub fn i64_bytes(v: &[i64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// base64(header) + base64(zlib blocks) of `bytes`.
///
/// The block size is 32 KiB unless the array length is an exact multiple of it: a "last block
/// size" of 0 means "full" in VTK but "empty" to vtkio's reader, so such arrays get a slightly
/// smaller block (the block size is per array). An empty array is one empty block.
fn encode(bytes: &[u8], level: u32, out: &mut String) {
    let mut block = BLOCK;
    while !bytes.is_empty() && bytes.len().is_multiple_of(block) {
        block -= 8;
    }
    let n_blocks = bytes.len().div_ceil(block).max(1);
    let mut header: Vec<u64> = vec![n_blocks as u64, block as u64, (bytes.len() % block) as u64];
    let mut data = Vec::with_capacity(bytes.len() / 2);
    let chunks: Vec<&[u8]> = if bytes.is_empty() {
        vec![&[][..]]
    } else {
        bytes.chunks(block).collect()
    };
    for block in chunks {
        let mut e = ZlibEncoder::new(
            Vec::with_capacity(block.len() / 2 + 64),
            Compression::new(level),
        );
        // One write of the whole block: the compressor sees 32 KiB at once.
        e.write_all(block).expect("writing to a Vec cannot fail");
        let c = e.finish().expect("writing to a Vec cannot fail");
        header.push(c.len() as u64);
        data.extend_from_slice(&c);
    }
    let header_bytes: Vec<u8> = header.iter().flat_map(|x| x.to_le_bytes()).collect();
    STANDARD.encode_string(&header_bytes, out);
    STANDARD.encode_string(&data, out);
}

fn array_xml(a: &Array, level: u32, out: &mut String) {
    let _ = write!(out, "<DataArray type=\"{}\"", a.vtk_type);
    if !a.name.is_empty() {
        let _ = write!(out, " Name=\"{}\"", escape(a.name));
    }
    if a.components > 1 {
        let _ = write!(out, " NumberOfComponents=\"{}\"", a.components);
    }
    out.push_str(" format=\"binary\">\n");
    encode(&a.bytes, level, out);
    out.push_str("\n</DataArray>\n");
}

/// The whole `<VTKFile>` element of an unstructured grid. `points` are xyz triples.
#[allow(clippy::too_many_arguments)]
pub fn unstructured_grid(
    n_points: usize,
    n_cells: usize,
    points: &[f64],
    connectivity: &[i64],
    offsets: &[i64],
    types: &[u8],
    point_data: &[Array],
    cell_data: &[Array],
    level: u32,
) -> String {
    let mut out = String::with_capacity(points.len() * 6 + 1024);
    out.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n");
    out.push_str("<UnstructuredGrid>\n");
    let _ = writeln!(
        out,
        "<Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">"
    );
    out.push_str("<PointData>\n");
    for a in point_data {
        array_xml(a, level, &mut out);
    }
    out.push_str("</PointData>\n<CellData>\n");
    for a in cell_data {
        array_xml(a, level, &mut out);
    }
    out.push_str("</CellData>\n<Points>\n");
    array_xml(
        &Array {
            name: "Points",
            vtk_type: "Float64",
            components: 3,
            bytes: f64_bytes(points),
        },
        level,
        &mut out,
    );
    out.push_str("</Points>\n<Cells>\n");
    for (name, vtk_type, bytes) in [
        ("connectivity", "Int64", i64_bytes(connectivity)),
        ("offsets", "Int64", i64_bytes(offsets)),
        ("types", "UInt8", types.to_vec()),
    ] {
        array_xml(
            &Array {
                name,
                vtk_type,
                components: 1,
                bytes,
            },
            level,
            &mut out,
        );
    }
    out.push_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    out
}
