//! # itpms-body-mode
//!
//! Spring and damper faults on cars with body accelerometers but no ride height: each
//! corner's body mode from its accelerometer's spectrum (DOMAIN.md 4). The body acceleration
//! over a rough road is the road's input through the corner's suspension, and its
//! autoregressive model has the body mode among its poles:
//! `omega^2 ~ ks/ms` (with the tyre's stiffness in series) and `2 zeta omega ~ Bs/ms`.
//!
//! Per block of driving (40 s above 20 km/h) and per corner, the acceleration goes through an
//! anti-alias filter, is decimated to 20 Hz and fitted by a sixth-order autoregressive model
//! (least squares); the body mode is the least damped of the model's poles between 0.6 and
//! 3 Hz. A pole does not depend on the excitation's level, so the road class (which on
//! ISO 8608 roads scales the input, waviness 2, and leaves its shape) and the speed drop out;
//! what is left of them is measured in the crate's tests. The same [`SuspensionMonitor`](itpms_core::decision::SuspensionMonitor) as
//! the force-balance detector's learns `ln(omega^2)` and `ln(2 zeta omega)` after a reset and
//! tests their difference, `ln(omega / (2 zeta))`, for a spring fault (it falls) and a damper
//! fault (it rises).
//!
//! What it can tell from load: added mass lowers `omega^2` and `2 zeta omega` alike and leaves
//! `omega / (2 zeta)` (`ks/Bs`), so a load change is no spring or damper fault by
//! construction; what the tyre's stiffness in series, the road's colour and the model's order
//! leave of that is measured (the crate's tests and `docs/validation.md`). What it cannot: the
//! mode gives no sensor offset or static sag, so a load that stays is only seen as both proxies
//! falling, and with three body accelerometers (front left, front right, rear centre) the rear
//! corners are not tested (the rear centre feels both).
//!
//! The crate is `#![no_std]` with `alloc`; nothing is allocated per tick.
//!
//! ```
//! use itpms_body_mode::{BodyMode, BodyModeParams};
//! use itpms_core::{BodyAccelerometers, Detector};
//! let d = BodyMode::new(BodyModeParams::default(), BodyAccelerometers::Corners, 0.31)?;
//! assert_eq!(d.name(), "body-mode");
//! assert!(!d.learned());
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]

extern crate alloc;

mod detector;
mod mode;

pub use detector::{AR_ORDER, BodyMode, BodyModeParams};
pub use mode::{Mode, body_mode};
