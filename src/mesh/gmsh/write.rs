//! The writer: a mesh as Gmsh MSH 4.1, ASCII or binary, laid out by [`Plan`] and written
//! through the one atomic writer ([`crate::atomic_file`]).

use std::fmt::Write as _;
use std::path::Path;

use super::plan::Plan;
use crate::atomic_file::write_atomic;
use crate::error::Result;
use crate::mesh::Mesh;

/// Writes `mesh` as a Gmsh MSH 4.1 ASCII file, atomically (a temporary file in the same
/// directory, renamed at the end).
///
/// Layout, chosen so that every group survives [`read`](super::read):
/// * nodes: one block, tags `1..=N` in mesh order (so indices are preserved);
/// * node sets: every node of every node set is its own point entity carrying the set's
///   physical tag, with one point element (type 15); an empty node set is a point entity at
///   the origin with the tag and no element;
/// * edge sets: one curve entity per set, one line element (type 1) per edge, in order;
/// * cells: each run of consecutive cells with the same kind and the same cell-block
///   membership is one surface entity carrying the physical tags of those blocks (none for
///   cells in no block), so cell order is preserved and a cell may be in several blocks;
///   a block left without cells is carried by an extra surface entity without elements.
///
/// Read back, a cell block comes out sorted and without repeats, as it is rebuilt from the
/// cells' membership. **[`CellKind::Interface4`] cells are not written** (Gmsh has no
/// zero-thickness element; `mesh::interface` inserts them again after reading); the other
/// cells are renumbered accordingly and interface cells are dropped from cell blocks, while
/// all nodes, including the duplicated interface nodes, are written.
///
/// Errors: a cell or group index out of range, a cell with the wrong number of nodes, a
/// non-finite coordinate, or a group name that is empty or contains `"` or a line break.
///
/// [`CellKind::Interface4`]: crate::mesh::CellKind::Interface4
pub fn write(path: &Path, mesh: &Mesh) -> Result<()> {
    let plan = Plan::new(mesh)?;
    write_atomic(path, plan.ascii(mesh).as_bytes())
}

/// As [`write()`], but MSH 4.1 binary (little-endian, 8-byte `size_t`).
pub fn write_binary(path: &Path, mesh: &Mesh) -> Result<()> {
    let plan = Plan::new(mesh)?;
    write_atomic(path, &plan.binary(mesh))
}

impl Plan {
    /// `$PhysicalNames` (text in both forms; nothing if there are no groups).
    fn physical_names(&self, out: &mut Vec<u8>) {
        if self.names.is_empty() {
            return;
        }
        let mut s = format!("$PhysicalNames\n{}\n", self.names.len());
        for (dim, tag, name) in &self.names {
            let _ = writeln!(s, "{dim} {tag} \"{name}\"");
        }
        s.push_str("$EndPhysicalNames\n");
        out.extend_from_slice(s.as_bytes());
    }

    /// The file as MSH 4.1 ASCII.
    fn ascii(&self, mesh: &Mesh) -> String {
        let mut head = b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n".to_vec();
        self.physical_names(&mut head);
        let mut s = String::from_utf8(head).unwrap_or_default();
        let _ = writeln!(
            s,
            "$Entities\n{} {} {} 0",
            self.points.len(),
            self.curves.len(),
            self.surfaces.len()
        );
        let phys = |s: &mut String, p: &[i32]| {
            let _ = write!(s, " {}", p.len());
            for t in p {
                let _ = write!(s, " {t}");
            }
        };
        for e in &self.points {
            let _ = write!(s, "{} {} {} 0", e.tag, num(e.bbox[0]), num(e.bbox[1]));
            phys(&mut s, &e.phys);
            s.push('\n');
        }
        for e in self.curves.iter().chain(&self.surfaces) {
            let b = e.bbox;
            let _ = write!(
                s,
                "{} {} {} 0 {} {} 0",
                e.tag,
                num(b[0]),
                num(b[1]),
                num(b[2]),
                num(b[3])
            );
            phys(&mut s, &e.phys);
            s.push_str(" 0\n");
        }
        s.push_str("$EndEntities\n$Nodes\n");
        let nn = mesh.nodes.len();
        if nn == 0 {
            s.push_str("0 0 0 0\n");
        } else {
            let _ = writeln!(s, "1 {nn} 1 {nn}\n2 {} 0 {nn}", self.node_entity);
            for i in 1..=nn {
                let _ = writeln!(s, "{i}");
            }
            for [x, y] in &mesh.nodes {
                let _ = writeln!(s, "{} {} 0", num(*x), num(*y));
            }
        }
        s.push_str("$EndNodes\n$Elements\n");
        let ne = self.n_elements();
        let _ = writeln!(
            s,
            "{} {ne} {} {ne}",
            self.blocks.len(),
            if ne == 0 { 0 } else { 1 }
        );
        let mut tag = 0usize;
        for b in &self.blocks {
            let k = b.et.nodes();
            let _ = writeln!(
                s,
                "{} {} {} {}",
                b.dim,
                b.entity,
                b.et.code(),
                b.conn.len() / k
            );
            for e in b.conn.chunks(k) {
                tag += 1;
                let _ = write!(s, "{tag}");
                for n in e {
                    let _ = write!(s, " {}", n + 1);
                }
                s.push('\n');
            }
        }
        s.push_str("$EndElements\n");
        s
    }

