//! The state-variable filter of Young's method (thesis 5.2.2, 5.3): pre-filtered time
//! derivatives of a signal for continuous-time estimation.
//!
//! The filter `F(s) = lambda^N / (s + lambda)^N` (unity DC gain) is realised as a chain whose
//! states are the filtered signal and its first `N - 1` derivatives, `x = [y_f, y_f', ...]`;
//! the `N`-th derivative follows from the input. Between samples the input is either held
//! ([`StateVariableFilter::step`], zero-order hold: `x(k+1) = Ad x(k) + G0 y(k)`) or joined
//! by a straight line ([`StateVariableFilter::step_linear`], first-order hold:
//! `x(k+1) = Ad x(k) + G0 y(k) + G1 (y(k+1) - y(k)) / T`), and the chain is advanced exactly
//! with `Ad = exp(A T)`, `G0 = A^-1 (Ad - I) b` and `G1 = A^-1 (G0 - T b)`, recomputed in
//! place when the step changes (CAN timing jitters), so nothing is allocated. The linear
//! join suits a smooth sampled signal (a sampled acceleration): its error is second order in
//! the step where the hold's is first order (half a step of delay).

use nalgebra::{SMatrix, SVector};

use crate::error::Error;

/// The matrix exponential by scaling and squaring with a Taylor series (no_std).
///
/// ```
/// use nalgebra::Matrix2;
/// // A harmonic oscillator turned a quarter period.
/// let quarter = Matrix2::new(0.0, 1.0, -1.0, 0.0) * core::f64::consts::FRAC_PI_2;
/// let e = itpms_core::estimation::expm(&quarter);
/// assert!((e - Matrix2::new(0.0, 1.0, -1.0, 0.0)).abs().max() < 1e-12);
/// ```
pub fn expm<const M: usize>(m: &SMatrix<f64, M, M>) -> SMatrix<f64, M, M> {
    let norm = m.abs().row_sum().max();
    let mut s = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 && s < 60 {
        scale *= 0.5;
        s += 1;
    }
    let scaled = m * scale;
    let mut term = SMatrix::<f64, M, M>::identity();
    let mut sum = term;
    for k in 1..=24 {
        term = term * scaled / f64::from(k);
        sum += term;
    }
    for _ in 0..s {
        sum = sum * sum;
    }
    sum
}

/// A state-variable filter of order `N`; see the module documentation.
///
/// ```
/// use itpms_core::estimation::StateVariableFilter;
/// // A unit step through lambda^2 / (s + lambda)^2: y_f(t) = 1 - (1 + lambda t) e^(-lambda t).
/// let mut f = StateVariableFilter::<2>::new(5.0)?;
/// let dt = 1e-3;
/// for _ in 0..1000 {
///     f.step(1.0, dt);
/// }
/// let t = 1.0;
/// let exact = 1.0 - (1.0 + 5.0 * t) * (-5.0 * t as f64).exp();
/// assert!((f.derivative(0) - exact).abs() < 1e-9);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateVariableFilter<const N: usize> {
    lambda: f64,
    a: SMatrix<f64, N, N>,
    b: SVector<f64, N>,
    ad: SMatrix<f64, N, N>,
    bd: SVector<f64, N>,
    /// First-order-hold input matrix `G1` (see the module documentation).
    b1: SVector<f64, N>,
    dt_s: f64,
    x: SVector<f64, N>,
    input: f64,
}

