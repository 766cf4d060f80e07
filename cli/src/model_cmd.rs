//! `itpms model ...`: print vehicle models.

use std::f64::consts::PI;

use clap::{Args, Subcommand};
use itpms_core::model::{Discretisation, QuarterCar, QuarterCarParams};
use serde::Serialize;

/// Model subcommands.
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// The quarter-car transfer functions from road displacement and their poles.
    ///
    /// Prints `den` (monic, s^4..s^0), `num_chassis_accel` (chassis acceleration over road
    /// displacement, s^3..s^0), `num_suspension_deflection` (suspension deflection xs - xus
    /// over road displacement, s^3..s^0, four coefficients) and `poles` (`[re, im]`, rad/s).
    /// Defaults: thesis Table 4.1.
    QuarterCar(QuarterCarArgs),
    /// The discrete transfer function of chassis acceleration over road displacement.
    ///
    /// Prints `num` and `den` (monic), coefficients of z^4..z^0, for `--method zoh` (zero-order
    /// hold), `tustin` (bilinear) or `matched` (matched pole-zero) at sampling period `--ts`.
    Discretise(DiscretiseArgs),
    /// The steady-state Kalman filter of the quarter car with the road as a fifth state.
    ///
    /// The road is first-order filtered white noise as thesis eq 5.60e writes it,
    /// `xr' = k (w - xr)` (`--k`, rad/s), `w` of intensity `--rw` (the thesis's Rw); the
    /// chassis acceleration is measured with noise of intensity `--rv`. Prints the error
    /// covariance `P` (5x5, states xs, xs', xus, xus', xr), the gain `K` (5), the
    /// `closed_loop_poles` of `A - K C` (`[re, im]`, rad/s), the Riccati `residual`
    /// (relative) and the `observability_condition` of the pair.
    Kalman(KalmanArgs),
}

/// Arguments of `itpms model kalman`.
#[derive(Debug, Args)]
pub struct KalmanArgs {
    /// Road pole, rad/s.
    #[arg(
        long,
        value_name = "RAD_PER_S",
        default_value_t = 10.0,
        allow_negative_numbers = true
    )]
    pub k: f64,
    /// Intensity of the white noise `w` the road follows (thesis Rw).
    #[arg(
        long,
        value_name = "X",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub rw: f64,
    /// Measurement-noise intensity.
    #[arg(
        long,
        value_name = "Y",
        default_value_t = 0.01,
        allow_negative_numbers = true
    )]
    pub rv: f64,
    #[command(flatten)]
    pub params: QuarterCarFlags,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Discretisation method on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    /// Zero-order hold.
    Zoh,
    /// Tustin's bilinear transform.
    Tustin,
    /// Matched pole-zero.
    Matched,
}

