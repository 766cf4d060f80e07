//! The force-balance detector against bad input and bad settings, and its snapshot.
#![allow(clippy::unwrap_used, missing_docs)]

use itpms_core::{BodyAccelerometers, Detector, VehicleDescription};
use itpms_force_balance::{ForceBalance, ForceBalanceParams};

fn make(layout: BodyAccelerometers) -> ForceBalance {
    ForceBalance::new(ForceBalanceParams::default(), layout, 0.31).unwrap()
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
fn without_ride_height_it_says_what_is_missing() {
    let mut d = make(BodyAccelerometers::Corners);
    let e = d.update(
        &itpms_conformance::good_sample(1.0),
        &itpms_core::VehicleContext::default(),
    );
    assert_eq!(
        e.unavailable,
        Some(itpms_core::Unavailable::MissingSignal(
            itpms_core::SignalId::HighRateSuspensionDeflection
        ))
    );
}

#[test]
fn bad_parameters_name_the_field() {
    for (p, field) in [
        (
            ForceBalanceParams {
                filter_hz: f64::NAN,
                ..ForceBalanceParams::default()
            },
            "filter_hz",
        ),
        (
            ForceBalanceParams {
                damper_shift: 0.05,
                ..ForceBalanceParams::default()
            },
            "damper_shift",
        ),
        (
            ForceBalanceParams {
                transfer_lag_s: -1.0,
                ..ForceBalanceParams::default()
            },
            "transfer_lag_s",
        ),
    ] {
        let e = p.build_for(&VehicleDescription::default()).unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
}
