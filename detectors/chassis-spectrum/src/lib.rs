//! # itpms-chassis-spectrum
//!
//! A soft tyre lowers each corner's wheel-hop resonance, and the chassis above the corner
//! feels it (thesis 3.1.1, DOMAIN.md 6.7). This detector needs only the per-corner chassis
//! vertical accelerometers some cars carry for their adaptive dampers: no road input, no
//! model of the car. Per corner it takes the power spectrum of the wheel-hop band, normalised
//! to unit band power so that the road's roughness and the speed drop out, and tests its
//! centroid against the one learned after a reset; the thesis's bin-wise squared difference
//! (eq 3.2) against the learned spectrum is reported with each window.
//!
//! The crate is `#![no_std]` with `alloc` (a Goertzel bank, not an FFT; nothing allocated
//! after construction).
//!
//! ```
//! use itpms_chassis_spectrum::ChassisSpectrumParams;
//! let p = ChassisSpectrumParams::default();
//! assert_eq!(p.bins, 26);
//! // A -13 % tyre stiffness lowers the wheel hop about 6 % (ks / kt = 0.075).
//! assert!((p.stiffness_change(-0.06) + 0.13).abs() < 0.01);
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]

extern crate alloc;

mod detector;

pub use detector::{ChassisCorner, ChassisSpectrum, ChassisSpectrumParams, WindowStats};
