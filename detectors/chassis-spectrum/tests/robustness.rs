//! The chassis-spectrum detector against bad input and bad settings, and its snapshot.
#![allow(clippy::unwrap_used, missing_docs)]

use itpms_chassis_spectrum::ChassisSpectrumParams;

#[test]
fn random_input_is_safe() {
    itpms_conformance::random_input_is_safe(
        || Box::new(ChassisSpectrumParams::default().build().unwrap()),
        64,
    );
    itpms_conformance::block_inputs_are_safe(
        || Box::new(ChassisSpectrumParams::default().build().unwrap()),
        128,
    );
    let mut d = ChassisSpectrumParams::default().build().unwrap();
    itpms_conformance::snapshot_round_trips(&mut d);
}

#[test]
fn bad_parameters_name_the_field() {
    for (p, field) in [
        (
            ChassisSpectrumParams {
                bins: 1,
                ..ChassisSpectrumParams::default()
            },
            "bins",
        ),
        (
            ChassisSpectrumParams {
                frame_s: f64::NAN,
                ..ChassisSpectrumParams::default()
            },
            "frame_s",
        ),
        (
            ChassisSpectrumParams {
                min_frames: 20,
                ..ChassisSpectrumParams::default()
            },
            "block_s",
        ),
    ] {
        let e = p.build().unwrap_err();
        assert!(e.to_string().contains(field), "{e}");
    }
}
