//! MSH 2.2 ASCII sections: `$Nodes` (one node per line) and `$Elements` (one element per
//! line, its first tag the physical tag; there are no entities, so each physical tag stands
//! for an entity carrying just that tag).

use std::collections::HashMap;

use super::element_type::{unsupported_type, EType};
use super::lexer::{cap, Src};
use super::raw::Raw;
use crate::error::Result;

/// `$Nodes`: the count, then 'tag x y z' lines.
pub(super) fn read_nodes(src: &mut Src, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let mut t = src.toks("the number of nodes")?;
    let n: usize = t.int("the number of nodes")?;
    t.done("the number of nodes")?;
    raw.nodes.reserve(cap(n, src.remaining(), 8));
    raw.tag_index.reserve(cap(n, src.remaining(), 8));
    for _ in 0..n {
        let mut t = src.toks("a node 'tag x y z'")?;
        let off = t.off;
        let tag: u64 = t.int("the node tag")?;
        let x = t.real("x")?;
        let y = t.real("y")?;
        let z = t.real("z")?;
        t.done("the node")?;
        raw.add_node(ctx, (off, off), false, tag, [x, y, z])?;
    }
    src.expect("$EndNodes")
}

/// `$Elements`: the count, then 'tag type ntags tags… nodes…' lines.
pub(super) fn read_elements(src: &mut Src, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let mut t = src.toks("the number of elements")?;
    let n: usize = t.int("the number of elements")?;
    t.done("the number of elements")?;
    let mut conn = Vec::with_capacity(4);
    // Gmsh 2.2 writes a cell once per physical group it belongs to (under a new element
    // tag): a cell with the same nodes as an earlier one is that cell, in one more group.
    let mut cell_of_nodes: HashMap<Vec<usize>, usize> = HashMap::new();
    for _ in 0..n {
        let line = src.line("an element 'tag type ntags tags… nodes…'")?;
        let off = line.off;
        let mut t = src.toks_of(&line);
        let elem: u64 = t.int("the element tag")?;
        let code: i64 = t.int("the element type")?;
        let et = EType::from_code(code).ok_or_else(|| ctx.err(off, unsupported_type(code)))?;
        let ntags: usize = t.int("the number of tags")?;
        let have = line.text.split_ascii_whitespace().count();
        if have.checked_sub(3 + et.nodes()) != Some(ntags) {
            return Err(ctx.err(
                off,
                format!(
                    "element {elem}: {ntags} tag(s) and a {} ({} node(s)) make {} values after \
                     the number of tags, this line has {}",
                    et.name(),
                    et.nodes(),
                    ntags.saturating_add(et.nodes()),
                    have.saturating_sub(3)
                ),
            ));
        }
        let mut physical = 0i32;
        for i in 0..ntags {
            let v: i32 = t.int("an element tag")?;
            if i == 0 {
                physical = v;
            }
        }
        conn.clear();
        for _ in 0..et.nodes() {
            let tag: u64 = t.int("a node tag")?;
            conn.push(raw.node(ctx, off, false, elem, tag)?);
        }
        t.done("the element")?;
        if physical != 0 {
            raw.entities
                .entry((et.dim(), physical))
                .or_insert_with(|| vec![physical]);
        }
        if et.dim() == 2 {
            if let Some(&c) = cell_of_nodes.get(&conn) {
                if physical != 0 {
                    raw.cell_extra.push((c, physical));
                }
                continue;
            }
            cell_of_nodes.insert(conn.clone(), raw.cells.len());
        }
        raw.add_element(et, physical, &conn);
    }
    src.expect("$EndElements")
}
