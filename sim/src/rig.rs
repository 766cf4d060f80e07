//! A single-corner test rig (one post of a four-poster): a quarter car driven by a known
//! road input, with a measured chassis acceleration, as in the thesis's estimation studies
//! (5.2-5.4) and its rig data (6.3).
//!
//! The post either follows an ISO 8608 road as the car would meet it at `speed_mps` (a
//! temporal Ornstein-Uhlenbeck process with the class's `Gd(n0) (n/n0)^-2` law above a
//! cut-on of 0.01 cycles/m: `dz = -beta z dt + sigma dW`, `beta = 2 pi v n_c`,
//! `sigma = pi n0 sqrt(2 Gd(n0) v)`), or plays band-limited white noise (the thesis's
//! estimation trials, 5.2-5.4, drive the corner with white noise): white noise through a
//! critically damped second-order low-pass `g / (s + w_c)^2`. The input filter and the corner
//! form one linear system driven by white noise held over each fine step, advanced exactly
//! (matrix exponential), so the data carry no integration error: what an estimator gets
//! wrong is its own. The input is smooth between fine steps, as a real post's is.
//!
//! The corner's parameters move linearly from `start` to `end` over the ramp (a slow
//! puncture, a weakening damper). The chassis acceleration carries additive noise drawn at
//! `sample_rate_hz` and held between draws (the thesis's `y(t_k) = x(t_k) + xi(t_k)`): white,
//! or coloured by the thesis's ARMA filter (eq 5.7) `(1 + 0.5 z^-1) / (1 - 1.4 z^-1 + 0.7 z^-2)`.
//! A discrete-time estimator reads the signal at the measurement instants; the thesis's
//! hybrid continuous-time estimator filters the signal between them too.

use std::f64::consts::PI;

use itpms_core::RoadClass;
use itpms_core::model::QuarterCarParams;
use nalgebra::{RowVector4, SMatrix, Vector2, Vector6};

use crate::SimError;
use crate::rng::Stream;

/// Cut-on spatial frequency of the rig's road, cycles/m.
const N_CUT_ON: f64 = 0.01;

/// Colour of the measurement noise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseColour {
    /// White at the sampling rate.
    White,
    /// The thesis's ARMA noise (eq 5.7), driven by white noise of the given variance.
    Arma,
}

/// What the post plays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RigInput {
    /// An ISO 8608 road of this class driven at this speed.
    Road {
        /// Road class.
        class: RoadClass,
        /// Speed, m/s.
        speed_mps: f64,
    },
    /// Band-limited white noise: white noise through `g / (s + w_c)^2`, `w_c` = 2 pi
    /// `bandwidth_hz`, scaled to a standard deviation of `sd_m`.
    WhiteNoise {
        /// Standard deviation, m.
        sd_m: f64,
        /// Corner frequency of the band limit, Hz.
        bandwidth_hz: f64,
    },
}

/// A rig run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigConfig {
    /// Corner parameters before the ramp.
    pub start: QuarterCarParams,
    /// Corner parameters after the ramp.
    pub end: QuarterCarParams,
    /// Ramp start, s.
    pub ramp_start_s: f64,
    /// Ramp end, s.
    pub ramp_end_s: f64,
    /// Number of measurements.
    pub samples: usize,
    /// Measurement rate, Hz.
    pub sample_rate_hz: f64,
    /// Fine steps of the input and the corner per measurement.
    pub steps_per_sample: usize,
    /// What the post plays.
    pub input: RigInput,
    /// Variance of the white noise driving the measurement noise, (m/s^2)^2.
    pub noise_variance: f64,
    /// Colour of the measurement noise.
    pub noise_colour: NoiseColour,
    /// Seed of the road and the noise.
    pub seed: u64,
}