/// Arguments of `itpms model discretise`.
#[derive(Debug, Args)]
pub struct DiscretiseArgs {
    /// Discretisation method.
    #[arg(long, value_enum)]
    pub method: MethodArg,
    /// Sampling period, s.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub ts: f64,
    #[command(flatten)]
    pub params: QuarterCarFlags,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Quarter-car parameters on the command line.
#[derive(Debug, Args)]
pub struct QuarterCarArgs {
    #[command(flatten)]
    pub params: QuarterCarFlags,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// The five quarter-car parameters as flags (SI units).
#[derive(Debug, Args, Clone, Copy)]
pub struct QuarterCarFlags {
    /// Sprung mass, kg.
    #[arg(long, value_name = "KG", default_value_t = QuarterCarParams::default().ms_kg, allow_negative_numbers = true)]
    pub ms: f64,
    /// Unsprung mass, kg.
    #[arg(long, value_name = "KG", default_value_t = QuarterCarParams::default().mus_kg, allow_negative_numbers = true)]
    pub mus: f64,
    /// Suspension spring stiffness, N/m.
    #[arg(long, value_name = "N_PER_M", default_value_t = QuarterCarParams::default().ks_n_per_m, allow_negative_numbers = true)]
    pub ks: f64,
    /// Damper coefficient, N s/m.
    #[arg(long, value_name = "NS_PER_M", default_value_t = QuarterCarParams::default().bs_ns_per_m, allow_negative_numbers = true)]
    pub bs: f64,
    /// Tyre vertical stiffness, N/m.
    #[arg(long, value_name = "N_PER_M", default_value_t = QuarterCarParams::default().kt_n_per_m, allow_negative_numbers = true)]
    pub kt: f64,
}

impl QuarterCarFlags {
    /// Checks the flags, naming the flag in the error.
    pub fn check(self) -> Result<QuarterCar, String> {
        let params = QuarterCarParams {
            ms_kg: self.ms,
            mus_kg: self.mus,
            ks_n_per_m: self.ks,
            bs_ns_per_m: self.bs,
            kt_n_per_m: self.kt,
        };
        params.check().map_err(|e| {
            let flag = match e.parameter() {
                Some("ms_kg") => "--ms",
                Some("mus_kg") => "--mus",
                Some("ks_n_per_m") => "--ks",
                Some("bs_ns_per_m") => "--bs",
                Some("kt_n_per_m") => "--kt",
                Some(_) => "quarter-car parameters",
                None => return e.to_string(),
            };
            format!("{flag}: {e}")
        })
    }
}

/// The JSON document of `itpms model quarter-car --json`.
#[derive(Debug, Serialize)]
struct QuarterCarReport {
    parameters: QuarterCarParams,
    den: [f64; 5],
    num_chassis_accel: [f64; 4],
    num_suspension_deflection: [f64; 4],
    poles: Vec<[f64; 2]>,
}

/// Runs a model subcommand.
pub fn run(cmd: ModelCommand) -> Result<(), String> {
    match cmd {
        ModelCommand::QuarterCar(args) => quarter_car(args),
        ModelCommand::Discretise(args) => discretise(args),
        ModelCommand::Kalman(args) => kalman(args),
    }
}

/// The JSON document of `itpms model kalman --json`.
#[derive(Debug, Serialize)]
struct KalmanReport {
    parameters: QuarterCarParams,
    k: f64,
    rw: f64,
    rv: f64,
    /// The error covariance (states xs, xs', xus, xus', xr).
    #[serde(rename = "P")]
    p: Vec<[f64; 5]>,
    /// The gain.
    #[serde(rename = "K")]
    gain: Vec<f64>,
    closed_loop_poles: Vec<[f64; 2]>,
    residual: f64,
    observability_condition: f64,
}

fn kalman(args: KalmanArgs) -> Result<(), String> {
    let car = args.params.check()?;
    let flag = |e: itpms_core::Error| match e.parameter() {
        Some("road_pole_k") => format!("--k: {e}"),
        Some("kalman_rw") => format!("--rw: {e}"),
        Some("kalman_rv") => format!("--rv: {e}"),
        _ => e.to_string(),
    };
    let model = car.road_state_model(args.k).map_err(flag)?;
    let kf = model.steady_kalman(args.rw, args.rv).map_err(flag)?;
    let mut poles: Vec<[f64; 2]> = kf.closed_loop_poles.iter().map(|z| [z.re, z.im]).collect();
    poles.sort_by(|a, b| {
        b[0].hypot(b[1])
            .total_cmp(&a[0].hypot(a[1]))
            .then(b[1].total_cmp(&a[1]))
    });
    let report = KalmanReport {
        parameters: *car.params(),
        k: args.k,
        rw: args.rw,
        rv: args.rv,
        p: (0..5)
            .map(|i| std::array::from_fn(|j| kf.p.get((i, j)).copied().unwrap_or(f64::NAN)))
            .collect(),
        gain: kf.k.iter().copied().collect(),
        closed_loop_poles: poles,
        residual: kf.residual,
        observability_condition: model.observability_condition(),
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "Road-input Kalman filter: road pole k {} rad/s, Rw {}, Rv {} (states xs, xs', xus, xus', xr)",
        args.k, args.rw, args.rv
    );
    println!("  P:");
    for r in &report.p {
        println!("    {}", row(r));
    }
    println!("  K: {}", row(&report.gain));
    let poles: Vec<String> = report
        .closed_loop_poles
        .iter()
        .map(|[re, im]| format!("{re:.4} {im:+.4}j"))
        .collect();
    println!("  poles of A - K C: {}", poles.join(", "));
    println!(
        "  Riccati residual {:.1e} (relative); observability condition {:.3e}",
        report.residual, report.observability_condition
    );
    Ok(())
}

/// The JSON document of `itpms model discretise --json`.
#[derive(Debug, Serialize)]
struct DiscreteReport {
    parameters: QuarterCarParams,
    method: Discretisation,
    ts_s: f64,
    num: [f64; 5],
    den: [f64; 5],
}

fn discretise(args: DiscretiseArgs) -> Result<(), String> {
    let car = args.params.check()?;
    let method = match args.method {
        MethodArg::Zoh => Discretisation::Zoh,
        MethodArg::Tustin => Discretisation::Tustin,
        MethodArg::Matched => Discretisation::Matched,
    };
    let tf = car
        .discretise(method, args.ts)
        .map_err(|e| match e.parameter() {
            Some("ts_s") => format!("--ts: {e}"),
            _ => e.to_string(),
        })?;
    let report = DiscreteReport {
        parameters: *car.params(),
        method,
        ts_s: args.ts,
        num: tf.num,
        den: tf.den,
    };
    if args.json {
        let text = serde_json::to_string(&report).map_err(|e| e.to_string())?;
        println!("{text}");
        return Ok(());
    }
    println!(
        "Chassis acceleration over road displacement, {:?} at Ts = {} s: G(z) = num(z) / den(z)",
        method, args.ts
    );
    println!("  num (z^4..z^0): {}", row(&report.num));
    println!("  den (z^4..z^0): {}", row(&report.den));
    Ok(())
}

fn quarter_car(args: QuarterCarArgs) -> Result<(), String> {
    let car = args.params.check()?;
    let tf = car.transfer_function();
    let poles = car.poles().map_err(|e| e.to_string())?;
    let report = QuarterCarReport {
        parameters: *car.params(),
        den: tf.den,
        num_chassis_accel: tf.num_chassis_accel,
        num_suspension_deflection: tf.num_suspension_deflection,
        poles: poles.iter().map(|p| [p.re, p.im]).collect(),
    };
    if args.json {
        let text = serde_json::to_string(&report).map_err(|e| e.to_string())?;
        println!("{text}");
        return Ok(());
    }
    let p = car.params();
    println!(
        "Quarter car: ms {} kg, mus {} kg, ks {} N/m, Bs {} N s/m, kt {} N/m",
        p.ms_kg, p.mus_kg, p.ks_n_per_m, p.bs_ns_per_m, p.kt_n_per_m
    );
    println!();
    println!("  G(s) = num(s) / den(s), input: road displacement");
    println!(
        "  den (s^4..s^0):                        {}",
        row(&report.den)
    );
    println!(
        "  chassis acceleration num (s^3..s^0):   {}",
        row(&report.num_chassis_accel)
    );
    println!(
        "  suspension deflection num (s^3..s^0):  {}",
        row(&report.num_suspension_deflection)
    );
    println!();
    println!("  poles (rad/s)                   natural frequency   damping ratio");
    for z in poles {
        let wn = z.re.hypot(z.im);
        println!(
            "  {:>12.6} {:>+12.6}j      {:>9.4} Hz         {:.4}",
            z.re,
            z.im,
            wn / (2.0 * PI),
            -z.re / wn
        );
    }
    Ok(())
}

fn row(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:>14.8}"))
        .collect::<Vec<_>>()
        .join(" ")
}
