//! Persisted state: snapshots that survive a power loss at any byte, damaged snapshots that
//! are detected and leave the supervisor relearning with the malfunction indication lit, and
//! snapshots of an older format that are migrated or refused with a clear error.
//!
//! `ITPMS_BLESS=1` rewrites the snapshot seeds of the `snapshot` fuzz target.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use std::path::PathBuf;

use itpms_detectors::{Config, Registry};
use itpms_sim::{Cycle, SimConfig, Simulator};
use itpms_supervisor::Supervisor;

fn default_supervisor() -> Supervisor {
    Config::default_set()
        .unwrap()
        .build(&Registry::builtin())
        .unwrap()
}

/// A supervisor after 10 min of the R141 drive, and its snapshot.
fn driven() -> (Supervisor, Vec<u8>) {
    let mut s = default_supervisor();
    let mut sim = Simulator::new(SimConfig::new(Cycle::Regulation, 600.0, 3)).unwrap();
    while let Some(tick) = sim.next_tick().unwrap() {
        s.update(&tick.sample);
    }
    let bytes = s.snapshot();
    (s, bytes)
}

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

#[test]
fn fuzz_seeds_are_current_snapshots() {
    let (_, bytes) = driven();
    let raw = [&[0u8][..], &bytes].concat();
    // The resealed mode takes the body: without magic, version and checksum.
    let body = &bytes[10..bytes.len() - 4];
    let resealed = [&[1u8][..], body].concat();
    let dir = repo("fuzz/corpus/snapshot");
    if std::env::var_os("ITPMS_BLESS").is_some() {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("raw"), &raw).unwrap();
        std::fs::write(dir.join("resealed"), &resealed).unwrap();
    }
    for name in ["raw", "resealed"] {
        let seed = std::fs::read(dir.join(name)).expect("seed present (ITPMS_BLESS=1 writes it)");
        let snapshot = if seed[0] == 0 {
            seed[1..].to_vec()
        } else {
            let mut b = itpms_supervisor::MAGIC.to_vec();
            b.extend_from_slice(&itpms_supervisor::FORMAT_VERSION.to_le_bytes());
            b.extend_from_slice(&seed[1..]);
            let crc = crc32(&b);
            b.extend_from_slice(&crc.to_le_bytes());
            b
        };
        default_supervisor()
            .restore(&snapshot)
            .unwrap_or_else(|e| panic!("seed {name} no longer restores ({e}): ITPMS_BLESS=1"));
    }
}

/// CRC-32 (ISO-HDLC), bit by bit: an independent check of the snapshot's checksum.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn the_checksum_is_crc_32_iso_hdlc() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    let (_, bytes) = driven();
    let (content, stored) = bytes.split_at(bytes.len() - 4);
    assert_eq!(crc32(content).to_le_bytes(), stored);
}

/// Two slots in RAM whose next write can be cut short by a power loss after `cut` bytes,
/// leaving the new bytes over the old (`overlay`) or only the new ones (a file truncated
/// on open).
#[derive(Default)]
struct Nvm {
    slots: [Vec<u8>; 2],
    cut: Option<usize>,
    overlay: bool,
}

impl itpms_supervisor::SlotStorage for Nvm {
    type Error = std::convert::Infallible;
    fn read_slot(&mut self, index: usize, out: &mut Vec<u8>) -> Result<(), Self::Error> {
        out.clear();
        out.extend_from_slice(&self.slots[index]);
        Ok(())
    }
    fn write_slot(&mut self, index: usize, bytes: &[u8]) -> Result<(), Self::Error> {
        let n = self.cut.take().unwrap_or(bytes.len()).min(bytes.len());
        let slot = &mut self.slots[index];
        if self.overlay {
            if slot.len() < n {
                slot.resize(n, 0);
            }
            slot[..n].copy_from_slice(&bytes[..n]);
        } else {
            *slot = bytes[..n].to_vec();
        }
        Ok(())
    }
}