impl RigConfig {
    /// The thesis's trial (5.3): `samples` at `sample_rate_hz`, the tyre stiffness ramping to
    /// half from a quarter to 60 % of the run, ARMA noise driven by white noise of variance
    /// 2.5e-3, a unit-variance white-noise input band-limited at 25 Hz (the thesis's MATLAB
    /// trials; the model is linear, so what matters is the ratio of input to noise), about
    /// 2 kHz fine steps.
    /// [`RigConfig::with_road`] puts a real road on the post instead.
    pub fn thesis_tyre_trial(sample_rate_hz: f64, samples: usize, seed: u64) -> Self {
        let start = QuarterCarParams::default();
        let end = QuarterCarParams {
            kt_n_per_m: start.kt_n_per_m * 0.5,
            ..start
        };
        let duration = samples as f64 / sample_rate_hz;
        RigConfig {
            start,
            end,
            ramp_start_s: 0.25 * duration,
            ramp_end_s: 0.6 * duration,
            samples,
            sample_rate_hz,
            steps_per_sample: (2000.0 / sample_rate_hz).ceil().max(1.0) as usize,
            input: RigInput::WhiteNoise {
                sd_m: 1.0,
                bandwidth_hz: 25.0,
            },
            noise_variance: 2.5e-3,
            noise_colour: NoiseColour::Arma,
            seed,
        }
    }

    /// The same run with an ISO 8608 road of `class` at `speed_mps` on the post.
    pub fn with_road(self, class: RoadClass, speed_mps: f64) -> Self {
        RigConfig {
            input: RigInput::Road { class, speed_mps },
            ..self
        }
    }

    /// The run's duration, s.
    pub fn duration_s(&self) -> f64 {
        self.samples as f64 / self.sample_rate_hz
    }

    /// The fine step, s.
    pub fn fine_step_s(&self) -> f64 {
        1.0 / (self.sample_rate_hz * self.steps_per_sample as f64)
    }

    /// The corner's parameters at time `t_s`.
    pub fn params_at(&self, t_s: f64) -> QuarterCarParams {
        let span = self.ramp_end_s - self.ramp_start_s;
        let f = if t_s <= self.ramp_start_s {
            0.0
        } else if span <= 0.0 || t_s >= self.ramp_end_s {
            1.0
        } else {
            (t_s - self.ramp_start_s) / span
        };
        let mix = |a: f64, b: f64| a + (b - a) * f;
        QuarterCarParams {
            ms_kg: mix(self.start.ms_kg, self.end.ms_kg),
            mus_kg: mix(self.start.mus_kg, self.end.mus_kg),
            ks_n_per_m: mix(self.start.ks_n_per_m, self.end.ks_n_per_m),
            bs_ns_per_m: mix(self.start.bs_ns_per_m, self.end.bs_ns_per_m),
            kt_n_per_m: mix(self.start.kt_n_per_m, self.end.kt_n_per_m),
        }
    }
}

/// One fine step of a rig run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigPoint {
    /// Time, s.
    pub time_s: f64,
    /// Road (post) displacement, m.
    pub road_m: f64,
    /// Measured chassis acceleration (the true one plus the held noise), m/s^2.
    pub accel_mps2: f64,
    /// Noise-free chassis acceleration, m/s^2.
    pub true_accel_mps2: f64,
    /// Whether a new measurement was taken at this point.
    pub measurement: bool,
}

/// A running rig; iterate it for its fine points.
#[derive(Clone, Debug)]
pub struct Rig {
    cfg: RigConfig,
    rng: Stream,
    /// Input filter: `f' = af f + bf w`, the post's displacement is `f[0]`.
    af: SMatrix<f64, 2, 2>,
    bf: Vector2<f64>,
    /// State `[xs, xs', xus, xus', f0, f1]` and its transition over a fine step with the
    /// white noise held.
    x: Vector6<f64>,
    phi: SMatrix<f64, 6, 6>,
    gamma: Vector6<f64>,
    c: RowVector4<f64>,
    /// Noise filter memory: e(k-1), xi(k-1), xi(k-2).
    noise: [f64; 3],
    held: f64,
    step: usize,
}

