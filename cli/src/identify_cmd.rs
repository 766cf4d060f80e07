//! `itpms identify`: offline identification of a corner's continuous-time transfer function
//! from a whole recording of road input and chassis acceleration (thesis 6.3, the rig data),
//! for calibrating a new vehicle.
//!
//! Both signals pass the state-variable filter of Young's method (joined linearly between
//! samples, so the rows may come at any spacing); every filtered sample is one equation of
//! the tall regression, solved by least squares with a QR factorisation (faer). The
//! instrumental-variable refinement repeats the fit with the filtered output of the previous
//! estimate driven by the input as instruments, which removes the bias the measurement noise
//! puts into least squares. The fit is the thesis's `R_T^2 = 1 - var(y - y_model) / var(y)`,
//! with `y_model` the estimated model simulated on the recorded input.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use faer::Mat;
use faer::linalg::solvers::{Solve, SolveLstsq};
use itpms_core::model::{
    AuxiliaryModel, COEFFICIENT_NAMES, COEFFICIENTS, Coefficients, ContinuousRegressor,
    Instruments, QuarterCarParams, Ratios,
};
use serde::Serialize;

/// Estimation method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum IdentifyMethod {
    /// Least squares on the filtered derivatives.
    Ls,
    /// Least squares, then instrumental-variable refinement.
    Iv,
}

/// Arguments of `itpms identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// CSV file with a `time_s` column (for example `itpms simulate --high-rate`).
    pub file: PathBuf,
    /// Column of the road input (road or rig-post displacement), m.
    #[arg(long, value_name = "COLUMN")]
    pub input: String,
    /// Column of the chassis acceleration, m/s^2.
    #[arg(long, value_name = "COLUMN")]
    pub output: String,
    /// Estimation method.
    #[arg(long, value_enum, default_value_t = IdentifyMethod::Iv)]
    pub method: IdentifyMethod,
    /// State-variable filter pole, rad/s.
    #[arg(
        long,
        value_name = "RAD_PER_S",
        default_value_t = 20.0,
        allow_negative_numbers = true
    )]
    pub lambda: f64,
    /// Time after the start (and after each gap) left out while the filters settle, s.
    #[arg(
        long = "settle-s",
        value_name = "S",
        default_value_t = 2.0,
        allow_negative_numbers = true
    )]
    pub settle_s: f64,
    /// Unsprung mass the physical parameters are scaled to (only ratios are identifiable
    /// from one input and one output), kg.
    #[arg(
        long = "unsprung-mass-kg",
        value_name = "KG",
        default_value_t = 45.0,
        allow_negative_numbers = true
    )]
    pub unsprung_mass_kg: f64,
    /// Instrumental-variable refinements.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub iterations: u32,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// What `itpms identify` reports.
#[derive(Debug, Serialize)]
struct Identification {
    file: String,
    input: String,
    output: String,
    method: IdentifyMethod,
    samples: usize,
    equations: usize,
    duration_s: f64,
    /// `[a1, a2, a3, a4, b1, b2]` of `(b1 s^3 + b2 s^2) / (s^4 + a1 s^3 + ... + a4)`.
    coefficients: [f64; COEFFICIENTS],
    ratios: Option<Ratios>,
    physical: Option<QuarterCarParams>,
    r_t_squared: f64,
}

/// The recording: time, input and output, rows with a missing value left out.
struct Recording {
    t: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
}

fn read(path: &PathBuf, input: &str, output: &str) -> Result<Recording, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| format!("{}: empty file", path.display()))?
        .split(',')
        .map(str::trim)
        .collect();
    let find = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            format!(
                "{}: no column `{name}` (columns: {})",
                path.display(),
                header.join(", ")
            )
        })
    };
    let (it, iu, iy) = (find("time_s")?, find(input)?, find(output)?);
    let mut rec = Recording {
        t: Vec::new(),
        u: Vec::new(),
        y: Vec::new(),
    };
    for (n, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let get = |i: usize| -> Result<Option<f64>, String> {
            match cells.get(i).map(|c| c.trim()) {
                None | Some("") => Ok(None),
                Some(c) => c.parse::<f64>().map(Some).map_err(|_| {
                    format!(
                        "{} line {}: `{c}` in column `{}` is not a number",
                        path.display(),
                        n + 2,
                        header.get(i).copied().unwrap_or("?")
                    )
                }),
            }
        };
        if let (Some(t), Some(u), Some(y)) = (get(it)?, get(iu)?, get(iy)?)
            && t.is_finite()
            && u.is_finite()
            && y.is_finite()
        {
            rec.t.push(t);
            rec.u.push(u);
            rec.y.push(y);
        }
    }
    if rec.t.len() < 100 {
        return Err(format!(
            "{}: only {} rows with `time_s`, `{input}` and `{output}` all present (need 100)",
            path.display(),
            rec.t.len()
        ));
    }
    Ok(rec)
}

