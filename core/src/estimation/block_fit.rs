//! [`BlockFit`]: least squares over one block of samples, from normal equations accumulated
//! sample by sample (nothing allocated), with the estimate's standard errors.

use nalgebra::{SMatrix, SVector};

/// The least-squares fit of `y = phi' theta + e` over the samples of one block.
///
/// ```
/// use itpms_core::estimation::BlockFit;
/// let mut fit = BlockFit::<2>::new();
/// for k in 0..200 {
///     let x = (k as f64 * 0.37).sin();
///     fit.add(&[x, 1.0], 3.0 * x - 0.5 + 0.01 * (k as f64 * 1.3).cos());
/// }
/// let est = fit.solve(1.0).unwrap();
/// assert!((est.theta[0] - 3.0).abs() < 0.01 && (est.theta[1] + 0.5).abs() < 0.01);
/// assert!(est.sd[0] > 0.0 && est.sd[0] < 0.01);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockFit<const N: usize> {
    info: SMatrix<f64, N, N>,
    cross: SVector<f64, N>,
    yy: f64,
    n: u64,
}

/// A block's estimate: the parameters and their standard errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<const N: usize> {
    /// The parameters.
    pub theta: [f64; N],
    /// Their standard errors (with the samples' correlation taken into account).
    pub sd: [f64; N],
    /// The residual's standard deviation.
    pub residual_sd: f64,
    /// Samples in the block.
    pub samples: u64,
}

impl<const N: usize> Default for BlockFit<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> BlockFit<N> {
    /// An empty block.
    pub fn new() -> Self {
        BlockFit {
            info: SMatrix::zeros(),
            cross: SVector::zeros(),
            yy: 0.0,
            n: 0,
        }
    }

    /// Adds one sample; one with a non-finite value is left out.
    #[inline]
    pub fn add(&mut self, phi: &[f64; N], y: f64) {
        if !(y.is_finite() && phi.iter().all(|v| v.is_finite())) {
            return;
        }
        let p = SVector::<f64, N>::from_column_slice(phi);
        // The lower triangle only; mirrored when solved.
        for j in 0..N {
            for i in j..N {
                if let (Some(m), Some(&a), Some(&b)) =
                    (self.info.get_mut((i, j)), p.get(i), p.get(j))
                {
                    *m += a * b;
                }
            }
        }
        self.cross += p * y;
        self.yy += y * y;
        self.n += 1;
    }

    /// Samples added.
    pub fn samples(&self) -> u64 {
        self.n
    }

    /// Empties the block.
    pub fn clear(&mut self) {
        *self = Self::new();
    }

    /// The least-squares estimate, its standard errors inflated by `correlation` (the
    /// number of successive samples that count as one: filtered signals are correlated
    /// over the filter's memory); `None` when there are too few samples or the regressors
    /// are (nearly) collinear.
    pub fn solve(&self, correlation: f64) -> Option<Estimate<N>> {
        if self.n <= 2 * N as u64 {
            return None;
        }
        let mut info = self.info;
        for j in 0..N {
            for i in (j + 1)..N {
                let v = info.get((i, j)).copied()?;
                *info.get_mut((j, i))? = v;
            }
        }
        let chol = info.cholesky()?;
        let theta = chol.solve(&self.cross);
        // Residual sum of squares from the normal equations, never below 0.
        let rss = (self.yy - theta.dot(&self.cross)).max(0.0);
        let dof = (self.n - N as u64) as f64;
        let residual_var = rss / dof;
        let inverse = chol.inverse();
        let inflation = correlation.max(1.0);
        let mut out = Estimate {
            theta: [0.0; N],
            sd: [0.0; N],
            residual_sd: libm::sqrt(residual_var),
            samples: self.n,
        };
        for i in 0..N {
            let t = theta.get(i).copied()?;
            let var = inverse.get((i, i)).copied()? * residual_var * inflation;
            if !(t.is_finite() && var.is_finite()) {
                return None;
            }
            *out.theta.get_mut(i)? = t;
            *out.sd.get_mut(i)? = libm::sqrt(var.max(0.0));
        }
        Some(out)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn too_few_or_collinear_samples_give_nothing() {
        let mut fit = BlockFit::<2>::new();
        for k in 0..3 {
            fit.add(&[k as f64, 1.0], k as f64);
        }
        assert!(fit.solve(1.0).is_none());
        let mut fit = BlockFit::<2>::new();
        for k in 0..100 {
            fit.add(&[k as f64, 2.0 * k as f64], 1.0);
        }
        assert!(fit.solve(1.0).is_none());
        let mut fit = BlockFit::<1>::new();
        fit.add(&[f64::NAN], 1.0);
        assert_eq!(fit.samples(), 0);
    }

    #[test]
    fn the_standard_error_is_the_textbook_one() {
        // y = b x + e with x = +-1 alternating and e = +-s: var(b) = s^2 / n exactly (the
        // residual's variance is s^2 n / (n - 1)).
        let n = 1000;
        let s = 0.1;
        let mut fit = BlockFit::<1>::new();
        for k in 0..n {
            let x = if k % 2 == 0 { 1.0 } else { -1.0 };
            let e = if k % 4 < 2 { s } else { -s };
            fit.add(&[x], 2.0 * x + e);
        }
        let est = fit.solve(4.0).unwrap();
        assert!((est.theta[0] - 2.0).abs() < 1e-9);
        let expected = (s * s * n as f64 / (n as f64 - 1.0) / n as f64 * 4.0).sqrt();
        assert!((est.sd[0] - expected).abs() < 1e-9 * expected, "{est:?}");
    }

    proptest! {
        #[test]
        fn noise_free_data_are_fitted_exactly(
            a in -100.0..100.0f64, b in -10.0..10.0f64, c in -1.0..1.0f64,
        ) {
            let mut fit = BlockFit::<3>::new();
            for k in 0..300 {
                let t = k as f64 * 0.01;
                let x = (7.0 * t).sin();
                let z = (2.3 * t).cos();
                fit.add(&[x, z, 1.0], a * x + b * z + c);
            }
            let est = fit.solve(1.0).unwrap();
            prop_assert!((est.theta[0] - a).abs() < 1e-6 * (1.0 + a.abs()));
            prop_assert!((est.theta[1] - b).abs() < 1e-6 * (1.0 + b.abs()));
            prop_assert!((est.theta[2] - c).abs() < 1e-6);
        }
    }
}