impl Rig {
    /// A rig for `cfg`.
    pub fn new(cfg: RigConfig) -> Result<Self, SimError> {
        let bad = |what: &str| Err(SimError::Spec(format!("rig: {what}")));
        if !(cfg.sample_rate_hz.is_finite() && cfg.sample_rate_hz > 0.0) {
            return bad("sample_rate_hz must be positive");
        }
        if cfg.steps_per_sample == 0 || cfg.samples == 0 {
            return bad("samples and steps_per_sample must be at least 1");
        }
        if !(cfg.noise_variance.is_finite() && cfg.noise_variance >= 0.0) {
            return bad("noise_variance must be >= 0");
        }
        let mut rng = Stream::new(cfg.seed, 0x0052_4947);
        let (af, bf, f0) = match cfg.input {
            RigInput::Road { class, speed_mps } => {
                if !(speed_mps.is_finite() && speed_mps > 0.0) {
                    return bad("speed_mps must be positive");
                }
                let beta = 2.0 * PI * speed_mps * N_CUT_ON;
                let gd0 = class.displacement_psd_n0_m3();
                let sigma = PI
                    * RoadClass::REFERENCE_SPATIAL_FREQUENCY_PER_M
                    * (2.0 * gd0 * speed_mps).sqrt();
                // Stationary start: variance sigma^2 / (2 beta). The second state is unused.
                let start = rng.normal() * sigma / (2.0 * beta).sqrt();
                (
                    SMatrix::<f64, 2, 2>::new(-beta, 0.0, 0.0, -1.0),
                    Vector2::new(sigma, 0.0),
                    Vector2::new(start, 0.0),
                )
            }
            RigInput::WhiteNoise { sd_m, bandwidth_hz } => {
                if !(sd_m.is_finite() && sd_m >= 0.0) {
                    return bad("sd_m must be >= 0");
                }
                if !(bandwidth_hz.is_finite() && bandwidth_hz > 0.0) {
                    return bad("bandwidth_hz must be positive");
                }
                let wc = 2.0 * PI * bandwidth_hz;
                // Output variance of g / (s + wc)^2 on unit white noise: g^2 / (4 wc^3).
                let g = sd_m * (4.0 * wc * wc * wc).sqrt();
                (
                    SMatrix::<f64, 2, 2>::new(0.0, 1.0, -wc * wc, -2.0 * wc),
                    Vector2::new(0.0, g),
                    Vector2::zeros(),
                )
            }
        };
        let z = f0.x;
        let mut rig = Rig {
            cfg,
            rng,
            af,
            bf,
            // Start on the road at rest relative to it (static equilibrium on the height).
            x: Vector6::new(z, 0.0, z, 0.0, f0.x, f0.y),
            phi: SMatrix::identity(),
            gamma: Vector6::zeros(),
            c: RowVector4::zeros(),
            noise: [0.0; 3],
            held: 0.0,
            step: 0,
        };
        rig.discretise(0.0)?;
        Ok(rig)
    }

    /// The configuration.
    pub fn config(&self) -> &RigConfig {
        &self.cfg
    }

    /// Exact discretisation of corner and input filter at time `t_s` for white noise held
    /// over a fine step: `exp([[M, g], [0, 0]] h)`.
    fn discretise(&mut self, t_s: f64) -> Result<(), SimError> {
        let car = self
            .cfg
            .params_at(t_s)
            .check()
            .map_err(|e| SimError::Model(e.to_string()))?;
        let ss = car.state_space();
        let h = self.cfg.fine_step_s();
        let mut m = SMatrix::<f64, 7, 7>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&ss.a);
        // The corner's road input is the filter's first state.
        m.fixed_view_mut::<4, 1>(0, 4).copy_from(&ss.b);
        m.fixed_view_mut::<2, 2>(4, 4).copy_from(&self.af);
        m.fixed_view_mut::<2, 1>(4, 6).copy_from(&self.bf);
        let e = (m * h).exp();
        self.phi = e.fixed_view::<6, 6>(0, 0).into_owned();
        self.gamma = e.fixed_view::<6, 1>(0, 6).into_owned();
        self.c = ss.c_chassis_accel;
        Ok(())
    }

    fn measurement_noise(&mut self) -> f64 {
        let e = self.cfg.noise_variance.sqrt() * self.rng.normal();
        match self.cfg.noise_colour {
            NoiseColour::White => e,
            NoiseColour::Arma => {
                let [e1, x1, x2] = self.noise;
                let xi = 1.4 * x1 - 0.7 * x2 + e + 0.5 * e1;
                self.noise = [e, xi, x1];
                xi
            }
        }
    }
}

