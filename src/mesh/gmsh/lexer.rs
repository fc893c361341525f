//! The text side of reading a `.msh` file: the file and its line numbers for error messages
//! ([`Ctx`]), a cursor over its lines ([`Src`]) and the values of one line ([`Toks`]).
//! Binary values are read by the same cursor (see `binary.rs`).

use crate::error::{Error, Result};
use std::path::Path;

/// The file, for error messages.
#[derive(Clone, Copy)]
pub(super) struct Ctx<'a> {
    pub(super) file: &'a Path,
    pub(super) data: &'a [u8],
}

impl<'a> Ctx<'a> {
    /// The 1-based line holding byte `off` (the last line at or past the end).
    fn line_of(&self, off: usize) -> usize {
        let end = off.min(self.data.len());
        let mut line = 1 + self.data[..end].iter().filter(|&&b| b == b'\n').count();
        if off >= self.data.len() && self.data.last() == Some(&b'\n') && line > 1 {
            line -= 1;
        }
        line
    }
    pub(super) fn err(&self, off: usize, msg: impl Into<String>) -> Error {
        Error::parse(self.file, self.line_of(off), msg)
    }
    pub(super) fn err_bin(&self, off: usize, msg: impl std::fmt::Display) -> Error {
        Error::parse(self.file, self.line_of(off), format!("byte {off}: {msg}"))
    }
    pub(super) fn at(&self, off: usize, bin: bool, msg: impl Into<String>) -> Error {
        if bin {
            self.err_bin(off, msg.into())
        } else {
            self.err(off, msg)
        }
    }
}

/// A token for an error message, shortened if long.
pub(super) fn show(s: &str) -> String {
    let s: String = s.chars().filter(|c| !c.is_control()).collect();
    if s.chars().count() > 40 {
        let head: String = s.chars().take(40).collect();
        format!("{head}…")
    } else {
        s
    }
}

/// `b` without leading and trailing ASCII whitespace.
pub(super) fn trim_bytes(mut b: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = b {
        if first.is_ascii_whitespace() {
            b = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = b {
        if last.is_ascii_whitespace() {
            b = rest;
        } else {
            break;
        }
    }
    b
}

/// At most `count` items, and no more than the remaining bytes can hold.
pub(super) fn cap(count: usize, remaining: usize, bytes_per_item: usize) -> usize {
    count.min(remaining / bytes_per_item.max(1))
}

/// One non-blank line of text and the offset of its first byte.
pub(super) struct Line<'a> {
    pub(super) off: usize,
    pub(super) text: &'a str,
}

/// A cursor over the file: `pos` is the offset of the next byte to read.
pub(super) struct Src<'a> {
    pub(super) ctx: Ctx<'a>,
    pub(super) pos: usize,
}

impl<'a> Src<'a> {
    /// Bytes not read yet.
    pub(super) fn remaining(&self) -> usize {
        self.ctx.data.len().saturating_sub(self.pos)
    }

    /// The next line (without its `\n` or `\r\n`) and its offset; `None` at the end.
    fn raw_line(&mut self) -> Option<(usize, &'a [u8])> {
        let data = self.ctx.data;
        if self.pos >= data.len() {
            return None;
        }
        let start = self.pos;
        let end = data[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(data.len(), |p| start + p);
        self.pos = (end + 1).min(data.len());
        let mut line = &data[start..end];
        if let [rest @ .., b'\r'] = line {
            line = rest;
        }
        Some((start, line))
    }

    /// The next line holding something other than whitespace.
    pub(super) fn next_nonblank(&mut self) -> Option<(usize, &'a [u8])> {
        loop {
            let (off, b) = self.raw_line()?;
            if b.iter().any(|c| !c.is_ascii_whitespace()) {
                return Some((off, b));
            }
        }
    }

    /// The next non-blank line as text; `what` names what was expected, for errors.
    pub(super) fn line(&mut self, what: &str) -> Result<Line<'a>> {
        let ctx = self.ctx;
        let (off, b) = self.next_nonblank().ok_or_else(|| {
            ctx.err(
                ctx.data.len(),
                format!("unexpected end of file: expected {what}"),
            )
        })?;
        let text = std::str::from_utf8(b).map_err(|_| {
            ctx.err(
                off,
                format!("expected {what}, found bytes that are not text"),
            )
        })?;
        Ok(Line { off, text })
    }

