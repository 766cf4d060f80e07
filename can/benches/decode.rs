//! Log reading throughput: candump lines of the simulator's bus (wheel speeds, dynamics,
//! chassis sensors: Motorola and Intel signals) read by `FrameReader` and every signal of
//! every frame decoded through the DBC; and the same frames from a Vector BLF log (zlib
//! containers of 128 kB, in memory) and an ASAM MDF4 log (a file, read on its thread),
//! read. The target is at least one million frames per second on one core.
#![allow(clippy::expect_used, missing_docs)]

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use itpms_can::{
    Database, FrameReader, synthetic_candump, write_synthetic_blf, write_synthetic_mf4,
};

fn decode(c: &mut Criterion) {
    let dbc = Path::new(env!("CARGO_MANIFEST_DIR")).join("dbc/itpms_sim.dbc");
    let db = Database::from_file(&dbc).expect("the simulator's DBC");
    let frames = 200_000;
    let log = synthetic_candump(&db, frames, 7);
    let mut group = c.benchmark_group("candump");
    group.throughput(Throughput::Elements(frames as u64));
    group.bench_function("read_and_decode", |b| {
        let mut values = Vec::with_capacity(16);
        b.iter(|| {
            let mut reader = FrameReader::new(log.as_bytes(), None, true);
            let mut sum = 0.0;
            while let Ok(Some(f)) = reader.next_frame(|_| {}) {
                if let Some(m) = db.message(f.id, f.extended) {
                    m.decode_into(f.payload(), &mut values);
                    sum += values.iter().map(|(_, v)| v).sum::<f64>();
                }
            }
            sum
        })
    });
    group.finish();
}

fn binary(c: &mut Criterion) {
    let dbc = Path::new(env!("CARGO_MANIFEST_DIR")).join("dbc/itpms_sim.dbc");
    let db = Database::from_file(&dbc).expect("the simulator's DBC");
    let frames = 500_000u64;
    let mut blf = Vec::new();
    write_synthetic_blf(&mut blf, &db, frames, 7).expect("a BLF in memory");
    let mut group = c.benchmark_group("blf");
    group.throughput(Throughput::Elements(frames));
    group.bench_function("read", |b| {
        b.iter(|| {
            let mut reader = FrameReader::new(&blf[..], None, true);
            let mut n = 0u64;
            while let Ok(Some(f)) = reader.next_frame(|_| {}) {
                n += u64::from(f.len);
            }
            n
        })
    });
    group.finish();
    let path = std::env::temp_dir().join(format!("itpms-bench-{}.mf4", std::process::id()));
    let mut file = std::io::BufWriter::new(std::fs::File::create(&path).expect("a temporary file"));
    write_synthetic_mf4(&mut file, &db, frames, 7).expect("an MF4 file");
    std::io::Write::flush(&mut file).expect("written");
    drop(file);
    let mut group = c.benchmark_group("mf4");
    group.throughput(Throughput::Elements(frames));
    group.bench_function("open_and_read", |b| {
        b.iter(|| {
            let mut reader = FrameReader::open(&path, true).expect("the MF4 file");
            let mut n = 0u64;
            while let Ok(Some(f)) = reader.next_frame(|_| {}) {
                n += u64::from(f.len);
            }
            n
        })
    });
    group.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, decode, binary);
criterion_main!(benches);
