//! The binary side of reading a `.msh` file (MSH 4.1 binary): fixed-width integers and reals
//! in the file's byte order, read by the same cursor as the text, and a check that a count of
//! items fits in the bytes left before anything is allocated for them.

use super::lexer::Src;
use crate::error::Result;

/// Binary layout: byte order and width of `size_t`.
#[derive(Clone, Copy)]
pub(super) struct Bin {
    /// Little-endian.
    pub(super) le: bool,
    /// Bytes of a `size_t`: 8 or 4.
    pub(super) size: usize,
}

impl<'a> Src<'a> {
    /// The next `n` bytes.
    pub(super) fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.remaining() < n {
            return Err(self.ctx.err_bin(
                self.pos,
                format!("unexpected end of file inside binary data: expected {what}"),
            ));
        }
        let s = &self.ctx.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// A 4-byte `int`.
    pub(super) fn b_i32(&mut self, b: Bin, what: &str) -> Result<i32> {
        let s = self.take(4, what)?;
        let a = [s[0], s[1], s[2], s[3]];
        Ok(if b.le {
            i32::from_le_bytes(a)
        } else {
            i32::from_be_bytes(a)
        })
    }
    /// A `size_t` (4 or 8 bytes).
    pub(super) fn b_size(&mut self, b: Bin, what: &str) -> Result<u64> {
        let s = self.take(b.size, what)?;
        Ok(if b.size == 4 {
            let a = [s[0], s[1], s[2], s[3]];
            (if b.le {
                u32::from_le_bytes(a)
            } else {
                u32::from_be_bytes(a)
            }) as u64
        } else {
            let mut a = [0u8; 8];
            a.copy_from_slice(s);
            if b.le {
                u64::from_le_bytes(a)
            } else {
                u64::from_be_bytes(a)
            }
        })
    }
    /// A `size_t` used as a count.
    pub(super) fn b_count(&mut self, b: Bin, what: &str) -> Result<usize> {
        let off = self.pos;
        let v = self.b_size(b, what)?;
        usize::try_from(v).map_err(|_| self.ctx.err_bin(off, format!("{what} {v} is too large")))
    }
    /// An 8-byte `double`.
    pub(super) fn b_f64(&mut self, b: Bin, what: &str) -> Result<f64> {
        let s = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        Ok(if b.le {
            f64::from_le_bytes(a)
        } else {
            f64::from_be_bytes(a)
        })
    }
    /// Checks that `count` items of `per_item` bytes fit in the rest of the file.
    pub(super) fn b_fits(&self, count: usize, per_item: usize, what: &str) -> Result<()> {
        let need = count.checked_mul(per_item);
        match need {
            Some(n) if n <= self.remaining() => Ok(()),
            _ => Err(self.ctx.err_bin(
                self.pos,
                format!(
                    "{what}: {count} items of {per_item} bytes do not fit in the {} bytes left \
                     (truncated file or wrong count)",
                    self.remaining()
                ),
            )),
        }
    }
}
