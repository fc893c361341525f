//! The Gmsh element types fpz reads and writes (15 point, 1 line, 2 triangle, 3 quadrangle),
//! the names of all the others for error messages, and the check of an element block's type
//! against its entity's dimension.

use super::lexer::Ctx;
use crate::error::Result;

/// An element type fpz reads: points feed node sets, lines edge sets, triangles and
/// quadrangles become cells.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum EType {
    Point,
    Line,
    Tri,
    Quad,
}

impl EType {
    /// The type of Gmsh code `code`, if fpz reads it.
    pub(super) fn from_code(code: i64) -> Option<EType> {
        match code {
            15 => Some(EType::Point),
            1 => Some(EType::Line),
            2 => Some(EType::Tri),
            3 => Some(EType::Quad),
            _ => None,
        }
    }
    /// The Gmsh code.
    pub(super) fn code(self) -> i32 {
        match self {
            EType::Point => 15,
            EType::Line => 1,
            EType::Tri => 2,
            EType::Quad => 3,
        }
    }
    /// Nodes per element.
    pub(super) fn nodes(self) -> usize {
        match self {
            EType::Point => 1,
            EType::Line => 2,
            EType::Tri => 3,
            EType::Quad => 4,
        }
    }
    /// Dimension of the element (and of the entity holding it).
    pub(super) fn dim(self) -> i32 {
        match self {
            EType::Point => 0,
            EType::Line => 1,
            EType::Tri | EType::Quad => 2,
        }
    }
    /// The name Gmsh's documentation gives it.
    pub(super) fn name(self) -> &'static str {
        type_name(self.code() as i64).unwrap_or("?")
    }
}

/// The name of every Gmsh element type, for error messages.
fn type_name(code: i64) -> Option<&'static str> {
    Some(match code {
        1 => "2-node line",
        2 => "3-node triangle",
        3 => "4-node quadrangle",
        4 => "4-node tetrahedron",
        5 => "8-node hexahedron",
        6 => "6-node prism",
        7 => "5-node pyramid",
        8 => "3-node line",
        9 => "6-node triangle",
        10 => "9-node quadrangle",
        11 => "10-node tetrahedron",
        12 => "27-node hexahedron",
        13 => "18-node prism",
        14 => "14-node pyramid",
        15 => "point",
        16 => "8-node quadrangle",
        17 => "20-node hexahedron",
        18 => "15-node prism",
        19 => "13-node pyramid",
        20 => "9-node incomplete triangle",
        21 => "10-node triangle",
        22 => "12-node incomplete triangle",
        23 => "15-node triangle",
        24 => "15-node incomplete triangle",
        25 => "21-node triangle",
        26 => "4-node line",
        27 => "5-node line",
        28 => "6-node line",
        29 => "20-node tetrahedron",
        30 => "35-node tetrahedron",
        31 => "56-node tetrahedron",
        92 => "64-node hexahedron",
        93 => "125-node hexahedron",
        _ => return None,
    })
}

/// The error message for an element type fpz does not read.
pub(super) fn unsupported_type(code: i64) -> String {
    let what = match type_name(code) {
        Some(n) => format!("element type {code} ({n})"),
        None => format!("element type {code}"),
    };
    format!(
        "{what} is not supported; fpz reads 3-node triangles, 4-node quadrilaterals, \
         2-node lines and points"
    )
}

/// Validates an element block's type and dimension.
pub(super) fn block_type(ctx: Ctx, off: usize, bin: bool, dim: i32, code: i32) -> Result<EType> {
    let et = EType::from_code(code as i64)
        .ok_or_else(|| ctx.at(off, bin, unsupported_type(code as i64)))?;
    if et.dim() != dim {
        return Err(ctx.at(
            off,
            bin,
            format!(
                "element type {code} ({}) has dimension {}, but its block belongs to an entity of dimension {dim}",
                et.name(),
                et.dim()
            ),
        ));
    }
    Ok(et)
}