/// The regression of a recording: scaled regressors and targets of the rows used, and for
/// instrumental variables their instruments.
struct Regression {
    rows: Vec<[f64; COEFFICIENTS]>,
    targets: Vec<f64>,
    instruments: Vec<[f64; COEFFICIENTS]>,
    /// Which recording rows the equations come from.
    used: Vec<usize>,
}

/// Runs the filters over the recording (restarting after a gap of more than ten typical
/// steps) and collects one equation per row after `settle_s`.
fn regress(
    rec: &Recording,
    lambda: f64,
    settle_s: f64,
    model: Option<&Coefficients>,
) -> Result<(ContinuousRegressor, Regression), String> {
    let mut reg = ContinuousRegressor::new(lambda).map_err(|e| e.to_string())?;
    let mut inst = match model {
        Some(c) => Some(
            Instruments::new(c, lambda)
                .map_err(|e| e.to_string())?
                .ok_or("the estimate is not that of a physical corner: use --method ls")?,
        ),
        None => None,
    };
    let mut steps: Vec<f64> = rec
        .t
        .iter()
        .zip(rec.t.iter().skip(1))
        .map(|(a, b)| b - a)
        .collect();
    steps.sort_by(f64::total_cmp);
    let typical = steps.get(steps.len() / 2).copied().unwrap_or(f64::NAN);
    let mut out = Regression {
        rows: Vec::new(),
        targets: Vec::new(),
        instruments: Vec::new(),
        used: Vec::new(),
    };
    let mut since = f64::NEG_INFINITY;
    let mut previous = f64::NAN;
    for (i, ((&t, &u), &y)) in rec.t.iter().zip(&rec.u).zip(&rec.y).enumerate() {
        let dt = t - previous;
        previous = t;
        if !(dt > 0.0 && dt <= 10.0 * typical) {
            reg.reset();
            if let Some(inst) = &mut inst {
                inst.reset();
            }
            since = t;
        }
        reg.step(u, y, dt);
        if let Some(inst) = &mut inst {
            inst.step(u, dt);
        }
        if t - since >= settle_s {
            out.rows.push(reg.regressor().into());
            out.targets.push(reg.target());
            if let Some(inst) = &inst {
                out.instruments.push(inst.vector(&reg).into());
            }
            out.used.push(i);
        }
    }
    if out.rows.len() < 10 * COEFFICIENTS {
        return Err(format!(
            "only {} equations after the settling time: record longer, or lower --settle-s",
            out.rows.len()
        ));
    }
    Ok((reg, out))
}

fn as_mat(rows: &[[f64; COEFFICIENTS]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), COEFFICIENTS, |i, j| {
        rows.get(i)
            .and_then(|r| r.get(j))
            .copied()
            .unwrap_or(f64::NAN)
    })
}

fn column(values: &[f64]) -> Mat<f64> {
    Mat::from_fn(values.len(), 1, |i, _| {
        values.get(i).copied().unwrap_or(f64::NAN)
    })
}

fn check(theta: &Mat<f64>) -> Result<[f64; COEFFICIENTS], String> {
    let singular =
        || "the regression is singular: the input does not excite the corner".to_string();
    if theta.ncols() != 1 || theta.nrows() != COEFFICIENTS {
        return Err(singular());
    }
    let col = theta.col_as_slice(0);
    let v: [f64; COEFFICIENTS] = std::array::from_fn(|j| col.get(j).copied().unwrap_or(f64::NAN));
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(singular())
    }
}

/// Least squares on the tall regression by QR.
fn least_squares(r: &Regression) -> Result<[f64; COEFFICIENTS], String> {
    let a = as_mat(&r.rows);
    check(&a.qr().solve_lstsq(&column(&r.targets)))
}

/// The instrumental-variable estimate `(Z^T A) theta = Z^T b`.
fn instrumental(r: &Regression) -> Result<[f64; COEFFICIENTS], String> {
    let a = as_mat(&r.rows);
    let z = as_mat(&r.instruments);
    let b = column(&r.targets);
    let zta = z.transpose() * &a;
    let ztb = z.transpose() * &b;
    check(&zta.partial_piv_lu().solve(&ztb))
}

