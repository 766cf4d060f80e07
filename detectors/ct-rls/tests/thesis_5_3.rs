//! Thesis 5.3 reproduced: continuous-time against discrete-time estimation of a slow tyre
//! deflation (kt ramps to half) across sampling rates of 10-200 Hz, with the thesis's
//! N = 10 000 samples, ARMA noise of variance 2.5e-3 and a known input; the normalised
//! Euclidean norm (eq 5.47) over the final 3000 samples.
//!
//! Run with `cargo test --release -p itpms-ct-rls --test thesis_5_3 -- --nocapture` for the
//! tables.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

use itpms_core::RoadClass;
use itpms_core::estimation::{Rls, normalised_euclidean_norm_percent};
use itpms_core::model::{Coefficients, Discretisation};
use itpms_ct_rls::{CtEstimator, Method};
use itpms_dt_rls::ArxEstimator;
use itpms_sim::rig::{Rig, RigConfig};

/// Sampling rates of the thesis's Table 5.7.
const RATES_HZ: [f64; 6] = [10.0, 15.0, 30.0, 110.0, 130.0, 200.0];
/// Prefilter pole, rad/s (between the body mode, 6 rad/s, and wheel hop, 68 rad/s).
const LAMBDA: f64 = 20.0;
/// Forgetting factor of both estimators (memory 100 samples; thesis 5.2.3).
const FORGETTING: f64 = 0.99;
/// Initial covariance (thesis 5.4.3.2: "100k").
const P0: f64 = 1e5;
/// Samples at the end over which the estimates are averaged.
const TAIL: usize = 3000;

struct Row {
    rate_hz: f64,
    ct: Coefficients,
    ct_en: f64,
    iv_en: f64,
    dt_en: f64,
}

fn run(cfg: RigConfig) -> Row {
    let nominal = Coefficients::of(&cfg.start).unwrap();
    let truth = Coefficients::of(&cfg.end).unwrap();
    let rls = |t| Rls::new(t, P0, FORGETTING);
    let mut ct = CtEstimator::new(LAMBDA, rls, &nominal).unwrap();
    let mut iv = CtEstimator::new(LAMBDA, rls, &nominal)
        .unwrap()
        .with_method(
            Method::InstrumentalVariable {
                refresh_updates: 10,
            },
            &nominal,
        )
        .unwrap();
    let ts = 1.0 / cfg.sample_rate_hz;
    let dt_truth = cfg
        .end
        .check()
        .unwrap()
        .discretise(Discretisation::Zoh, ts)
        .unwrap();
    let mut dt = ArxEstimator::new(Rls::new(Default::default(), P0, FORGETTING).unwrap(), 100.0);
    let h = cfg.fine_step_s();
    let (mut k, mut n) = (0usize, 0.0);
    let (mut sum_ct, mut sum_iv, mut sum_dt) = ([0.0; 6], [0.0; 6], [0.0; 8]);
    for p in Rig::new(cfg).unwrap() {
        ct.filter(p.road_m, p.accel_mps2, h);
        iv.filter(p.road_m, p.accel_mps2, h);
        if !p.measurement {
            continue;
        }
        // The continuous-time estimators start once the prefilters have settled (1 s).
        if k > 20 {
            ct.update();
            iv.update();
        }
        dt.update(p.road_m, p.accel_mps2);
        if k >= cfg.samples - TAIL {
            for (s, c) in sum_ct.iter_mut().zip(ct.coefficients().0) {
                *s += c;
            }
            for (s, c) in sum_iv.iter_mut().zip(iv.coefficients().0) {
                *s += c;
            }
            let tf = dt.transfer_function();
            for (s, c) in sum_dt
                .iter_mut()
                .zip(tf.den[1..].iter().chain(&tf.num[1..]))
            {
                *s += c;
            }
            n += 1.0;
        }
        k += 1;
    }
    let mean = |s: &[f64]| s.iter().map(|x| x / n).collect::<Vec<f64>>();
    let dt_true: Vec<f64> = dt_truth.den[1..]
        .iter()
        .chain(&dt_truth.num[1..])
        .copied()
        .collect();
    let ct_mean = mean(&sum_ct);
    Row {
        rate_hz: cfg.sample_rate_hz,
        ct: Coefficients(ct_mean.clone().try_into().unwrap()),
        ct_en: normalised_euclidean_norm_percent(&truth.0, &ct_mean),
        iv_en: normalised_euclidean_norm_percent(&truth.0, &mean(&sum_iv)),
        dt_en: normalised_euclidean_norm_percent(&dt_true, &mean(&sum_dt)),
    }
}

