//! Little-endian encoding of a detector's learned state for snapshots.
//!
//! Detectors write their state with [`StateWriter`] and read it back with [`StateReader`]; the
//! supervisor wraps every detector's bytes with its name, version, length and checksum.

use alloc::string::ToString;
use alloc::vec::Vec;

use crate::error::Error;

/// Appends values to a byte buffer.
#[derive(Debug)]
pub struct StateWriter<'a> {
    out: &'a mut Vec<u8>,
}

impl<'a> StateWriter<'a> {
    /// A writer appending to `out`.
    pub fn new(out: &'a mut Vec<u8>) -> Self {
        StateWriter { out }
    }

    /// Appends an `f64`.
    pub fn f64(&mut self, value: f64) -> &mut Self {
        self.out.extend_from_slice(&value.to_le_bytes());
        self
    }

    /// Appends every `f64` of a slice.
    pub fn f64s(&mut self, values: &[f64]) -> &mut Self {
        for &v in values {
            self.f64(v);
        }
        self
    }

    /// Appends a `u64`.
    pub fn u64(&mut self, value: u64) -> &mut Self {
        self.out.extend_from_slice(&value.to_le_bytes());
        self
    }

    /// Appends a `bool` as one byte.
    pub fn bool(&mut self, value: bool) -> &mut Self {
        self.out.push(u8::from(value));
        self
    }
}

/// Reads values written by [`StateWriter`], failing cleanly on short or malformed input.
#[derive(Debug)]
pub struct StateReader<'a> {
    bytes: &'a [u8],
    owner: &'a str,
}

impl<'a> StateReader<'a> {
    /// A reader over `bytes`; `owner` names the detector in error messages.
    pub fn new(owner: &'a str, bytes: &'a [u8]) -> Self {
        StateReader { bytes, owner }
    }

    fn error(&self, reason: &str) -> Error {
        Error::Snapshot {
            detector: self.owner.to_string(),
            reason: reason.to_string(),
        }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], Error> {
        let (head, rest) = self
            .bytes
            .split_first_chunk::<N>()
            .ok_or_else(|| self.error("state is shorter than expected"))?;
        self.bytes = rest;
        Ok(*head)
    }

    /// Reads an `f64`.
    pub fn f64(&mut self) -> Result<f64, Error> {
        self.take::<8>().map(f64::from_le_bytes)
    }

    /// Fills `values` with `f64`s.
    pub fn f64s(&mut self, values: &mut [f64]) -> Result<(), Error> {
        for v in values {
            *v = self.f64()?;
        }
        Ok(())
    }

    /// Reads a `u64`.
    pub fn u64(&mut self) -> Result<u64, Error> {
        self.take::<8>().map(u64::from_le_bytes)
    }

    /// Reads a `bool`.
    pub fn bool(&mut self) -> Result<bool, Error> {
        match self.take::<1>()? {
            [0] => Ok(false),
            [1] => Ok(true),
            _ => Err(self.error("a boolean byte is neither 0 nor 1")),
        }
    }

    /// Whether every byte has been read (a state of an older layout may end early).
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// Succeeds only if every byte was read.
    pub fn finish(self) -> Result<(), Error> {
        if self.bytes.is_empty() {
            Ok(())
        } else {
            Err(self.error("state is longer than expected"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let mut buf = Vec::new();
        StateWriter::new(&mut buf)
            .f64(1.5)
            .u64(7)
            .bool(true)
            .f64s(&[2.0, 3.0]);
        let mut r = StateReader::new("t", &buf);
        assert_eq!(r.f64().unwrap(), 1.5);
        assert_eq!(r.u64().unwrap(), 7);
        assert!(r.bool().unwrap());
        let mut two = [0.0; 2];
        r.f64s(&mut two).unwrap();
        assert_eq!(two, [2.0, 3.0]);
        r.finish().unwrap();

        let mut short = StateReader::new("t", &buf[..3]);
        assert!(short.f64().is_err());
        let long = StateReader::new("t", &buf);
        assert!(long.finish().is_err());
        let mut bad = StateReader::new("t", &[2u8]);
        assert!(bad.bool().is_err());
    }
}
