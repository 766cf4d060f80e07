//! The five-state road-input Kalman filter against scipy's `solve_continuous_are`
//! (`tests/data/kalman_reference.py` wrote the JSON, with the thesis's eq 5.61:
//! `G = [0 0 0 0 k]^T`): the DOMAIN.md case (nominal corner, k = 10, Rw = 1, Rv = 0.01) and
//! two more.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_core::model::QuarterCarParams;
use serde_json::Value;

const REFERENCE: &str = include_str!("data/kalman_reference.json");

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Largest difference relative to the largest entry (entries that vanish are compared at the
/// scale of the others).
fn rel(got: &[f64], want: &[f64]) -> f64 {
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn covariance_gain_and_poles_agree_with_scipy() {
    let reference: Value = serde_json::from_str(REFERENCE).unwrap();
    for case in reference["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let params: QuarterCarParams = serde_json::from_value(case["params"].clone()).unwrap();
        let model = params
            .check()
            .unwrap()
            .road_state_model(case["k"].as_f64().unwrap())
            .unwrap();
        let kf = model
            .steady_kalman(case["rw"].as_f64().unwrap(), case["rv"].as_f64().unwrap())
            .unwrap();
        let p_want: Vec<f64> = case["P"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(numbers)
            .collect();
        let p_got: Vec<f64> = (0..5)
            .flat_map(|i| (0..5).map(move |j| (i, j)))
            .map(|(i, j)| kf.p[(i, j)])
            .collect();
        let gain_err = rel(kf.k.as_slice(), &numbers(&case["K"]));
        let p_err = rel(&p_got, &p_want);
        let mut poles = kf.closed_loop_poles.clone();
        poles.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
        let want: Vec<(f64, f64)> = case["closed_loop_poles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|z| (z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
            .collect();
        let pole_err = poles
            .iter()
            .zip(&want)
            .map(|(g, (re, im))| ((g.re - re).powi(2) + (g.im - im).powi(2)).sqrt() / re.hypot(*im))
            .fold(0.0, f64::max);
        let cond = model.observability_condition();
        let cond_want = case["observability_condition"].as_f64().unwrap();
        println!(
            "{name}: Riccati residual {:.1e}, P {p_err:.1e}, K {gain_err:.1e}, poles {pole_err:.1e} relative to scipy; observability condition {cond:.3e} (numpy {cond_want:.3e})",
            kf.residual
        );
        assert!(kf.residual < 1e-8, "{name}: residual {}", kf.residual);
        assert!(p_err < 1e-9 && gain_err < 1e-9 && pole_err < 1e-9, "{name}");
        assert!(
            (cond / cond_want - 1.0).abs() < 1e-3,
            "{name}: {cond} vs {cond_want}"
        );
    }
}