fn print(title: &str, truth: &Coefficients, rows: &[Row]) {
    println!("\n{title}");
    print!("{:>10}", "true");
    for r in rows {
        print!(" {:>9}", format!("{} Hz", r.rate_hz));
    }
    println!();
    for (i, name) in itpms_core::model::COEFFICIENT_NAMES.iter().enumerate() {
        print!("{name:>3} {:>6.1}", truth.0[i]);
        for r in rows {
            print!(" {:>9.1}", r.ct.0[i]);
        }
        println!();
    }
    let line = |label: &str, f: &dyn Fn(&Row) -> f64| {
        print!("{label:>10}");
        for r in rows {
            print!(" {:>9.4}", f(r));
        }
        println!();
    };
    line("CT EN %", &|r| r.ct_en);
    line("CT-IV EN %", &|r| r.iv_en);
    line("DT EN %", &|r| r.dt_en);
}

fn spread(values: impl Iterator<Item = f64>) -> (f64, f64, f64) {
    let v: Vec<f64> = values.collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
    let worst = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (mean, var, worst)
}

/// The thesis's conditions: a white-noise input (unit variance, band-limited at 25 Hz).
#[test]
fn continuous_time_estimation_is_accurate_at_every_sampling_rate() {
    let rows: Vec<Row> = RATES_HZ
        .iter()
        .map(|&fs| run(RigConfig::thesis_tyre_trial(fs, 10_000, 1)))
        .collect();
    let cfg = RigConfig::thesis_tyre_trial(10.0, 10_000, 1);
    let truth = Coefficients::of(&cfg.end).unwrap();
    print(
        "Thesis 5.3 (Table 5.7 and 5.8): kt -> kt/2, white-noise input, CT estimates (RLS) by sampling rate",
        &truth,
        &rows,
    );
    let (ct_mean, ct_var, ct_worst) = spread(rows.iter().map(|r| r.ct_en));
    let (dt_mean, dt_var, _) = spread(rows.iter().map(|r| r.dt_en));
    let (iv_mean, iv_var, iv_worst) = spread(rows.iter().map(|r| r.iv_en));
    println!(
        "Table 5.8: mean EN CT {ct_mean:.4} % (variance {ct_var:.2e}), CT-IV {iv_mean:.4} % ({iv_var:.2e}), DT {dt_mean:.2} % ({dt_var:.2e}); thesis CT 0.0504 (0.4e-6), DT 2.487 (2.007)"
    );
    // The thesis's claim: below 0.1 % at every rate, and nearly the same at every rate.
    assert!(ct_worst < 0.1, "worst CT EN {ct_worst} %");
    assert!(iv_worst < 0.1, "worst CT-IV EN {iv_worst} %");
    assert!(ct_var.sqrt() < 0.05, "CT EN varies by {} %", ct_var.sqrt());
    // Discrete time: larger at every rate.
    for r in &rows {
        assert!(r.dt_en.abs() > r.ct_en.abs(), "{} Hz", r.rate_hz);
    }
}

/// The same trial with a real road on the post: a class C road at 72 km/h gives the corner
/// about 1 m/s^2 rms, against which the thesis's noise (0.18 m/s^2 rms after the ARMA filter)
/// is large; least squares is then biased by the noise in its regressors, instrumental
/// variables are not. Reported, with the one claim that holds: instrumental variables do
/// better than least squares on average.
#[test]
fn on_a_real_road_instrumental_variables_remove_the_noise_bias() {
    let rows: Vec<Row> = RATES_HZ
        .iter()
        .map(|&fs| run(RigConfig::thesis_tyre_trial(fs, 10_000, 1).with_road(RoadClass::C, 20.0)))
        .collect();
    let cfg = RigConfig::thesis_tyre_trial(10.0, 10_000, 1);
    let truth = Coefficients::of(&cfg.end).unwrap();
    print(
        "Thesis 5.3 on a class C road at 72 km/h: CT estimates (RLS) by sampling rate",
        &truth,
        &rows,
    );
    let (ls, _, _) = spread(rows.iter().map(|r| r.ct_en.abs()));
    let (iv, _, _) = spread(rows.iter().map(|r| r.iv_en.abs()));
    println!("mean |EN|: least squares {ls:.2} %, instrumental variables {iv:.2} %");
    assert!(iv < ls);
}
