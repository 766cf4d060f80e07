//! # itpms-dt-rls
//!
//! Discrete-time estimation of the quarter car (thesis 5.2): an ARX model of chassis
//! acceleration from road input, estimated by recursive least squares with a forgetting
//! factor at a chosen sampling rate. Its coefficients are those of the corner's discretised
//! transfer function, which depend on the sampling interval; the corner's modes ten to one
//! apart make the choice of rate a compromise (thesis 5.3), which is why
//! [`itpms-ct-rls`](https://docs.rs/itpms-ct-rls) estimates in continuous time.
#![no_std]
#![cfg_attr(test, allow(clippy::indexing_slicing))]

extern crate alloc;

mod detector;
mod estimator;

pub use detector::{DtCorner, DtParams, DtRls};
pub use estimator::{ArxEstimator, ORDER, PARAMETERS};
