//! Gmsh `.msh` files: a reader for MSH 4.1 (ASCII and binary) and MSH 2.2 (ASCII), and a
//! writer for MSH 4.1 (ASCII, and binary for tests and large meshes).
//!
//! # What is read
//!
//! * Element types 2 (3-node triangle → [`CellKind::Tri3`]) and 3 (4-node quadrangle →
//!   [`CellKind::Quad4`]) become cells, in file order, with their node order as in the file.
//! * Element type 1 (2-node line) only feeds edge sets and type 15 (point) only node sets;
//!   neither becomes a cell.
//! * Any other element type is an error naming the file, the line and the type.
//! * Physical groups become named groups: dimension 0 → [`Groups::nodes`] (the node of each
//!   point element), 1 → [`Groups::edges`] (one `[a, b]` pair per line element, in file
//!   order), 2 → [`Groups::cells`] (indices into [`Mesh::cells`], ascending). A physical group
//!   without an entry in `$PhysicalNames` is called `physical_<tag>`. In 4.1 the physical tags
//!   come from the `$Entities` section (an element belongs to the physical groups of its
//!   entity; an entity carrying a physical tag but no element gives an empty group); in 2.2
//!   the physical tag is the first element tag (0 or no tag: no group), and a cell Gmsh
//!   repeats for a second physical group (same nodes, new element tag) is one cell in both
//!   groups. A 4.1 element block whose entity is not in `$Entities` belongs to no group.
//!   Physical names of dimension 3 are refused (fpz is 2D).
//! * Node tags may be sparse and in any order: nodes get 0-based indices in the order they
//!   appear in the file and connectivity is mapped through the tags. Nodes used by no cell
//!   (e.g. geometry points only used by point or line elements) are kept.
//! * The mesh is 2D: the z coordinate is read (it must be a finite number) and ignored,
//!   whatever its value. Parametric node coordinates are skipped.
//! * Other sections (`$NodeData`, `$Periodic`, `$Comments`, …) are skipped (up to their
//!   `$End…` line, also in binary files).
//! * Binary 4.1: either byte order (from the check integer 1 after the format line) and a
//!   `size_t` of 8 bytes (what Gmsh writes) or 4; `$PhysicalNames` is text, as Gmsh writes it.
//!
//! # Errors
//!
//! Every error is an [`Error::Parse`] naming the file and the line; inside binary data the
//! message also gives the byte offset ("byte 1234"), and the line is the line an editor would
//! show at that offset. Truncation, counts that do not match, non-numeric or non-finite
//! numbers, duplicate node tags, elements with an unknown node tag or the wrong number of
//! nodes, and physical names that no entity (4.1) or element (2.2) carries are all errors.
//! Counts in the file never size an allocation beyond what the remaining bytes can hold.
//!
//! [`CellKind::Tri3`]: crate::mesh::CellKind::Tri3
//! [`CellKind::Quad4`]: crate::mesh::CellKind::Quad4
//! [`Groups::nodes`]: crate::mesh::Groups::nodes
//! [`Groups::edges`]: crate::mesh::Groups::edges
//! [`Groups::cells`]: crate::mesh::Groups::cells
//! [`Mesh::cells`]: crate::mesh::Mesh::cells
//!
//! # Files
//!
//! * `read.rs`: the reader: `$MeshFormat`, the section loop, `$PhysicalNames`;
//! * `v41_ascii.rs`, `v41_binary.rs`, `v22.rs`: the sections of each format;
//! * `raw.rs`: what the sections give, and the named groups built from it;
//! * `element_type.rs`: the element types (shared by reader and writer);
//! * `lexer.rs`, `binary.rs`: lines, values and binary numbers, with error positions;
//! * `plan.rs`, `write.rs`: the writer's layout, and its text and binary forms.

mod binary;
mod element_type;
mod lexer;
mod plan;
mod raw;
mod read;
mod v22;
mod v41_ascii;
mod v41_binary;
mod write;

use std::path::Path;

use crate::error::{Error, Result};
use crate::mesh::Mesh;

pub use read::read_bytes;
pub use write::{write, write_binary};

/// Reads a Gmsh mesh file (MSH 4.1 ASCII or binary, MSH 2.2 ASCII); the format is detected
/// from `$MeshFormat`. See the module documentation for what is kept.
pub fn read(path: &Path) -> Result<Mesh> {
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(path, &data)
}
