//! MSH 4.1 binary sections: the same records as in ASCII (see `v41_ascii.rs`), as fixed-width
//! values without line structure; every count is checked against the bytes left before it
//! sizes an allocation.

use super::binary::Bin;
use super::element_type::block_type;
use super::lexer::{cap, Src};
use super::raw::Raw;
use super::read::check_total;
use super::v41_ascii::ENTITY_COUNTS;
use crate::error::Result;

/// `$Entities`: four counts, then per entity its tag, bounding box, physical tags and (curves
/// and surfaces) bounding entities.
pub(super) fn read_entities(src: &mut Src, b: Bin, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let mut counts = [0usize; 4];
    for (c, what) in counts.iter_mut().zip(ENTITY_COUNTS) {
        *c = src.b_count(b, what)?;
    }
    for (dim, &count) in counts.iter().enumerate() {
        let dim = dim as i32;
        for _ in 0..count {
            let off = src.pos;
            let tag = src.b_i32(b, "an entity tag")?;
            let nbox = if dim == 0 { 3 } else { 6 };
            for _ in 0..nbox {
                src.b_f64(b, "a coordinate of the entity")?;
            }
            let np = src.b_count(b, "the number of physical tags")?;
            src.b_fits(np, 4, "physical tags of an entity")?;
            let mut phys = Vec::with_capacity(np);
            for _ in 0..np {
                phys.push(src.b_i32(b, "a physical tag")?);
            }
            if dim > 0 {
                let nb = src.b_count(b, "the number of bounding entities")?;
                src.b_fits(nb, 4, "bounding entities of an entity")?;
                for _ in 0..nb {
                    src.b_i32(b, "a bounding entity tag")?;
                }
            }
            raw.add_entity(ctx, off, true, dim, tag, phys)?;
        }
    }
    src.expect("$EndEntities")
}

/// `$Nodes`: per block, the node tags, then the coordinates.
pub(super) fn read_nodes(src: &mut Src, b: Bin, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let head_off = src.pos;
    let nblocks = src.b_count(b, "the number of node blocks")?;
    let total = src.b_count(b, "the number of nodes")?;
    src.b_size(b, "the smallest node tag")?;
    src.b_size(b, "the largest node tag")?;
    raw.nodes.reserve(cap(total, src.remaining(), b.size + 24));
    raw.tag_index
        .reserve(cap(total, src.remaining(), b.size + 24));
    let mut found = 0usize;
    for _ in 0..nblocks {
        let dim = src.b_i32(b, "the entity dimension of a node block")?;
        src.b_i32(b, "the entity tag of a node block")?;
        let parametric = src.b_i32(b, "the parametric flag of a node block")?;
        let n = src.b_count(b, "the number of nodes in a block")?;
        let extra = if parametric != 0 {
            dim.clamp(0, 2) as usize
        } else {
            0
        };
        src.b_fits(n, b.size + 8 * (3 + extra), "node block")?;
        let mut tags = Vec::with_capacity(n);
        for _ in 0..n {
            tags.push((src.pos, src.b_size(b, "a node tag")?));
        }
        for &(tag_off, tag) in &tags {
            let off = src.pos;
            let x = src.b_f64(b, "x")?;
            let y = src.b_f64(b, "y")?;
            let z = src.b_f64(b, "z")?;
            for _ in 0..extra {
                src.b_f64(b, "a parametric coordinate")?;
            }
            raw.add_node(ctx, (off, tag_off), true, tag, [x, y, z])?;
        }
        found = found.saturating_add(n);
    }
    check_total(ctx, head_off, true, "nodes", total, found)?;
    src.expect("$EndNodes")
}

/// `$Elements`: per block (entity, type, count), each element's tag and node tags.
pub(super) fn read_elements(src: &mut Src, b: Bin, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let head_off = src.pos;
    let nblocks = src.b_count(b, "the number of element blocks")?;
    let total = src.b_count(b, "the number of elements")?;
    src.b_size(b, "the smallest element tag")?;
    src.b_size(b, "the largest element tag")?;
    let mut found = 0usize;
    let mut conn = Vec::with_capacity(4);
    for _ in 0..nblocks {
        let off = src.pos;
        let dim = src.b_i32(b, "the entity dimension of an element block")?;
        let entity = src.b_i32(b, "the entity tag of an element block")?;
        let code = src.b_i32(b, "the element type of an element block")?;
        let n = src.b_count(b, "the number of elements in a block")?;
        let et = block_type(ctx, off, true, dim, code)?;
        src.b_fits(n, b.size * (1 + et.nodes()), "element block")?;
        if et.dim() == 2 {
            raw.cells.reserve(n);
            raw.cell_key.reserve(n);
        }
        for _ in 0..n {
            let off = src.pos;
            let elem = src.b_size(b, "an element tag")?;
            conn.clear();
            for _ in 0..et.nodes() {
                let tag = src.b_size(b, "a node tag")?;
                conn.push(raw.node(ctx, off, true, elem, tag)?);
            }
            raw.add_element(et, entity, &conn);
        }
        found = found.saturating_add(n);
    }
    check_total(ctx, head_off, true, "elements", total, found)?;
    src.expect("$EndElements")
}
