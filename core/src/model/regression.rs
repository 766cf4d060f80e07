//! The quarter car as a linear regression, for estimating its transfer function from road
//! input and chassis acceleration (thesis 5.2-5.4).
//!
//! [`Coefficients`] are the six coefficients `theta = [a1, a2, a3, a4, b1, b2]` of
//! `G(s) = (b1 s^3 + b2 s^2) / (s^4 + a1 s^3 + a2 s^2 + a3 s + a4)` and what they imply about
//! the corner: a tyre fault lowers `kt/mus`, a spring fault `ks/ms`, a damper fault `Bs/ms`,
//! and added load raises `ms/mus` while lowering `ks/ms` and `Bs/ms` together.
//!
//! [`ContinuousRegressor`] is Young's state-variable-filter method: both signals pass the same
//! filter `lambda^4 / (s + lambda)^4`, whose states are their filtered derivatives, and the
//! differential equation holds between the filtered signals:
//! `y_f'''' = -a1 y_f''' - a2 y_f'' - a3 y_f' - a4 y_f + b1 u_f''' + b2 u_f''`.
//! The regression is scaled by `lambda^-4` so that its regressors are all accelerations of
//! similar size (`theta_scaled = theta / [l, l^2, l^3, l^4, l^3, l^4]`), which keeps the
//! estimator's covariance well conditioned.
//!
//! Noise on the measured acceleration enters the regressors as well as the target, which
//! biases least squares. [`Instruments`] gives the instrumental variables of Young's refined
//! method: the same filtered derivatives of an auxiliary model's noise-free output (the
//! current estimate driven by the measured road input), correlated with the regressors and
//! not with the noise.

use nalgebra::{Matrix4, RowVector4, SMatrix, SVector, Vector4};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::estimation::{StateVariableFilter, expm};
use crate::model::{QuarterCarParams, TransferFunction};

/// Number of coefficients of the chassis-acceleration transfer function.
pub const COEFFICIENTS: usize = 6;

/// Names of the coefficients, in order.
pub const COEFFICIENT_NAMES: [&str; COEFFICIENTS] = ["a1", "a2", "a3", "a4", "b1", "b2"];

/// The coefficients `[a1, a2, a3, a4, b1, b2]` of the chassis-acceleration transfer function.
///
/// ```
/// use itpms_core::model::{Coefficients, QuarterCarParams};
/// let nominal = Coefficients::of(&QuarterCarParams::default())?;
/// assert!((nominal.0[1] - 4820.6349).abs() < 1e-3); // DOMAIN.md 4
/// let ratios = nominal.ratios().unwrap();
/// assert!((ratios.kt_over_mus - 200e3 / 45.0).abs() < 1e-6);
/// assert!((ratios.ms_over_mus - 350.0 / 45.0).abs() < 1e-9);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Coefficients(pub [f64; COEFFICIENTS]);

/// The physical ratios a set of coefficients implies (masses are identifiable only up to
/// scale from one input and one output).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Ratios {
    /// Tyre stiffness over unsprung mass, 1/s^2.
    pub kt_over_mus: f64,
    /// Spring stiffness over sprung mass, 1/s^2.
    pub ks_over_ms: f64,
    /// Damping over sprung mass, 1/s.
    pub bs_over_ms: f64,
    /// Sprung over unsprung mass.
    pub ms_over_mus: f64,
}

impl Coefficients {
    /// The coefficients of a quarter car (closed form, DOMAIN.md 4).
    pub fn of(params: &QuarterCarParams) -> Result<Self, Error> {
        Ok(Self::from_transfer_function(
            &params.check()?.transfer_function(),
        ))
    }

    /// The coefficients of a transfer function.
    pub fn from_transfer_function(tf: &TransferFunction) -> Self {
        let [_, a1, a2, a3, a4] = tf.den;
        let [b1, b2, _, _] = tf.num_chassis_accel;
        Coefficients([a1, a2, a3, a4, b1, b2])
    }

    /// As a vector.
    pub fn to_vector(&self) -> SVector<f64, COEFFICIENTS> {
        SVector::from(self.0)
    }

