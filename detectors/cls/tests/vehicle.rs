//! The cautious-least-squares detector on the simulated car with a road-preview sensor: a
//! tyre losing 30 % of its vertical stiffness on one corner, on class B-D roads; spring and
//! damper faults; and 20 fault-free hours with passengers and luggage coming and going
//! (`itpms_sim::harness::road_input`).
//!
//! Heavy: `cargo test --release -p itpms-cls --test vehicle -- --include-ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_cls::ClsParams;
use itpms_core::{Hypothesis, Wheel, WheelSet};
use itpms_sim::harness::road_input::{
    LIMIT_S, TYRE_STIFFNESS_LOSS_AT_S as FAULT_AT_S, TYRE_STIFFNESS_LOSS_RAMP_S as FAULT_RAMP_S,
    fault_free_suite, tyre_stiffness_suite, with_road_input,
};
use itpms_sim::harness::{par_map, run_detector};
use itpms_sim::{Cycle, Fault, FaultKind, SimConfig};

#[test]
#[ignore = "Monte Carlo: run with --release -- --include-ignored"]
fn detects_a_30_percent_tyre_stiffness_loss_within_10_minutes() {
    let (share, early) = tyre_stiffness_suite(
        "cls",
        || ClsParams::default().build().unwrap(),
        |d| d.alarm(),
    );
    assert!(share >= 0.9 && early == 0);
}

#[test]
#[ignore = "Monte Carlo: run with --release -- --include-ignored"]
fn no_false_detection_in_20_fault_free_hours_with_load_changes() {
    let faults = [
        Hypothesis::Deflation,
        Hypothesis::Spring,
        Hypothesis::Damper,
    ];
    let false_alarms = fault_free_suite(
        "cls",
        || ClsParams::default().build().unwrap(),
        |d| {
            faults
                .iter()
                .fold(WheelSet::EMPTY, |s, h| s.union(d.alarms(*h)))
        },
        |d| {
            format!(
                "resets since learning {:?}, pattern {:?}",
                d.counts(),
                d.classification()
            )
        },
    );
    assert_eq!(false_alarms, 0);
}

/// Spring and damper faults on the car (each losing half): the reset pattern names them.
#[test]
#[ignore = "Monte Carlo: run with --release -- --include-ignored"]
fn reset_patterns_name_spring_and_damper_faults_on_the_car() {
    let mut runs = Vec::new();
    for i in 0..8usize {
        let wheel = Wheel::ALL[i % 4];
        let cycle = [Cycle::Urban, Cycle::Rough][i % 2];
        let cfg = with_road_input(SimConfig::new(
            cycle,
            FAULT_AT_S + FAULT_RAMP_S + LIMIT_S,
            900 + i as u64,
        ));
        let kind = if i < 4 {
            FaultKind::Spring(wheel, 0.5)
        } else {
            FaultKind::Damper(wheel, 0.5)
        };
        let h = if i < 4 {
            Hypothesis::Spring
        } else {
            Hypothesis::Damper
        };
        runs.push((
            cfg.with_fault(Fault {
                kind,
                at_s: FAULT_AT_S,
                duration_s: FAULT_RAMP_S,
            }),
            wheel,
            h,
        ));
    }
    let outcomes = par_map(&runs, |(cfg, _, h)| {
        let mut d = ClsParams::default().build().unwrap();
        let h = *h;
        let out = run_detector(cfg.clone(), &mut d, move |d| d.alarms(h), 0.0).unwrap();
        // The other fault hypotheses must stay quiet.
        let others = [
            Hypothesis::Deflation,
            Hypothesis::Spring,
            Hypothesis::Damper,
        ]
        .into_iter()
        .filter(|o| *o != h)
        .fold(WheelSet::EMPTY, |s, o| s.union(d.alarms(o)));
        (out, d.classification(), others)
    });
    let mut right = 0;
    for ((_, wheel, h), (o, class, others)) in runs.iter().zip(&outcomes) {
        let ok = o.final_alarm == WheelSet::EMPTY.with(*wheel) && others.is_empty();
        right += usize::from(ok);
        println!(
            "  {h:?} on {wheel:?}: alarm {:?} at {:?} s after onset, other alarms {others:?}, reset patterns since learning {:?}",
            o.final_alarm,
            o.first_alarm.map(|a| a.0 - FAULT_AT_S),
            class
        );
    }
    println!(
        "cls: {right} of {} spring and damper faults (to 50 %) named on the right corner, and nothing else, within {LIMIT_S} s",
        runs.len()
    );
    assert!(right * 10 >= runs.len() * 9);
}
