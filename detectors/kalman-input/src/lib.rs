//! # itpms-kalman-input
//!
//! The enhanced Kalman filter of the thesis (5.5, DOMAIN.md 6.5): per corner, the quarter
//! car with the road displacement as a fifth state (first-order filtered white noise), the
//! steady-state filter from the continuous algebraic Riccati equation
//! ([`itpms_core::estimation::steady_kalman`], which copes with the model's observability condition
//! number of about 1.7e9), and its tyre-deflection estimate `xus - xr` from the chassis
//! acceleration alone; the detector reads the estimate's gain and rate in the wheel-hop band
//! against what it learned after a reset.
//!
//! The crate is `#![no_std]` with `alloc`.
//!
//! ```
//! use itpms_kalman_input::{FilterParams, RoadKalman};
//! // k = 10 rad/s, Rw = 0.01 (k^2 Rw = 1 on the road state), Rv = 0.01.
//! let mut f = RoadKalman::new(&FilterParams::default(), 500.0)?;
//! assert!(f.riccati_residual() < 1e-8);
//! let out = f.step(0.0);
//! assert_eq!(out.tyre_deflection_m, 0.0);
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]

extern crate alloc;

mod detector;
mod filter;

pub use detector::{KalmanCorner, KalmanInput, KalmanInputParams};
pub use filter::{FilterOutput, FilterParams, RoadKalman};
