//! The unknown-input-observer detector against bad input and bad settings, and its
//! snapshot.
#![allow(clippy::unwrap_used, missing_docs)]

use itpms_uio::UioParams;

#[test]
fn random_input_is_safe() {
    itpms_conformance::random_input_is_safe(|| Box::new(UioParams::default().build().unwrap()), 64);
    itpms_conformance::block_inputs_are_safe(
        || Box::new(UioParams::default().build().unwrap()),
        128,
    );
    let mut d = UioParams::default().build().unwrap();
    itpms_conformance::snapshot_round_trips(&mut d);
}

#[test]
fn bad_parameters_name_the_field() {
    let mut p = UioParams::default();
    p.observer.drift_pole_radps = 0.0;
    let e = p.build().unwrap_err();
    assert!(e.to_string().contains("drift_pole_radps"), "{e}");
    let p = UioParams {
        portrait: [0.1, 0.05],
        ..UioParams::default()
    };
    let e = p.build().unwrap_err();
    assert!(e.to_string().contains("shift"), "{e}");
}
