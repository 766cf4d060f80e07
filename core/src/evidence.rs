//! [`Evidence`]: what one detector tells the supervisor in one tick.

use core::fmt;
use core::ops::{Index, IndexMut};

use serde::{Deserialize, Serialize};

use crate::signal::SignalId;
use crate::wheel::{PerWheel, Wheel};

/// A per-wheel hypothesis that evidence speaks for (positive) or against (negative).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hypothesis {
    /// The tyre has lost pressure (lower vertical stiffness, smaller rolling radius).
    Deflation,
    /// The suspension spring at this corner is weaker.
    Spring,
    /// The damper at this corner is weaker.
    Damper,
    /// This corner carries more load than at the reset: not a fault, but it mimics deflation
    /// in radius methods, so it is evidence against [`Hypothesis::Deflation`].
    LoadIncrease,
}

impl Hypothesis {
    /// Number of hypotheses.
    pub const COUNT: usize = 4;
    /// Every hypothesis in index order.
    pub const ALL: [Hypothesis; Self::COUNT] = [
        Hypothesis::Deflation,
        Hypothesis::Spring,
        Hypothesis::Damper,
        Hypothesis::LoadIncrease,
    ];
}

/// One value per [`Hypothesis`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ByHypothesis<T>(pub [T; Hypothesis::COUNT]);

impl<T> Index<Hypothesis> for ByHypothesis<T> {
    type Output = T;
    fn index(&self, h: Hypothesis) -> &T {
        let [deflation, spring, damper, load] = &self.0;
        match h {
            Hypothesis::Deflation => deflation,
            Hypothesis::Spring => spring,
            Hypothesis::Damper => damper,
            Hypothesis::LoadIncrease => load,
        }
    }
}

impl<T> IndexMut<Hypothesis> for ByHypothesis<T> {
    fn index_mut(&mut self, h: Hypothesis) -> &mut T {
        let [deflation, spring, damper, load] = &mut self.0;
        match h {
            Hypothesis::Deflation => deflation,
            Hypothesis::Spring => spring,
            Hypothesis::Damper => damper,
            Hypothesis::LoadIncrease => load,
        }
    }
}

/// Why a detector gives no usable evidence this tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unavailable {
    /// A required signal is not fitted.
    MissingSignal(SignalId),
    /// A required signal is flagged invalid, NaN or infinite.
    InvalidSignal(SignalId),
    /// A required signal has not been refreshed within its timeout.
    StaleSignal(SignalId),
    /// The timestamp did not advance (repeated or going backwards).
    TimeNotIncreasing,
    /// The time step is implausibly large (a gap in the data).
    TimeGap,
    /// The detector is still learning its reference after a reset.
    Learning,
    /// The driving gives too little excitation (smooth road, standstill).
    InsufficientExcitation,
    /// The driving is outside the conditions the method tolerates (braking, slip, cornering).
    OutsideConditions,
}

impl fmt::Display for Unavailable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Unavailable::MissingSignal(s) => write!(f, "signal {s} is not available"),
            Unavailable::InvalidSignal(s) => write!(f, "signal {s} is invalid or not finite"),
            Unavailable::StaleSignal(s) => write!(f, "signal {s} is stale"),
            Unavailable::TimeNotIncreasing => f.write_str("timestamp did not increase"),
            Unavailable::TimeGap => f.write_str("gap in the data"),
            Unavailable::Learning => f.write_str("learning the reference after a reset"),
            Unavailable::InsufficientExcitation => f.write_str("too little excitation"),
            Unavailable::OutsideConditions => {
                f.write_str("driving outside the method's conditions")
            }
        }
    }
}

/// An estimate of how large a change is, as a relative change of the physical quantity the
/// hypothesis concerns (pressure for deflation, stiffness or damping for the suspension, the
/// corner's load for a load increase): -0.2 means 20 % less.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Magnitude {
    /// The estimated relative change.
    pub relative_change: f64,
    /// Its standard deviation.
    pub sd: f64,
}

/// The evidence level at which a detector alone would decide. Detectors scale the increments
/// they put into [`Evidence`] so that a CUSUM of them reaching this level
/// means what their own decision means (a detector whose own CUSUM threshold is `h` emits
/// `llr * DECISION_LEVEL / h`), so that the supervisor adds evidence of one scale; it is the
/// default threshold of the supervisor's weighted-sum fusion.
pub const DECISION_LEVEL: f64 = 12.0;

