//! The loss of a whole CAN message, through the CAN path: the simulated drive encoded into
//! frames with the simulated car's DBC and signal map, one message's frames dropped for
//! 20 min, the rest decoded into samples (timeouts and all) and run through the default
//! supervisor. Heavy: `cargo test --release -p itpms-cli --test can_loss -- --include-ignored
//! --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_can::{Database, SampleBuilder, SignalMap};
use itpms_detectors::{Config, Registry};
use itpms_sim::harness::par_map;
use itpms_sim::{Cycle, SimConfig, Simulator};

const FAULT_AT_S: f64 = 2400.0;
const FAULT_FOR_S: f64 = 1200.0;
const AFTER_S: f64 = 2400.0;

fn builder() -> SampleBuilder {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../can/dbc/");
    let db =
        Database::parse(&std::fs::read_to_string(format!("{root}itpms_sim.dbc")).unwrap()).unwrap();
    let map = SignalMap::from_file(std::path::Path::new(&format!("{root}itpms_sim.toml"))).unwrap();
    SampleBuilder::new(db, &map).unwrap()
}

/// (deflation alarm, lit before, lit after s of driving in the fault, off for good after
/// the end, s of driving)
fn run(message: &str) -> (bool, bool, Option<f64>, Option<f64>) {
    let mut encoder = builder();
    let mut decoder = builder();
    let lost = encoder.database().message_by_name(message).unwrap().1.id;
    let cfg = SimConfig::new(Cycle::Regulation, FAULT_AT_S + FAULT_FOR_S + AFTER_S, 11);
    let mut sim = Simulator::new(cfg).unwrap();
    let mut s = Config::default_set()
        .unwrap()
        .build(&Registry::builtin())
        .unwrap();
    let mut frames = Vec::new();
    let (mut alarm, mut before, mut lit_after, mut off_after) = (false, false, None, None);
    let (mut in_fault_s, mut after_s, mut last_driving) = (0.0, 0.0, 0.0);
    while let Some(tick) = sim.next_tick().unwrap() {
        let t = tick.truth.time_s;
        let driving = tick.truth.driving_time_s;
        let dt = driving - last_driving;
        last_driving = driving;
        frames.clear();
        encoder.encode(&tick.sample, t, &mut frames);
        let in_fault = (FAULT_AT_S..FAULT_AT_S + FAULT_FOR_S).contains(&t);
        for f in &frames {
            if in_fault && f.id == lost {
                continue;
            }
            if let Some(sample) = decoder.push(f) {
                let d = s.update(&sample);
                alarm |= d.tell_tale;
                if t < FAULT_AT_S {
                    before |= d.malfunction;
                } else if in_fault {
                    if d.malfunction && lit_after.is_none() {
                        lit_after = Some(in_fault_s);
                    }
                } else if d.malfunction {
                    off_after = None;
                } else if off_after.is_none() {
                    off_after = Some(after_s);
                }
            }
        }
        if in_fault {
            in_fault_s += dt;
        } else if t >= FAULT_AT_S {
            after_s += dt;
        }
    }
    (alarm, before, lit_after, off_after)
}

/// The messages: the loss of each must light the malfunction indication within 10 min of
/// driving (the tick message's wheel speeds and the dynamics through the detectors, the
/// others as signals this car gives that are lost).
const CASES: [&str; 5] = [
    "WHEEL_SPEEDS",
    "DYNAMICS",
    "SPEED_STATUS",
    "STEER_ANGLE",
    "GPS_SPEED",
];

#[test]
#[ignore]
fn a_lost_message_is_indicated_without_a_false_alarm_and_recovers() {
    let out = par_map(&CASES, |m| run(m));
    println!(
        "message lost 20 min | deflation alarm | malfunction before | lit after (driving s) | off for good after the end (driving s)"
    );
    let mut failures = Vec::new();
    for ((alarm, before, lit, off), m) in out.iter().zip(CASES) {
        println!(
            "{m:14} | {alarm:5} | {before:5} | {:>8} | {:>8}",
            lit.map_or("never".into(), |x| format!("{x:.0}")),
            off.map_or("never".into(), |x| format!("{x:.0}")),
        );
        let lit_in_time = lit.is_some_and(|x| x <= 600.0);
        if *alarm || *before || !lit_in_time || off.is_none() {
            failures.push(m);
        }
    }
    assert!(failures.is_empty(), "failed: {failures:?}");
}
