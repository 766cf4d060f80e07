//! Log decoding throughput: candump lines of the simulator's bus (wheel speeds, dynamics,
//! chassis sensors: Motorola and Intel signals) read by `FrameReader` and every signal of
//! every frame decoded through the DBC. The target is at least one million frames per
//! second on one core (a 1 GB log, about 23 million frames, in under 25 s).
#![allow(clippy::expect_used, missing_docs)]

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use itpms_can::{Database, FrameReader, synthetic_candump};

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

criterion_group!(benches, decode);
criterion_main!(benches);