#[test]
fn a_store_cut_at_any_byte_leaves_the_previous_snapshot() {
    use itpms_supervisor::{SnapshotSlots, Stored};
    let (mut s, first) = driven();
    let mut sim = Simulator::new(SimConfig::new(Cycle::Regulation, 60.0, 4)).unwrap();
    while let Some(tick) = sim.next_tick().unwrap() {
        s.update(&tick.sample);
    }
    let previous = s.snapshot();
    let next = [previous.clone(), previous.clone()].concat(); // any other bytes, longer
    let record_len = next.len() + 8 + 8 + 8 + 4;
    let mut checked = 0;
    for overlay in [false, true] {
        for cut in 0..=record_len {
            let mut slots = SnapshotSlots::new(Nvm {
                overlay,
                ..Nvm::default()
            });
            slots.store(&first).unwrap();
            slots.store(&previous).unwrap();
            let mut nvm = slots.into_inner();
            nvm.cut = Some(cut);
            let mut slots = SnapshotSlots::new(nvm);
            slots.store(&next).unwrap();
            let expected = if cut == record_len { &next } else { &previous };
            match slots.load().unwrap() {
                Stored::Snapshot(b) => assert!(&b == expected, "cut at {cut} (overlay {overlay})"),
                other => panic!("cut at {cut} (overlay {overlay}): {other:?}"),
            }
            checked += 1;
        }
    }
    // What was loaded restores.
    let mut fresh = default_supervisor();
    fresh.restore(&previous).unwrap();
    assert_eq!(fresh.snapshot(), previous);
    println!("power loss at each of {checked} byte positions: the previous snapshot loads");
}

