//! The reader: the `$MeshFormat` header decides the format, then each section goes to the
//! parser of that format (`v41_ascii.rs`, `v41_binary.rs`, `v22.rs`); `$PhysicalNames`, text
//! in every format, is parsed here. What the sections give is collected in a [`Raw`] and turned
//! into the mesh at the end.

use std::path::Path;

use super::binary::Bin;
use super::lexer::{show, trim_bytes, Ctx, Src};
use super::raw::{PhysName, Raw};
use super::{v22, v41_ascii, v41_binary};
use crate::error::Result;
use crate::mesh::Mesh;

/// The formats fpz reads.
#[derive(Clone, Copy)]
enum Format {
    V22,
    V41Ascii,
    V41Binary(Bin),
}

/// Parses the bytes of a `.msh` file; `name` only names the file in error messages.
pub fn read_bytes(name: &Path, data: &[u8]) -> Result<Mesh> {
    let ctx = Ctx { file: name, data };
    let mut src = Src { ctx, pos: 0 };
    let format = read_format(&mut src)?;
    let raw = read_sections(&mut src, format)?;
    raw.finish(ctx)
}

/// The `$MeshFormat` section, which must come first: version, file type and data size (and,
/// in a binary file, the integer 1 that gives the byte order).
fn read_format(src: &mut Src) -> Result<Format> {
    let ctx = src.ctx;
    match src.next_nonblank() {
        Some((_, b)) if trim_bytes(b) == b"$MeshFormat" => {}
        Some((off, b)) => {
            return Err(ctx.err(
                off,
                format!(
                    "expected $MeshFormat as the first line of a Gmsh file, found '{}'",
                    show(&String::from_utf8_lossy(b))
                ),
            ))
        }
        None => return Err(ctx.err(0, "the file is empty (expected $MeshFormat)")),
    }
    let mut t = src.toks("the format line 'version file-type data-size'")?;
    let fmt_off = t.off;
    let version = t.word("the MSH version")?;
    let file_type: u32 = t.int("the file type (0 ASCII, 1 binary)")?;
    let data_size: usize = t.int("the data size")?;
    t.done("the format line")?;
    let v41 = match version {
        "4.1" => true,
        "2.2" => false,
        v => {
            return Err(ctx.err(
                fmt_off,
                format!(
                    "MSH version {} is not supported; fpz reads 4.1 (ASCII or binary) \
                 and 2.2 (ASCII) (in Gmsh: File > Export, 'Version 4 ASCII')",
                    show(v)
                ),
            ))
        }
    };
    let format = match file_type {
        0 if v41 => Format::V41Ascii,
        0 => Format::V22,
        1 if !v41 => {
            return Err(ctx.err(
                fmt_off,
                "MSH 2.2 binary is not supported; fpz reads 2.2 ASCII and 4.1 ASCII or binary",
            ))
        }
        1 => {
            if data_size != 8 && data_size != 4 {
                return Err(ctx.err(
                    fmt_off,
                    format!("data size {data_size} is not supported (size_t must be 8 or 4 bytes)"),
                ));
            }
            Format::V41Binary(read_byte_order(src, data_size)?)
        }
        n => {
            return Err(ctx.err(
                fmt_off,
                format!("file type {n} is neither 0 (ASCII) nor 1 (binary)"),
            ))
        }
    };
    src.expect("$EndMeshFormat")?;
    Ok(format)
}

/// The binary layout: the byte order is the one in which the check integer reads 1.
fn read_byte_order(src: &mut Src, size: usize) -> Result<Bin> {
    let off = src.pos;
    let b = src.take(4, "the endianness check integer (1)")?;
    let b = [b[0], b[1], b[2], b[3]];
    let le = if i32::from_le_bytes(b) == 1 {
        true
    } else if i32::from_be_bytes(b) == 1 {
        false
    } else {
        return Err(src.ctx.err_bin(
            off,
            format!("the endianness check integer is {b:02x?}, not 1 in either byte order"),
        ));
    };
    Ok(Bin { le, size })
}

