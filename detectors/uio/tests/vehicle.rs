//! The unknown-input-observer detector on the simulated car: its three indicators on a soft
//! tyre, their indifference to road roughness, and the acceptance suites (kt -30 % on one
//! corner; 20 fault-free hours with road-class and load changes).
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::{Detector, RoadClass, VehicleContext, Wheel, WheelSet};
use itpms_sim::harness::road_input::{
    chassis_fault_free_suite, chassis_tyre_stiffness_suite, vehicle_off_the_car,
};
use itpms_sim::{Cycle, Fault, FaultKind, SimConfig, Simulator};
use itpms_uio::{Uio, UioParams};

fn drive(cfg: SimConfig, params: UioParams) -> Uio {
    let mut sim = Simulator::new(cfg).unwrap();
    let mut d = params.build().unwrap();
    let ctx = VehicleContext::default();
    while let Some(tick) = sim.next_tick().unwrap() {
        d.update(&tick.sample, &ctx);
    }
    d
}

/// kt -30 % on the rear right at 900 s of the FMVSS 138 drive on a class D road: all three
/// indicators of that corner fall, the vote decides on it alone, with the suspension
/// deflection and without it.
#[test]
fn a_soft_tyre_moves_all_three_indicators() {
    let mut cfg = SimConfig::new(Cycle::Fmvss138, 1500.0, 41);
    cfg.road_class = Some(RoadClass::D);
    let fraction = 0.30 / (1.0 - cfg.vehicle.tyre(itpms_core::Axle::Front).carcass_fraction);
    let cfg = cfg.with_fault(Fault {
        kind: FaultKind::AirLoss {
            wheels: WheelSet::EMPTY.with(Wheel::RR),
            fraction,
            diffusion: false,
        },
        at_s: 900.0,
        duration_s: 30.0,
    });
    for use_deflection in [true, false] {
        let params = UioParams {
            use_deflection,
            ..UioParams::default()
        };
        let d = drive(cfg.clone(), params);
        assert_eq!(d.corners().rr.uses_deflection(), use_deflection);
        let c = d.changes();
        println!(
            "deflection used: {use_deflection}; changes since learning (compliance, ln band ratio, ln portrait rate): RR {:+.3?}, FL {:+.3?}; votes {:?}",
            c.rr,
            c.fl,
            d.votes()
        );
        for (x, shift) in c.rr.iter().zip([0.06, 0.25, 0.05]) {
            assert!(*x < -shift, "{x}");
        }
        assert_eq!(d.alarm(), WheelSet::EMPTY.with(Wheel::RR));
        assert_eq!(d.votes().rr, 3);
    }
}

/// Acceptance: kt -30 % on one corner within 10 min in at least 90 % of runs on class B-D
/// roads (mixed cycles, and held at 50-100 km/h), no alarm before the loss.
#[test]
#[ignore = "Monte Carlo: 40 drives of 41 min; cargo test --release -- --include-ignored"]
fn detects_a_soft_tyre_on_one_corner() {
    let (share, early) = chassis_tyre_stiffness_suite("uio", make, |d| d.alarm());
    assert!(share >= 0.9, "{share}");
    assert_eq!(early, 0);
}

/// Acceptance: no false detection in 20 fault-free hours with road-class and load changes,
/// a tyre change with its reset and an ignition-off.
#[test]
#[ignore = "Monte Carlo: 20 h of driving; cargo test --release -- --include-ignored"]
fn no_false_detection_in_20_fault_free_hours() {
    let false_alarms = chassis_fault_free_suite(
        "uio",
        make,
        |d| d.alarm(),
        |d| {
            format!(
                "votes {:?}, last changes FL {:+.3?}",
                d.votes(),
                d.changes().fl
            )
        },
    );
    assert_eq!(false_alarms, 0);
}

fn make() -> Uio {
    UioParams::default().build().unwrap()
}

/// The car's corner is not the described one (`vehicle_off_the_car`: springs +20 %,
/// dampers -20 %, tyres -10 %, masses +15 %): what is learned after the reset absorbs it; the same
/// acceptance figures.
#[test]
#[ignore = "Monte Carlo: 40 drives of 41 min and 20 h; cargo test --release -- --include-ignored"]
fn a_corner_off_the_configured_one() {
    let p = UioParams::default();
    let described = vehicle_off_the_car();
    let name = "uio, configured corner off the car's";
    let (share, early) =
        chassis_tyre_stiffness_suite(name, || p.build_for(&described).unwrap(), |d| d.alarm());
    let false_alarms = chassis_fault_free_suite(
        name,
        || p.build_for(&described).unwrap(),
        |d| d.alarm(),
        |d| format!("votes {:?}", d.votes()),
    );
    assert!(share >= 0.9, "{share}");
    assert_eq!((early, false_alarms), (0, 0));
}
