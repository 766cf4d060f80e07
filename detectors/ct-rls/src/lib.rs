//! # itpms-ct-rls
//!
//! Continuous-time estimation of the quarter car's transfer function from road input and
//! chassis acceleration (thesis 5.2.2, 5.3): Young's state-variable filter gives filtered
//! derivatives of both signals, in which the differential equation of the corner is a linear
//! regression, and recursive least squares estimates its six coefficients. Unlike a
//! discrete-time model, the coefficients do not depend on the sampling interval, and the
//! corner's two modes (1 and 11 Hz) are estimated equally well.
#![no_std]

extern crate alloc;

mod detector;
mod estimator;

pub use detector::{CtCorner, CtParams, CtRls};
pub use estimator::{CtEstimator, Method};