/// Every section after `$MeshFormat`, each at most once; `$Nodes` before `$Elements`, both
/// required; unknown sections (and `$Entities` in 2.2) skipped.
fn read_sections(src: &mut Src, format: Format) -> Result<Raw> {
    let ctx = src.ctx;
    let v41 = !matches!(format, Format::V22);
    let mut raw = Raw::default();
    let mut seen: Vec<&'static str> = Vec::new();
    let mut have_nodes = false;
    let mut have_elements = false;
    while let Some((off, b)) = src.next_nonblank() {
        let head = trim_bytes(b);
        let section: &'static str = match head {
            b"$PhysicalNames" => "$PhysicalNames",
            b"$Entities" if v41 => "$Entities",
            b"$Nodes" => "$Nodes",
            b"$Elements" => "$Elements",
            _ if head.first() == Some(&b'$') && !head.starts_with(b"$End") => {
                src.skip_section(off, head)?;
                continue;
            }
            _ => {
                return Err(ctx.err(
                    off,
                    format!(
                        "expected a section such as $Nodes, found '{}'",
                        show(&String::from_utf8_lossy(head))
                    ),
                ))
            }
        };
        if seen.contains(&section) {
            return Err(ctx.err(off, format!("a second {section} section")));
        }
        seen.push(section);
        match (section, format) {
            ("$PhysicalNames", _) => read_physical_names(src, &mut raw)?,
            ("$Entities", Format::V41Binary(b)) => v41_binary::read_entities(src, b, &mut raw)?,
            ("$Entities", _) => v41_ascii::read_entities(src, &mut raw)?,
            ("$Nodes", _) => {
                have_nodes = true;
                match format {
                    Format::V22 => v22::read_nodes(src, &mut raw)?,
                    Format::V41Ascii => v41_ascii::read_nodes(src, &mut raw)?,
                    Format::V41Binary(b) => v41_binary::read_nodes(src, b, &mut raw)?,
                }
            }
            _ => {
                if !have_nodes {
                    return Err(ctx.err(off, "found $Elements before $Nodes"));
                }
                have_elements = true;
                match format {
                    Format::V22 => v22::read_elements(src, &mut raw)?,
                    Format::V41Ascii => v41_ascii::read_elements(src, &mut raw)?,
                    Format::V41Binary(b) => v41_binary::read_elements(src, b, &mut raw)?,
                }
            }
        }
    }
    if !have_nodes || !have_elements {
        let missing = if have_nodes { "$Elements" } else { "$Nodes" };
        return Err(ctx.err(ctx.data.len(), format!("the file has no {missing} section")));
    }
    Ok(raw)
}

/// The count in a section header must equal the sum of its blocks' counts (4.1).
pub(super) fn check_total(
    ctx: Ctx,
    off: usize,
    bin: bool,
    what: &str,
    header: usize,
    found: usize,
) -> Result<()> {
    if header != found {
        return Err(ctx.at(
            off,
            bin,
            format!("the section header announces {header} {what}, but its blocks hold {found}"),
        ));
    }
    Ok(())
}

/// `$PhysicalNames`: 'dimension tag "name"' lines (text in every format).
fn read_physical_names(src: &mut Src, raw: &mut Raw) -> Result<()> {
    let ctx = src.ctx;
    let mut t = src.toks("the number of physical names")?;
    let n: usize = t.int("the number of physical names")?;
    t.done("the number of physical names")?;
    for _ in 0..n {
        let line = src.line("a physical name 'dimension tag \"name\"'")?;
        let off = line.off;
        let mut t = src.toks_of(&line);
        let dim: i32 = t.int("the physical dimension")?;
        let tag: i32 = t.int("the physical tag")?;
        // The name is the rest of the line, between double quotes (it may hold spaces).
        let rest = {
            let mut r = line.text.trim_start();
            for _ in 0..2 {
                let end = r.find(|c: char| c.is_ascii_whitespace()).unwrap_or(r.len());
                r = r[end..].trim_start();
            }
            r.trim_end()
        };
        if rest.len() < 2 || !rest.starts_with('"') || !rest.ends_with('"') {
            return Err(ctx.err(
                off,
                format!(
                    "expected a physical name in double quotes after the dimension and tag, \
                     found '{}'",
                    show(rest)
                ),
            ));
        }
        let name = rest[1..rest.len() - 1].to_string();
        if !(0..=2).contains(&dim) {
            return Err(ctx.err(
                off,
                format!(
                    "physical group \"{name}\" has dimension {dim}; fpz is 2D and reads \
                     physical groups of dimension 0, 1 and 2"
                ),
            ));
        }
        if raw.names.iter().any(|p| p.dim == dim && p.tag == tag) {
            return Err(ctx.err(
                off,
                format!("physical tag {tag} of dimension {dim} is named twice"),
            ));
        }
        raw.names.push(PhysName {
            dim,
            tag,
            name,
            off,
        });
    }
    src.expect("$EndPhysicalNames")
}
