//! What a reader has taken from the file so far, whatever the format: nodes and their tags,
//! cells, point and line elements with the entity they belong to, the physical tags of each
//! entity and the physical names; and the step that turns it into a [`Mesh`] with named groups.

use std::collections::{BTreeMap, BTreeSet, HashMap};

use super::element_type::EType;
use super::lexer::Ctx;
use crate::error::Result;
use crate::mesh::{Cell, CellKind, Groups, Mesh};

/// A physical group: (dimension 0, 1 or 2; physical tag).
type GroupKey = (i32, i32);

/// One line of `$PhysicalNames`, and where it is.
pub(super) struct PhysName {
    pub(super) dim: i32,
    pub(super) tag: i32,
    pub(super) name: String,
    pub(super) off: usize,
}

/// The file's content as read, indexed as the mesh will be.
#[derive(Default)]
pub(super) struct Raw {
    pub(super) nodes: Vec<[f64; 2]>,
    pub(super) tag_index: HashMap<u64, usize>,
    pub(super) cells: Vec<Cell>,
    /// Entity key of each cell (4.1: entity tag; 2.2: physical tag).
    pub(super) cell_key: Vec<i32>,
    points: Vec<(i32, usize)>,
    lines: Vec<(i32, [usize; 2])>,
    /// Physical tags of each entity `(dim, tag)`. For 2.2, `(dim, p) → [p]`.
    pub(super) entities: HashMap<(i32, i32), Vec<i32>>,
    /// 2.2 only: further physical tags of a cell repeated under the same element tag.
    pub(super) cell_extra: Vec<(usize, i32)>,
    pub(super) names: Vec<PhysName>,
}

/// The members of every physical group, before the groups get their names.
#[derive(Default)]
struct Members {
    nodes: BTreeMap<GroupKey, Vec<usize>>,
    edges: BTreeMap<GroupKey, Vec<[usize; 2]>>,
    cells: BTreeMap<GroupKey, Vec<usize>>,
}

impl Raw {
    /// `off`: where the coordinates are; `tag_off`: where the tag is.
    pub(super) fn add_node(
        &mut self,
        ctx: Ctx,
        (off, tag_off): (usize, usize),
        bin: bool,
        tag: u64,
        xyz: [f64; 3],
    ) -> Result<()> {
        if let Some(c) = xyz.iter().position(|v| !v.is_finite()) {
            return Err(ctx.at(
                off,
                bin,
                format!(
                    "node {tag}: coordinate {} is {}, not a finite number",
                    ["x", "y", "z"][c],
                    xyz[c]
                ),
            ));
        }
        let index = self.nodes.len();
        if self.tag_index.insert(tag, index).is_some() {
            return Err(ctx.at(
                tag_off,
                bin,
                format!("node tag {tag} appears twice in $Nodes"),
            ));
        }
        self.nodes.push([xyz[0], xyz[1]]);
        Ok(())
    }

    /// The index of the node with tag `tag`, which element `elem` refers to.
    pub(super) fn node(
        &self,
        ctx: Ctx,
        off: usize,
        bin: bool,
        elem: u64,
        tag: u64,
    ) -> Result<usize> {
        self.tag_index.get(&tag).copied().ok_or_else(|| {
            ctx.at(
                off,
                bin,
                format!("element {elem} refers to node tag {tag}, which is not in $Nodes"),
            )
        })
    }

    /// An element of type `et` in entity `key` with nodes `conn` (0-based indices).
    pub(super) fn add_element(&mut self, et: EType, key: i32, conn: &[usize]) {
        match et {
            EType::Point => self.points.push((key, conn[0])),
            EType::Line => self.lines.push((key, [conn[0], conn[1]])),
            EType::Tri | EType::Quad => {
                let kind = if et == EType::Tri {
                    CellKind::Tri3
                } else {
                    CellKind::Quad4
                };
                self.cells.push(Cell {
                    kind,
                    nodes: conn.to_vec(),
                });
                self.cell_key.push(key);
            }
        }
    }

    /// Entity `(dim, tag)` with physical tags `phys`; listed twice is an error.
    pub(super) fn add_entity(
        &mut self,
        ctx: Ctx,
        off: usize,
        bin: bool,
        dim: i32,
        tag: i32,
        phys: Vec<i32>,
    ) -> Result<()> {
        if self.entities.insert((dim, tag), phys).is_some() {
            return Err(ctx.at(
                off,
                bin,
                format!("entity of dimension {dim} with tag {tag} is listed twice in $Entities"),
            ));
        }
        Ok(())
    }

