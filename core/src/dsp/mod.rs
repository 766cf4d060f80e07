//! Signal processing: filter sections, sampling-rate reduction and spectra on fixed bins,
//! each in constant memory and without allocation after construction.
//!
//! - [`Biquad`] and [`BandPass`]: Butterworth second-order sections;
//! - [`Decimator`]: a linear-phase FIR anti-alias low pass evaluated at the kept samples;
//! - [`GoertzelBank`]: the power spectrum on fixed bins, block by block, Hann windowed.

mod biquad;
mod decimator;
mod goertzel;

pub use biquad::{BandPass, Biquad};
pub use decimator::Decimator;
pub use goertzel::GoertzelBank;
