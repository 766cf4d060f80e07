//! The model-based detectors (continuous- and discrete-time RLS, on the shared corner frame)
//! against bad input, and their snapshots across an ignition-off.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::{Detector, VehicleContext, Wheel, WheelSet};
use itpms_ct_rls::{CtParams, Method};
use itpms_dt_rls::DtParams;
use itpms_sim::{Cycle, Fault, FaultKind, SimConfig, Simulator};

#[test]
fn random_blocks_never_panic_or_give_non_finite_evidence() {
    itpms_conformance::block_inputs_are_safe(
        || Box::new(CtParams::default().build().unwrap()),
        128,
    );
    itpms_conformance::block_inputs_are_safe(
        || Box::new(DtParams::default().build().unwrap()),
        128,
    );
}

#[test]
fn wheel_speed_only_ticks_are_safe_and_unavailable() {
    itpms_conformance::random_input_is_safe(|| Box::new(CtParams::default().build().unwrap()), 64);
    let mut d = CtParams::default().build().unwrap();
    itpms_conformance::snapshot_round_trips(&mut d);
}

#[test]
fn bad_parameters_name_the_field() {
    let e = CtParams {
        lambda: 0.0,
        ..CtParams::default()
    }
    .build()
    .unwrap_err();
    assert!(e.to_string().contains("lambda"), "{e}");
    let e = DtParams {
        decimation: 0,
        ..DtParams::default()
    }
    .build()
    .unwrap_err();
    assert!(e.to_string().contains("decimation"), "{e}");
    let e = CtParams {
        method: Method::LeastSquares,
        forgetting: 2.0,
        ..CtParams::default()
    }
    .build()
    .unwrap_err();
    assert!(e.to_string().contains("forgetting"), "{e}");
}

/// Learned, then the state is saved (as at an ignition-off) and restored into a fresh
/// detector: it
/// keeps what it learned and detects a later fault; truncated state is refused.
#[test]
fn a_restored_detector_keeps_its_reference() {
    let mut cfg = SimConfig::new(Cycle::Urban, 1500.0, 21);
    cfg.vehicle.sensors.road_preview = true;
    let cfg = cfg.with_fault(Fault {
        kind: FaultKind::AirLoss {
            wheels: WheelSet::EMPTY.with(Wheel::RL),
            fraction: 0.316,
            diffusion: false,
        },
        at_s: 1100.0,
        duration_s: 30.0,
    });
    for make in [
        || Box::new(CtParams::default().build().unwrap()) as Box<dyn Detector>,
        || Box::new(DtParams::default().build().unwrap()) as Box<dyn Detector>,
    ] {
        let mut sim = Simulator::new(cfg.clone()).unwrap();
        let ctx = VehicleContext::default();
        let mut d = make();
        let mut restored: Option<Box<dyn Detector>> = None;
        let mut deflation = 0.0;
        while let Some(tick) = sim.next_tick().unwrap() {
            match &mut restored {
                None => {
                    d.update(&tick.sample, &ctx);
                    if tick.sample.time_s >= 1000.0 {
                        let mut state = Vec::new();
                        d.snapshot(&mut state);
                        let mut fresh = make();
                        assert!(fresh.restore(&state[..state.len() - 1]).is_err());
                        fresh.restore(&state).unwrap();
                        let mut again = Vec::new();
                        fresh.snapshot(&mut again);
                        assert_eq!(state, again, "{}", d.name());
                        restored = Some(fresh);
                    }
                }
                Some(r) => {
                    let e = r.update(&tick.sample, &ctx);
                    // Available at once: the reference survived.
                    if e.is_available() {
                        deflation += e.llr(Wheel::RL, itpms_core::Hypothesis::Deflation);
                    }
                }
            }
        }
        println!(
            "{}: deflation evidence on RL after the restore {deflation:.0}",
            d.name()
        );
        assert!(
            deflation > itpms_core::DECISION_LEVEL,
            "{}: {deflation}",
            d.name()
        );
    }
}