    /// The physical ratios implied, using the model's redundancy `a3 = b1`, `a4 = b2` (each
    /// pair averaged); `None` when they are not those of a physical corner (a non-positive or
    /// non-finite ratio).
    ///
    /// With `p = Bs/ms`, `r = ks/ms`, `t = kt/mus`, `rho = ms/mus`: `a1 = p (1 + rho)`,
    /// `a2 = r (1 + rho) + t`, `a3 = p t`, `a4 = r t`, so `t = a2 - a1 a4 / a3`,
    /// `p = a3 / t`, `r = a4 / t`, `rho = a1 / p - 1`.
    pub fn ratios(&self) -> Option<Ratios> {
        let [a1, a2, a3, a4, b1, b2] = self.0;
        let c3 = 0.5 * (a3 + b1);
        let c4 = 0.5 * (a4 + b2);
        let t = a2 - a1 * c4 / c3;
        let p = c3 / t;
        let r = c4 / t;
        let rho = a1 / p - 1.0;
        let ratios = Ratios {
            kt_over_mus: t,
            ks_over_ms: r,
            bs_over_ms: p,
            ms_over_mus: rho,
        };
        [t, p, r, rho]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
            .then_some(ratios)
    }

    /// The quarter car these coefficients imply for a given unsprung mass.
    pub fn implied_params(&self, mus_kg: f64) -> Option<QuarterCarParams> {
        let r = self.ratios()?;
        let ms = r.ms_over_mus * mus_kg;
        let params = QuarterCarParams {
            ms_kg: ms,
            mus_kg,
            ks_n_per_m: r.ks_over_ms * ms,
            bs_ns_per_m: r.bs_over_ms * ms,
            kt_n_per_m: r.kt_over_mus * mus_kg,
        };
        params.check().ok().map(|_| params)
    }
}

/// Filtered regressors of the quarter car for continuous-time estimation; see the module
/// documentation. Fixed size, allocation-free.
///
/// ```
/// use itpms_core::model::{Coefficients, ContinuousRegressor, QuarterCarParams};
/// use itpms_core::estimation::Rls;
/// use nalgebra::{Matrix4, SVector, Vector4};
/// // Noise-free data from the exact quarter car driven by a smooth road, sampled at 2 kHz.
/// let params = QuarterCarParams::default();
/// let ss = params.check()?.state_space();
/// let dt = 5e-4;
/// let phi = (ss.a * dt).exp();
/// let gamma = ss.a.try_inverse().unwrap() * (phi - Matrix4::identity()) * ss.b;
/// let road = |t: f64| 0.01 * ((3.0 * t).sin() + (17.0 * t).sin() + (41.0 * t).sin() + (73.0 * t).sin());
/// let mut x = Vector4::zeros();
/// let mut reg = ContinuousRegressor::new(30.0)?;
/// let mut rls = Rls::new(SVector::zeros(), 1e3, 1.0)?;
/// for k in 0..40_000 {
///     let t = k as f64 * dt;
///     x = phi * x + gamma * road(t + dt / 2.0); // the road at mid-step, held
///     reg.step(road(t + dt), (ss.c_chassis_accel * x).x, dt);
///     if k > 500 {
///         rls.update(&reg.regressor(), reg.target());
///     }
/// }
/// let estimate = reg.unscale(rls.theta());
/// let truth = Coefficients::of(&params)?;
/// for (e, t) in estimate.0.iter().zip(truth.0) {
///     assert!((e / t - 1.0).abs() < 0.01, "{e} vs {t}");
/// }
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuousRegressor {
    input: StateVariableFilter<4>,
    output: StateVariableFilter<4>,
    scale: [f64; COEFFICIENTS],
    started: bool,
}

impl ContinuousRegressor {
    /// A regressor with filter pole `-lambda` (rad/s, > 0): put it near the band of interest
    /// (the body mode is about 6 rad/s, wheel hop about 70 rad/s).
    pub fn new(lambda: f64) -> Result<Self, Error> {
        let l = lambda;
        Ok(ContinuousRegressor {
            input: StateVariableFilter::new(lambda)?,
            output: StateVariableFilter::new(lambda)?,
            scale: [l, l * l, l * l * l, l * l * l * l, l * l * l, l * l * l * l],
            started: false,
        })
    }

    /// The filter pole, rad/s.
    pub fn lambda(&self) -> f64 {
        self.output.lambda()
    }

    /// Advances by `dt_s` to the new samples `u` (road height, m) and `y` (chassis
    /// acceleration, m/s^2), both joined linearly to the previous samples (a sampled
    /// sensor signal). The first call after a start or [`ContinuousRegressor::reset`] only
    /// records the samples. Non-finite values leave the regressor as it was.
    pub fn step(&mut self, u: f64, y: f64, dt_s: f64) {
        if !(u.is_finite() && y.is_finite()) {
            return;
        }
        if !self.started {
            self.input.set_input(u);
            self.output.set_input(y);
            self.started = true;
            return;
        }
        self.input.step_linear(u, dt_s);
        self.output.step_linear(y, dt_s);
    }