    /// The file as MSH 4.1 binary.
    fn binary(&self, mesh: &Mesh) -> Vec<u8> {
        let mut o = b"$MeshFormat\n4.1 1 8\n".to_vec();
        o.extend_from_slice(&1i32.to_le_bytes());
        o.extend_from_slice(b"\n$EndMeshFormat\n");
        self.physical_names(&mut o);
        let int = |o: &mut Vec<u8>, v: i32| o.extend_from_slice(&v.to_le_bytes());
        let size = |o: &mut Vec<u8>, v: usize| o.extend_from_slice(&(v as u64).to_le_bytes());
        let real = |o: &mut Vec<u8>, v: f64| o.extend_from_slice(&v.to_le_bytes());
        o.extend_from_slice(b"$Entities\n");
        for n in [self.points.len(), self.curves.len(), self.surfaces.len(), 0] {
            size(&mut o, n);
        }
        for e in &self.points {
            int(&mut o, e.tag);
            real(&mut o, e.bbox[0]);
            real(&mut o, e.bbox[1]);
            real(&mut o, 0.0);
            size(&mut o, e.phys.len());
            e.phys.iter().for_each(|&p| int(&mut o, p));
        }
        for e in self.curves.iter().chain(&self.surfaces) {
            int(&mut o, e.tag);
            for v in [e.bbox[0], e.bbox[1], 0.0, e.bbox[2], e.bbox[3], 0.0] {
                real(&mut o, v);
            }
            size(&mut o, e.phys.len());
            e.phys.iter().for_each(|&p| int(&mut o, p));
            size(&mut o, 0);
        }
        o.extend_from_slice(b"\n$EndEntities\n$Nodes\n");
        let nn = mesh.nodes.len();
        if nn == 0 {
            (0..4).for_each(|_| size(&mut o, 0));
        } else {
            for v in [1, nn, 1, nn] {
                size(&mut o, v);
            }
            int(&mut o, 2);
            int(&mut o, self.node_entity);
            int(&mut o, 0);
            size(&mut o, nn);
            (1..=nn).for_each(|i| size(&mut o, i));
            for [x, y] in &mesh.nodes {
                real(&mut o, *x);
                real(&mut o, *y);
                real(&mut o, 0.0);
            }
        }
        o.extend_from_slice(b"\n$EndNodes\n$Elements\n");
        let ne = self.n_elements();
        for v in [self.blocks.len(), ne, usize::from(ne > 0), ne] {
            size(&mut o, v);
        }
        let mut tag = 0usize;
        for b in &self.blocks {
            let k = b.et.nodes();
            int(&mut o, b.dim);
            int(&mut o, b.entity);
            int(&mut o, b.et.code());
            size(&mut o, b.conn.len() / k);
            for e in b.conn.chunks(k) {
                tag += 1;
                size(&mut o, tag);
                e.iter().for_each(|&n| size(&mut o, n + 1));
            }
        }
        o.extend_from_slice(b"\n$EndElements\n");
        o
    }
}

/// A number written so that it reads back exactly (shortest round-trip form).
fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