/// What a detector reports each tick.
///
/// `llr` holds per wheel and hypothesis a log-likelihood-ratio increment for "changed" against
/// "nominal", so evidence from different detectors and ticks adds; detectors scale it so that
/// accumulated evidence of [`DECISION_LEVEL`] means what their own
/// decision means. An unavailable evidence has
/// every increment zero, quality zero and a reason.
///
/// ```
/// use itpms_core::{Evidence, Hypothesis, Unavailable, Wheel};
/// let mut e = Evidence::available(0.8);
/// e.add(Wheel::FL, Hypothesis::Deflation, 0.3);
/// assert_eq!(e.llr(Wheel::FL, Hypothesis::Deflation), 0.3);
/// let none = Evidence::unavailable(Unavailable::TimeNotIncreasing);
/// assert!(!none.is_available() && none.is_neutral());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evidence {
    /// `None` when available; otherwise why not.
    pub unavailable: Option<Unavailable>,
    /// The detector's own quality this tick in [0, 1] (excitation, convergence).
    pub quality: f64,
    /// Log-likelihood-ratio increments per wheel and hypothesis.
    pub llr: PerWheel<ByHypothesis<f64>>,
    /// Optional magnitude estimates per wheel and hypothesis.
    pub magnitude: PerWheel<ByHypothesis<Option<Magnitude>>>,
}

impl Evidence {
    /// Available evidence with the given quality (clamped to [0, 1], NaN -> 0) and no
    /// increments yet.
    pub fn available(quality: f64) -> Self {
        Evidence {
            unavailable: None,
            quality: if quality.is_nan() {
                0.0
            } else {
                quality.clamp(0.0, 1.0)
            },
            llr: PerWheel::default(),
            magnitude: PerWheel::default(),
        }
    }

    /// Unavailable evidence with a reason.
    pub fn unavailable(reason: Unavailable) -> Self {
        Evidence {
            unavailable: Some(reason),
            ..Evidence::available(0.0)
        }
    }

    /// Whether the evidence is available.
    pub fn is_available(&self) -> bool {
        self.unavailable.is_none()
    }

    /// Whether every increment is zero.
    pub fn is_neutral(&self) -> bool {
        self.llr.iter().all(|(_, h)| h.0.iter().all(|&x| x == 0.0))
    }

    /// Whether a magnitude is given for any wheel and hypothesis.
    pub fn has_magnitude(&self) -> bool {
        self.magnitude
            .iter()
            .any(|(_, h)| h.0.iter().any(Option::is_some))
    }

    /// The increment for `wheel` and `hypothesis`.
    pub fn llr(&self, wheel: Wheel, hypothesis: Hypothesis) -> f64 {
        self.llr[wheel][hypothesis]
    }

    /// Adds `increment` for `wheel` and `hypothesis`; a non-finite increment is ignored, so
    /// evidence never carries NaN.
    pub fn add(&mut self, wheel: Wheel, hypothesis: Hypothesis, increment: f64) {
        if increment.is_finite() {
            self.llr[wheel][hypothesis] += increment;
        }
    }

    /// Sets the magnitude estimate for `wheel` and `hypothesis` (ignored unless finite).
    pub fn set_magnitude(&mut self, wheel: Wheel, hypothesis: Hypothesis, magnitude: Magnitude) {
        if magnitude.relative_change.is_finite() && magnitude.sd.is_finite() {
            self.magnitude[wheel][hypothesis] = Some(magnitude);
        }
    }

    /// The same evidence seen in a left-right mirror.
    pub fn mirrored_left_right(&self) -> Self {
        Evidence {
            llr: self.llr.mirrored_left_right(),
            magnitude: self.magnitude.mirrored_left_right(),
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_increments_are_ignored() {
        let mut e = Evidence::available(f64::NAN);
        assert_eq!(e.quality, 0.0);
        e.add(Wheel::RR, Hypothesis::Spring, f64::NAN);
        e.add(Wheel::RR, Hypothesis::Spring, f64::INFINITY);
        assert!(e.is_neutral());
        e.add(Wheel::RR, Hypothesis::Spring, -1.0);
        assert_eq!(
            e.mirrored_left_right().llr(Wheel::RL, Hypothesis::Spring),
            -1.0
        );
        for h in Hypothesis::ALL {
            let mut b = ByHypothesis([0.0; 4]);
            b[h] = 1.0;
            assert_eq!(b[h], 1.0);
        }
    }
}
