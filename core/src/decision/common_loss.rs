//! [`CommonLossBand`]: the loss shared by all four tyres that a per-wheel test forgives. The
//! season's cold takes the same share of air from every tyre (about 1 % of gauge pressure
//! per 2 degC against the reset), and a test that measures each wheel against its own
//! reference sees it on every wheel: a common loss just inside the band that must stay quiet
//! then keeps each wheel's statistic near its decision drift for the tens of hours between
//! resets, and one wheel's crosses. Taking off the fullest tyre's loss while it is inside the
//! band makes such a test see the tyres against each other; past the band it counts in full
//! again, so a loss of all four is still found.

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::wheel::PerWheel;

/// The band of a loss common to all four tyres that is not a fault, as shares of the
/// pressure at the last reset.
///
/// The common loss (the fullest tyre's) is taken off every wheel in full up to `quiet`;
/// from `counted` on, none of it; in between, a linearly falling share of it. A tyre losing
/// air beside three that the cold has taken 8 % from is measured against them. The share
/// is judged on the common loss, not on each wheel's own: how much a pressure change moves
/// a measured quantity differs between the axles, and a wheel that reads the same cold a
/// little larger would otherwise keep less of it forgiven.
///
/// ```
/// use itpms_core::decision::CommonLossBand;
/// let band = CommonLossBand::default(); // 10 % quiet, counted from 13 %
/// // All four 8 % low: nothing is left on any of them; a tyre 22 % low beside them is
/// // measured against them, 14 %.
/// assert_eq!(band.forgiven(0.08), 0.08);
/// // Half-way through the band, half of the common loss is forgiven.
/// assert!((band.forgiven(0.115) - 0.0575).abs() < 1e-12);
/// // All four 20 % low: counted against the reset.
/// assert_eq!(band.forgiven(0.20), 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CommonLossBand {
    /// Up to this the common loss is forgiven in full (0.10: the 10 % within which no
    /// deflation may be warned).
    pub quiet: f64,
    /// From this common loss on nothing is forgiven (0.13: below the 15 % at which every
    /// pattern must be found, by about the scatter of a smoothed loss, so that a loss of
    /// all four at 15 % is counted in full).
    pub counted: f64,
}

impl Default for CommonLossBand {
    fn default() -> Self {
        CommonLossBand {
            quiet: 0.10,
            counted: 0.13,
        }
    }
}

impl CommonLossBand {
    /// Nothing forgiven: every loss counts against the reset.
    pub const NONE: CommonLossBand = CommonLossBand {
        quiet: 0.0,
        counted: 0.0,
    };

    /// Checks the band, naming the field (as a detector's `common_loss` parameter).
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("common_loss.quiet", self.quiet, 0.0, 0.5)?;
        Error::check_range("common_loss.counted", self.counted, self.quiet, 0.5)?;
        Ok(())
    }

    /// The loss common to all four tyres given each one's `losses`: the smallest, none
    /// (0) below zero or while a wheel has none (not finite).
    pub fn common_of(losses: &PerWheel<f64>) -> f64 {
        losses
            .iter()
            .try_fold(f64::INFINITY, |m, (_, &l)| l.is_finite().then(|| m.min(l)))
            .map_or(0.0, |m| m.max(0.0))
    }

    /// The share of a `common` loss that is forgiven: 1 up to `quiet`, 0 from `counted`,
    /// linear between (0 for NaN).
    pub fn share(&self, common: f64) -> f64 {
        if common.is_nan() {
            return 0.0;
        }
        if common <= self.quiet {
            return if self.counted > 0.0 { 1.0 } else { 0.0 };
        }
        if common >= self.counted {
            return 0.0;
        }
        (self.counted - common) / (self.counted - self.quiet)
    }

    /// The loss taken off every wheel's measured loss: the `common` loss (the fullest
    /// tyre's, negative taken as none) times its [`share`](Self::share). Zero for
    /// non-finite input.
    pub fn forgiven(&self, common: f64) -> f64 {
        let c = common.max(0.0);
        let x = c * self.share(c);
        if x.is_finite() { x } else { 0.0 }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_share_falls_linearly_through_the_band() {
        let band = CommonLossBand::default();
        assert_eq!(band.share(-0.05), 1.0);
        assert_eq!(band.share(0.10), 1.0);
        assert!((band.share(0.11) - 2.0 / 3.0).abs() < 1e-12);
        assert!((band.share(0.125) - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(band.share(0.13), 0.0);
        assert_eq!(band.share(0.30), 0.0);
        assert_eq!(band.share(f64::NAN), 0.0);
        assert_eq!(CommonLossBand::NONE.share(0.0), 0.0);
        assert_eq!(CommonLossBand::NONE.forgiven(0.08), 0.0);
    }

    #[test]
    fn the_common_loss_is_the_fullest_tyres() {
        let of = |fl, fr, rl, rr| CommonLossBand::common_of(&PerWheel::new(fl, fr, rl, rr));
        assert_eq!(of(0.08, 0.09, 0.07, 0.2), 0.07);
        assert_eq!(of(0.08, -0.01, 0.07, 0.2), 0.0);
        assert_eq!(of(0.08, f64::NAN, 0.07, 0.2), 0.0);
    }

    #[test]
    fn a_band_out_of_order_is_refused() {
        assert!(CommonLossBand::default().check().is_ok());
        let reversed = CommonLossBand {
            quiet: 0.15,
            counted: 0.10,
        };
        assert!(reversed.check().is_err());
        let nan = CommonLossBand {
            quiet: f64::NAN,
            counted: 0.1,
        };
        assert!(nan.check().is_err());
    }

    proptest! {
        /// What is forgiven is never more than the common loss, and nothing past the band.
        #[test]
        fn what_is_forgiven_is_bounded(common in -0.1f64..0.5) {
            let band = CommonLossBand::default();
            let f = band.forgiven(common);
            prop_assert!((0.0..=common.max(0.0) + 1e-12).contains(&f));
            if common >= band.counted {
                prop_assert_eq!(f, 0.0);
            }
        }

        /// What is left of a loss of all four never falls as the loss grows: the forgiving
        /// cannot turn a larger common loss into a smaller one.
        #[test]
        fn a_larger_common_loss_is_never_less(a in 0.0f64..0.4, b in 0.0f64..0.4) {
            let band = CommonLossBand::default();
            let (a, b) = (a.min(b), a.max(b));
            prop_assert!(a - band.forgiven(a) <= b - band.forgiven(b) + 1e-12);
        }
    }
}
