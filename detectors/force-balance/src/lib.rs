//! # itpms-force-balance
//!
//! Spring and damper faults on cars that measure the ride height at each corner (adaptive
//! dampers, air suspension) and the body's vertical acceleration: no road input needed.
//! With the suspension deflection `d` measured, the sprung mass's force balance is
//! `ms a_s = -ks d - Bs d'`, so `ks/ms` and `Bs/ms` are identifiable per corner. Added load
//! moves both by the same factor, a weak spring only the first, a worn damper only the
//! second (DOMAIN.md 4).
//!
//! Per block of driving (10 s above 20 km/h) and per corner, least squares on
//!
//! `a = -(ks/ms) d - (Bs/ms) d' + c_y a_y + c_x a_x + c_0`
//!
//! with every signal through the same state-variable filter (which also gives `d'`, thesis
//! 5.2.2): the lateral and longitudinal accelerations stand for the load transfer that rolls
//! and pitches the body without accelerating it, the constant for the ride-height sensor's
//! offset. On a car with three body accelerometers (front left, front right, rear centre) the
//! rear centre feels the mean of the rear corners, and one fit takes both rear corners'
//! deflections and rates as regressors. A block whose ratios are uncertain (a smooth road,
//! too little excitation) is left out. A
//! [`SuspensionMonitor`](itpms_core::decision::SuspensionMonitor) per corner learns the two
//! ratios after a reset and tests each block for a spring fault (`ks/Bs` falls), a damper
//! fault (it rises) and added mass (both fall, by the smaller of the two falls).
//!
//! The crate is `#![no_std]` with `alloc`; nothing is allocated per tick.
//!
//! ```
//! use itpms_core::{BodyAccelerometers, Detector};
//! use itpms_force_balance::{ForceBalance, ForceBalanceParams};
//! let d = ForceBalance::new(ForceBalanceParams::default(), BodyAccelerometers::Corners, 0.31)?;
//! assert_eq!(d.name(), "force-balance");
//! assert!(!d.learned());
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]

extern crate alloc;

mod detector;

pub use detector::{ForceBalance, ForceBalanceParams};