#[test]
fn file_slots_survive_a_torn_write() {
    use itpms_supervisor::{FileSlots, SnapshotSlots, Stored};
    let dir = std::env::temp_dir().join(format!("itpms-slots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("state");
    let (_, bytes) = driven();
    let mut slots = SnapshotSlots::new(FileSlots::new(&path));
    assert_eq!(slots.load().unwrap(), Stored::Empty);
    slots.store(b"older").unwrap();
    slots.store(&bytes).unwrap();
    // The next store goes to slot a (it holds the older record): tear it half-way.
    let torn = std::fs::read(dir.join("state.a")).unwrap();
    std::fs::write(dir.join("state.a"), &torn[..torn.len() / 2]).unwrap();
    assert_eq!(slots.load().unwrap(), Stored::Snapshot(bytes.clone()));
    // Both damaged: the state is lost, and says so.
    std::fs::write(dir.join("state.b"), b"ITPMSLOT garbage").unwrap();
    assert_eq!(slots.load().unwrap(), Stored::Damaged);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_damaged_snapshot_is_refused_and_the_supervisor_relearns_with_the_malfunction_lit() {
    let (_, bytes) = driven();
    // Every single-bit flip and every truncation is caught by the checksum or the length.
    for i in 0..bytes.len() {
        let mut bad = bytes.clone();
        bad[i] ^= 1 << (i % 8);
        let e = default_supervisor().restore(&bad).unwrap_err().to_string();
        assert!(
            e.contains("checksum mismatch") || e.contains("not an itpms"),
            "flip at {i}: {e}"
        );
    }
    for n in 0..bytes.len() {
        let e = default_supervisor()
            .restore(&bytes[..n])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("checksum mismatch") || e.contains("too short"),
            "truncated to {n}: {e}"
        );
    }
    // restore_or_relearn: relearning, malfunction lit at once, no tell-tale.
    let mut bad = bytes.clone();
    bad[100] ^= 0x10;
    let mut s = default_supervisor();
    let e = s.restore_or_relearn(&bad).unwrap_err();
    assert!(e.to_string().contains("checksum mismatch"), "{e}");
    assert!(s.is_relearning());
    assert!(s.diagnosis().malfunction && !s.diagnosis().tell_tale);
    // Relearning survives an ignition cycle.
    let mut again = default_supervisor();
    again.restore(&s.snapshot()).unwrap();
    assert!(again.is_relearning() && again.diagnosis().malfunction);
    // Driving: lit while the detectors learn, off once one gives evidence again.
    let mut sim = Simulator::new(SimConfig::new(Cycle::Regulation, 3600.0, 5)).unwrap();
    let mut lit_until = f64::NAN;
    while let Some(tick) = sim.next_tick().unwrap() {
        let d = again.update(&tick.sample);
        assert!(
            !d.tell_tale,
            "no deflation alarm while relearning a fault-free car"
        );
        if d.malfunction {
            lit_until = d.time_s;
        }
    }
    assert!(!again.is_relearning() && !again.diagnosis().malfunction);
    println!(
        "damaged snapshot: malfunction lit from the start until {lit_until:.0} s, then relearned"
    );
    assert!(lit_until > 60.0);
}

/// `bytes` with its checksum recomputed over a changed content.
fn resealed(mut bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len() - 4;
    let crc = crc32(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
    bytes
}

#[test]
fn an_older_format_is_migrated_and_an_unknown_one_refused_by_name() {
    // Format 1 (before the relearning state) is read as taken in normal running, format 2
    // (before the suspect load evidence) as holding none, format 3 (before the signal
    // presence) as having seen no signal yet, format 4 of a version that watched 19 signals
    // (before the wheel pulse counters' angle) as not having seen the 20th.
    for (file, version) in [
        ("detectors/bundle/tests/data/snapshot_format_1.bin", 1u16),
        ("detectors/bundle/tests/data/snapshot_format_2.bin", 2),
        ("detectors/bundle/tests/data/snapshot_format_3.bin", 3),
        (
            "detectors/bundle/tests/data/snapshot_format_4_19_signals.bin",
            4,
        ),
    ] {
        let old = std::fs::read(repo(file)).unwrap();
        assert_eq!(u16::from_le_bytes([old[8], old[9]]), version);
        let mut s = default_supervisor();
        s.restore(&old)
            .unwrap_or_else(|e| panic!("a format-{version} snapshot is migrated: {e}"));
        assert!(!s.is_relearning());
        let now = s.snapshot();
        assert_eq!(
            u16::from_le_bytes([now[8], now[9]]),
            itpms_supervisor::FORMAT_VERSION
        );
        // Its state came through: the same as restoring it again.
        let mut t = default_supervisor();
        t.restore(&now).unwrap();
        assert_eq!(t.snapshot(), now);
    }
    let v1 = std::fs::read(repo("detectors/bundle/tests/data/snapshot_format_1.bin")).unwrap();
    for version in [0u16, 5, 999] {
        let mut b = v1.clone();
        b[8..10].copy_from_slice(&version.to_le_bytes());
        let e = default_supervisor()
            .restore(&resealed(b))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("format version {version} is not supported"))
                && e.contains("reads versions 1 to 4"),
            "{e}"
        );
    }
    // A detector whose state format changed: named, with both versions.
    let (_, bytes) = driven();
    let name = b"wheel-spectrum";
    let at = bytes.windows(name.len()).position(|w| w == name).unwrap() + name.len();
    let mut b = bytes.clone();
    b[at..at + 8].copy_from_slice(&1u64.to_le_bytes());
    let mut s = default_supervisor();
    let e = s.restore_or_relearn(&resealed(b)).unwrap_err().to_string();
    assert!(
        e.contains("wheel-spectrum") && e.contains("version 1") && e.contains("version 2"),
        "{e}"
    );
    assert!(s.is_relearning() && s.diagnosis().malfunction);
}

/// The default set's state restores into a configuration that adds a detector (a software
/// update that adds the body-mode detector to a car with body accelerometers): every detector
/// of the snapshot keeps what it learned, the new one starts afresh, and its next snapshot
/// restores in full.
#[test]
fn a_configuration_with_a_detector_added_keeps_the_others_state() {
    let (old, bytes) = driven();
    let mut config = Config::default_set().unwrap();
    config.detector.extend(
        Config::from_toml("[[detector]]\ntype = \"body-mode\"\n")
            .unwrap()
            .detector,
    );
    let mut updated = config.build(&Registry::builtin()).unwrap();
    updated.restore(&bytes).unwrap();
    assert_eq!(updated.detectors().len(), old.detectors().len() + 1);
    for (a, b) in old.detectors().iter().zip(updated.detectors()) {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        a.snapshot(&mut x);
        b.snapshot(&mut y);
        assert_eq!((a.name(), x), (b.name(), y));
    }
    let lamps = |s: &Supervisor| {
        let d = s.diagnosis();
        (d.tell_tale, d.malfunction, d.finding)
    };
    assert_eq!(lamps(&updated), lamps(&old));
    let again = updated.snapshot();
    config
        .build(&Registry::builtin())
        .unwrap()
        .restore(&again)
        .unwrap();
}
