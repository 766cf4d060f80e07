//! # itpms-uio
//!
//! The unknown input observer of the thesis (5.6, DOMAIN.md 6.6), derived afresh: per
//! corner, a reduced-order observer reconstructs the road under the wheel from the chassis
//! vertical acceleration (and the suspension deflection when the car has it) by inverting
//! the nominal corner; see [`observer`](RoadObserver) for the derivation. A soft tyre
//! leaves its resonance in the reconstruction, which three tests read (a tyre-compliance
//! estimate on the reconstructed input, the variance of the input estimate in the wheel-hop
//! band, the rate of its phase portrait), learned after a reset; two of three decide.
//!
//! The crate is `#![no_std]` with `alloc`.
//!
//! ```
//! use itpms_uio::{ObserverModel, ObserverParams};
//! let m = ObserverModel::new(&ObserverParams::default(), false)?;
//! // The error decays: -ks/Bs (the invariant zero), the drift pole twice, the derivative.
//! let poles = m.error_poles();
//! assert!((poles[0] + 15_000.0 / 1100.0).abs() < 1e-9);
//! assert!(poles.iter().all(|p| *p < 0.0));
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]

extern crate alloc;

mod detector;
mod indicators;
mod observer;

pub use detector::{Uio, UioCorner, UioParams};
pub use indicators::{Bands, IndicatorWindow, WindowIndicators};
pub use observer::{ObserverModel, ObserverParams, RoadEstimate, RoadObserver};
