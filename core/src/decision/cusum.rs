//! [`Cusum`]: Page's one-sided CUSUM on log-likelihood-ratio increments, and the Gaussian
//! mean-shift increment it usually sums ([`gaussian_shift_llr`]), also with a share of
//! outliers ([`contaminated_shift_llr`]).

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Log-likelihood ratio of one measurement `x` with noise sd `sigma` for a mean shift to
/// `shift` against mean 0: `(shift x - shift^2 / 2) / sigma^2`. Zero for non-finite input
/// or a non-positive `sigma`.
///
/// ```
/// use itpms_core::decision::gaussian_shift_llr;
/// assert_eq!(gaussian_shift_llr(0.5, 1.0, 1.0), 0.0); // half-way: no preference
/// assert!(gaussian_shift_llr(1.0, 1.0, 1.0) > 0.0);
/// assert_eq!(gaussian_shift_llr(f64::NAN, 1.0, 1.0), 0.0);
/// ```
pub fn gaussian_shift_llr(x: f64, shift: f64, sigma: f64) -> f64 {
    let v = (shift * x - 0.5 * shift * shift) / (sigma * sigma);
    if v.is_finite() && sigma > 0.0 { v } else { 0.0 }
}

/// Log-likelihood ratio of one measurement `x` for a mean shift to `shift` against mean 0,
/// when the measurement is Gaussian with sd `sigma` but for outliers spread with density
/// `outlier_density` (per unit of `x`, the same under both hypotheses):
/// `ln((N(x; shift, sigma) + d) / (N(x; 0, sigma) + d))`. An outlier far from both means
/// weighs nearly nothing, and no single measurement weighs more than
/// `ln(1 + 1 / (sigma sqrt(2 pi) d))` either way, where the Gaussian ratio grows without
/// bound; near the two means it is the Gaussian ratio. `outlier_density` 0 gives
/// [`gaussian_shift_llr`]. Zero for non-finite input, a non-positive `sigma` or a negative
/// density.
///
/// ```
/// use itpms_core::decision::{contaminated_shift_llr, gaussian_shift_llr};
/// assert_eq!(contaminated_shift_llr(0.5, 1.0, 1.0, 0.01), 0.0); // half-way
/// // Far out, a Gaussian measurement would decide alone; with outliers it weighs little.
/// assert!(gaussian_shift_llr(8.0, 1.0, 1.0) > 7.0);
/// assert!(contaminated_shift_llr(8.0, 1.0, 1.0, 0.01) < 0.1);
/// ```
pub fn contaminated_shift_llr(x: f64, shift: f64, sigma: f64, outlier_density: f64) -> f64 {
    if outlier_density == 0.0 {
        return gaussian_shift_llr(x, shift, sigma);
    }
    if !(x.is_finite() && shift.is_finite() && sigma > 0.0 && outlier_density > 0.0) {
        return 0.0;
    }
    // ln(N + d) from ln N, without underflow: max + ln(1 + e^-|difference|).
    let ln_d = libm::log(outlier_density);
    let ln_norm = -libm::log(sigma * libm::sqrt(2.0 * core::f64::consts::PI));
    let ln_plus_d = |z: f64| {
        let ln_n = ln_norm - 0.5 * z * z;
        ln_n.max(ln_d) + libm::log1p(libm::exp(-libm::fabs(ln_n - ln_d)))
    };
    let v = ln_plus_d((x - shift) / sigma) - ln_plus_d(x / sigma);
    if v.is_finite() { v } else { 0.0 }
}

/// Page's one-sided CUSUM: `S = max(0, S + increment)`, alarm when `S >= threshold`, with
/// the time the statistic last left zero (the estimated change time).
///
/// ```
/// use itpms_core::decision::Cusum;
/// let mut c = Cusum::new(5.0)?;
/// for t in 0..10 {
///     c.update(-1.0, t as f64); // nominal: stays at zero
/// }
/// assert_eq!(c.statistic(), 0.0);
/// let mut alarm_at = None;
/// for t in 10..20 {
///     if c.update(1.0, t as f64) && alarm_at.is_none() {
///         alarm_at = Some(t);
///     }
/// }
/// assert_eq!(alarm_at, Some(14));
/// assert_eq!(c.change_time_s(), 10.0);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cusum {
    threshold: f64,
    statistic: f64,
    change_time_s: f64,
}

impl Cusum {
    /// A CUSUM with a positive, finite threshold.
    pub fn new(threshold: f64) -> Result<Self, Error> {
        Error::check_positive("cusum_threshold", threshold)?;
        Ok(Cusum {
            threshold,
            statistic: 0.0,
            change_time_s: f64::NAN,
        })
    }