/// `R_T^2` of the model with `coefficients` simulated on the recorded input over the rows
/// used (restarted at gaps as the filters were).
fn fit(rec: &Recording, coefficients: &Coefficients, used: &[usize]) -> f64 {
    let Some(mut model) = AuxiliaryModel::new(coefficients) else {
        return f64::NAN;
    };
    let mut sim = Vec::with_capacity(rec.t.len());
    let mut previous = f64::NAN;
    for (&t, &u) in rec.t.iter().zip(&rec.u) {
        let dt = t - previous;
        previous = t;
        sim.push(if dt > 0.0 {
            model.step(u, dt)
        } else {
            model.settle(u);
            model.output()
        });
    }
    let pairs = || {
        used.iter()
            .filter_map(|&i| Some((*rec.y.get(i)?, *sim.get(i)?)))
    };
    let n = pairs().count() as f64;
    let mean = pairs().map(|(y, _)| y).sum::<f64>() / n;
    let var = pairs().map(|(y, _)| (y - mean).powi(2)).sum::<f64>();
    let err = pairs().map(|(y, m)| (y - m).powi(2)).sum::<f64>();
    1.0 - err / var
}

/// Runs `itpms identify`.
pub fn run(args: IdentifyArgs) -> Result<(), String> {
    if !(args.lambda.is_finite() && args.lambda > 0.0) {
        return Err(format!("--lambda {}: must be positive", args.lambda));
    }
    if !(args.settle_s.is_finite() && args.settle_s >= 0.0) {
        return Err(format!("--settle-s {}: must be >= 0", args.settle_s));
    }
    if !(args.unsprung_mass_kg.is_finite() && args.unsprung_mass_kg > 0.0) {
        return Err(format!(
            "--unsprung-mass-kg {}: must be positive",
            args.unsprung_mass_kg
        ));
    }
    let rec = read(&args.file, &args.input, &args.output)?;
    let (reg, ls) = regress(&rec, args.lambda, args.settle_s, None)?;
    let mut coefficients = reg.unscale(&least_squares(&ls)?.into());
    let mut used = ls.used;
    let mut equations = ls.rows.len();
    if args.method == IdentifyMethod::Iv {
        for _ in 0..args.iterations.max(1) {
            let (reg, r) = regress(&rec, args.lambda, args.settle_s, Some(&coefficients))?;
            coefficients = reg.unscale(&instrumental(&r)?.into());
            used = r.used;
            equations = r.rows.len();
        }
    }
    let ratios = coefficients.ratios();
    let physical = coefficients.implied_params(args.unsprung_mass_kg);
    let report = Identification {
        file: args.file.display().to_string(),
        input: args.input,
        output: args.output,
        method: args.method,
        samples: rec.t.len(),
        equations,
        duration_s: rec.t.last().copied().unwrap_or(0.0) - rec.t.first().copied().unwrap_or(0.0),
        coefficients: coefficients.0,
        ratios,
        physical,
        r_t_squared: fit(&rec, &coefficients, &used),
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "{}: {} from {}, {} samples over {:.1} s, {} equations, {}",
        report.file,
        report.output,
        report.input,
        report.samples,
        report.duration_s,
        report.equations,
        match report.method {
            IdentifyMethod::Ls => "least squares",
            IdentifyMethod::Iv => "instrumental variables",
        }
    );
    println!("G(s) = (b1 s^3 + b2 s^2) / (s^4 + a1 s^3 + a2 s^2 + a3 s + a4)");
    for (name, c) in COEFFICIENT_NAMES.iter().zip(report.coefficients) {
        println!("  {name} = {c:.6e}");
    }
    match (report.ratios, report.physical) {
        (Some(r), Some(p)) => {
            println!(
                "ratios: kt/mus {:.1} 1/s^2, ks/ms {:.2} 1/s^2, Bs/ms {:.3} 1/s, ms/mus {:.3}",
                r.kt_over_mus, r.ks_over_ms, r.bs_over_ms, r.ms_over_mus
            );
            println!(
                "corner for mus = {:.1} kg: ms {:.1} kg, ks {:.0} N/m, Bs {:.0} N s/m, kt {:.0} N/m",
                p.mus_kg, p.ms_kg, p.ks_n_per_m, p.bs_ns_per_m, p.kt_n_per_m
            );
        }
        _ => println!("the coefficients are not those of a physical corner"),
    }
    println!("fit R_T^2 = {:.4}", report.r_t_squared);
    Ok(())
}
