//! # itpms-conformance
//!
//! Checks that every itpms detector, built in or in a user's own crate, should pass in its
//! tests (they panic with a message naming the detector on failure):
//!
//! - [`bad_inputs_name_their_reason`]: NaN, invalid, missing or infinite wheel speeds, no yaw
//!   or steering signal, braking, a crawl, time going backwards or jumping give unavailable
//!   evidence with the right reason, neutral and with quality 0;
//! - [`random_input_is_safe`]: random signals and timestamps never panic, never give
//!   non-finite evidence, and unavailable evidence is always neutral;
//! - [`snapshot_round_trips`]: a snapshot restores to the same bytes and truncated or
//!   extended bytes are refused.
//!
//! ```
//! use itpms_conformance::good_sample;
//! assert_eq!(good_sample(1.0).time_s, 1.0);
//! ```
#![allow(clippy::indexing_slicing)]

use itpms_core::{
    Block, Detector, PerWheel, Signal, SignalId, Unavailable, VehicleContext, VehicleSample,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// A plausible tick at time `t_s`: straight driving at about 90 km/h, every wheel-speed
/// detector's inputs valid.
pub fn good_sample(t_s: f64) -> VehicleSample<'static> {
    VehicleSample {
        time_s: t_s,
        wheel_speed_radps: PerWheel::splat(Signal::Valid(80.0)),
        yaw_rate_radps: Signal::Valid(0.0),
        accel_long_mps2: Signal::Valid(0.0),
        accel_lat_mps2: Signal::Valid(0.0),
        ..VehicleSample::default()
    }
}

/// Feeds a fresh detector one good tick, then each bad input, and checks the reason given.
pub fn bad_inputs_name_their_reason(d: &mut dyn Detector) {
    let ctx = VehicleContext::default();
    let first = d.update(&good_sample(1.0), &ctx);
    assert!(
        first.unavailable != Some(Unavailable::TimeNotIncreasing),
        "{}: the first tick was refused",
        d.name()
    );
    let cases: Vec<(VehicleSample<'static>, Unavailable)> = vec![
        (good_sample(0.5), Unavailable::TimeNotIncreasing),
        (good_sample(1.0), Unavailable::TimeNotIncreasing),
        (good_sample(f64::NAN), Unavailable::TimeNotIncreasing),
        (
            VehicleSample {
                wheel_speed_radps: PerWheel::new(
                    Signal::Valid(f64::NAN),
                    Signal::Valid(80.0),
                    Signal::Valid(80.0),
                    Signal::Valid(80.0),
                ),
                ..good_sample(1.1)
            },
            Unavailable::InvalidSignal(SignalId::WheelSpeed),
        ),
        (
            VehicleSample {
                wheel_speed_radps: PerWheel::new(
                    Signal::Valid(80.0),
                    Signal::Invalid,
                    Signal::Valid(80.0),
                    Signal::Valid(80.0),
                ),
                ..good_sample(1.2)
            },
            Unavailable::InvalidSignal(SignalId::WheelSpeed),
        ),
        (
            VehicleSample {
                wheel_speed_radps: PerWheel::new(
                    Signal::Valid(80.0),
                    Signal::Valid(80.0),
                    Signal::Absent,
                    Signal::Valid(80.0),
                ),
                ..good_sample(1.3)
            },
            Unavailable::MissingSignal(SignalId::WheelSpeed),
        ),
        (
            VehicleSample {
                wheel_speed_radps: PerWheel::splat(Signal::Valid(f64::INFINITY)),
                ..good_sample(1.4)
            },
            Unavailable::InvalidSignal(SignalId::WheelSpeed),
        ),
        (
            VehicleSample {
                yaw_rate_radps: Signal::Invalid,
                steering_wheel_angle_rad: Signal::Absent,
                ..good_sample(1.5)
            },
            Unavailable::MissingSignal(SignalId::YawRate),
        ),
        (
            VehicleSample {
                brake_active: Signal::Valid(true),
                ..good_sample(1.6)
            },
            Unavailable::OutsideConditions,
        ),
        (
            VehicleSample {
                wheel_speed_radps: PerWheel::splat(Signal::Valid(2.0)),
                ..good_sample(1.7)
            },
            Unavailable::OutsideConditions,
        ),
        (good_sample(10.0), Unavailable::TimeGap),
    ];
    for (sample, reason) in cases {
        let e = d.update(&sample, &ctx);
        assert_eq!(e.unavailable, Some(reason), "{}: {sample:?}", d.name());
        assert!(e.is_neutral() && e.quality == 0.0, "{}: {e:?}", d.name());
    }
}

fn any_signal() -> impl Strategy<Value = Signal<f64>> {
    prop_oneof![
        Just(Signal::Absent),
        Just(Signal::Invalid),
        (-200.0..200.0f64).prop_map(Signal::Valid),
        any::<f64>().prop_map(Signal::Valid),
    ]
}

