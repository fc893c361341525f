//! The little-endian binary encoding both checkpoints use (FE and particle runs): every number
//! as 8 bytes (u64, or an f64 as its IEEE-754 bits), a length before every list; a reader that
//! checks each length against the bytes that remain before it allocates, so a truncated or
//! corrupted file is an input error naming the byte offset, never a panic.

use crate::error::{Error, Result};
use crate::post::crack_state::CrackState;

/// The writer: bytes appended to a buffer.
pub(crate) struct Writer(pub(crate) Vec<u8>);

impl Writer {
    pub(crate) fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    /// A flag (0/1), then the value (0 when absent).
    pub(crate) fn opt_f64(&mut self, v: Option<f64>) {
        self.u64(v.is_some() as u64);
        self.f64(v.unwrap_or(0.0));
    }
    pub(crate) fn vec(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    /// The length, then the bytes.
    pub(crate) fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.0.extend_from_slice(b);
    }
    pub(crate) fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
    pub(crate) fn crack(&mut self, c: &CrackState) {
        for v in [
            c.traction_free_length_mm,
            c.process_zone_length_mm,
            c.crack_tip_mm,
            c.real_crack_tip_mm,
            c.crack_tip_xy[0],
            c.crack_tip_xy[1],
            c.ctod_mm,
        ] {
            self.f64(v);
        }
    }
}

/// The reader: a position in the bytes.
pub(crate) struct Reader<'a> {
    pub(crate) b: &'a [u8],
    pub(crate) at: usize,
}

impl Reader<'_> {
    pub(crate) fn bad(&self, what: &str) -> Error {
        Error::input(format!(
            "checkpoint: {what} at byte {} of {} (truncated or corrupted file)",
            self.at,
            self.b.len()
        ))
    }
    pub(crate) fn u64(&mut self) -> Result<u64> {
        let s = self
            .b
            .get(self.at..self.at + 8)
            .ok_or_else(|| self.bad("unexpected end"))?;
        self.at += 8;
        Ok(u64::from_le_bytes(s.try_into().expect("8 bytes")))
    }
    /// A count of items of `size` bytes each, checked against the remaining bytes.
    pub(crate) fn count(&mut self, size: usize) -> Result<usize> {
        let n = self.u64()?;
        let left = (self.b.len() - self.at) as u64;
        if n.checked_mul(size as u64).is_none_or(|t| t > left) {
            return Err(self.bad(&format!("a length of {n} items exceeds the file")));
        }
        Ok(n as usize)
    }
    pub(crate) fn usize(&mut self) -> Result<usize> {
        let v = self.u64()?;
        usize::try_from(v).map_err(|_| self.bad("a counter out of range"))
    }
    pub(crate) fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    pub(crate) fn flag(&mut self) -> Result<bool> {
        match self.u64()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(self.bad("a flag that is neither 0 nor 1")),
        }
    }
    pub(crate) fn opt_f64(&mut self) -> Result<Option<f64>> {
        let some = self.flag()?;
        let v = self.f64()?;
        Ok(some.then_some(v))
    }
    pub(crate) fn vec(&mut self) -> Result<Vec<f64>> {
        let n = self.count(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub(crate) fn bytes(&mut self) -> Result<Vec<u8>> {
        let n = self.count(1)?;
        let s = self.b[self.at..self.at + n].to_vec();
        self.at += n;
        Ok(s)
    }
    pub(crate) fn str(&mut self) -> Result<String> {
        let b = self.bytes()?;
        String::from_utf8(b).map_err(|_| self.bad("text that is not UTF-8"))
    }
    pub(crate) fn crack(&mut self) -> Result<CrackState> {
        Ok(CrackState {
            traction_free_length_mm: self.f64()?,
            process_zone_length_mm: self.f64()?,
            crack_tip_mm: self.f64()?,
            real_crack_tip_mm: self.f64()?,
            crack_tip_xy: [self.f64()?, self.f64()?],
            ctod_mm: self.f64()?,
        })
    }
}