impl<const N: usize> StateVariableFilter<N> {
    /// A filter with pole `-lambda` of multiplicity `N` (`lambda` in rad/s, > 0; `N` >= 1).
    pub fn new(lambda: f64) -> Result<Self, Error> {
        Error::check_positive("svf_lambda", lambda)?;
        if N == 0 {
            return Err(Error::InvalidParameter {
                name: "svf_order",
                value: 0.0,
                reason: "the order must be at least 1",
            });
        }
        // (s + lambda)^N = s^N + sum alpha_i s^i: binomial coefficients.
        let mut alpha = [0.0; N];
        for (i, a) in alpha.iter_mut().enumerate() {
            *a = binomial(N, i) * libm::pow(lambda, (N - i) as f64);
        }
        let mut a = SMatrix::<f64, N, N>::zeros();
        for i in 0..N.saturating_sub(1) {
            if let Some(x) = a.get_mut((i, i + 1)) {
                *x = 1.0;
            }
        }
        for (i, al) in alpha.iter().enumerate() {
            if let Some(x) = a.get_mut((N - 1, i)) {
                *x = -al;
            }
        }
        let mut b = SVector::<f64, N>::zeros();
        if let Some(x) = b.get_mut(N - 1) {
            *x = libm::pow(lambda, N as f64);
        }
        Ok(StateVariableFilter {
            lambda,
            a,
            b,
            ad: SMatrix::identity(),
            bd: SVector::zeros(),
            b1: SVector::zeros(),
            dt_s: f64::NAN,
            x: SVector::zeros(),
            input: 0.0,
        })
    }

    /// The filter's pole magnitude, rad/s.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Advances by `dt_s` with the input `y` held over the step (its value from this tick
    /// on); a non-finite `y` or step leaves the filter as it was.
    pub fn step(&mut self, y: f64, dt_s: f64) {
        if !(y.is_finite() && self.prepare(dt_s)) {
            return;
        }
        self.x = self.ad * self.x + self.bd * y;
        self.input = y;
    }

    /// Advances by `dt_s` with the input moving linearly from the previous input to `y`
    /// (first-order hold: exact for a piecewise-linear input); `y` is the input at the end
    /// of the step. A non-finite `y` or step leaves the filter as it was.
    pub fn step_linear(&mut self, y: f64, dt_s: f64) {
        if !(y.is_finite() && self.prepare(dt_s)) {
            return;
        }
        let slope = (y - self.input) / dt_s;
        self.x = self.ad * self.x + self.bd * self.input + self.b1 * slope;
        self.input = y;
    }

