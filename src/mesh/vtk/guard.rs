//! The sizes a zlib-compressed VTK XML file declares, checked before vtkio reads it.
//!
//! A compressed data array starts with the header [nb][nu][np][nc_1] … [nc_nb] (block count,
//! block size, last block's size, compressed size of each block; UInt32 or UInt64 as the
//! file's `header_type` says). vtkio allocates the uncompressed size nu·(nb − 1) + np before
//! it decompresses anything, so a corrupt header (or nb = 0, which wraps) asks for hundreds of
//! GB and the allocation failure aborts the process, which no error handling can catch. zlib
//! expands data at most 1032:1, so an array whose declared size exceeds that of the bytes it
//! carries is refused here, with its name.

use base64::Engine;

/// zlib's largest expansion (deflate's stored-block limit is 1032:1), with slack.
const MAX_RATIO: usize = 1100;

/// The value of attribute `name` in the start tag `tag` (either quote style).
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(i) = tag[from..].find(name) {
        let at = from + i;
        from = at + name.len();
        let before_ok = at == 0 || tag.as_bytes()[at - 1].is_ascii_whitespace();
        let rest = tag[from..].trim_start();
        if !before_ok || !rest.starts_with('=') {
            continue;
        }
        let rest = rest[1..].trim_start();
        let quote = rest.chars().next()?;
        if quote != '"' && quote != '\'' {
            return None;
        }
        let value = &rest[1..];
        return value.find(quote).map(|end| &value[..end]);
    }
    None
}

/// The start tags `<name …>` of the text, with the byte offset just after each.
fn start_tags<'a>(text: &'a str, name: &'a str) -> impl Iterator<Item = (&'a str, usize)> + 'a {
    let open = format!("<{name}");
    let mut from = 0;
    std::iter::from_fn(move || loop {
        let i = text[from..].find(&open)? + from;
        let after_name = i + open.len();
        let end = text[after_name..].find('>')? + after_name;
        from = end + 1;
        let next = text.as_bytes().get(after_name).copied().unwrap_or(b'>');
        if next.is_ascii_whitespace() || next == b'>' || next == b'/' {
            return Some((&text[after_name..end], end + 1));
        }
    })
}

/// 4·⌈n/3⌉: base64 characters that encode n bytes.
fn b64_len(n: usize) -> Option<usize> {
    n.checked_add(2)?.checked_div(3)?.checked_mul(4)
}

/// Checks one array's base64 payload (header, then data); Err with the reason.
fn check_payload(payload: &[u8], word: usize, little: bool) -> Result<(), String> {
    let decode = |n_bytes: usize| -> Option<Vec<u8>> {
        let chars = b64_len(n_bytes)?;
        base64::engine::general_purpose::STANDARD
            .decode(payload.get(..chars)?)
            .ok()
    };
    let number = |b: &[u8]| -> usize {
        let mut v = [0u8; 8];
        if little {
            v[..word].copy_from_slice(b);
            u64::from_le_bytes(v) as usize
        } else {
            v[8 - word..].copy_from_slice(b);
            u64::from_be_bytes(v) as usize
        }
    };
    // What vtkio cannot decode it rejects by itself, before allocating.
    let Some(first) = decode(word).filter(|b| b.len() >= word) else {
        return Ok(());
    };
    let nb = number(&first[..word]);
    let carried = payload.len() / 4 * 3;
    if nb == 0 || nb > carried {
        return Err(format!(
            "its zlib header declares {nb} blocks for {carried} bytes of data"
        ));
    }
    let Some(header) = (3 + nb)
        .checked_mul(word)
        .and_then(decode)
        .filter(|b| b.len() >= 3 * word)
    else {
        return Ok(());
    };
    let (nu, np) = (
        number(&header[word..2 * word]),
        number(&header[2 * word..3 * word]),
    );
    let declared = nu
        .checked_mul(nb - 1)
        .and_then(|v| v.checked_add(np))
        .unwrap_or(usize::MAX);
    if declared > MAX_RATIO.saturating_mul(carried) {
        return Err(format!(
            "its zlib header declares {declared} uncompressed bytes from {carried} bytes of data (zlib expands at most 1032:1)"
        ));
    }
    Ok(())
}

