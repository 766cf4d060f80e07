//! What itpms costs per tick: one supervisor tick with the default detector set (on the
//! default car, and on the same car without ride height, where the force balance stands
//! aside), and each built-in detector's `update` alone, over a recorded 5 min drive of the
//! mixed cycle with every sensor of the default car (the CAN tick is about 12 ms: a tick taking 1.2 us runs
//! at 10 000x real time). The samples are built from the recording before the clock starts
//! (what an ECU's bus layer does); building them is measured on its own, as `replay`.
#![allow(clippy::expect_used, missing_docs)]

use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use itpms_core::{Detector, VehicleContext};
use itpms_detectors::{Config, Registry};
use itpms_sim::{Cycle, Recording, SimConfig};

fn recording(ride_height: bool) -> Recording {
    let mut cfg = SimConfig::new(Cycle::Mixed, 300.0, 42);
    cfg.vehicle.sensors.ride_height = ride_height;
    Recording::of(cfg).expect("the default car")
}

fn pipeline(c: &mut Criterion) {
    let rec = recording(true);
    let registry = Registry::builtin();
    let config = Config::default_set().expect("the default set");
    let ticks = rec.len() as u64;
    let samples: Vec<_> = rec.samples(0.0).collect();
    let mut group = c.benchmark_group("replay");
    group.sample_size(10);
    group.throughput(Throughput::Elements(ticks));
    group.bench_function("recording_sample", |b| {
        b.iter(|| {
            for sample in rec.samples(0.0) {
                std::hint::black_box(&sample);
            }
        })
    });
    group.finish();

    let mut group = c.benchmark_group("supervisor");
    group.sample_size(10);
    group.throughput(Throughput::Elements(ticks));
    let plain = recording(false);
    let plain_samples: Vec<_> = plain.samples(0.0).collect();
    for (name, samples, label) in [
        ("default_set_per_drive_tick", &samples, "default set"),
        (
            "default_set_without_ride_height_per_drive_tick",
            &plain_samples,
            "default set, no ride height",
        ),
    ] {
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for k in 0..iters {
                    let mut s = config.build(&registry).expect("builds");
                    let start = Instant::now();
                    for sample in samples.iter() {
                        s.update(sample);
                    }
                    total += start.elapsed();
                    if k == 0 {
                        let per_tick = start.elapsed().as_secs_f64() / ticks as f64;
                        eprintln!(
                            "{label}: {:.2} us per tick, {:.0}x real time ({} ticks, {:.0} s)",
                            per_tick * 1e6,
                            rec.duration_s() / start.elapsed().as_secs_f64(),
                            ticks,
                            rec.duration_s()
                        );
                    }
                }
                total
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("detector");
    group.sample_size(10);
    group.throughput(Throughput::Elements(ticks));
    let ctx = VehicleContext::default();
    for tag in registry.tags() {
        let one = Config::from_toml(&format!("[[detector]]\ntype = \"{tag}\"\n")).expect("config");
        group.bench_function(tag, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let mut d: Box<dyn Detector> = one
                        .detectors(&registry)
                        .expect("builds")
                        .pop()
                        .expect("one");
                    let start = Instant::now();
                    for sample in &samples {
                        std::hint::black_box(d.update(sample, &ctx));
                    }
                    total += start.elapsed();
                }
                total
            })
        });
    }
    group.finish();
}

criterion_group!(benches, pipeline);
criterion_main!(benches);
