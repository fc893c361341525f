//! MSH 4.1 ASCII sections: `$Entities` (the physical tags of each point, curve and surface),
//! `$Nodes` and `$Elements`, both in blocks, one per entity. An element belongs to the
//! physical groups of its block's entity.

use super::element_type::block_type;
use super::lexer::{cap, Src};
use super::raw::Raw;
use super::read::check_total;
use crate::error::Result;

/// What the four counts of `$Entities` are (ASCII and binary alike), for error messages.
pub(super) const ENTITY_COUNTS: [&str; 4] = [
    "the number of points",
    "the number of curves",
    "the number of surfaces",
    "the number of volumes",
];

/// `$Entities`: counts, then one line per entity: tag, bounding box, physical tags and (curves
/// and surfaces) bounding entities.
pub(super) fn read_entities(src: &mut Src, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let mut t = src.toks("the entity counts 'points curves surfaces volumes'")?;
    let mut counts = [0usize; 4];
    for (c, what) in counts.iter_mut().zip(ENTITY_COUNTS) {
        *c = t.int(what)?;
    }
    t.done("the entity counts")?;
    for (dim, &count) in counts.iter().enumerate() {
        let dim = dim as i32;
        for _ in 0..count {
            let mut t = src.toks("an entity")?;
            let off = t.off;
            let tag: i32 = t.int("the entity tag")?;
            let nbox = if dim == 0 { 3 } else { 6 };
            for _ in 0..nbox {
                t.real_any("a coordinate of the entity")?;
            }
            let np: usize = t.int("the number of physical tags")?;
            let mut phys = Vec::with_capacity(cap(np, t.bytes_left(), 2));
            for _ in 0..np {
                phys.push(t.int::<i32>("a physical tag")?);
            }
            if dim > 0 {
                let nb: usize = t.int("the number of bounding entities")?;
                for _ in 0..nb {
                    t.int::<i32>("a bounding entity tag")?;
                }
            }
            t.done("the entity")?;
            raw.add_entity(ctx, off, false, dim, tag, phys)?;
        }
    }
    src.expect("$EndEntities")
}

/// `$Nodes`: per block, the node tags (one per line), then the coordinates (one node per line).
pub(super) fn read_nodes(src: &mut Src, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let mut t = src.toks("the node header 'blocks nodes min-tag max-tag'")?;
    let head_off = t.off;
    let nblocks: usize = t.int("the number of node blocks")?;
    let total: usize = t.int("the number of nodes")?;
    t.int::<u64>("the smallest node tag")?;
    t.int::<u64>("the largest node tag")?;
    t.done("the node header")?;
    raw.nodes.reserve(cap(total, src.remaining(), 8));
    raw.tag_index.reserve(cap(total, src.remaining(), 8));
    let mut found = 0usize;
    for _ in 0..nblocks {
        let mut t = src.toks("a node block header 'dimension entity parametric count'")?;
        let dim: i32 = t.int("the entity dimension")?;
        t.int::<i32>("the entity tag")?;
        let parametric: i32 = t.int("the parametric flag (0 or 1)")?;
        let n: usize = t.int("the number of nodes in the block")?;
        t.done("the node block header")?;
        let extra = if parametric != 0 {
            dim.clamp(0, 2) as usize
        } else {
            0
        };
        let mut tags: Vec<(u64, usize)> = Vec::with_capacity(cap(n, src.remaining(), 4));
        for _ in 0..n {
            let mut t = src.toks("a node tag")?;
            let off = t.off;
            let tag: u64 = t.int("a node tag")?;
            t.done("the node tag (one tag per line; does the block's node count match?)")?;
            tags.push((tag, off));
        }
        for &(tag, tag_off) in &tags {
            let mut t = src.toks("node coordinates 'x y z'")?;
            let off = t.off;
            let x = t.real("x")?;
            let y = t.real("y")?;
            let z = t.real("z")?;
            for _ in 0..extra {
                t.real_any("a parametric coordinate")?;
            }
            t.done("the node coordinates")?;
            raw.add_node(ctx, (off, tag_off), false, tag, [x, y, z])?;
        }
        found = found.saturating_add(n);
    }
    check_total(ctx, head_off, false, "nodes", total, found)?;
    src.expect("$EndNodes")
}

/// `$Elements`: per block (entity, type, count), one element per line: tag and node tags.
pub(super) fn read_elements(src: &mut Src, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let mut t = src.toks("the element header 'blocks elements min-tag max-tag'")?;
    let head_off = t.off;
    let nblocks: usize = t.int("the number of element blocks")?;
    let total: usize = t.int("the number of elements")?;
    t.int::<u64>("the smallest element tag")?;
    t.int::<u64>("the largest element tag")?;
    t.done("the element header")?;
    let mut found = 0usize;
    let mut conn = Vec::with_capacity(4);
    for _ in 0..nblocks {
        let mut t = src.toks("an element block header 'dimension entity type count'")?;
        let off = t.off;
        let dim: i32 = t.int("the entity dimension")?;
        let entity: i32 = t.int("the entity tag")?;
        let code: i32 = t.int("the element type")?;
        let n: usize = t.int("the number of elements in the block")?;
        t.done("the element block header")?;
        let et = block_type(ctx, off, false, dim, code)?;
        if et.dim() == 2 {
            raw.cells.reserve(cap(n, src.remaining(), 8));
            raw.cell_key.reserve(cap(n, src.remaining(), 8));
        }
        for _ in 0..n {
            let line = src.line("an element 'tag node-tags…'")?;
            let mut t = src.toks_of(&line);
            let elem: u64 = t.int("the element tag")?;
            let have = line.text.split_ascii_whitespace().count() - 1;
            if have != et.nodes() {
                return Err(ctx.err(
                    line.off,
                    format!(
                        "element {elem}: a {} needs {} node tag(s), this line has {have}",
                        et.name(),
                        et.nodes()
                    ),
                ));
            }
            conn.clear();
            for _ in 0..et.nodes() {
                let tag: u64 = t.int("a node tag")?;
                conn.push(raw.node(ctx, line.off, false, elem, tag)?);
            }
            raw.add_element(et, entity, &conn);
        }
        found = found.saturating_add(n);
    }
    check_total(ctx, head_off, false, "elements", total, found)?;
    src.expect("$EndElements")
}
