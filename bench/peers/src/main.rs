//! The Rust side of the peer comparison (`bench/peers/run.sh`): `itpms-peers gen DIR` writes
//! the shared data, `itpms-peers run DIR` times the RLS, parameter Kalman filter and Welch
//! PSD kernels of itpms on it and prints their times and results as JSON.
//!
//! Data: the DOMAIN.md RLS reference system `y(k) = 1.5 y(k-1) - 0.7 y(k-2) + u(k-1) +
//! 0.5 u(k-2) + e(k)` (200 000 samples, `arx.csv`: the regressors and the output), and a
//! 1 kHz signal of 2^20 samples for the PSD (`signal.csv`).

use std::fs;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

use itpms_core::estimation::{ParameterKalman, Rls};
use nalgebra::SVector;

const ARX_SAMPLES: usize = 200_000;
const SIGNAL_SAMPLES: usize = 1 << 20;
const SEGMENT: usize = 1024;
const FS_HZ: f64 = 1000.0;

/// A deterministic normal generator (xorshift64* and Box-Muller).
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn next(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

fn generate(dir: &Path) -> std::io::Result<()> {
    fs::create_dir_all(dir)?;
    let mut rng = Normal(0x9e37_79b9_7f4a_7c15);
    let mut arx = std::io::BufWriter::new(fs::File::create(dir.join("arx.csv"))?);
    let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
    for _ in 0..ARX_SAMPLES {
        let u = rng.next();
        let y = 1.5 * y1 - 0.7 * y2 + u1 + 0.5 * u2 + 0.1 * rng.next();
        writeln!(arx, "{y1:e},{y2:e},{u1:e},{u2:e},{y:e}")?;
        (y2, y1, u2, u1) = (y1, y, u1, u);
    }
    arx.flush()?;
    let mut sig = std::io::BufWriter::new(fs::File::create(dir.join("signal.csv"))?);
    for k in 0..SIGNAL_SAMPLES {
        let t = k as f64 / FS_HZ;
        let x = (2.0 * std::f64::consts::PI * 45.3 * t).sin() + 0.5 * rng.next();
        writeln!(sig, "{x:e}")?;
    }
    sig.flush()
}

fn read_rows(path: &Path) -> Result<Vec<Vec<f64>>, String> {
    let text = fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            l.split(',')
                .map(|c| {
                    c.parse::<f64>()
                        .map_err(|_| format!("{}:{}: `{c}` is not a number", path.display(), i + 1))
                })
                .collect()
        })
        .collect()
}

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = f();
    for _ in 0..runs {
        let start = Instant::now();
        out = f();
        best = best.min(start.elapsed().as_secs_f64());
    }
    (best, out)
}

fn run(dir: &Path) -> Result<serde_json::Value, String> {
    let rows = read_rows(&dir.join("arx.csv"))?;
    let data: Vec<(SVector<f64, 4>, f64)> = rows
        .iter()
        .filter_map(|r| match r.as_slice() {
            [a, b, c, d, y] => Some((SVector::from([*a, *b, *c, *d]), *y)),
            _ => None,
        })
        .collect();
    let signal: Vec<f64> = read_rows(&dir.join("signal.csv"))?
        .into_iter()
        .filter_map(|r| r.first().copied())
        .collect();
    let (rls_s, rls) = best_of(5, || {
        let mut rls = Rls::<4>::new(SVector::zeros(), 1000.0, 0.99).map_err(|e| e.to_string())?;
        for (phi, y) in &data {
            rls.update(phi, *y);
        }
        Ok::<_, String>(*rls.theta())
    });
    let rls = rls?;
    let (kf_s, kf) = best_of(5, || {
        let mut kf = ParameterKalman::<4>::new(SVector::zeros(), 1000.0, 1e-6, 0.01)
            .map_err(|e| e.to_string())?;
        for (phi, y) in &data {
            kf.update(phi, *y);
        }
        Ok::<_, String>(*kf.theta())
    });
    let kf = kf?;
    let (welch_s, (_, psd)) = best_of(5, || itpms_sim::spectrum::welch(&signal, FS_HZ, SEGMENT));
    Ok(serde_json::json!({
        "rls": {"seconds": rls_s, "theta": rls.as_slice()},
        "kalman": {"seconds": kf_s, "theta": kf.as_slice()},
        "welch": {"seconds": welch_s, "psd_sum": psd.iter().sum::<f64>(), "bins": psd.len()},
    }))
}

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let result = match args.as_slice() {
        [_, cmd, dir] if cmd == "gen" => generate(Path::new(dir))
            .map_err(|e| e.to_string())
            .map(|()| None),
        [_, cmd, dir] if cmd == "run" => run(Path::new(dir)).map(Some),
        _ => Err("usage: itpms-peers gen|run DIR".into()),
    };
    match result {
        Ok(Some(v)) => {
            println!("{v}");
            std::process::ExitCode::SUCCESS
        }
        Ok(None) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            std::process::ExitCode::FAILURE
        }
    }
}
