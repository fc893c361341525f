//! The binary encoding of BPM checkpoints: little-endian u64 and f64 (bit patterns, so a
//! value reads back exactly), lengths before sequences, a tag before each section. A reader
//! that finds a wrong tag, a short file or an absurd length reports which section.

use crate::error::{Error, Result};
use std::io::{Read, Write};

/// Writes values in the checkpoint encoding.
pub struct Encoder<'a, W: Write> {
    out: &'a mut W,
}

impl<'a, W: Write> Encoder<'a, W> {
    pub fn new(out: &'a mut W) -> Self {
        Encoder { out }
    }

    fn bytes(&mut self, b: &[u8]) -> Result<()> {
        self.out
            .write_all(b)
            .map_err(|e| Error::input(format!("bpm checkpoint: write failed: {e}")))
    }

    pub fn tag(&mut self, tag: &str) -> Result<()> {
        self.u64(tag.len() as u64)?;
        self.bytes(tag.as_bytes())
    }

    pub fn u64(&mut self, v: u64) -> Result<()> {
        self.bytes(&v.to_le_bytes())
    }

    pub fn f64(&mut self, v: f64) -> Result<()> {
        self.u64(v.to_bits())
    }

    pub fn bool(&mut self, v: bool) -> Result<()> {
        self.u64(v as u64)
    }

    pub fn f64s(&mut self, v: &[f64]) -> Result<()> {
        self.u64(v.len() as u64)?;
        v.iter().try_for_each(|x| self.f64(*x))
    }

    pub fn points(&mut self, v: &[[f64; 2]]) -> Result<()> {
        self.u64(v.len() as u64)?;
        v.iter().try_for_each(|x| {
            self.f64(x[0])?;
            self.f64(x[1])
        })
    }

    pub fn indices(&mut self, v: &[usize]) -> Result<()> {
        self.u64(v.len() as u64)?;
        v.iter().try_for_each(|x| self.u64(*x as u64))
    }
}

/// Reads values written by [`Encoder`].
pub struct Decoder<'a, R: Read> {
    input: &'a mut R,
    /// The section being read (for errors).
    section: String,
}

impl<'a, R: Read> Decoder<'a, R> {
    pub fn new(input: &'a mut R) -> Self {
        Decoder {
            input,
            section: "header".into(),
        }
    }

    /// A bad-input error in the current section.
    pub fn error(&self, msg: &str) -> Error {
        Error::input(format!("bpm checkpoint, section `{}`: {msg}", self.section))
    }

    fn bytes<const N: usize>(&mut self) -> Result<[u8; N]> {
        let mut b = [0u8; N];
        self.input
            .read_exact(&mut b)
            .map_err(|e| self.error(&format!("truncated or unreadable ({e})")))?;
        Ok(b)
    }

    /// Expect the section tag `tag`.
    pub fn tag(&mut self, tag: &str) -> Result<()> {
        self.tag_of(&[tag]).map(|_| ())
    }

    /// Expect one of the section tags `tags`; which one.
    pub fn tag_of(&mut self, tags: &[&str]) -> Result<usize> {
        let n = self.u64()? as usize;
        let mut found = vec![0u8; n.min(64)];
        self.input
            .read_exact(&mut found)
            .map_err(|e| self.error(&format!("truncated ({e})")))?;
        let Some(k) = (tags.iter()).position(|t| n == t.len() && found == t.as_bytes()) else {
            return Err(self.error(&format!(
                "expected the section `{}`, found `{}`: not a checkpoint of this version",
                tags.join("` or `"),
                String::from_utf8_lossy(&found)
            )));
        };
        self.section = tags[k].to_string();
        Ok(k)
    }

    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.bytes::<8>()?))
    }

    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }

    pub fn bool(&mut self) -> Result<bool> {
        match self.u64()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(self.error(&format!("a flag of value {v}"))),
        }
    }

    /// A length, at most `limit`.
    pub fn len(&mut self, limit: usize) -> Result<usize> {
        let n = self.u64()?;
        if n > limit as u64 {
            return Err(self.error(&format!("a length of {n}, more than {limit}")));
        }
        Ok(n as usize)
    }

    pub fn f64s(&mut self, limit: usize) -> Result<Vec<f64>> {
        let n = self.len(limit)?;
        (0..n).map(|_| self.f64()).collect()
    }

    pub fn points(&mut self, limit: usize) -> Result<Vec<[f64; 2]>> {
        let n = self.len(limit)?;
        (0..n).map(|_| Ok([self.f64()?, self.f64()?])).collect()
    }

    /// Indices each below `bound`.
    pub fn indices(&mut self, limit: usize, bound: usize) -> Result<Vec<usize>> {
        let n = self.len(limit)?;
        (0..n)
            .map(|_| {
                let v = self.u64()?;
                if v >= bound as u64 {
                    return Err(self.error(&format!("index {v} out of range (< {bound})")));
                }
                Ok(v as usize)
            })
            .collect()
    }
}
