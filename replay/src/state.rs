//! The supervisor's state over ignition cycles, in snapshot slots beside a file.

use std::path::Path;

use itpms_supervisor::{FileSlots, SnapshotSlots, Stored, Supervisor};

use crate::ReplayError;

/// The replay's own record in the snapshot slots: a tag, the drive's last time, then the
/// supervisor's snapshot.
const STATE_TAG: &[u8; 8] = b"ITPMSRP1";

/// Restores `supervisor` from the snapshot slots `path.a` and `path.b`; returns the stored
/// drive's last time, s (0 when nothing was stored). Two damaged slots, or a snapshot of
/// another detector set or version, are refused with the reason.
pub fn restore_state(supervisor: &mut Supervisor, path: &Path) -> Result<f64, ReplayError> {
    let mut slots = SnapshotSlots::new(FileSlots::new(path));
    let name = path.display();
    match slots
        .load()
        .map_err(|e| ReplayError::State(format!("{name}: {e}")))?
    {
        Stored::Empty => Ok(0.0),
        Stored::Damaged => Err(ReplayError::State(format!(
            "{name}: both snapshot slots are damaged (refused; delete {name}.a and {name}.b to start afresh)"
        ))),
        Stored::Snapshot(bytes) => {
            let (time, snapshot) = match bytes.strip_prefix(STATE_TAG.as_slice()) {
                Some(rest) if rest.len() >= 8 => {
                    let (t, snap) = rest.split_at(8);
                    let t = f64::from_le_bytes(t.try_into().unwrap_or([0; 8]));
                    (if t.is_finite() { t } else { 0.0 }, snap)
                }
                _ => (0.0, bytes.as_slice()),
            };
            supervisor
                .restore(snapshot)
                .map_err(|e| ReplayError::State(format!("{name}: refused: {e}")))?;
            Ok(time)
        }
    }
}

/// Stores `supervisor` and the drive's last time `last_s` in the snapshot slots beside
/// `path` (the older slot is overwritten; the other stays whole).
pub fn store_state(supervisor: &Supervisor, path: &Path, last_s: f64) -> Result<(), ReplayError> {
    let mut record = STATE_TAG.to_vec();
    record.extend_from_slice(&last_s.to_le_bytes());
    record.extend_from_slice(&supervisor.snapshot());
    SnapshotSlots::new(FileSlots::new(path))
        .store(&record)
        .map_err(|e| ReplayError::State(format!("{}: {e}", path.display())))
}