impl Iterator for Rig {
    type Item = RigPoint;

    fn next(&mut self) -> Option<RigPoint> {
        let per = self.cfg.steps_per_sample;
        let total = self.cfg.samples * per;
        if self.step > total {
            return None;
        }
        let h = self.cfg.fine_step_s();
        if self.step > 0 {
            let t0 = (self.step - 1) as f64 * h;
            if self.step.is_multiple_of(per)
                && t0 > self.cfg.ramp_start_s - h
                && t0 < self.cfg.ramp_end_s + h
            {
                // Parameters move between measurements (fixed within each).
                self.discretise(t0).ok()?;
            }
            // Unit-intensity white noise held over the step: variance 1 / h.
            let w = self.rng.normal() / h.sqrt();
            self.x = self.phi * self.x + self.gamma * w;
        }
        let t = self.step as f64 * h;
        let truth = (self.c * self.x.fixed_rows::<4>(0)).x;
        let measurement = self.step.is_multiple_of(per);
        if measurement {
            self.held = self.measurement_noise();
        }
        self.step += 1;
        Some(RigPoint {
            time_s: t,
            // State 4 (coordinate `a` of a 6-vector) is the post displacement.
            road_m: self.x.a,
            accel_mps2: truth + self.held,
            true_accel_mps2: truth,
            measurement,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chassis acceleration has the variance of the closed form: the integral of
    /// `|G(jw) H(jw)|^2` over frequency for the band-limited white-noise input.
    #[test]
    fn accel_variance_matches_the_transfer_functions() {
        let mut cfg = RigConfig::thesis_tyre_trial(100.0, 60_000, 3);
        cfg.noise_variance = 0.0;
        cfg.ramp_start_s = 1e9; // constant parameters
        let (sd, fc) = (0.01, 25.0);
        cfg.input = RigInput::WhiteNoise {
            sd_m: sd,
            bandwidth_hz: fc,
        };
        let points: Vec<RigPoint> = Rig::new(cfg).unwrap().skip(20_000).collect();
        let n = points.len() as f64;
        let var_u = points.iter().map(|p| p.road_m.powi(2)).sum::<f64>() / n;
        let var_y = points.iter().map(|p| p.accel_mps2.powi(2)).sum::<f64>() / n;
        let tf = cfg.start.check().unwrap().transfer_function();
        let wc = 2.0 * PI * fc;
        let g2 = sd * sd * 4.0 * wc.powi(3);
        let mut want = 0.0;
        let dw = 0.01;
        for k in 0..2_000_000 {
            let w = (k as f64 + 0.5) * dw;
            let s = nalgebra::Complex::new(0.0, w);
            let num = s.powi(3) * tf.num_chassis_accel[0] + s.powi(2) * tf.num_chassis_accel[1];
            let den = s.powi(4)
                + s.powi(3) * tf.den[1]
                + s.powi(2) * tf.den[2]
                + s * tf.den[3]
                + tf.den[4];
            let h2 = g2 / (w * w + wc * wc).powi(2);
            want += (num / den).norm_sqr() * h2 * dw / PI;
        }
        assert!((var_u / (sd * sd) - 1.0).abs() < 0.05, "{var_u}");
        assert!((var_y / want - 1.0).abs() < 0.05, "{var_y} vs {want}");
    }

    #[test]
    fn road_has_the_class_variance() {
        // Stationary variance of the OU road: sigma^2 / (2 beta) = pi n0^2 Gd0 / (2 n_c).
        let cfg = RigConfig {
            samples: 40_000,
            steps_per_sample: 1,
            ..RigConfig::thesis_tyre_trial(20.0, 40_000, 5).with_road(RoadClass::C, 20.0)
        };
        let rig = Rig::new(cfg).unwrap();
        let heights: Vec<f64> = rig.map(|p| p.road_m).collect();
        let mean = heights.iter().sum::<f64>() / heights.len() as f64;
        let var = heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / heights.len() as f64;
        let want = PI * 0.01 * 256e-6 / (2.0 * 0.01);
        assert!((var / want - 1.0).abs() < 0.1, "{var} vs {want}");
    }
}