    /// The values of the next non-blank line.
    pub(super) fn toks(&mut self, what: &str) -> Result<Toks<'a>> {
        let line = self.line(what)?;
        Ok(self.toks_of(&line))
    }

    /// The values of a line already read.
    pub(super) fn toks_of(&self, line: &Line<'a>) -> Toks<'a> {
        Toks {
            ctx: self.ctx,
            off: line.off,
            it: line.text.split_ascii_whitespace(),
            count: 0,
        }
    }

    /// The next non-blank line must be `marker` (e.g. `$EndNodes`).
    pub(super) fn expect(&mut self, marker: &str) -> Result<()> {
        let line = self.line(marker)?;
        if line.text.trim() != marker {
            return Err(self.ctx.err(
                line.off,
                format!(
                    "expected {marker}, found '{}' (does a count not match the data?)",
                    show(line.text.trim())
                ),
            ));
        }
        Ok(())
    }

    /// Skips an unknown section `$Name` up to its `$EndName` line.
    pub(super) fn skip_section(&mut self, off: usize, head: &[u8]) -> Result<()> {
        let mut end = b"$End".to_vec();
        end.extend_from_slice(&head[1..]);
        while let Some((_, b)) = self.raw_line() {
            if trim_bytes(b) == end.as_slice() {
                return Ok(());
            }
        }
        Err(self.ctx.err(
            off,
            format!(
                "section {} has no {}",
                show(&String::from_utf8_lossy(head)),
                show(&String::from_utf8_lossy(&end))
            ),
        ))
    }
}

/// The values of one text line.
pub(super) struct Toks<'a> {
    ctx: Ctx<'a>,
    /// Offset of the line's first byte.
    pub(super) off: usize,
    it: std::str::SplitAsciiWhitespace<'a>,
    count: usize,
}

impl<'a> Toks<'a> {
    /// Bytes from this line to the end of the file (bound for allocations from counts on it).
    pub(super) fn bytes_left(&self) -> usize {
        self.ctx.data.len().saturating_sub(self.off)
    }

    /// The next value as it is written.
    pub(super) fn word(&mut self, what: &str) -> Result<&'a str> {
        match self.it.next() {
            Some(w) => {
                self.count += 1;
                Ok(w)
            }
            None => Err(self.ctx.err(
                self.off,
                format!(
                    "expected {what}, but the line ends after {} value(s)",
                    self.count
                ),
            )),
        }
    }
    /// The next value as an integer of type `T`.
    pub(super) fn int<T: std::str::FromStr>(&mut self, what: &str) -> Result<T> {
        let w = self.word(what)?;
        w.parse().map_err(|_| {
            self.ctx.err(
                self.off,
                format!("expected {what} (an integer), found '{}'", show(w)),
            )
        })
    }
    /// A number that is used: must be finite.
    pub(super) fn real(&mut self, what: &str) -> Result<f64> {
        let w = self.word(what)?;
        let v: f64 = w.parse().map_err(|_| {
            self.ctx.err(
                self.off,
                format!("expected {what} (a number), found '{}'", show(w)),
            )
        })?;
        if !v.is_finite() {
            return Err(self.ctx.err(
                self.off,
                format!("{what} is '{}', not a finite number", show(w)),
            ));
        }
        Ok(v)
    }
    /// A number that is ignored (bounding boxes): any value that parses.
    pub(super) fn real_any(&mut self, what: &str) -> Result<f64> {
        let w = self.word(what)?;
        w.parse().map_err(|_| {
            self.ctx.err(
                self.off,
                format!("expected {what} (a number), found '{}'", show(w)),
            )
        })
    }
    /// The line must end here.
    pub(super) fn done(mut self, what: &str) -> Result<()> {
        match self.it.next() {
            None => Ok(()),
            Some(w) => Err(self
                .ctx
                .err(self.off, format!("unexpected '{}' after {what}", show(w)))),
        }
    }
}
