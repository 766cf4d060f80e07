//! `itpms model kalman --json` against scipy's `solve_continuous_are` (the reference written
//! by `core/tests/data/kalman_reference.py`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

mod common;

use common::{itpms, numbers};
use serde_json::Value;

const REFERENCE: &str = include_str!("../../core/tests/data/kalman_reference.json");

fn rel(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn agrees_with_scipy_to_1e_9() {
    let reference: Value = serde_json::from_str(REFERENCE).unwrap();
    for case in reference["cases"].as_array().unwrap() {
        let p = &case["params"];
        let arg = |v: &Value| v.as_f64().unwrap().to_string();
        let o = itpms(&[
            "model",
            "kalman",
            "--k",
            &arg(&case["k"]),
            "--rw",
            &arg(&case["rw"]),
            "--rv",
            &arg(&case["rv"]),
            "--ms",
            &arg(&p["ms_kg"]),
            "--mus",
            &arg(&p["mus_kg"]),
            "--ks",
            &arg(&p["ks_n_per_m"]),
            "--bs",
            &arg(&p["bs_ns_per_m"]),
            "--kt",
            &arg(&p["kt_n_per_m"]),
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
        let flat =
            |v: &Value| -> Vec<f64> { v.as_array().unwrap().iter().flat_map(numbers).collect() };
        let p_err = rel(&flat(&doc["P"]), &flat(&case["P"]));
        let k_err = rel(&numbers(&doc["K"]), &numbers(&case["K"]));
        let pole_err = rel(
            &flat(&doc["closed_loop_poles"]),
            &flat(&case["closed_loop_poles"]),
        );
        let name = case["name"].as_str().unwrap();
        println!(
            "{name}: P {p_err:.1e}, K {k_err:.1e}, poles {pole_err:.1e}, residual {}",
            doc["residual"]
        );
        assert!(p_err < 1e-9 && k_err < 1e-9 && pole_err < 1e-9, "{name}");
        assert!(doc["residual"].as_f64().unwrap() < 1e-8);
    }
    let o = itpms(&["model", "kalman", "--rw", "-1"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--rw"));
}
