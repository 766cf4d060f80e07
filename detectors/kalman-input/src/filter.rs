//! The enhanced Kalman filter of one corner (thesis 5.5, eqs 5.59-5.65): the quarter car
//! with the road as a fifth state, first-order filtered white noise `xr' = -k xr + w`; the
//! steady-state continuous filter from the algebraic Riccati equation, advanced exactly
//! between samples.

use itpms_core::Error;
use itpms_core::estimation::expm;
use itpms_core::model::QuarterCarParams;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Settings of [`RoadKalman`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FilterParams {
    /// The corner the filter models: the car's, from the vehicle description
    /// ([`KalmanInputParams::build_for`](crate::KalmanInputParams::build_for) sets it per
    /// axle; not read from configuration).
    #[serde(skip)]
    pub corner: QuarterCarParams,
    /// Pole of the road state, rad/s.
    pub road_pole_radps: f64,
    /// Intensity `Rw` of the white noise `w_n` the road state follows, `xr' = k (w_n - xr)`
    /// (thesis eq 5.60e), m^2 s. The default, 0.01 at `k` = 10 rad/s, puts `k^2 Rw` = 1 on
    /// the road state: the filter the detector's figures were measured with.
    pub road_noise: f64,
    /// Intensity of the measurement noise, (m/s^2)^2 s.
    pub measurement_noise: f64,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            corner: QuarterCarParams::default(),
            road_pole_radps: 10.0,
            road_noise: 0.01,
            measurement_noise: 0.01,
        }
    }
}

/// One sample of the filter's output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilterOutput {
    /// Innovation: the measured chassis acceleration minus the predicted one, m/s^2.
    pub innovation_mps2: f64,
    /// The tyre deflection estimate `xus - xr`, m.
    pub tyre_deflection_m: f64,
    /// The road estimate, m.
    pub road_m: f64,
}

/// The steady-state filter of one corner, sampled.
///
/// ```
/// use itpms_kalman_input::{FilterParams, RoadKalman};
/// let f = RoadKalman::new(&FilterParams::default(), 500.0)?;
/// assert!(f.riccati_residual() < 1e-8);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadKalman {
    phi: SMatrix<f64, 5, 5>,
    gamma: SVector<f64, 5>,
    c: SMatrix<f64, 1, 5>,
    x: SVector<f64, 5>,
    residual: f64,
    sample_rate_hz: f64,
}

impl RoadKalman {
    /// The filter of `params` at `sample_rate_hz`.
    pub fn new(params: &FilterParams, sample_rate_hz: f64) -> Result<Self, Error> {
        Error::check_range("sample_rate_hz", sample_rate_hz, 10.0, 1e5)?;
        Error::check_positive("road_noise", params.road_noise)?;
        Error::check_positive("measurement_noise", params.measurement_noise)?;
        let model = params
            .corner
            .check()?
            .road_state_model(params.road_pole_radps)?;
        let kf = model.steady_kalman(params.road_noise, params.measurement_noise)?;
        // x' = (A - K C) x + K y, held y between samples.
        let a = SMatrix::<f64, 5, 5>::from_fn(|i, j| {
            model.a.get((i, j)).copied().unwrap_or(0.0)
                - kf.k.get(i).copied().unwrap_or(0.0) * model.c.get((0, j)).copied().unwrap_or(0.0)
        });
        let k = SVector::<f64, 5>::from_fn(|i, _| kf.k.get(i).copied().unwrap_or(0.0));
        let c = SMatrix::<f64, 1, 5>::from_fn(|_, j| model.c.get((0, j)).copied().unwrap_or(0.0));
        let dt = 1.0 / sample_rate_hz;
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<5, 5>(0, 0).copy_from(&(a * dt));
        m.fixed_view_mut::<5, 1>(0, 5).copy_from(&(k * dt));
        let e = expm(&m);
        let phi = e.fixed_view::<5, 5>(0, 0).into_owned();
        let gamma = e.fixed_view::<5, 1>(0, 5).into_owned();
        if !(phi.iter().chain(gamma.iter()).all(|v| v.is_finite())) {
            return Err(Error::InvalidParameter {
                name: "sample_rate_hz",
                value: sample_rate_hz,
                reason: "the sampled filter is not finite",
            });
        }
        Ok(RoadKalman {
            phi,
            gamma,
            c,
            x: SVector::zeros(),
            residual: kf.residual,
            sample_rate_hz,
        })
    }

    /// The relative residual of the Riccati equation the gain came from.
    pub fn riccati_residual(&self) -> f64 {
        self.residual
    }

    /// The sampling rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Starts from rest (after a gap).
    pub fn restart(&mut self) {
        self.x = SVector::zeros();
    }

    /// Takes one chassis acceleration sample (m/s^2); a non-finite one restarts the filter
    /// and gives NaN.
    pub fn step(&mut self, y: f64) -> FilterOutput {
        if !y.is_finite() {
            self.restart();
            return FilterOutput {
                innovation_mps2: f64::NAN,
                tyre_deflection_m: f64::NAN,
                road_m: f64::NAN,
            };
        }
        let predicted = (self.c * self.x).x;
        let out = FilterOutput {
            innovation_mps2: y - predicted,
            tyre_deflection_m: self.x.z - self.x.get(4).copied().unwrap_or(0.0),
            road_m: self.x.get(4).copied().unwrap_or(0.0),
        };
        self.x = self.phi * self.x + self.gamma * y;
        out
    }
}
