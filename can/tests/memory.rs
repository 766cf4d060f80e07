//! A 1 GB candump log decodes in constant memory: the log is generated as it is read (it is
//! never in memory), and the process's peak resident memory does not grow while it is read
//! and every frame decoded. A 1 GiB Vector BLF log and a 1 GiB MDF4 log, written to disk
//! first, read in constant memory too.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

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

/// Writes a synthetic log of `frames` frames with `write` and reads it back frame by frame:
/// (frames read, seconds, file bytes).
fn write_and_read(
    name: &str,
    frames: u64,
    write: &impl Fn(&mut std::io::BufWriter<std::fs::File>, &Database, u64) -> std::io::Result<()>,
) -> (u64, f64, u64) {
    let dbc = Path::new(env!("CARGO_MANIFEST_DIR")).join("dbc/itpms_sim.dbc");
    let db = Database::from_file(&dbc).unwrap();
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    {
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        write(&mut out, &db, frames).unwrap();
        std::io::Write::flush(&mut out).unwrap();
    }
    let bytes = std::fs::metadata(&path).unwrap().len();
    let start = Instant::now();
    let mut reader = FrameReader::open(&path, true).unwrap();
    let mut n = 0u64;
    while reader.next_frame(|_| {}).unwrap().is_some() {
        n += 1;
    }
    let seconds = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&path);
    (n, seconds, bytes)
}

/// A log of `frames` frames (about 1 GiB) read after one of a sixteenth of it: the peak
/// memory after the small one (the reader's working set) and after the big one must be the
/// same within 4 MB. Prints the figures.
fn flat_on_a_gigabyte(
    name: &str,
    frames: u64,
    write: impl Fn(&mut std::io::BufWriter<std::fs::File>, &Database, u64) -> std::io::Result<()>,
) {
    let before = peak_kb().unwrap_or(0);
    write_and_read(name, frames / 16, &write);
    let small = peak_kb().unwrap_or(0);
    let (n, seconds, bytes) = write_and_read(name, frames, &write);
    let big = peak_kb().unwrap_or(0);
    println!("{name}: peak resident memory {before} kB at the start");
    assert_eq!(n, frames);
    assert!(bytes > 1 << 30, "{bytes}");
    assert!(
        big.saturating_sub(small) < 4096,
        "peak memory grew from {small} to {big} kB"
    );
    println!(
        "{name}: {:.2} GiB, {n} frames in {seconds:.1} s ({:.2} M frames/s); peak resident memory after a sixteenth of it {small} kB, after all of it {big} kB",
        bytes as f64 / (1u64 << 30) as f64,
        n as f64 / seconds / 1e6
    );
}

#[test]
#[ignore = "writes and reads 1 GiB of BLF; cargo test --release -p itpms-can --test memory -- --include-ignored"]
fn a_gigabyte_blf_log_reads_in_constant_memory() {
    // CAN_MESSAGE objects of 48 bytes in zlib containers (about 18 bytes each compressed).
    let frames = 66_000_000;
    flat_on_a_gigabyte("big.blf", frames, |out, db, n| {
        itpms_can::write_synthetic_blf(out, db, n, 5)
    });
}

#[test]
#[ignore = "writes and reads 1 GiB of MF4; cargo test --release -p itpms-can --test memory -- --include-ignored"]
fn a_gigabyte_mf4_log_reads_in_constant_memory() {
    // 24-byte records in one DT block.
    let frames = 45_000_000;
    flat_on_a_gigabyte("big.mf4", frames, |out, db, n| {
        itpms_can::write_synthetic_mf4(out, db, n, 5)
    });
}
