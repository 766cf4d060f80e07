//! Simulator throughput: one simulated hour of the mixed cycle with every sensor of the
//! default vehicle (four corners, 500 Hz chassis acceleration, 1 kHz wheel speed, tooth
//! times). The target is one hour in under 3.6 s (1000x real time) on one core.
#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use itpms_sim::{Cycle, SimConfig, Simulator};

fn one_hour(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulator");
    group.sample_size(10);
    group.bench_function("mixed_cycle_1h", |b| {
        b.iter(|| {
            let mut sim =
                Simulator::new(SimConfig::new(Cycle::Mixed, 3600.0, 42)).expect("default vehicle");
            let mut n = 0u64;
            while let Ok(Some(tick)) = sim.next_tick() {
                n += tick
                    .sample
                    .wheel_speed_high_rate
                    .fl
                    .map_or(0, |b| b.values.len()) as u64;
            }
            n
        })
    });
    group.finish();
}

criterion_group!(benches, one_hour);
criterion_main!(benches);
