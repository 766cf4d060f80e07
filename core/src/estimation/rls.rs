//! Recursive least squares with a forgetting factor and covariance reset (fixed size,
//! allocation-free).

use nalgebra::{SMatrix, SVector};

use crate::error::Error;

/// The measurement update shared by RLS and the parameter Kalman filter: with gain
/// `K = P zeta / (r + phi^T P zeta)`, the new estimate `theta + K err` and
/// `P - K (phi^T P)`; `zeta = phi` is least squares, another `zeta` is the instrumental
/// variable form (whose `P` is not symmetric; the least-squares one is kept symmetric).
/// `None` when the denominator is not a positive finite number.
pub(crate) fn gain_step<const N: usize>(
    theta: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
    phi: &SVector<f64, N>,
    zeta: &SVector<f64, N>,
    err: f64,
    r: f64,
) -> Option<(SVector<f64, N>, SMatrix<f64, N, N>)> {
    let p_zeta = p * zeta;
    let denom = r + phi.dot(&p_zeta);
    if !(denom.is_finite() && denom > 0.0) {
        return None;
    }
    let gain = p_zeta / denom;
    let phi_p = p.tr_mul(phi);
    let next = p - gain * phi_p.transpose();
    let next = if phi == zeta {
        (next + next.transpose()) * 0.5
    } else {
        next
    };
    Some((theta + gain * err, next))
}

/// A recursive estimator of `theta` in `y = phi^T theta + e` ([`Rls`], [`ParameterKalman`]),
/// so that a method such as cautious least squares can run on either.
///
/// [`ParameterKalman`]: crate::estimation::ParameterKalman
pub trait ParameterEstimator<const N: usize> {
    /// One measurement update; returns the a-priori prediction error (NaN for ignored data).
    fn update(&mut self, phi: &SVector<f64, N>, y: f64) -> f64;
    /// One instrumental-variable update with instruments `zeta`.
    fn update_instrumental(&mut self, phi: &SVector<f64, N>, zeta: &SVector<f64, N>, y: f64)
    -> f64;
    /// The estimate.
    fn theta(&self) -> &SVector<f64, N>;
    /// The covariance of the estimate.
    fn covariance(&self) -> &SMatrix<f64, N, N>;
    /// Sets the estimate and covariance; refuses non-finite values.
    fn set(&mut self, theta: SVector<f64, N>, p: SMatrix<f64, N, N>) -> Result<(), Error>;
    /// Resets the covariance to its initial value (keeps the estimate).
    fn reset_covariance(&mut self);
}

/// Checks an estimator state for [`ParameterEstimator::set`].
pub(crate) fn check_state<const N: usize>(
    theta: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
) -> Result<(), Error> {
    if theta.iter().chain(p.iter()).any(|x| !x.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "estimator_state",
            value: f64::NAN,
            reason: "estimate and covariance must be finite",
        });
    }
    Ok(())
}

/// RLS estimate of `theta` in `y = phi^T theta + e`, with forgetting factor `lambda`
/// (memory about `1 / (1 - lambda)` samples).
///
/// ```
/// use itpms_core::estimation::Rls;
/// use nalgebra::SVector;
/// // y = 2 + 3 x, exactly.
/// let mut rls = Rls::<2>::new(SVector::zeros(), 1000.0, 1.0)?;
/// for k in 0..50 {
///     let x = k as f64 * 0.1;
///     rls.update(&SVector::from([1.0, x]), 2.0 + 3.0 * x);
/// }
/// assert!((rls.theta()[0] - 2.0).abs() < 1e-3 && (rls.theta()[1] - 3.0).abs() < 1e-3);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rls<const N: usize> {
    theta: SVector<f64, N>,
    p: SMatrix<f64, N, N>,
    p0: f64,
    lambda: f64,
}

