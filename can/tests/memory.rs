//! A 1 GB candump log decodes in constant memory: the log is generated as it is read (it is
//! never in memory), and the process's peak resident memory does not grow while it is read
//! and every frame decoded.
#![allow(clippy::unwrap_used, missing_docs)]

use std::io::BufReader;
use std::path::Path;
use std::time::Instant;

use itpms_can::{Database, FrameReader, SyntheticLog};

/// Peak resident memory of this process, kB (Linux).
fn peak_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
#[ignore = "reads 1 GB; cargo test --release -p itpms-can --test memory -- --include-ignored"]
fn a_gigabyte_log_decodes_in_constant_memory() {
    let dbc = Path::new(env!("CARGO_MANIFEST_DIR")).join("dbc/itpms_sim.dbc");
    let db = Database::from_file(&dbc).unwrap();
    let before = peak_kb();
    let log = SyntheticLog::new(&db, 1 << 30, 11);
    let mut reader = FrameReader::new(BufReader::with_capacity(1 << 16, log), None, true);
    let mut values = Vec::with_capacity(16);
    let (mut decoded, mut signals) = (0u64, 0u64);
    let start = Instant::now();
    while let Some(f) = reader.next_frame(|_| {}).unwrap() {
        if let Some(m) = db.message(f.id, f.extended) {
            m.decode_into(f.payload(), &mut values);
            signals += values.len() as u64;
            decoded += 1;
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let after = peak_kb();
    let growth = after.zip(before).map(|(a, b)| a.saturating_sub(b));
    println!(
        "1 GiB candump log: {decoded} frames ({signals} signals) decoded in {seconds:.1} s ({:.2} M frames/s, generating the log included); peak resident memory {before:?} -> {after:?} kB",
        decoded as f64 / seconds / 1e6
    );
    assert_eq!(decoded, reader.stats().frames);
    assert!(decoded > 20_000_000);
    if let Some(g) = growth {
        assert!(g < 4096, "peak memory grew {g} kB");
    }
}
