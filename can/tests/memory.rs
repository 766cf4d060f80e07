//! A 1 GB candump log decodes in constant memory: the log is generated as it is read (it is
//! never in memory), and the process's peak resident memory does not grow while it is read
//! and every frame decoded. A 256 MB Vector BLF log (one file's zlib containers over and over)
//! reads in constant memory too.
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

/// A BLF file's objects over and over, behind its header, up to `len` bytes.
struct CycledBlf {
    header: Vec<u8>,
    objects: Vec<u8>,
    pos: u64,
    len: u64,
}

impl std::io::Read for CycledBlf {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.pos >= self.len {
            return Ok(0);
        }
        let h = self.header.len() as u64;
        let (src, at) = if self.pos < h {
            (&self.header, self.pos as usize)
        } else {
            (
                &self.objects,
                ((self.pos - h) % self.objects.len() as u64) as usize,
            )
        };
        let n = buf.len().min(src.len() - at);
        buf[..n].copy_from_slice(&src[at..at + n]);
        self.pos += n as u64;
        Ok(n)
    }
}

#[test]
#[ignore = "reads 256 MB of BLF; cargo test --release -p itpms-can --test memory -- --include-ignored"]
fn a_quarter_gigabyte_blf_log_reads_in_constant_memory() {
    let file =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/logs/python_can.blf"))
            .unwrap();
    let (header, objects) = file.split_at(144);
    let before = peak_kb();
    let log = CycledBlf {
        header: header.to_vec(),
        objects: objects.to_vec(),
        pos: 0,
        len: 144 + (objects.len() as u64) * ((256u64 << 20) / objects.len() as u64),
    };
    let mut reader = FrameReader::new(BufReader::with_capacity(1 << 16, log), None, true);
    let start = Instant::now();
    let mut frames = 0u64;
    while reader.next_frame(|_| {}).unwrap().is_some() {
        frames += 1;
    }
    let seconds = start.elapsed().as_secs_f64();
    let after = peak_kb();
    println!(
        "256 MiB BLF log (zlib containers): {frames} frames in {seconds:.1} s ({:.2} M frames/s); peak resident memory {before:?} -> {after:?} kB",
        frames as f64 / seconds / 1e6
    );
    assert!(frames > 9_000_000, "{frames}");
    if let Some(g) = after.zip(before).map(|(a, b)| a.saturating_sub(b)) {
        assert!(g < 4096, "peak memory grew {g} kB");
    }
}
