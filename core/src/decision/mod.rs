//! Decision statistics detectors make their own decisions with: Page's CUSUM on
//! log-likelihood-ratio increments, the Gaussian mean-shift increment, and the shift test
//! that learns a block indicator after a reset and then tests it for a one-sided shift.
//!
//! The scale every detector's evidence is put on, [`DECISION_LEVEL`](crate::DECISION_LEVEL),
//! is part of the vocabulary at the crate root.

mod cusum;
mod shift_test;

pub use cusum::{Cusum, gaussian_shift_llr};
pub use shift_test::{Direction, SHIFT_TEST_PARTS, ShiftParams, ShiftTest};
