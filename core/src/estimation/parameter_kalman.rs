//! A Kalman filter on parameters (random-walk model) and the normalised Euclidean-norm metric
//! of thesis eq 5.47 (fixed size, allocation-free).

use nalgebra::{SMatrix, SVector};

use crate::error::Error;
use crate::estimation::{ParameterEstimator, check_state, gain_step};

/// Kalman estimate of `theta` in `y = phi^T theta + v` when `theta` drifts as a random walk:
/// `theta(k+1) = theta(k) + w`, `w ~ N(0, Rw I)`, `v ~ N(0, Rv)` (thesis 5.4: the "tuned"
/// filter sets `Rw` to the expected rate of parameter change). With `Rw = 0` and `Rv = 1` it
/// is recursive least squares without forgetting.
///
/// ```
/// use itpms_core::estimation::ParameterKalman;
/// use nalgebra::SVector;
/// // y = 2 + 3 x, then the slope steps to 4: the filter follows.
/// let mut kf = ParameterKalman::<2>::new(SVector::zeros(), 1000.0, 1e-4, 1e-4)?;
/// for k in 0..400 {
///     let x = (k % 20) as f64 * 0.1;
///     let slope = if k < 200 { 3.0 } else { 4.0 };
///     kf.update(&SVector::from([1.0, x]), 2.0 + slope * x);
/// }
/// assert!((kf.theta()[1] - 4.0).abs() < 0.01);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParameterKalman<const N: usize> {
    theta: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    p0: f64,
    rw: SVector<f64, N>,
    rv: f64,
}

impl<const N: usize> ParameterKalman<N> {
    /// A filter starting at `theta0` with covariance `p0 I`, random-walk variance `rw` per
    /// step (>= 0) and measurement-noise variance `rv` (> 0).
    pub fn new(theta0: SVector<f64, N>, p0: f64, rw: f64, rv: f64) -> Result<Self, Error> {
        Self::with_drift(theta0, p0, SVector::repeat(rw), rv)
    }

    /// A filter whose parameters drift at their own rates: random-walk variance `rw[i]` per
    /// step for parameter `i` (the thesis's tuned filter expects the parameters a fault
    /// moves to move).
    pub fn with_drift(
        theta0: SVector<f64, N>,
        p0: f64,
        rw: SVector<f64, N>,
        rv: f64,
    ) -> Result<Self, Error> {
        Error::check_positive("kalman_p0", p0)?;
        for &r in rw.iter() {
            Error::check_range("kalman_rw", r, 0.0, f64::MAX)?;
        }
        Error::check_positive("kalman_rv", rv)?;
        if theta0.iter().any(|t| !t.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "kalman_theta0",
                value: f64::NAN,
                reason: "initial parameters must be finite",
            });
        }
        Ok(ParameterKalman {
            theta: theta0,
            p: SMatrix::identity() * p0,
            p0,
            rw,
            rv,
        })
    }

    /// One prediction and measurement update; returns the a-priori prediction error.
    /// Non-finite data are ignored (returns NaN), and a covariance that stops being finite
    /// is reset to `p0 I`.
    pub fn update(&mut self, phi: &SVector<f64, N>, y: f64) -> f64 {
        self.step(phi, phi, y)
    }

    /// One update with instruments `zeta` in the gain (the instrumental-variable form):
    /// unbiased where the plain update is biased by noise in the regressors.
    pub fn update_instrumental(
        &mut self,
        phi: &SVector<f64, N>,
        zeta: &SVector<f64, N>,
        y: f64,
    ) -> f64 {
        self.step(phi, zeta, y)
    }

    fn step(&mut self, phi: &SVector<f64, N>, zeta: &SVector<f64, N>, y: f64) -> f64 {
        if !y.is_finite() || phi.iter().chain(zeta.iter()).any(|x| !x.is_finite()) {
            return f64::NAN;
        }
        let predicted = self.p + SMatrix::<f64, N, N>::from_diagonal(&self.rw);
        let err = y - phi.dot(&self.theta);
        let Some((theta, p)) = gain_step(&self.theta, &predicted, phi, zeta, err, self.rv) else {
            self.reset_covariance();
            return err;
        };
        if theta.iter().all(|t| t.is_finite()) && p.iter().all(|x| x.is_finite()) {
            self.theta = theta;
            self.p = p;
        } else {
            self.reset_covariance();
        }
        err
    }

    /// The estimate.
    pub fn theta(&self) -> &SVector<f64, N> {
        &self.theta
    }

    /// The covariance of the estimate.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.p
    }

    /// Resets the covariance to `p0 I` (the estimate is kept).
    pub fn reset_covariance(&mut self) {
        self.p = SMatrix::identity() * self.p0;
    }

    /// Sets the estimate and covariance (from a snapshot or a safe set); refuses non-finite
    /// values.
    pub fn set(&mut self, theta: SVector<f64, N>, p: SMatrix<f64, N, N>) -> Result<(), Error> {
        check_state(&theta, &p)?;
        self.theta = theta;
        self.p = p;
        Ok(())
    }
}

