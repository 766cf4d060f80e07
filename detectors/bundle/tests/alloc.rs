//! After construction, the supervisor with every default detector (the force-balance one
//! among them, on a car with ride height), and with the body-mode detector added, allocates
//! nothing per tick: 100 000 ticks of a recorded drive under a counting global
//! allocator.
#![allow(clippy::unwrap_used, missing_docs)]

use std::alloc::System;

use itpms_detectors::{Config, Registry};
use itpms_sim::{Cycle, Recording, SimConfig};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// One test: the counter is global, so a second test running beside it would count here.
#[test]
fn the_default_pipeline_allocates_nothing_per_tick() {
    allocates_nothing(Config::default_set().unwrap());
    // With the body-mode detector added.
    let mut config = Config::default_set().unwrap();
    config.detector.extend(
        Config::from_toml("[[detector]]\ntype = \"body-mode\"\n")
            .unwrap()
            .detector,
    );
    allocates_nothing(config);
}

/// Runs 100 000 ticks through the supervisor of `config` and counts the allocations.
fn allocates_nothing(config: Config) {
    let rec = Recording::of(SimConfig::new(Cycle::Mixed, 300.0, 9)).unwrap();
    let mut s = config.build(&Registry::builtin()).unwrap();
    // One pass to reach every code path's steady state (learning ends, windows close).
    for sample in rec.samples(0.0) {
        s.update(&sample);
    }
    let mut ticks = 0u64;
    let mut pass = 1.0;
    let region = Region::new(GLOBAL);
    while ticks < 100_000 {
        for sample in rec.samples(pass * (rec.duration_s() + 1.0)) {
            s.update(&sample);
            ticks += 1;
        }
        pass += 1.0;
    }
    let stats = region.change();
    println!(
        "{ticks} supervisor ticks with {} detectors: {} allocations, {} reallocations",
        s.detector_names().len(),
        stats.allocations,
        stats.reallocations
    );
    assert_eq!((stats.allocations, stats.reallocations), (0, 0));
    // The counter does count: one vector in a region is one allocation.
    let region = Region::new(GLOBAL);
    let v: Vec<u64> = Vec::with_capacity(std::hint::black_box(4));
    assert_eq!(region.change().allocations, 1);
    drop(v);
}