    /// Sets the transition matrices for a step of `dt_s`; false for an unusable step.
    fn prepare(&mut self, dt_s: f64) -> bool {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return false;
        }
        if (dt_s / self.dt_s - 1.0).abs() > 1e-12 || self.dt_s.is_nan() {
            let ad = expm(&(self.a * dt_s));
            let Some(inv) = self.a.try_inverse() else {
                return false;
            };
            self.ad = ad;
            self.bd = inv * (ad - SMatrix::<f64, N, N>::identity()) * self.b;
            self.b1 = inv * (self.bd - self.b * dt_s);
            self.dt_s = dt_s;
        }
        true
    }

    /// Sets the input the next [`StateVariableFilter::step_linear`] starts from without
    /// moving the filter (the first sample after a start or a gap).
    pub fn set_input(&mut self, y: f64) {
        if y.is_finite() {
            self.input = y;
        }
    }

    /// The `i`-th filtered derivative, `s^i F(s) y`, for `i` in `0..=N` (NaN beyond); the
    /// `N`-th uses the latest input.
    pub fn derivative(&self, i: usize) -> f64 {
        if i < N {
            self.x.get(i).copied().unwrap_or(f64::NAN)
        } else if i == N {
            // x_N' = lambda^N y - sum alpha_i x_i: the last row of A x + b y.
            let row = self.a.row(N - 1);
            row.dot(&self.x.transpose()) + self.b.get(N - 1).copied().unwrap_or(0.0) * self.input
        } else {
            f64::NAN
        }
    }

    /// Restarts from rest.
    pub fn reset(&mut self) {
        self.x = SVector::zeros();
        self.input = 0.0;
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    let mut r = 1.0;
    for j in 0..k {
        r = r * (n - j) as f64 / (j + 1) as f64;
    }
    r
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    /// A unit step through lambda^4 / (s + lambda)^4: the Erlang CDF and its derivatives.
    #[test]
    fn step_response_matches_the_closed_form() {
        let lambda: f64 = 8.0;
        let mut f = StateVariableFilter::<4>::new(lambda).unwrap();
        // Irregular steps: the exact discretisation does not care.
        let steps = [0.010, 0.014, 0.012, 0.009];
        let mut t: f64 = 0.0;
        for k in 0..200 {
            let dt = steps[k % steps.len()];
            f.step(1.0, dt);
            t += dt;
        }
        let lt = lambda * t;
        let e = (-lt).exp();
        // y_f = 1 - e^-lt (1 + lt + lt^2/2 + lt^3/6); y_f' = lambda^4 t^3 e^-lt / 6;
        // y_f'' = d/dt of that; y_f'''' from the input.
        let yf = 1.0 - e * (1.0 + lt + lt * lt / 2.0 + lt.powi(3) / 6.0);
        let d1 = lambda.powi(4) * t.powi(3) * e / 6.0;
        let d2 = lambda.powi(4) * e * (3.0 * t * t - lambda * t.powi(3)) / 6.0;
        assert!(
            (f.derivative(0) - yf).abs() < 1e-10,
            "{} vs {yf}",
            f.derivative(0)
        );
        assert!(
            (f.derivative(1) - d1).abs() < 1e-9 * lambda,
            "{}",
            f.derivative(1)
        );
        assert!((f.derivative(2) - d2).abs() < 1e-8 * lambda * lambda);
        assert!(f.derivative(5).is_nan());
    }

    /// A sine far below lambda passes with its true derivatives.
    #[test]
    fn slow_sine_gives_its_derivatives() {
        let lambda: f64 = 200.0;
        let w: f64 = 2.0;
        let mut f = StateVariableFilter::<2>::new(lambda).unwrap();
        let dt: f64 = 1e-4;
        let mut t: f64 = 0.0;
        for _ in 0..40_000 {
            // Hold the value at the middle of the step to remove the hold's half-step delay.
            f.step((w * (t + dt / 2.0)).sin(), dt);
            t += dt;
        }
        // Steady state: y_f = |F| sin(w t + arg F), |F| ~ 1 - (w/lambda)^2.
        let lag = 2.0 * (w / lambda).atan();
        let gain = 1.0 / (1.0 + (w / lambda).powi(2));
        assert!((f.derivative(0) - gain * (w * t - lag).sin()).abs() < 1e-6);
        assert!((f.derivative(1) - gain * w * (w * t - lag).cos()).abs() < 1e-5);
    }

    /// A ramp is piecewise linear: the linear join is exact where the hold lags half a step.
    #[test]
    fn linear_join_is_exact_for_a_ramp() {
        let lambda: f64 = 6.0;
        let mut lin = StateVariableFilter::<2>::new(lambda).unwrap();
        let mut held = lin;
        let dt = 0.05;
        let mut t: f64 = 0.0;
        for _ in 0..100 {
            t += dt;
            lin.step_linear(t, dt);
            held.step(t, dt);
        }
        // A unit ramp through lambda^2/(s+lambda)^2: y_f = t - 2/lambda + (2/lambda + t) e^-lt.
        let exact = t - 2.0 / lambda + (2.0 / lambda + t) * (-lambda * t).exp();
        assert!(
            (lin.derivative(0) - exact).abs() < 1e-12,
            "{}",
            lin.derivative(0)
        );
        // The hold of each end value runs half a step ahead of the ramp.
        assert!((held.derivative(0) - exact - dt / 2.0).abs() < 1e-3 * dt);
        // y_f' = 1 - (1 + lambda t) e^-lt, and the second derivative from the latest input.
        let d1 = 1.0 - (1.0 + lambda * t) * (-lambda * t).exp();
        assert!((lin.derivative(1) - d1).abs() < 1e-12);
        let d2 = lambda * lambda * t * (-lambda * t).exp();
        assert!((lin.derivative(2) - d2).abs() < 1e-10);
    }

    #[test]
    fn bad_input_changes_nothing() {
        let mut f = StateVariableFilter::<3>::new(10.0).unwrap();
        f.step(1.0, 0.01);
        let before = f;
        f.step(f64::NAN, 0.01);
        f.step(1.0, -1.0);
        f.step(1.0, f64::INFINITY);
        f.step_linear(f64::NAN, 0.01);
        f.step_linear(1.0, 0.0);
        assert_eq!(f, before);
        assert!(StateVariableFilter::<3>::new(0.0).is_err());
        assert!(StateVariableFilter::<0>::new(1.0).is_err());
    }
}