    /// The scaled regressor `[-y'''/l^3, -y''/l^2, -y'/l, -y, u'''/l, u'']` (filtered).
    pub fn regressor(&self) -> SVector<f64, COEFFICIENTS> {
        let l = self.lambda();
        let y = |i| self.output.derivative(i);
        let u = |i| self.input.derivative(i);
        SVector::from([
            -y(3) / (l * l * l),
            -y(2) / (l * l),
            -y(1) / l,
            -y(0),
            u(3) / l,
            u(2),
        ])
    }

    /// The scaled target `y'''' / l^4` (filtered).
    pub fn target(&self) -> f64 {
        let l2 = self.lambda() * self.lambda();
        self.output.derivative(4) / (l2 * l2)
    }

    /// The coefficients from scaled parameters.
    pub fn unscale(&self, theta: &SVector<f64, COEFFICIENTS>) -> Coefficients {
        let mut c = [0.0; COEFFICIENTS];
        for ((c, t), s) in c.iter_mut().zip(theta.iter()).zip(self.scale) {
            *c = t * s;
        }
        Coefficients(c)
    }

    /// Scaled parameters from coefficients.
    pub fn scaled(&self, coefficients: &Coefficients) -> SVector<f64, COEFFICIENTS> {
        let mut out = SVector::<f64, COEFFICIENTS>::zeros();
        for ((t, c), s) in out.iter_mut().zip(coefficients.0).zip(self.scale) {
            *t = c / s;
        }
        out
    }

    /// Restarts the filters from rest (after a gap in the data).
    pub fn reset(&mut self) {
        self.input.reset();
        self.output.reset();
        self.started = false;
    }
}

/// The auxiliary model of the instrumental-variable method: a corner with given coefficients
/// driven by the road input, advanced exactly for an input joined linearly between samples.
/// It is realised in the physical coordinates of the implied corner (well conditioned,
/// stable), so only physical coefficients are accepted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AuxiliaryModel {
    a: Matrix4<f64>,
    b: Vector4<f64>,
    c: RowVector4<f64>,
    phi: Matrix4<f64>,
    g0: Vector4<f64>,
    g1: Vector4<f64>,
    dt_s: f64,
    x: Vector4<f64>,
    input: f64,
}

impl AuxiliaryModel {
    /// A model with these coefficients at rest; `None` if they are not physical.
    pub fn new(coefficients: &Coefficients) -> Option<Self> {
        let mut m = AuxiliaryModel {
            a: Matrix4::zeros(),
            b: Vector4::zeros(),
            c: RowVector4::zeros(),
            phi: Matrix4::identity(),
            g0: Vector4::zeros(),
            g1: Vector4::zeros(),
            dt_s: f64::NAN,
            x: Vector4::zeros(),
            input: 0.0,
        };
        m.set(coefficients).then_some(m)
    }

    /// Moves to new coefficients, keeping the state (the implied corner's coordinates are
    /// the same physical positions and velocities); false, and unchanged, if they are not
    /// physical.
    pub fn set(&mut self, coefficients: &Coefficients) -> bool {
        // The unsprung mass only scales the realisation; 1 kg keeps the numbers plain.
        let Some(params) = coefficients.implied_params(1.0) else {
            return false;
        };
        let Ok(car) = params.check() else {
            return false;
        };
        let ss = car.state_space();
        self.a = ss.a;
        self.b = ss.b;
        self.c = ss.c_chassis_accel;
        self.dt_s = f64::NAN;
        true
    }

    /// Advances by `dt_s` to the input `u` (joined linearly from the previous input) and
    /// returns the model's chassis acceleration. Non-finite values leave it as it was.
    pub fn step(&mut self, u: f64, dt_s: f64) -> f64 {
        if !(u.is_finite() && dt_s.is_finite() && dt_s > 0.0) {
            return self.output();
        }
        if (dt_s / self.dt_s - 1.0).abs() > 1e-12 || self.dt_s.is_nan() {
            // exp([[A, b, 0], [0, 0, 1/T], [0, 0, 0]] T) = [[Phi, G0, G1], ...].
            let mut m = SMatrix::<f64, 6, 6>::zeros();
            m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(self.a * dt_s));
            m.fixed_view_mut::<4, 1>(0, 4).copy_from(&(self.b * dt_s));
            if let Some(x) = m.get_mut((4, 5)) {
                *x = 1.0;
            }
            let e = expm(&m);
            self.phi = e.fixed_view::<4, 4>(0, 0).into_owned();
            self.g0 = e.fixed_view::<4, 1>(0, 4).into_owned();
            self.g1 = e.fixed_view::<4, 1>(0, 5).into_owned();
            self.dt_s = dt_s;
        }
        let x = self.phi * self.x + self.g0 * self.input + self.g1 * (u - self.input);
        if x.iter().all(|v| v.is_finite()) {
            self.x = x;
            self.input = u;
        }
        self.output()
    }

    /// Starts from the equilibrium on road height `u`.
    pub fn settle(&mut self, u: f64) {
        if u.is_finite() {
            self.x = Vector4::new(u, 0.0, u, 0.0);
            self.input = u;
        }
    }

    /// The model's chassis acceleration, m/s^2.
    pub fn output(&self) -> f64 {
        (self.c * self.x).x
    }
}