impl<const N: usize> Rls<N> {
    /// An estimator starting at `theta0` with covariance `p0 I` and forgetting `lambda` in
    /// (0, 1].
    pub fn new(theta0: SVector<f64, N>, p0: f64, lambda: f64) -> Result<Self, Error> {
        Error::check_positive("rls_p0", p0)?;
        Error::check_range("rls_lambda", lambda, f64::MIN_POSITIVE, 1.0)?;
        if theta0.iter().any(|t| !t.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "rls_theta0",
                value: f64::NAN,
                reason: "initial parameters must be finite",
            });
        }
        Ok(Rls {
            theta: theta0,
            p: SMatrix::identity() * p0,
            p0,
            lambda,
        })
    }

    /// One update; returns the a-priori prediction error. Non-finite data are ignored
    /// (returns NaN), and a covariance that stops being finite is reset to `p0 I`.
    pub fn update(&mut self, phi: &SVector<f64, N>, y: f64) -> f64 {
        self.step(phi, phi, y)
    }

    /// One recursive instrumental-variable update with instruments `zeta` (correlated with
    /// the regressor `phi`, not with the noise): unbiased where least squares is biased by
    /// noise in the regressors. Returns the a-priori prediction error.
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
        let err = y - phi.dot(&self.theta);
        let Some((theta, p)) = gain_step(&self.theta, &self.p, phi, zeta, err, self.lambda) else {
            self.reset_covariance();
            return err;
        };
        self.theta = theta;
        self.p = p / self.lambda;
        if self.p.iter().any(|x| !x.is_finite()) || self.theta.iter().any(|x| !x.is_finite()) {
            self.theta = self.theta.map(|x| if x.is_finite() { x } else { 0.0 });
            self.reset_covariance();
        }
        err
    }

    /// The estimate.
    pub fn theta(&self) -> &SVector<f64, N> {
        &self.theta
    }

    /// The covariance.
    pub fn covariance(&self) -> &SMatrix<f64, N, N> {
        &self.p
    }

    /// Resets the covariance to `p0 I` (keeps the estimate).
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

impl<const N: usize> ParameterEstimator<N> for Rls<N> {
    fn update(&mut self, phi: &SVector<f64, N>, y: f64) -> f64 {
        Rls::update(self, phi, y)
    }
    fn update_instrumental(
        &mut self,
        phi: &SVector<f64, N>,
        zeta: &SVector<f64, N>,
        y: f64,
    ) -> f64 {
        Rls::update_instrumental(self, phi, zeta, y)
    }
    fn theta(&self) -> &SVector<f64, N> {
        Rls::theta(self)
    }
    fn covariance(&self) -> &SMatrix<f64, N, N> {
        Rls::covariance(self)
    }
    fn set(&mut self, theta: SVector<f64, N>, p: SMatrix<f64, N, N>) -> Result<(), Error> {
        Rls::set(self, theta, p)
    }
    fn reset_covariance(&mut self) {
        Rls::reset_covariance(self);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// DOMAIN.md reference: lambda 0.99, P0 = 1000 I, on
    /// y(k) = 1.5 y(k-1) - 0.7 y(k-2) + u(k-1) + 0.5 u(k-2) + e (2000 samples) converges to
    /// within 0.01 of the true parameters.
    #[test]
    fn arx_reference_case_converges_within_0_01() {
        let mut rls = Rls::<4>::new(SVector::zeros(), 1000.0, 0.99).unwrap();
        // Deterministic pseudo-random input and small noise (xorshift).
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut rand = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..2000 {
            let u = if rand() > 0.0 { 1.0 } else { -1.0 };
            let y = 1.5 * y1 - 0.7 * y2 + u1 + 0.5 * u2 + 0.02 * rand();
            rls.update(&SVector::from([y1, y2, u1, u2]), y);
            (y2, y1, u2, u1) = (y1, y, u1, u);
        }
        let truth = [1.5, -0.7, 1.0, 0.5];
        for (t, w) in rls.theta().iter().zip(truth) {
            assert!((t - w).abs() < 0.01, "{t} vs {w}");
        }
    }

    #[test]
    fn non_finite_data_are_ignored() {
        let mut rls = Rls::<2>::new(SVector::zeros(), 10.0, 1.0).unwrap();
        assert!(rls.update(&SVector::from([f64::NAN, 1.0]), 1.0).is_nan());
        assert!(
            rls.update(&SVector::from([1.0, 1.0]), f64::INFINITY)
                .is_nan()
        );
        assert_eq!(rls.theta(), &SVector::<f64, 2>::zeros());
        assert!(Rls::<2>::new(SVector::zeros(), 0.0, 1.0).is_err());
        assert!(Rls::<2>::new(SVector::zeros(), 1.0, 1.5).is_err());
    }
}
