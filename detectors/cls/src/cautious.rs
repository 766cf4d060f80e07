//! Cautious least squares (thesis 5.4.3.2, eqs 5.48-5.54) on any recursive estimator.

use itpms_core::Error;
use itpms_core::estimation::ParameterEstimator;
use itpms_core::model::COEFFICIENTS;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// The settings of [`Cautious`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CautiousParams {
    /// Half-width of the safe region around each safe parameter, as a fraction of it.
    pub region: [f64; COEFFICIENTS],
    /// Weight `psi` of the cautious cost `J2 = (theta - theta_s)^T psi (theta - theta_s)`
    /// (eq 5.48) per update, in the estimator's (scaled) units; 0 leaves only the resets.
    pub pull: f64,
    /// Variance a reset parameter gets back (its row and column of the covariance), in the
    /// estimator's units: it re-learns, the others keep what they know.
    pub reset_variance: f64,
    /// Reset the whole estimate to the safe set (and the covariance to
    /// `reset_variance I`) when any parameter leaves its region, counting those that left
    /// (the thesis's description); otherwise only the parameters that left are reset.
    pub reset_whole: bool,
}

impl Default for CautiousParams {
    fn default() -> Self {
        CautiousParams {
            region: [0.15; COEFFICIENTS],
            pull: 0.0,
            reset_variance: 1.0,
            reset_whole: false,
        }
    }
}

impl CautiousParams {
    /// Checks the settings, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        for &r in &self.region {
            Error::check_range("region", r, 1e-6, 10.0)?;
        }
        Error::check_range("pull", self.pull, 0.0, 1e12)?;
        Error::check_positive("reset_variance", self.reset_variance)?;
        Ok(())
    }
}

/// Cautious least squares: after each update of the wrapped estimator, a sequential step
/// toward the safe set `theta_s` (eqs 5.50-5.52, with weight `pull`), then every parameter
/// outside its safe region is reset to its safe value, its covariance row and column are
/// reset, and its reset counter counts one. The pattern of the counts tells which physical
/// part changed ([`crate::FaultClass`]).
///
/// ```
/// use itpms_cls::{Cautious, CautiousParams};
/// use itpms_core::estimation::Rls;
/// use nalgebra::SVector;
/// let safe = SVector::<f64, 6>::repeat(1.0);
/// let mut cls = Cautious::new(Rls::new(safe, 1.0, 1.0)?, safe, CautiousParams::default())?;
/// // Data that pull the first parameter to 2: it leaves its region and is reset, counted.
/// let mut phi = SVector::<f64, 6>::zeros();
/// phi[0] = 1.0;
/// for _ in 0..50 {
///     cls.update(&phi, 2.0);
/// }
/// assert!(cls.counts()[0] > 0);
/// assert_eq!(cls.counts()[1..], [0; 5]);
/// assert!(cls.estimator().theta()[0] <= 1.15 + 1e-12);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cautious<E> {
    estimator: E,
    safe: SVector<f64, COEFFICIENTS>,
    params: CautiousParams,
    counts: [u32; COEFFICIENTS],
}

impl<E: ParameterEstimator<COEFFICIENTS>> Cautious<E> {
    /// Cautious estimation on `estimator` with safe set `safe` (in the estimator's units).
    pub fn new(
        estimator: E,
        safe: SVector<f64, COEFFICIENTS>,
        params: CautiousParams,
    ) -> Result<Self, Error> {
        params.check()?;
        if safe.iter().any(|s| !s.is_finite()) {
            return Err(Error::InvalidParameter {
                name: "safe_set",
                value: f64::NAN,
                reason: "the safe set must be finite",
            });
        }
        Ok(Cautious {
            estimator,
            safe,
            params,
            counts: [0; COEFFICIENTS],
        })
    }

    /// One estimator update, the cautious step and the resets; returns the estimator's
    /// prediction error.
    pub fn update(&mut self, phi: &SVector<f64, COEFFICIENTS>, y: f64) -> f64 {
        let err = self.estimator.update(phi, y);
        self.caution();
        err
    }

    /// As [`Cautious::update`] with instruments `zeta`.
    pub fn update_instrumental(
        &mut self,
        phi: &SVector<f64, COEFFICIENTS>,
        zeta: &SVector<f64, COEFFICIENTS>,
        y: f64,
    ) -> f64 {
        let err = self.estimator.update_instrumental(phi, zeta, y);
        self.caution();
        err
    }

