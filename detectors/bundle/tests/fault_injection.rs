//! Fault injection through the supervisor with the default detector set: sensor, clock and
//! bus faults on a fault-free R141 drive. Each must cause no panic and no deflation alarm,
//! light the malfunction indication within 10 min of driving while it lasts, and let it go
//! off again after it ends. Heavy: `cargo test --release -p itpms-detectors --test
//! fault_injection -- --include-ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_detectors::{Config, Registry};
use itpms_sim::harness::par_map;
use itpms_sim::{Cycle, SimConfig, Simulator};

/// The fault starts after the warm soak and learning, lasts 20 min, and the drive goes on
/// for 40 min after it.
const FAULT_AT_S: f64 = 2400.0;
const FAULT_FOR_S: f64 = 1200.0;
const AFTER_S: f64 = 2400.0;

struct Outcome {
    spec: String,
    tell_tale: bool,
    lit_before: bool,
    lit_after_s: Option<f64>,
    off_after_end_s: Option<f64>,
}

fn run(spec: &str) -> Outcome {
    let cfg = SimConfig::new(Cycle::Regulation, FAULT_AT_S + FAULT_FOR_S + AFTER_S, 11).with_fault(
        format!("{spec}@{FAULT_AT_S}s/{FAULT_FOR_S}s")
            .parse()
            .unwrap(),
    );
    let mut sim = Simulator::new(cfg).unwrap();
    let mut s = Config::default_set()
        .unwrap()
        .build(&Registry::builtin())
        .unwrap();
    let (mut tell_tale, mut lit_before) = (false, false);
    let (mut lit_after_s, mut off_after_end_s) = (None, None);
    let (mut driving_in_fault, mut driving_after) = (0.0, 0.0);
    let mut last_t = 0.0;
    while let Some(tick) = sim.next_tick().unwrap() {
        let t = tick.truth.time_s;
        let dt = t - last_t;
        last_t = t;
        let moving = tick.truth.speed_mps > 1.0;
        let d = s.update(&tick.sample);
        tell_tale |= d.tell_tale;
        let in_fault = (FAULT_AT_S..FAULT_AT_S + FAULT_FOR_S).contains(&t);
        if t < FAULT_AT_S {
            lit_before |= d.malfunction;
        } else if in_fault {
            if moving {
                driving_in_fault += dt;
            }
            if d.malfunction && lit_after_s.is_none() {
                lit_after_s = Some(driving_in_fault);
            }
        } else {
            if moving {
                driving_after += dt;
            }
            if !d.malfunction && off_after_end_s.is_none() {
                off_after_end_s = Some(driving_after);
            }
            if d.malfunction {
                off_after_end_s = None;
            }
        }
    }
    Outcome {
        spec: spec.to_string(),
        tell_tale,
        lit_before,
        lit_after_s,
        off_after_end_s,
    }
}

/// The faults: each must light the malfunction indication within 10 min of driving while
/// it lasts. The GPS outage is a signal this car gives, lost; the clock 10 min ahead is a
/// jump the supervisor's own timeline sees until it is undone at the end.
const CASES: [&str; 10] = [
    "sensor:wheel_speed_fl:dropout",
    "sensor:wheel_speed_rr:stuck",
    "sensor:wheel_speed_fr:spikes",
    "sensor:wheel_speed_rl:nan",
    "sensor:wheel_speed_fl:inf",
    "sensor:wheel_speed_rr:bias",
    "sensor:gps:dropout",
    "clock:repeat",
    "clock:jump",
    "clock:backwards",
];

#[test]
#[ignore]
fn every_injected_fault_is_indicated_without_a_false_alarm_and_recovers() {
    let out = par_map(&CASES, |spec| run(spec));
    println!(
        "fault, 20 min from 40 min into the R141 drive | deflation alarm | malfunction before | lit after (driving s) | off for good after the end (driving s)"
    );
    let mut failures = Vec::new();
    for o in &out {
        println!(
            "{:32} | {:5} | {:5} | {:>8} | {:>8}",
            o.spec,
            o.tell_tale,
            o.lit_before,
            o.lit_after_s.map_or("never".into(), |x| format!("{x:.0}")),
            o.off_after_end_s
                .map_or("never".into(), |x| format!("{x:.0}")),
        );
        let lit_in_time = o.lit_after_s.is_some_and(|x| x <= 600.0);
        if o.tell_tale || o.lit_before || !lit_in_time || o.off_after_end_s.is_none() {
            failures.push(o.spec.clone());
        }
    }
    assert!(failures.is_empty(), "failed: {failures:?}");
}
