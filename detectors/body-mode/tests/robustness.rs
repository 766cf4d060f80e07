//! The body-mode detector against bad input and bad settings, and its snapshot.
#![allow(clippy::unwrap_used, missing_docs)]

use itpms_body_mode::{BodyMode, BodyModeParams};
use itpms_core::{BodyAccelerometers, Detector, VehicleDescription};

fn make(layout: BodyAccelerometers) -> BodyMode {
    BodyMode::new(BodyModeParams::default(), layout, 0.31).unwrap()
}

#[test]
fn random_input_is_safe() {
    for layout in [
        BodyAccelerometers::Corners,
        BodyAccelerometers::FrontCornersRearCentre,
    ] {
        itpms_conformance::random_input_is_safe(|| Box::new(make(layout)), 64);
        itpms_conformance::block_inputs_are_safe(|| Box::new(make(layout)), 128);
        let mut d = make(layout);
        itpms_conformance::snapshot_round_trips(&mut d);
    }
}

#[test]
fn without_body_accelerometers_it_says_what_is_missing() {
    let mut d = make(BodyAccelerometers::Corners);
    let mut sample = itpms_conformance::good_sample(1.0);
    sample.chassis_accel_high_rate = itpms_core::PerWheel::splat(None);
    let e = d.update(&sample, &itpms_core::VehicleContext::default());
    assert_eq!(
        e.unavailable,
        Some(itpms_core::Unavailable::MissingSignal(
            itpms_core::SignalId::HighRateChassisAccel
        ))
    );
}

#[test]
fn bad_parameters_name_the_field() {
    for (p, field) in [
        (
            BodyModeParams {
                anti_alias_hz: f64::NAN,
                ..BodyModeParams::default()
            },
            "anti_alias_hz",
        ),
        (
            BodyModeParams {
                band_high_hz: 15.0,
                ..BodyModeParams::default()
            },
            "band_high_hz",
        ),
        (
            BodyModeParams {
                spring_shift: 0.05,
                ..BodyModeParams::default()
            },
            "spring_shift",
        ),
    ] {
        let e = p.build_for(&VehicleDescription::default()).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
}