    fn caution(&mut self) {
        let mut theta = *self.estimator.theta();
        let mut p = *self.estimator.covariance();
        if self.params.pull > 0.0 {
            pull_toward(&mut theta, &mut p, &self.safe, self.params.pull);
        }
        let mut reset = false;
        for j in 0..COEFFICIENTS {
            let (Some(t), Some(s), Some(r)) = (
                theta.get(j).copied(),
                self.safe.get(j).copied(),
                self.params.region.get(j).copied(),
            ) else {
                continue;
            };
            if (t - s).abs() > r * s.abs() || !t.is_finite() {
                if let Some(x) = theta.get_mut(j) {
                    *x = s;
                }
                for k in 0..COEFFICIENTS {
                    let v = if k == j {
                        self.params.reset_variance
                    } else {
                        0.0
                    };
                    if let Some(x) = p.get_mut((j, k)) {
                        *x = v;
                    }
                    if let Some(x) = p.get_mut((k, j)) {
                        *x = v;
                    }
                }
                if let Some(c) = self.counts.get_mut(j) {
                    *c = c.saturating_add(1);
                }
                reset = true;
            }
        }
        if reset && self.params.reset_whole {
            theta = self.safe;
            p = SMatrix::identity() * self.params.reset_variance;
        }
        if (reset || self.params.pull > 0.0) && self.estimator.set(theta, p).is_err() {
            self.estimator.reset_covariance();
        }
    }

    /// The reset counts per parameter.
    pub fn counts(&self) -> &[u32; COEFFICIENTS] {
        &self.counts
    }

    /// Clears the counts (a new observation window).
    pub fn clear_counts(&mut self) {
        self.counts = [0; COEFFICIENTS];
    }

    /// The wrapped estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The wrapped estimator, to set or reset.
    pub fn estimator_mut(&mut self) -> &mut E {
        &mut self.estimator
    }

    /// The settings.
    pub fn params(&self) -> &CautiousParams {
        &self.params
    }

    /// The safe set.
    pub fn safe_set(&self) -> &SVector<f64, COEFFICIENTS> {
        &self.safe
    }

    /// Moves the safe set (after a calibration reset).
    pub fn set_safe_set(&mut self, safe: SVector<f64, COEFFICIENTS>) {
        if safe.iter().all(|s| s.is_finite()) {
            self.safe = safe;
        }
    }
}

/// The sequential minimisation of the cautious cost (eqs 5.50-5.52): for each unit vector
/// `e_j`, `phi_j = Phi e_j / (1/psi + e_j^T Phi e_j)`,
/// `theta += phi_j (theta_s,j - theta_j)`, `Phi = (I - phi_j e_j^T) Phi` (the thesis's
/// equations with weight `psi`; `psi = 1` is eq 5.51 as printed).
pub fn pull_toward<const N: usize>(
    theta: &mut SVector<f64, N>,
    p: &mut SMatrix<f64, N, N>,
    safe: &SVector<f64, N>,
    psi: f64,
) {
    if !(psi.is_finite() && psi > 0.0) {
        return;
    }
    for j in 0..N {
        let col = p.column(j).into_owned();
        let Some(pjj) = col.get(j).copied() else {
            continue;
        };
        let denom = 1.0 / psi + pjj;
        if !(denom.is_finite() && denom > 0.0) {
            continue;
        }
        let gain = col / denom;
        let (Some(s), Some(t)) = (safe.get(j).copied(), theta.get(j).copied()) else {
            continue;
        };
        *theta += gain * (s - t);
        let row = p.row(j).into_owned();
        *p -= gain * row;
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]
    use super::*;
    use itpms_core::estimation::Rls;

    /// One pull with a diagonal covariance is the scalar Bayesian update of each parameter
    /// toward its safe value: `theta + P/(1/psi + P) (s - theta)`, `P psi^-1 / (1/psi + P)`.
    #[test]
    fn pull_matches_the_scalar_closed_form() {
        let mut theta = SVector::<f64, 2>::new(3.0, -1.0);
        let mut p = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::from([2.0, 0.5]));
        let safe = SVector::<f64, 2>::new(1.0, 1.0);
        pull_toward(&mut theta, &mut p, &safe, 4.0);
        let want0 = 3.0 + 2.0 / (0.25 + 2.0) * (1.0 - 3.0);
        let want1 = -1.0 + 0.5 / (0.25 + 0.5) * (1.0 + 1.0);
        assert!((theta[0] - want0).abs() < 1e-12 && (theta[1] - want1).abs() < 1e-12);
        assert!((p[(0, 0)] - 2.0 * 0.25 / 2.25).abs() < 1e-12);
        assert!(p[(0, 1)].abs() < 1e-15);
    }

    #[test]
    fn resets_only_the_parameter_that_left() {
        let safe = SVector::<f64, 6>::repeat(1.0);
        let mut cls = Cautious::new(
            Rls::new(safe, 1.0, 1.0).unwrap(),
            safe,
            CautiousParams::default(),
        )
        .unwrap();
        // Fit theta_1 = 3 with the others exactly at 1.
        let mut phi = SVector::<f64, 6>::zeros();
        phi[1] = 1.0;
        for _ in 0..20 {
            cls.update(&phi, 3.0);
        }
        assert!(cls.counts()[1] >= 1);
        assert_eq!(cls.counts()[0], 0);
        assert!((cls.estimator().theta()[0] - 1.0).abs() < 1e-12);
        assert!(
            CautiousParams {
                region: [0.0; 6],
                ..Default::default()
            }
            .check()
            .is_err()
        );
    }
}
