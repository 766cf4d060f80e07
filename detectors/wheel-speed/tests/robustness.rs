//! Bad input gives unavailable evidence with a reason: never a panic, never fault evidence.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_core::{
    Detector, PerWheel, Signal, SignalId, Unavailable, VehicleContext, VehicleSample,
};
use itpms_wheel_speed::{BetaComparator, RadiusDeviation};
use proptest::prelude::*;

fn good(t: f64) -> VehicleSample<'static> {
    VehicleSample {
        time_s: t,
        wheel_speed_radps: PerWheel::splat(Signal::Valid(80.0)),
        yaw_rate_radps: Signal::Valid(0.0),
        accel_long_mps2: Signal::Valid(0.0),
        accel_lat_mps2: Signal::Valid(0.0),
        ..VehicleSample::default()
    }
}

fn detectors() -> Vec<Box<dyn Detector>> {
    vec![
        Box::new(BetaComparator::new().unwrap()),
        Box::new(RadiusDeviation::new().unwrap()),
    ]
}

#[test]
fn each_bad_input_names_its_reason() {
    let ctx = VehicleContext::default();
    for mut d in detectors() {
        assert!(d.update(&good(1.0), &ctx).unavailable != Some(Unavailable::TimeNotIncreasing));
        let cases: Vec<(VehicleSample<'static>, Unavailable)> = vec![
            (good(0.5), Unavailable::TimeNotIncreasing),
            (good(1.0), Unavailable::TimeNotIncreasing),
            (good(f64::NAN), Unavailable::TimeNotIncreasing),
            (
                VehicleSample {
                    wheel_speed_radps: PerWheel::new(
                        Signal::Valid(f64::NAN),
                        Signal::Valid(80.0),
                        Signal::Valid(80.0),
                        Signal::Valid(80.0),
                    ),
                    ..good(1.1)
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
                    ..good(1.2)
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
                    ..good(1.3)
                },
                Unavailable::MissingSignal(SignalId::WheelSpeed),
            ),
            (
                VehicleSample {
                    wheel_speed_radps: PerWheel::splat(Signal::Valid(f64::INFINITY)),
                    ..good(1.4)
                },
                Unavailable::InvalidSignal(SignalId::WheelSpeed),
            ),
            (
                VehicleSample {
                    yaw_rate_radps: Signal::Invalid,
                    steering_wheel_angle_rad: Signal::Absent,
                    ..good(1.5)
                },
                Unavailable::MissingSignal(SignalId::YawRate),
            ),
            (
                VehicleSample {
                    brake_active: Signal::Valid(true),
                    ..good(1.6)
                },
                Unavailable::OutsideConditions,
            ),
            (
                VehicleSample {
                    wheel_speed_radps: PerWheel::splat(Signal::Valid(2.0)),
                    ..good(1.7)
                },
                Unavailable::OutsideConditions,
            ),
            (good(10.0), Unavailable::TimeGap),
        ];
        for (sample, reason) in cases {
            let e = d.update(&sample, &ctx);
            assert_eq!(e.unavailable, Some(reason), "{}: {sample:?}", d.name());
            assert!(e.is_neutral() && e.quality == 0.0);
        }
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

proptest! {
    #[test]
    fn random_input_never_panics_or_gives_non_finite_evidence(
        ticks in prop::collection::vec(
            (any::<f64>(), -0.1..0.1f64, prop::array::uniform4(any_signal()), any_signal(), any_signal()),
            1..200,
        )
    ) {
        let ctx = VehicleContext::default();
        for mut d in detectors() {
            let mut t = 0.0;
            for (jump, dt, speeds, yaw, ax) in &ticks {
                t = if jump.is_finite() && jump.abs() < 1e3 { t + dt } else { *jump };
                let sample = VehicleSample {
                    time_s: t,
                    wheel_speed_radps: PerWheel::from_array(*speeds),
                    yaw_rate_radps: *yaw,
                    accel_long_mps2: *ax,
                    ..VehicleSample::default()
                };
                let e = d.update(&sample, &ctx);
                prop_assert!(e.llr.iter().all(|(_, h)| h.0.iter().all(|x| x.is_finite())));
                prop_assert!((0.0..=1.0).contains(&e.quality));
                if !e.is_available() {
                    prop_assert!(e.is_neutral());
                }
            }
        }
    }
}

#[test]
fn snapshots_round_trip_and_refuse_garbage() {
    let ctx = VehicleContext::default();
    for mut d in detectors() {
        for k in 0..2000 {
            d.update(&good(1.0 + k as f64 * 0.012), &ctx);
        }
        let mut saved = Vec::new();
        d.snapshot(&mut saved);
        let mut again = Vec::new();
        d.restore(&saved).unwrap();
        d.snapshot(&mut again);
        assert_eq!(saved, again, "{}", d.name());
        assert!(d.restore(&saved[..saved.len() - 1]).is_err());
        let mut longer = saved.clone();
        longer.push(0);
        assert!(d.restore(&longer).is_err());
    }
}