    /// Builds the mesh and its named groups.
    pub(super) fn finish(mut self, ctx: Ctx) -> Result<Mesh> {
        self.cell_extra.sort_unstable();
        let carried = self.carried_groups(ctx)?;
        let members = self.members(&carried);
        let groups = self.named_groups(ctx, members)?;
        Ok(Mesh {
            nodes: self.nodes,
            cells: self.cells,
            groups,
        })
    }

    /// The physical tags of entity `key` of dimension `dim` (none if it is not listed).
    fn phys(&self, dim: i32, key: i32) -> &[i32] {
        const NO_PHYS: &[i32] = &[];
        self.entities
            .get(&(dim, key))
            .map_or(NO_PHYS, |v| v.as_slice())
    }

    /// Every (dim, physical tag) carried by an entity: each gives a group, possibly empty.
    /// A physical name that no entity carries is an error.
    fn carried_groups(&self, ctx: Ctx) -> Result<BTreeSet<GroupKey>> {
        let mut carried: BTreeSet<GroupKey> = BTreeSet::new();
        for (&(dim, _), tags) in &self.entities {
            if (0..=2).contains(&dim) {
                carried.extend(tags.iter().map(|&p| (dim, p)));
            }
        }
        for n in &self.names {
            if !carried.contains(&(n.dim, n.tag)) {
                return Err(ctx.err(
                    n.off,
                    format!(
                        "physical group \"{}\" (dimension {}, tag {}) is named here, but no \
                         entity or element belongs to it",
                        n.name, n.dim, n.tag
                    ),
                ));
            }
        }
        Ok(carried)
    }

    /// The members of each carried group: the node of each point element, the edge of each
    /// line element (file order), and each cell once (ascending), also if it is in a group
    /// through `cell_extra`.
    fn members(&self, carried: &BTreeSet<GroupKey>) -> Members {
        let mut m = Members::default();
        for &key in carried {
            match key.0 {
                0 => drop(m.nodes.entry(key).or_default()),
                1 => drop(m.edges.entry(key).or_default()),
                _ => drop(m.cells.entry(key).or_default()),
            }
        }
        for &(key, n) in &self.points {
            for &p in self.phys(0, key) {
                m.nodes.entry((0, p)).or_default().push(n);
            }
        }
        for &(key, e) in &self.lines {
            for &p in self.phys(1, key) {
                m.edges.entry((1, p)).or_default().push(e);
            }
        }
        let mut extra = self.cell_extra.iter().peekable();
        for (i, &key) in self.cell_key.iter().enumerate() {
            let mut tags = self.phys(2, key).to_vec();
            while let Some(&(_, p)) = extra.next_if(|&&(c, _)| c == i) {
                tags.push(p);
            }
            tags.sort_unstable();
            tags.dedup();
            for p in tags {
                m.cells.entry((2, p)).or_default().push(i);
            }
        }
        m
    }

    /// The groups under their physical names (`physical_<tag>` for an unnamed group); two
    /// groups of one dimension with the same name are an error.
    fn named_groups(&self, ctx: Ctx, members: Members) -> Result<Groups> {
        let names: HashMap<GroupKey, &PhysName> =
            self.names.iter().map(|n| ((n.dim, n.tag), n)).collect();
        let name_of = |key: GroupKey| -> (String, usize) {
            match names.get(&key) {
                Some(n) if !n.name.is_empty() => (n.name.clone(), n.off),
                Some(n) => (format!("physical_{}", key.1), n.off),
                None => (format!("physical_{}", key.1), ctx.data.len()),
            }
        };
        let mut groups = Groups::default();
        insert_named(ctx, 0, &name_of, members.nodes, &mut groups.nodes)?;
        insert_named(ctx, 1, &name_of, members.edges, &mut groups.edges)?;
        insert_named(ctx, 2, &name_of, members.cells, &mut groups.cells)?;
        Ok(groups)
    }
}

/// Moves the groups of dimension `dim` into `named` under their names; a name already taken
/// in that dimension is an error.
fn insert_named<V>(
    ctx: Ctx,
    dim: i32,
    name_of: &dyn Fn(GroupKey) -> (String, usize),
    groups: BTreeMap<GroupKey, V>,
    named: &mut BTreeMap<String, V>,
) -> Result<()> {
    for (key, v) in groups {
        let (name, off) = name_of(key);
        if named.contains_key(&name) {
            return Err(ctx.err(
                off,
                format!("two physical groups of dimension {dim} are both called \"{name}\""),
            ));
        }
        named.insert(name, v);
    }
    Ok(())
}
