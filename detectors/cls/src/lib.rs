//! # itpms-cls
//!
//! Cautious least squares (thesis 5.4): a recursive estimate of the corner's transfer
//! function is kept inside a safe region around a safe set (the calibrated corner); a
//! parameter that leaves it is reset and counted, and the pattern of the per-parameter reset
//! counts isolates the fault: tyre (a2 a3 a4 b1 b2), spring (a4 b2, a2 a little) or damper
//! (a1 a3 b1), Table 5.9. It runs on recursive least squares or on a Kalman filter on the
//! parameters, and as a bank of Kalman filters each tuned for one fault.
#![no_std]
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::indexing_slicing))]

extern crate alloc;

mod bank;
mod cautious;
mod detector;
mod signature;

pub use bank::{BANK_PARTS, KalmanBank};
pub use cautious::{Cautious, CautiousParams, pull_toward};
pub use detector::{ClsDetector, ClsParams};
pub use signature::{FaultClass, classify, signature};