/// Ok unless a zlib-compressed data array of the VTK XML text declares more than its bytes can
/// hold; the error names the array.
pub fn check(bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    let Some((root, _)) = start_tags(&text, "VTKFile").next() else {
        return Ok(());
    };
    if attribute(root, "compressor") != Some("vtkZLibDataCompressor") {
        return Ok(());
    }
    let word = if attribute(root, "header_type") == Some("UInt64") {
        8
    } else {
        4
    };
    let little = attribute(root, "byte_order") != Some("BigEndian");
    // Appended base64 data: after the `_` that follows the AppendedData tag.
    let appended = start_tags(&text, "AppendedData")
        .next()
        .filter(|(tag, _)| attribute(tag, "encoding") == Some("base64"))
        .and_then(|(_, at)| {
            let rest = text[at..].trim_start();
            let data = rest.strip_prefix('_')?;
            Some(&data[..data.find('<').unwrap_or(data.len())])
        });
    for (tag, at) in start_tags(&text, "DataArray") {
        let payload = match attribute(tag, "format") {
            Some("binary") => {
                let rest = &text[at..];
                rest[..rest.find('<').unwrap_or(rest.len())].trim()
            }
            Some("appended") => {
                let offset = attribute(tag, "offset").and_then(|o| o.trim().parse::<usize>().ok());
                match (appended, offset) {
                    (Some(a), Some(o)) if o <= a.len() => &a[o..],
                    _ => continue,
                }
            }
            _ => continue,
        };
        check_payload(payload.as_bytes(), word, little).map_err(|why| {
            format!(
                "DataArray \"{}\": {why}: a corrupt file",
                attribute(tag, "Name").unwrap_or("?")
            )
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn payload(header: &[u32], data: &[u8]) -> String {
        let b64 = base64::engine::general_purpose::STANDARD;
        let h: Vec<u8> = header.iter().flat_map(|v| v.to_le_bytes()).collect();
        format!("{}{}", b64.encode(h), b64.encode(data))
    }

    fn file(p: &str) -> String {
        format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\" header_type=\"UInt32\" compressor=\"vtkZLibDataCompressor\">\n<UnstructuredGrid><Piece NumberOfPoints=\"1\" NumberOfCells=\"0\"><Points>\n<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"binary\">\n{p}\n</DataArray>\n</Points></Piece></UnstructuredGrid></VTKFile>\n"
        )
    }

    /// TEST GOAL: a header within zlib's expansion limit passes; a block size of 4 GB for 12
    /// bytes of data, and nb = 0 (which wraps in nu·(nb − 1)), are refused naming the array.
    /// REFERENCE: the VTK XML compressed-array layout [nb][nu][np][nc…] and deflate's 1032:1
    /// limit.
    #[test]
    fn declared_sizes_beyond_zlib_expansion_are_refused() {
        let data = [0x78u8, 0x9c, 3, 0, 0, 0, 0, 1, 0, 0, 0, 0];
        assert_eq!(
            check(file(&payload(&[1, 24, 24, 12], &data)).as_bytes()),
            Ok(())
        );
        let huge = check(file(&payload(&[2, u32::MAX, 24, 6, 6], &data)).as_bytes()).unwrap_err();
        assert!(
            huge.contains("DataArray \"Points\"") && huge.contains("uncompressed bytes"),
            "{huge}"
        );
        let none = check(file(&payload(&[0, 24, 24], &data)).as_bytes()).unwrap_err();
        assert!(none.contains("0 blocks"), "{none}");
        // Without compression nothing is checked.
        let plain = file("AAAA").replace(" compressor=\"vtkZLibDataCompressor\"", "");
        assert_eq!(check(plain.as_bytes()), Ok(()));
    }
}
