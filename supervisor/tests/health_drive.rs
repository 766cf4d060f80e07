//! The signal-health monitor on fault-free simulated drives: it flags nothing.
#![allow(clippy::unwrap_used)]

use itpms_sim::{Cycle, SimConfig, Simulator};
use itpms_supervisor::{HealthParams, SignalHealth};

/// Mountain roads: bends one after the other, hairpins below the comparison speed. The
/// inner and outer wheels of a bend differ by more than the 3 % offset limit, and the ratio,
/// smoothed over 2 s, carries a bend into the brief straight after it; before the offset had
/// to hold through steady driving without a break (and started afresh after a hairpin), this
/// drive had the front wheels flagged from 901 s on, and the malfunction indication lit.
#[test]
fn a_winding_mountain_road_is_no_sensor_fault() {
    let mut cfg = SimConfig::new(Cycle::Mountain, 3200.0, 900_102);
    cfg.faults.push("load:+400kg:center@1500s".parse().unwrap());
    let mut sim = Simulator::new(cfg).unwrap();
    let mut health = SignalHealth::new(HealthParams::default());
    let mut flagged = Vec::new();
    while let Some(tick) = sim.next_tick().unwrap() {
        if health.check(&tick.sample).is_some() {
            flagged.push(tick.sample.time_s);
        }
    }
    assert!(
        flagged.is_empty(),
        "flagged from {:?} s on",
        flagged.first()
    );
}
