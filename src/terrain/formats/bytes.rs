//! A bounds-checked little-endian reader over a byte slice for the binary formats.

use super::{FormatError, TerrainFormat};

/// Reads little-endian values from a slice; every read is checked and a short read
/// is a [`FormatError::Truncated`] naming what was being read.
pub(super) struct LeReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    format: TerrainFormat,
}

impl<'a> LeReader<'a> {
    /// A reader at offset 0.
    pub(super) fn new(bytes: &'a [u8], format: TerrainFormat) -> LeReader<'a> {
        LeReader { bytes, pos: 0, format }
    }

    /// Bytes left after the current offset.
    pub(super) fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    /// The truncation error for a read of `needed` bytes at the current offset.
    pub(super) fn truncated(&self, needed: u64, what: &'static str) -> FormatError {
        FormatError::Truncated {
            format: self.format,
            offset: self.pos as u64,
            needed,
            available: self.remaining() as u64,
            what,
        }
    }

    /// Takes `n` bytes.
    ///
    /// # Errors
    /// [`FormatError::Truncated`] when fewer remain.
    pub(super) fn take(&mut self, n: u64, what: &'static str) -> Result<&'a [u8], FormatError> {
        if n > self.remaining() as u64 {
            return Err(self.truncated(n, what));
        }
        let n = n as usize;
        let out = self.bytes.get(self.pos..self.pos + n).ok_or_else(|| self.truncated(n as u64, what))?;
        self.pos += n;
        Ok(out)
    }

    /// Takes exactly `N` bytes as an array.
    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], FormatError> {
        let s = self.take(N as u64, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// Reads an `i16`.
    pub(super) fn i16(&mut self, what: &'static str) -> Result<i16, FormatError> {
        Ok(i16::from_le_bytes(self.array(what)?))
    }

    /// Reads an `i32`.
    pub(super) fn i32(&mut self, what: &'static str) -> Result<i32, FormatError> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }

    /// Reads an `f64`.
    pub(super) fn f64(&mut self, what: &'static str) -> Result<f64, FormatError> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }
}

/// Decodes `n` little-endian `f32` heights (already bounds-checked slice).
pub(super) fn f32_values(body: &[u8]) -> impl Iterator<Item = f64> + '_ {
    body.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
}

/// Decodes little-endian `f64` heights (already bounds-checked slice).
pub(super) fn f64_values(body: &[u8]) -> impl Iterator<Item = f64> + '_ {
    body.chunks_exact(8).map(|c| {
        let mut a = [0u8; 8];
        a.copy_from_slice(c);
        f64::from_le_bytes(a)
    })
}
