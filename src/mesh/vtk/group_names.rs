//! Group names in VTK files: fpz writes a cell group's name into the `<!-- fpz:group_names
//! id=name … -->` comment of a `.vtu` (by [`crate::output::vtk`]) and reads it back (by
//! [`super::file`]); the bytes that would break the comment or the `id=name` list are
//! percent-encoded (`%XX`).

use std::fmt::Write;

/// Percent-encodes the bytes that could break the XML comment or the `id=name` list.
pub fn percent_encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for &b in s.as_bytes() {
        match b {
            b'%' | b' ' | b'-' | b'<' | b'>' | b'&' | b'=' | 0..=0x20 | 0x7f..=0xff => {
                let _ = write!(out, "%{b:02X}");
            }
            _ => out.push(b as char),
        }
    }
    out
}

/// Inverse of [`percent_encode`]; `None` on a malformed escape or invalid UTF-8.
pub fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_roundtrip() {
        for s in ["bulk", "notch tip", "a-b%c<d>&e=f", "Größe", ""] {
            let e = percent_encode(s);
            assert!(
                !e.contains(' ') && !e.contains('-') && !e.contains('='),
                "{e}"
            );
            assert_eq!(percent_decode(&e).as_deref(), Some(s));
        }
        assert_eq!(percent_decode("%4"), None);
        assert_eq!(percent_decode("%zz"), None);
    }
}
