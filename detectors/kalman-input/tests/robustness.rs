//! The enhanced-Kalman-filter detector against bad input and bad settings, and its
//! snapshot.
#![allow(clippy::unwrap_used, missing_docs)]

use itpms_kalman_input::KalmanInputParams;

#[test]
fn random_input_is_safe() {
    let make = || KalmanInputParams::default().build().unwrap();
    itpms_conformance::random_input_is_safe(|| Box::new(make()), 64);
    itpms_conformance::block_inputs_are_safe(|| Box::new(make()), 128);
    let mut d = make();
    itpms_conformance::snapshot_round_trips(&mut d);
}

#[test]
fn bad_parameters_name_the_field() {
    let mut p = KalmanInputParams::default();
    p.filter.measurement_noise = 0.0;
    let e = p.build().unwrap_err();
    assert!(e.to_string().contains("measurement_noise"), "{e}");
    let p = KalmanInputParams {
        hop_band_hz: [15.0, 7.0],
        ..KalmanInputParams::default()
    };
    let e = p.build().unwrap_err();
    assert!(e.to_string().contains("hop_band_hz"), "{e}");
}