/// Runs `cases` random input sequences (random signals, timestamps stepping, jumping, going
/// backwards or non-finite) through fresh detectors from `make`.
pub fn random_input_is_safe(make: impl Fn() -> Box<dyn Detector>, cases: u32) {
    let mut runner = TestRunner::new(Config::with_cases(cases));
    let strategy = prop::collection::vec(
        (
            any::<f64>(),
            -0.1..0.1f64,
            prop::array::uniform4(any_signal()),
            prop::array::uniform3(any_signal()),
        ),
        1..200,
    );
    let result = runner.run(&strategy, |ticks| {
        let ctx = VehicleContext::default();
        let mut d = make();
        let mut t = 0.0;
        for (jump, dt, speeds, [yaw, ax, ay]) in &ticks {
            t = if jump.is_finite() && jump.abs() < 1e3 {
                t + dt
            } else {
                *jump
            };
            let sample = VehicleSample {
                time_s: t,
                wheel_speed_radps: PerWheel::from_array(*speeds),
                yaw_rate_radps: *yaw,
                accel_long_mps2: *ax,
                accel_lat_mps2: *ay,
                ..VehicleSample::default()
            };
            let e = d.update(&sample, &ctx);
            prop_assert!(e.llr.iter().all(|(_, h)| h.0.iter().all(|x| x.is_finite())));
            prop_assert!((0.0..=1.0).contains(&e.quality));
            if !e.is_available() {
                prop_assert!(e.is_neutral());
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{}: {e}", make().name());
    }
}

/// Runs `cases` random sequences of ticks carrying high-rate road-input (also as the
/// suspension deflection), chassis-acceleration and rear-centre body-acceleration blocks (random lengths, periods, start times and values, NaN and
/// infinities included) through fresh detectors from `make`: no panic, finite evidence,
/// neutral when unavailable.
pub fn block_inputs_are_safe(make: impl Fn() -> Box<dyn Detector>, cases: u32) {
    let mut runner = TestRunner::new(Config::with_cases(cases));
    let value = prop_oneof![
        8 => -0.05..0.05f64,
        1 => any::<f64>(),
    ];
    let tick = (
        0.0..0.03f64,
        prop_oneof![Just(0.002), Just(0.0), Just(-0.002), any::<f64>()],
        prop::collection::vec(value.clone(), 0..12),
        prop::collection::vec(value, 0..12),
        -0.01..0.01f64,
        prop_oneof![Just(25.0), -10.0..60.0f64, any::<f64>()],
        any::<bool>(),
    );
    let result = runner.run(&prop::collection::vec(tick, 1..120), |ticks| {
        let ctx = VehicleContext::default();
        let mut d = make();
        let mut t = 0.0;
        for (dt, period, u, y, skew, speed, door) in &ticks {
            t += dt;
            let ub = Block {
                start_time_s: t,
                sample_period_s: *period,
                values: u,
            };
            let yb = Block {
                start_time_s: t + skew,
                sample_period_s: *period,
                values: y,
            };
            let sample = VehicleSample {
                time_s: t,
                wheel_speed_radps: PerWheel::splat(Signal::Valid(speed / 0.31)),
                vehicle_speed_mps: Signal::Valid(*speed),
                door_open: Signal::Valid(*door),
                accel_lat_mps2: Signal::Valid(0.5),
                accel_long_mps2: Signal::Valid(-0.2),
                road_input_high_rate: PerWheel::splat(Some(ub)),
                suspension_deflection_high_rate: PerWheel::splat(Some(ub)),
                chassis_accel_high_rate: PerWheel::splat(Some(yb)),
                chassis_accel_rear_centre_high_rate: Some(yb),
                ..VehicleSample::default()
            };
            let e = d.update(&sample, &ctx);
            prop_assert!(e.llr.iter().all(|(_, h)| h.0.iter().all(|x| x.is_finite())));
            prop_assert!((0.0..=1.0).contains(&e.quality));
            if !e.is_available() {
                prop_assert!(e.is_neutral());
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{}: {e}", make().name());
    }
}

/// Drives `d` for 2000 good ticks, then checks that its snapshot restores to the same bytes
/// and that truncated or extended bytes are refused.
pub fn snapshot_round_trips(d: &mut dyn Detector) {
    let ctx = VehicleContext::default();
    for k in 0..2000 {
        d.update(&good_sample(1.0 + f64::from(k) * 0.012), &ctx);
    }
    let mut saved = Vec::new();
    d.snapshot(&mut saved);
    let mut again = Vec::new();
    if let Err(e) = d.restore(&saved) {
        panic!("{}: own snapshot refused: {e}", d.name());
    }
    d.snapshot(&mut again);
    assert_eq!(saved, again, "{}", d.name());
    assert!(
        d.restore(&saved[..saved.len().saturating_sub(1)]).is_err(),
        "{}",
        d.name()
    );
    let mut longer = saved.clone();
    longer.push(0);
    assert!(d.restore(&longer).is_err(), "{}", d.name());
}