    /// Adds an increment observed at `time_s` (non-finite increments are ignored) and
    /// returns whether the statistic is at or above the threshold.
    pub fn update(&mut self, increment: f64, time_s: f64) -> bool {
        if increment.is_finite() {
            if self.statistic == 0.0 && increment > 0.0 {
                self.change_time_s = time_s;
            }
            self.statistic = (self.statistic + increment).max(0.0);
        }
        self.alarm()
    }

    /// Whether the statistic is at or above the threshold.
    pub fn alarm(&self) -> bool {
        self.statistic >= self.threshold
    }

    /// The statistic.
    pub fn statistic(&self) -> f64 {
        self.statistic
    }

    /// The threshold.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// When the statistic last left zero, s (NaN before).
    pub fn change_time_s(&self) -> f64 {
        self.change_time_s
    }

    /// Back to zero.
    pub fn reset(&mut self) {
        self.statistic = 0.0;
        self.change_time_s = f64::NAN;
    }

    /// Restores the statistic and change time (from a snapshot); refuses non-finite or
    /// negative statistics.
    pub fn restore(&mut self, statistic: f64, change_time_s: f64) -> Result<(), Error> {
        if !(statistic.is_finite() && statistic >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "cusum_statistic",
                value: statistic,
                reason: "must be finite and not negative",
            });
        }
        self.statistic = statistic;
        self.change_time_s = change_time_s;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_contaminated_ratio_is_the_gaussian_near_the_means_and_bounded_far_out() {
        let (shift, sigma, d) = (1.2, 0.6, 0.05 / 7.4);
        let bound = libm::log1p(1.0 / (sigma * libm::sqrt(2.0 * core::f64::consts::PI) * d));
        for i in -400..=400 {
            let x = f64::from(i) * 0.05;
            let v = contaminated_shift_llr(x, shift, sigma, d);
            // Symmetric about half the shift, bounded, and as the Gaussian at the means.
            let mirrored = contaminated_shift_llr(shift - x, shift, sigma, d);
            assert!((v + mirrored).abs() < 1e-9, "{x}: {v} {mirrored}");
            assert!(v.abs() <= bound + 1e-12, "{x}: {v} > {bound}");
            assert_eq!(
                contaminated_shift_llr(x, shift, sigma, 0.0),
                gaussian_shift_llr(x, shift, sigma)
            );
            let tiny = contaminated_shift_llr(x, shift, sigma, 1e-300);
            if x.abs() < 3.0 {
                assert!(
                    (tiny - gaussian_shift_llr(x, shift, sigma)).abs() < 1e-9,
                    "{x}"
                );
            }
        }
        // At the shift: ln((N(0) + d) / (N(shift) + d)) by hand.
        let n =
            |z: f64| libm::exp(-0.5 * z * z) / (sigma * libm::sqrt(2.0 * core::f64::consts::PI));
        let by_hand = libm::log((n(0.0) + d) / (n(shift / sigma) + d));
        assert!((contaminated_shift_llr(shift, shift, sigma, d) - by_hand).abs() < 1e-12);
        for bad in [f64::NAN, f64::INFINITY] {
            assert_eq!(contaminated_shift_llr(bad, shift, sigma, d), 0.0);
        }
        assert_eq!(contaminated_shift_llr(1.0, shift, 0.0, d), 0.0);
        assert_eq!(contaminated_shift_llr(1.0, shift, sigma, -1.0), 0.0);
    }

    #[test]
    fn cusum_ignores_nan_and_rejects_bad_threshold() {
        let mut c = Cusum::new(1.0).unwrap();
        assert!(!c.update(f64::NAN, 0.0));
        assert!(!c.update(f64::INFINITY, 0.0));
        assert!(c.update(1.0, 1.0));
        c.reset();
        assert!(!c.alarm());
        assert!(Cusum::new(0.0).is_err());
        assert!(Cusum::new(f64::NAN).is_err());
        assert!(c.restore(-1.0, 0.0).is_err());
    }

    /// Closed form: with increments +d the alarm comes after ceil(h/d) steps.
    #[test]
    fn detection_delay_matches_closed_form() {
        for (h, d) in [(10.0, 0.3), (50.0, 2.5), (7.0, 7.0)] {
            let mut c = Cusum::new(h).unwrap();
            let mut n = 0;
            while !c.update(d, n as f64) {
                n += 1;
            }
            assert_eq!(n + 1, (h / d).ceil() as usize);
        }
    }

    #[test]
    fn gaussian_llr_closed_form() {
        // x = shift: LLR = shift^2 / (2 sigma^2).
        assert!((gaussian_shift_llr(2.0, 2.0, 0.5) - 8.0).abs() < 1e-12);
        assert_eq!(gaussian_shift_llr(1.0, 1.0, 0.0), 0.0);
    }
}
