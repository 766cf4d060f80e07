//! # itpms-wheel-spectrum
//!
//! The torsional resonance of each wheel from the high-rate wheel-speed signal (DOMAIN.md 5,
//! thesis 2.2.3): the tyre belt and the rim form a torsional oscillator excited by the road,
//! whose resonance (tens of Hz) falls with pressure. It sees every tyre on its own, so it sees
//! all four deflating at once, without GPS.
//!
//! Per wheel the detector brings the ABS ECU's high-rate wheel speed down to about four times
//! the band's top frequency (a fourth-order Butterworth anti-alias low pass, then 250 Hz from
//! 1 kHz for the default 28-68 Hz band: a quarter of the filter-bank work), high-passes it,
//! takes its power spectrum on fixed bins with a Goertzel filter bank (Hann-windowed blocks,
//! constant memory, no FFT, nothing allocated after construction), averages the blocks of a
//! window, and reads the resonance off the peak, located by the least-squares parabola
//! through the log powers within 4 Hz of it (the resonance is several hertz wide: a third
//! less scatter than three bins give). The peak rises with speed by a slope of the car's own
//! (0.017-0.073 Hz per m/s over the fleet), learned common to the four wheels in the first
//! two hours after a reset; each estimate is taken to its reference's speed. After a reset
//! it learns each wheel's reference resonance, from the estimates that agree with the other
//! wheels' of the same window (the four tyres share one mode; a lightly excited wheel's
//! spectrum peaks near the band's edges now and then); then each window's drop from the
//! reference gives deflation evidence, as the log-likelihood ratio of a Gaussian with a
//! share of spurious peaks, so that no single window weighs much.
//!
//! Its zone is 40-140 km/h: above, the rotation harmonics of the encoder's tooth errors reach
//! the resonance band; below, excitation and tooth rate are low.
//!
//! ```
//! use itpms_core::{Detector, VehicleContext, VehicleSample};
//! use itpms_wheel_spectrum::WheelSpectrum;
//!
//! let mut d = WheelSpectrum::new()?;
//! // A car without the high-rate signal: unavailable, with a reason.
//! let e = d.update(&VehicleSample::default(), &VehicleContext::default());
//! assert!(!e.is_available() && e.is_neutral());
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]

extern crate alloc;

mod detector;
mod speed_slope;

pub use detector::{SpectrumParams, WheelSpectrum};
pub use itpms_core::dsp::Biquad;
pub use itpms_core::dsp::GoertzelBank;
