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
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(path)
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