/// The instrumental variables for a [`ContinuousRegressor`]: an [`AuxiliaryModel`] driven
/// by the road input and the same state-variable filter on its output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instruments {
    model: AuxiliaryModel,
    filter: StateVariableFilter<4>,
    started: bool,
}

impl Instruments {
    /// Instruments from a model with `coefficients` (`None` if not physical) and a filter
    /// with pole `lambda` (that of the regressor).
    pub fn new(coefficients: &Coefficients, lambda: f64) -> Result<Option<Self>, Error> {
        let filter = StateVariableFilter::new(lambda)?;
        Ok(AuxiliaryModel::new(coefficients).map(|model| Instruments {
            model,
            filter,
            started: false,
        }))
    }

    /// Moves the auxiliary model to new coefficients; false if they are not physical.
    pub fn set_model(&mut self, coefficients: &Coefficients) -> bool {
        self.model.set(coefficients)
    }

    /// Advances by `dt_s` to the road input `u` (as [`ContinuousRegressor::step`]).
    pub fn step(&mut self, u: f64, dt_s: f64) {
        if !u.is_finite() {
            return;
        }
        if !self.started {
            self.model.settle(u);
            self.filter.set_input(self.model.output());
            self.started = true;
            return;
        }
        let out = self.model.step(u, dt_s);
        self.filter.step_linear(out, dt_s);
    }

    /// The instrument vector matching `regressor`'s regressor: the model output's filtered
    /// derivatives in place of the measured ones.
    pub fn vector(&self, regressor: &ContinuousRegressor) -> SVector<f64, COEFFICIENTS> {
        let l = regressor.lambda();
        let x = |i| self.filter.derivative(i);
        let mut zeta = regressor.regressor();
        let own = [-x(3) / (l * l * l), -x(2) / (l * l), -x(1) / l, -x(0)];
        for (z, o) in zeta.iter_mut().zip(own) {
            *z = o;
        }
        zeta
    }

    /// Restarts from rest (after a gap in the data).
    pub fn reset(&mut self) {
        self.filter.reset();
        self.started = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DOMAIN.md 4 table: the three single faults.
    #[test]
    fn ratios_follow_the_faults() {
        let nominal = QuarterCarParams::default();
        let base = Coefficients::of(&nominal).unwrap().ratios().unwrap();
        let tyre = Coefficients::of(&QuarterCarParams {
            kt_n_per_m: 100e3,
            ..nominal
        })
        .unwrap();
        assert!((tyre.0[3] - 95238.095).abs() < 1e-2);
        let r = tyre.ratios().unwrap();
        assert!((r.kt_over_mus / base.kt_over_mus - 0.5).abs() < 1e-12);
        assert!((r.ks_over_ms / base.ks_over_ms - 1.0).abs() < 1e-12);
        let back = tyre.implied_params(45.0).unwrap();
        assert!((back.kt_n_per_m - 100e3).abs() < 1e-6);
        assert!((back.ms_kg - 350.0).abs() < 1e-9);
        assert!((back.bs_ns_per_m - 1100.0).abs() < 1e-9);
        assert!((back.ks_n_per_m - 15e3).abs() < 1e-9);
        assert!(Coefficients([0.0; 6]).ratios().is_none());
        assert!(Coefficients([f64::NAN; 6]).implied_params(45.0).is_none());
    }

    #[test]
    fn scaling_round_trips() {
        let reg = ContinuousRegressor::new(50.0).unwrap();
        let c = Coefficients::of(&QuarterCarParams::default()).unwrap();
        let back = reg.unscale(&reg.scaled(&c));
        for (a, b) in back.0.iter().zip(c.0) {
            assert!((a / b - 1.0).abs() < 1e-14);
        }
    }
}