impl<const N: usize> ParameterEstimator<N> for ParameterKalman<N> {
    fn update(&mut self, phi: &SVector<f64, N>, y: f64) -> f64 {
        ParameterKalman::update(self, phi, y)
    }
    fn update_instrumental(
        &mut self,
        phi: &SVector<f64, N>,
        zeta: &SVector<f64, N>,
        y: f64,
    ) -> f64 {
        ParameterKalman::update_instrumental(self, phi, zeta, y)
    }
    fn theta(&self) -> &SVector<f64, N> {
        ParameterKalman::theta(self)
    }
    fn covariance(&self) -> &SMatrix<f64, N, N> {
        ParameterKalman::covariance(self)
    }
    fn set(&mut self, theta: SVector<f64, N>, p: SMatrix<f64, N, N>) -> Result<(), Error> {
        ParameterKalman::set(self, theta, p)
    }
    fn reset_covariance(&mut self) {
        ParameterKalman::reset_covariance(self);
    }
}

/// The normalised percentage Euclidean norm of thesis eq 5.47:
/// `EN = (|theta| - |theta_hat|) / |theta| * 100`. NaN when the lengths differ, a value is not
/// finite, or `|theta|` is zero.
///
/// ```
/// use itpms_core::estimation::normalised_euclidean_norm_percent;
/// let en = normalised_euclidean_norm_percent(&[3.0, 4.0], &[3.0, 3.9]);
/// assert!((en - (5.0 - 3.9f64.hypot(3.0)) / 5.0 * 100.0).abs() < 1e-12);
/// assert!(normalised_euclidean_norm_percent(&[0.0], &[1.0]).is_nan());
/// ```
pub fn normalised_euclidean_norm_percent(actual: &[f64], estimated: &[f64]) -> f64 {
    if actual.len() != estimated.len() || actual.iter().chain(estimated).any(|x| !x.is_finite()) {
        return f64::NAN;
    }
    let norm = |v: &[f64]| libm::sqrt(v.iter().map(|x| x * x).sum::<f64>());
    let a = norm(actual);
    if a == 0.0 {
        return f64::NAN;
    }
    (a - norm(estimated)) / a * 100.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimation::Rls;

    fn xorshift(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// The DOMAIN.md ARX reference case: the untuned filter (Rw = 0) converges like RLS.
    #[test]
    fn arx_reference_case_converges_within_0_01() {
        let mut kf = ParameterKalman::<4>::new(SVector::zeros(), 1000.0, 0.0, 1.0).unwrap();
        let mut rand = xorshift(0x2545_F491_4F6C_DD1D);
        let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..2000 {
            let u = if rand() > 0.0 { 1.0 } else { -1.0 };
            let y = 1.5 * y1 - 0.7 * y2 + u1 + 0.5 * u2 + 0.02 * rand();
            kf.update(&SVector::from([y1, y2, u1, u2]), y);
            (y2, y1, u2, u1) = (y1, y, u1, u);
        }
        for (t, w) in kf.theta().iter().zip([1.5, -0.7, 1.0, 0.5]) {
            assert!((t - w).abs() < 0.01, "{t} vs {w}");
        }
    }

    /// With Rw = 0 and Rv = 1 the filter is exactly RLS without forgetting.
    #[test]
    fn untuned_filter_is_recursive_least_squares() {
        let mut kf = ParameterKalman::<2>::new(SVector::zeros(), 100.0, 0.0, 1.0).unwrap();
        let mut rls = Rls::<2>::new(SVector::zeros(), 100.0, 1.0).unwrap();
        let mut rand = xorshift(7);
        for _ in 0..500 {
            let phi = SVector::from([1.0, rand()]);
            let y = 0.3 + 2.0 * phi[1] + 0.1 * rand();
            kf.update(&phi, y);
            rls.update(&phi, y);
        }
        assert!((kf.theta() - rls.theta()).norm() < 1e-9);
    }

    /// A tuned filter follows a parameter step that RLS without forgetting only averages.
    #[test]
    fn a_tuned_filter_tracks_a_step() {
        let mut tuned = ParameterKalman::<1>::new(SVector::zeros(), 10.0, 1e-4, 0.01).unwrap();
        let mut untuned = ParameterKalman::<1>::new(SVector::zeros(), 10.0, 0.0, 0.01).unwrap();
        let mut rand = xorshift(11);
        for k in 0..4000 {
            let theta = if k < 2000 { 1.0 } else { 0.5 };
            let phi = SVector::from([1.0 + rand()]);
            let y = theta * phi[0] + 0.1 * rand();
            tuned.update(&phi, y);
            untuned.update(&phi, y);
        }
        assert!(
            (tuned.theta()[0] - 0.5).abs() < 0.02,
            "{}",
            tuned.theta()[0]
        );
        assert!(
            (untuned.theta()[0] - 0.75).abs() < 0.05,
            "{}",
            untuned.theta()[0]
        );
    }

    #[test]
    fn bad_input_is_ignored_and_bad_parameters_named() {
        let mut kf = ParameterKalman::<2>::new(SVector::zeros(), 10.0, 0.0, 1.0).unwrap();
        assert!(kf.update(&SVector::from([f64::NAN, 1.0]), 1.0).is_nan());
        assert!(kf.update(&SVector::from([1.0, 1.0]), f64::NAN).is_nan());
        assert_eq!(kf.theta(), &SVector::<f64, 2>::zeros());
        let e = ParameterKalman::<2>::new(SVector::zeros(), 1.0, -1.0, 1.0).unwrap_err();
        assert!(alloc::format!("{e}").contains("kalman_rw"));
        assert!(ParameterKalman::<2>::new(SVector::zeros(), 1.0, 0.0, 0.0).is_err());
        assert!(normalised_euclidean_norm_percent(&[1.0, 2.0], &[1.0]).is_nan());
        assert!(normalised_euclidean_norm_percent(&[1.0], &[f64::NAN]).is_nan());
    }
}
