//! The quarter-car model against independent references: scipy's `ss2tf` and numpy's
//! eigenvalues (`tests/data/quarter_car_reference.py` wrote the JSON), for the four cases of
//! DOMAIN.md 4 and three other vehicles.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_core::model::QuarterCarParams;
use serde_json::Value;

const REFERENCE: &str = include_str!("data/quarter_car_reference.json");
const TOLERANCE: f64 = 1e-9;

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Coefficient-wise agreement: relative for coefficients that are not zero, and relative to
/// the polynomial's largest coefficient for those that are (scipy leaves ~1e-9 residues there).
fn assert_poly(name: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{name}");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (g, w) in got.iter().zip(want) {
        let err = if w.abs() > 1e-6 * scale {
            (g - w).abs() / w.abs()
        } else {
            (g - w).abs() / scale
        };
        assert!(err < TOLERANCE, "{name}: {g} vs {w} ({err:e})");
    }
}

#[test]
fn coefficients_and_poles_agree_with_scipy_to_1e_9() {
    let reference: Value = serde_json::from_str(REFERENCE).unwrap();
    let cases = reference["cases"].as_object().unwrap();
    assert_eq!(cases.len(), 7);
    for (name, case) in cases {
        let p = &case["params"];
        let params = QuarterCarParams {
            ms_kg: p["ms"].as_f64().unwrap(),
            mus_kg: p["mus"].as_f64().unwrap(),
            ks_n_per_m: p["ks"].as_f64().unwrap(),
            bs_ns_per_m: p["bs"].as_f64().unwrap(),
            kt_n_per_m: p["kt"].as_f64().unwrap(),
        };
        let car = params.check().unwrap();
        let tf = car.transfer_function();
        assert_poly(&format!("{name} den"), &tf.den, &numbers(&case["den"]));
        assert_poly(
            &format!("{name} chassis"),
            &tf.num_chassis_accel,
            &numbers(&case["num_chassis_accel"]),
        );
        assert_poly(
            &format!("{name} deflection"),
            &tf.num_suspension_deflection,
            &numbers(&case["num_suspension_deflection"]),
        );
        let poles = car.poles().unwrap();
        let mut worst = 0.0f64;
        for want in case["poles"].as_array().unwrap() {
            let (re, im) = (want[0].as_f64().unwrap(), want[1].as_f64().unwrap());
            let err = poles
                .iter()
                .map(|z| (z.re - re).hypot(z.im - im) / re.hypot(im))
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(err);
        }
        println!("{name:>10}: worst pole error {worst:.2e} relative");
        assert!(worst < TOLERANCE, "{name} poles {poles:?}");
    }
}
