//! The cautious-least-squares detector against bad input, and its snapshot.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_cls::ClsParams;
use itpms_core::{Detector, Hypothesis, VehicleContext, Wheel};
use itpms_sim::{Cycle, Fault, FaultKind, SimConfig, Simulator};

#[test]
fn random_blocks_never_panic_or_give_non_finite_evidence() {
    itpms_conformance::block_inputs_are_safe(
        || Box::new(ClsParams::default().build().unwrap()),
        128,
    );
    itpms_conformance::random_input_is_safe(|| Box::new(ClsParams::default().build().unwrap()), 64);
    itpms_conformance::snapshot_round_trips(&mut ClsParams::default().build().unwrap());
}

#[test]
fn bad_parameters_name_the_field() {
    let e = ClsParams {
        fault_resets: 0.1,
        ..ClsParams::default()
    }
    .build()
    .unwrap_err();
    assert!(e.to_string().contains("fault_resets"), "{e}");
    let e = ClsParams {
        region_sds: 0.0,
        ..ClsParams::default()
    }
    .build()
    .unwrap_err();
    assert!(e.to_string().contains("region_sds"), "{e}");
}

/// Saved after learning and restored into a fresh detector: it goes on with the safe set
/// and names a damper fault that comes later.
#[test]
fn a_restored_detector_keeps_its_safe_set() {
    let mut cfg = SimConfig::new(Cycle::Urban, 1400.0, 22);
    cfg.vehicle.sensors.road_preview = true;
    let cfg = cfg.with_fault(Fault {
        kind: FaultKind::Damper(Wheel::FR, 0.5),
        at_s: 1100.0,
        duration_s: 30.0,
    });
    let mut sim = Simulator::new(cfg).unwrap();
    let ctx = VehicleContext::default();
    let mut d = ClsParams::default().build().unwrap();
    let mut restored = None;
    while let Some(tick) = sim.next_tick().unwrap() {
        match &mut restored {
            None => {
                d.update(&tick.sample, &ctx);
                if tick.sample.time_s >= 1000.0 {
                    assert!(d.learned());
                    let mut state = Vec::new();
                    d.snapshot(&mut state);
                    let mut fresh = ClsParams::default().build().unwrap();
                    assert!(fresh.restore(&state[..state.len() - 1]).is_err());
                    fresh.restore(&state).unwrap();
                    assert!(fresh.learned());
                    restored = Some(fresh);
                }
            }
            Some(r) => {
                r.update(&tick.sample, &ctx);
            }
        }
    }
    let r = restored.unwrap();
    assert_eq!(
        r.alarms(Hypothesis::Damper),
        itpms_core::WheelSet::EMPTY.with(Wheel::FR)
    );
    assert!(r.alarms(Hypothesis::Deflation).is_empty());
    assert!(r.alarms(Hypothesis::Spring).is_empty());
    // The bank went on from its saved filters.
    println!(
        "bank verdict on FR at the end: {:?}",
        r.bank_verdicts()[Wheel::FR]
    );
    assert!(r.bank_verdicts()[Wheel::FR].is_some_and(|v| v.0.is_some()));
}
