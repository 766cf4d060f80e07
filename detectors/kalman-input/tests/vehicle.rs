//! The enhanced-Kalman-filter detector on the simulated car: its indicators on a soft tyre,
//! their indifference to road roughness, and the acceptance suites (kt -30 % on one corner;
//! 20 fault-free hours with road-class and load changes).
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::{Detector, RoadClass, VehicleContext, Wheel, WheelSet};
use itpms_kalman_input::{KalmanInput, KalmanInputParams};
use itpms_sim::harness::road_input::{
    chassis_fault_free_suite, chassis_tyre_stiffness_suite, vehicle_off_the_car,
};
use itpms_sim::{Cycle, Fault, FaultKind, SimConfig, Simulator};

fn make() -> KalmanInput {
    KalmanInputParams::default().build().unwrap()
}

fn drive(cfg: SimConfig) -> KalmanInput {
    let mut sim = Simulator::new(cfg).unwrap();
    let mut d = make();
    let ctx = VehicleContext::default();
    while let Some(tick) = sim.next_tick().unwrap() {
        d.update(&tick.sample, &ctx);
    }
    d
}

/// kt -30 % on the front right at 900 s of the FMVSS 138 drive on a class B road: both
/// indicators of that corner fall, the detector decides on it alone.
#[test]
fn a_soft_tyre_lowers_both_indicators() {
    let mut cfg = SimConfig::new(Cycle::Fmvss138, 1500.0, 51);
    cfg.road_class = Some(RoadClass::B);
    let fraction = 0.30 / (1.0 - cfg.vehicle.tyre(itpms_core::Axle::Front).carcass_fraction);
    let cfg = cfg.with_fault(Fault {
        kind: FaultKind::AirLoss {
            wheels: WheelSet::EMPTY.with(Wheel::FR),
            fraction,
            diffusion: false,
        },
        at_s: 900.0,
        duration_s: 30.0,
    });
    let d = drive(cfg);
    let c = d.changes();
    let share = d.corners().map(|k| k.innovation_share());
    println!(
        "changes since learning (ln gain, ln rate): FR {:+.3?}, FL {:+.3?}, RL {:+.3?}, RR {:+.3?}; votes {:?}; innovation share of the acceleration {:.4?}",
        c.fr,
        c.fl,
        c.rl,
        c.rr,
        d.votes(),
        [share.fl, share.fr, share.rl, share.rr],
    );
    for x in c.fr {
        assert!(x < -0.05, "{x}");
    }
    assert_eq!(d.alarm(), WheelSet::EMPTY.with(Wheel::FR));
}

/// The indicators are ratios of the response: the same drive on a class B and a class D
/// road (four times the amplitude) learns the same values within 1 %.
#[test]
fn road_roughness_drops_out() {
    let mut learned = Vec::new();
    for class in [RoadClass::B, RoadClass::D] {
        let mut cfg = SimConfig::new(Cycle::Fmvss138, 900.0, 52);
        cfg.road_class = Some(class);
        let m = drive(cfg).learned_means();
        println!("class {class:?}: learned (ln gain, ln rate) {m:.4?}");
        learned.push(m);
    }
    for w in Wheel::ALL {
        for i in 0..2 {
            assert!(
                (learned[0][w][i] - learned[1][w][i]).abs() < 0.01,
                "{learned:?}"
            );
        }
    }
}

/// Acceptance: kt -30 % on one corner within 10 min in at least 90 % of runs on class B-D
/// roads (mixed cycles, and held at 50-100 km/h), no alarm before the loss.
#[test]
#[ignore = "Monte Carlo: 40 drives of 41 min; cargo test --release -- --include-ignored"]
fn detects_a_soft_tyre_on_one_corner() {
    let (share, early) = chassis_tyre_stiffness_suite("kalman-input", make, |d| d.alarm());
    assert!(share >= 0.9, "{share}");
    assert_eq!(early, 0);
}

/// Acceptance: no false detection in 20 fault-free hours with road-class and load changes,
/// a tyre change with its reset and an ignition-off.
#[test]
#[ignore = "Monte Carlo: 20 h of driving; cargo test --release -- --include-ignored"]
fn no_false_detection_in_20_fault_free_hours() {
    let false_alarms = chassis_fault_free_suite(
        "kalman-input",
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

/// The car's corner is not the described one (`vehicle_off_the_car`: springs +20 %,
/// dampers -20 %, tyres -10 %, masses +15 %): what is learned after the reset absorbs it; the same
/// acceptance figures.
#[test]
#[ignore = "Monte Carlo: 40 drives of 41 min and 20 h; cargo test --release -- --include-ignored"]
fn a_corner_off_the_configured_one() {
    let p = KalmanInputParams::default();
    let described = vehicle_off_the_car();
    let name = "kalman-input, configured corner off the car's";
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
