//! Keeping snapshots where a power loss cannot take them: two slots written alternately,
//! and a file written atomically.

use alloc::vec::Vec;

use super::format::CRC;

/// Writes `bytes` to `path` atomically: to a temporary file beside it, flushed to disk, then
/// renamed over `path`, so that a power loss leaves either the old or the new snapshot.
#[cfg(feature = "std")]
pub fn write_atomically(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::borrow::ToOwned;
    use std::io::Write;
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // Make the rename itself durable where the platform allows opening a directory.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Non-volatile storage with two slots for snapshots: an ECU's two NVM blocks, or two files
/// ([`FileSlots`]). A slot is written whole by [`write_slot`](Self::write_slot); a power
/// loss may leave it holding any prefix of the new bytes over any of the old.
pub trait SlotStorage {
    /// The storage's own error.
    type Error: core::fmt::Display;
    /// Reads slot `index` (0 or 1) into `out` (cleared first); a never-written slot reads
    /// as no bytes.
    fn read_slot(&mut self, index: usize, out: &mut Vec<u8>) -> Result<(), Self::Error>;
    /// Writes `bytes` as the whole content of slot `index` (0 or 1).
    fn write_slot(&mut self, index: usize, bytes: &[u8]) -> Result<(), Self::Error>;
}

/// What [`SnapshotSlots::load`] found.
#[derive(Clone, Debug, PartialEq)]
pub enum Stored {
    /// Neither slot was ever written (a new ECU): start learning as after a reset.
    Empty,
    /// The newest intact snapshot, for [`Supervisor::restore_or_relearn`](crate::Supervisor::restore_or_relearn).
    Snapshot(Vec<u8>),
    /// Something was written but no slot holds an intact record: the state is lost; the
    /// supervisor should [`relearn`](crate::Supervisor::relearn).
    Damaged,
}

const SLOT_MAGIC: &[u8; 8] = b"ITPMSLOT";
const SLOT_HEADER: usize = 8 + 8 + 8;

/// Snapshots kept in two slots, written alternately: each store goes to the slot that does
/// not hold the newest intact snapshot, as a record of a magic, a generation count, the
/// length, the snapshot and a CRC-32 of all of it. A power loss during a store damages at
/// most the slot being written; the other still holds the previous snapshot, which
/// [`load`](Self::load) then returns.
///
/// ```
/// use itpms_supervisor::snapshot::{SlotStorage, SnapshotSlots, Stored};
///
/// /// Two slots in RAM (an ECU would use its NVM blocks).
/// #[derive(Default)]
/// struct Ram([Vec<u8>; 2]);
/// impl SlotStorage for Ram {
///     type Error = core::convert::Infallible;
///     fn read_slot(&mut self, i: usize, out: &mut Vec<u8>) -> Result<(), Self::Error> {
///         out.clear();
///         out.extend_from_slice(&self.0[i]);
///         Ok(())
///     }
///     fn write_slot(&mut self, i: usize, bytes: &[u8]) -> Result<(), Self::Error> {
///         self.0[i] = bytes.to_vec();
///         Ok(())
///     }
/// }
///
/// let mut slots = SnapshotSlots::new(Ram::default());
/// assert_eq!(slots.load()?, Stored::Empty);
/// slots.store(b"first")?;
/// slots.store(b"second")?;
/// assert_eq!(slots.load()?, Stored::Snapshot(b"second".to_vec()));
/// # Ok::<(), core::convert::Infallible>(())
/// ```
pub struct SnapshotSlots<S> {
    storage: S,
    scratch: Vec<u8>,
}

impl<S: SlotStorage> SnapshotSlots<S> {
    /// Slots on `storage`.
    pub fn new(storage: S) -> Self {
        SnapshotSlots {
            storage,
            scratch: Vec::new(),
        }
    }

    /// The storage.
    pub fn into_inner(self) -> S {
        self.storage
    }

    /// Reads slot `index`.
    fn read(&mut self, index: usize) -> Result<Slot, S::Error> {
        self.storage.read_slot(index, &mut self.scratch)?;
        let b = &self.scratch;
        if b.is_empty() {
            return Ok(Slot::Empty);
        }
        let intact = || -> Option<Slot> {
            if b.len() < SLOT_HEADER + 4 || b.get(..8)? != SLOT_MAGIC {
                return None;
            }
            let (content, crc) = b.split_at(b.len() - 4);
            if CRC.checksum(content) != u32::from_le_bytes(crc.try_into().ok()?) {
                return None;
            }
            let generation = u64::from_le_bytes(content.get(8..16)?.try_into().ok()?);
            let len = u64::from_le_bytes(content.get(16..24)?.try_into().ok()?);
            let body = content.get(SLOT_HEADER..)?;
            (usize::try_from(len).ok()? == body.len())
                .then(|| Slot::Intact(generation, body.to_vec()))
        };
        Ok(intact().unwrap_or(Slot::Damaged))
    }

    /// The newest intact snapshot, or what the slots hold instead.
    pub fn load(&mut self) -> Result<Stored, S::Error> {
        let a = self.read(0)?;
        let b = self.read(1)?;
        Ok(match (a, b) {
            (Slot::Intact(ga, sa), Slot::Intact(gb, sb)) => {
                Stored::Snapshot(if gb > ga { sb } else { sa })
            }
            (Slot::Intact(_, s), _) | (_, Slot::Intact(_, s)) => Stored::Snapshot(s),
            (Slot::Empty, Slot::Empty) => Stored::Empty,
            _ => Stored::Damaged,
        })
    }

    /// Stores `snapshot` in the slot that does not hold the newest intact one.
    pub fn store(&mut self, snapshot: &[u8]) -> Result<(), S::Error> {
        let a = self.read(0)?.generation();
        let b = self.read(1)?.generation();
        let (slot, newest) = match (a, b) {
            (Some(ga), Some(gb)) if gb > ga => (0, gb),
            (Some(ga), _) => (1, ga),
            (None, Some(gb)) => (0, gb),
            (None, None) => (0, 0),
        };
        let mut record = Vec::with_capacity(SLOT_HEADER + snapshot.len() + 4);
        record.extend_from_slice(SLOT_MAGIC);
        record.extend_from_slice(&(newest + 1).to_le_bytes());
        record.extend_from_slice(&(snapshot.len() as u64).to_le_bytes());
        record.extend_from_slice(snapshot);
        let crc = CRC.checksum(&record);
        record.extend_from_slice(&crc.to_le_bytes());
        self.storage.write_slot(slot, &record)
    }
}

/// What one slot holds.
enum Slot {
    Empty,
    Damaged,
    Intact(u64, Vec<u8>),
}

impl Slot {
    fn generation(&self) -> Option<u64> {
        match self {
            Slot::Intact(g, _) => Some(*g),
            _ => None,
        }
    }
}

/// Two files as the two slots: `PATH.a` and `PATH.b`, each written and flushed to disk
/// whole.
#[cfg(feature = "std")]
pub struct FileSlots {
    paths: [std::path::PathBuf; 2],
}

#[cfg(feature = "std")]
impl FileSlots {
    /// The slots `path.a` and `path.b`.
    pub fn new(path: &std::path::Path) -> Self {
        let with = |suffix: &str| {
            let mut p = std::ffi::OsString::from(path.as_os_str());
            p.push(suffix);
            std::path::PathBuf::from(p)
        };
        FileSlots {
            paths: [with(".a"), with(".b")],
        }
    }
}

#[cfg(feature = "std")]
impl SlotStorage for FileSlots {
    type Error = std::io::Error;

    fn read_slot(&mut self, index: usize, out: &mut Vec<u8>) -> Result<(), Self::Error> {
        use std::io::Read;
        out.clear();
        let Some(path) = self.paths.get(index) else {
            return Ok(());
        };
        match std::fs::File::open(path) {
            Ok(mut f) => f.read_to_end(out).map(|_| ()),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(e),
        }
    }

    fn write_slot(&mut self, index: usize, bytes: &[u8]) -> Result<(), Self::Error> {
        use std::io::Write;
        let Some(path) = self.paths.get(index) else {
            return Ok(());
        };
        let mut f = std::fs::File::create(path)?;
        f.write_all(bytes)?;
        f.sync_all()
    }
}
