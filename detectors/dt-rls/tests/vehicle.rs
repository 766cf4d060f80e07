//! The discrete-time RLS detector on the simulated car with a road-preview sensor: a tyre losing
//! 30 % of its vertical stiffness on one corner, on class B-D roads, and 20 fault-free hours
//! with passengers and luggage coming and going (`itpms_sim::harness::road_input`).
//!
//! Heavy: `cargo test --release -p itpms-dt-rls --test vehicle -- --include-ignored --nocapture`.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::{Hypothesis, WheelSet};
use itpms_dt_rls::DtParams;
use itpms_sim::harness::road_input::{fault_free_suite, tyre_stiffness_suite};

#[test]
#[ignore = "Monte Carlo: run with --release -- --include-ignored"]
fn detects_a_30_percent_tyre_stiffness_loss_within_10_minutes() {
    let (share, early) = tyre_stiffness_suite(
        "dt-rls",
        || DtParams::default().build().unwrap(),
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
        "dt-rls",
        || DtParams::default().build().unwrap(),
        |d| {
            faults
                .iter()
                .fold(WheelSet::EMPTY, |s, h| s.union(d.alarms(*h)))
        },
        |d| {
            format!(
                "load alarm {:?}, last changes of kt/mus, ks/Bs, ms/mus (%) {:?}",
                d.alarms(Hypothesis::LoadIncrease),
                d.changes().map(|c| c.map(|x| (x * 1000.0).round() / 10.0))
            )
        },
    );
    assert_eq!(false_alarms, 0);
}
