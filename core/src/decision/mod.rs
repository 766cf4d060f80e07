//! Decision statistics detectors make their own decisions with: Page's CUSUM on
//! log-likelihood-ratio increments, the Gaussian mean-shift increment, and the shift test
//! that learns a block indicator after a reset and then tests it for a one-sided shift; and
//! the band of a loss common to all four tyres that per-wheel tests forgive
//! ([`CommonLossBand`]).
//!
//! The scale every detector's evidence is put on, [`DECISION_LEVEL`](crate::DECISION_LEVEL),
//! is part of the vocabulary at the crate root.

mod common_loss;
mod cusum;
mod learned;
mod shift_test;
mod suspension;

pub use common_loss::CommonLossBand;

pub use cusum::{Cusum, contaminated_shift_llr, gaussian_shift_llr};
pub use learned::LearnedTests;
pub use shift_test::{Direction, SHIFT_TEST_PARTS, ShiftParams, ShiftTest};
pub use suspension::{
    MonitorSettings, SUSPENSION_MONITOR_PARTS, SUSPENSION_TESTED, SuspensionMonitor,
    SuspensionMonitors,
};
