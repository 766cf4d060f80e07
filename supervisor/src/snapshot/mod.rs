//! Snapshots: versioned, checksummed bytes the host application stores at ignition off, and
//! the slots that keep them through a power loss.
//!
//! Layout: the magic `ITPMSSUP`, the format version (u16, little endian), the body, and a
//! CRC-32 (ISO-HDLC, as zlib and Ethernet) of everything before it. The body is a sequence of
//! little-endian `u64`/`f64` values, booleans as one byte, and length-prefixed strings and
//! byte strings (each detector's own state, its name and version). What the body holds,
//! and how older formats are read, is the supervisor's
//! ([`Supervisor::snapshot`](crate::Supervisor::snapshot)).

mod format;
mod slots;

pub use format::{FORMAT_VERSION, MAGIC, OLDEST_FORMAT_VERSION};
pub(crate) use format::{SnapshotReader, SnapshotWriter};
#[cfg(feature = "std")]
pub use slots::{FileSlots, write_atomically};
pub use slots::{SlotStorage, SnapshotSlots, Stored};
