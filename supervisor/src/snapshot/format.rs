//! The snapshot format: magic, version, body and checksum, and the reader and writer of
//! the body's values.

use alloc::vec::Vec;

use crc::{CRC_32_ISO_HDLC, Crc};
use itpms_core::Error;

/// The magic that opens every snapshot.
pub const MAGIC: &[u8; 8] = b"ITPMSSUP";
/// The format version written. Version 2 added the relearning state after lost state (a
/// version-1 snapshot is read as one taken in normal running); version 3 the deflation
/// evidence suspected of being a load change (none in older snapshots); version 4 the
/// signals this car gives and how long each has been missing (seen afresh after an older
/// snapshot).
pub const FORMAT_VERSION: u16 = 4;
/// The oldest format version still read.
pub const OLDEST_FORMAT_VERSION: u16 = 1;

pub(crate) const CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

fn bad(reason: &str) -> Error {
    Error::Snapshot {
        detector: "supervisor".into(),
        reason: reason.into(),
    }
}

/// Writes a snapshot.
pub(crate) struct SnapshotWriter {
    out: Vec<u8>,
}

impl SnapshotWriter {
    pub(crate) fn new() -> Self {
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        SnapshotWriter { out }
    }

    pub(crate) fn u64(&mut self, v: u64) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub(crate) fn f64(&mut self, v: f64) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub(crate) fn bool(&mut self, v: bool) -> &mut Self {
        self.out.push(u8::from(v));
        self
    }

    pub(crate) fn bytes(&mut self, v: &[u8]) -> &mut Self {
        self.u64(v.len() as u64);
        self.out.extend_from_slice(v);
        self
    }

    pub(crate) fn str(&mut self, v: &str) -> &mut Self {
        self.bytes(v.as_bytes())
    }

    pub(crate) fn finish(mut self) -> Vec<u8> {
        let crc = CRC.checksum(&self.out);
        self.out.extend_from_slice(&crc.to_le_bytes());
        self.out
    }
}

/// Reads a snapshot, checking magic, version and checksum first.
pub(crate) struct SnapshotReader<'a> {
    body: &'a [u8],
    version: u16,
}

impl<'a> SnapshotReader<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Result<Self, Error> {
        if bytes.len() < MAGIC.len() + 2 + 4 {
            return Err(bad("too short to be a snapshot"));
        }
        let (content, crc) = bytes.split_at(bytes.len() - 4);
        let stored = u32::from_le_bytes(crc.try_into().map_err(|_| bad("no checksum"))?);
        if CRC.checksum(content) != stored {
            return Err(bad("checksum mismatch: the bytes are damaged"));
        }
        let (magic, rest) = content.split_at(MAGIC.len());
        if magic != MAGIC {
            return Err(bad("not an itpms supervisor snapshot"));
        }
        let (version, body) = rest.split_at(2);
        let version = u16::from_le_bytes(version.try_into().map_err(|_| bad("no version"))?);
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(Error::Snapshot {
                detector: "supervisor".into(),
                reason: alloc::format!(
                    "snapshot format version {version} is not supported: this build reads \
                     versions {OLDEST_FORMAT_VERSION} to {FORMAT_VERSION}"
                ),
            });
        }
        Ok(SnapshotReader { body, version })
    }

    /// The format version of the snapshot being read.
    pub(crate) fn version(&self) -> u16 {
        self.version
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], Error> {
        if self.body.len() < n {
            return Err(bad("snapshot ends early"));
        }
        let (head, tail) = self.body.split_at(n);
        self.body = tail;
        Ok(head)
    }

    pub(crate) fn u64(&mut self) -> Result<u64, Error> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(
            b.try_into().map_err(|_| bad("short value"))?,
        ))
    }

    pub(crate) fn f64(&mut self) -> Result<f64, Error> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(
            b.try_into().map_err(|_| bad("short value"))?,
        ))
    }

    pub(crate) fn bool(&mut self) -> Result<bool, Error> {
        match self.take(1)? {
            [0] => Ok(false),
            [1] => Ok(true),
            _ => Err(bad("a flag is neither 0 nor 1")),
        }
    }

    pub(crate) fn bytes(&mut self) -> Result<&'a [u8], Error> {
        let n = self.u64()?;
        let n = usize::try_from(n).map_err(|_| bad("length too large"))?;
        self.take(n)
    }

    pub(crate) fn str(&mut self) -> Result<&'a str, Error> {
        core::str::from_utf8(self.bytes()?).map_err(|_| bad("a name is not UTF-8"))
    }

    pub(crate) fn finish(self) -> Result<(), Error> {
        if self.body.is_empty() {
            Ok(())
        } else {
            Err(bad("trailing bytes after the snapshot"))
        }
    }
}
