//! # itpms-wheel-speed
//!
//! The wheel-speed detectors of itpms, which need nothing but what every car with ABS puts on
//! its bus (thesis 6.3: "the backbone"):
//!
//! - [`BetaComparator`]: the inflation measure of thesis eq 5.102 against a baseline learned
//!   after reset; sees one deflated tyre or a deflated diagonal pair, not two on one axle,
//!   two on one side or all four (thesis Table 5.11).
//! - [`RadiusDeviation`]: each wheel's rolling radius against the others, learned after a
//!   reset and compensated for cornering, traction slip and load transfer; isolates one to
//!   three deflated tyres, and all four with GPS speed.
//!
//! Both implement [`itpms_core::Detector`] and declare their operating zone: above 30 km/h,
//! no braking or slip control, moderate longitudinal and lateral acceleration.
//!
//! ```
//! use itpms_core::{Detector, PerWheel, Signal, VehicleContext, VehicleSample};
//! use itpms_wheel_speed::RadiusDeviation;
//!
//! let mut detector = RadiusDeviation::new()?;
//! let sample = VehicleSample {
//!     time_s: 1.0,
//!     wheel_speed_radps: PerWheel::splat(Signal::Valid(f64::NAN)),
//!     ..VehicleSample::default()
//! };
//! // A NaN wheel speed is unavailable evidence with a reason, never fault evidence.
//! let e = detector.update(&sample, &VehicleContext::default());
//! assert!(!e.is_available() && e.is_neutral());
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]

extern crate alloc;

mod beta;
mod load_steps;
mod pressure;
mod radius;

pub use beta::{BetaComparator, BetaParams, DIAGONALS, beta, signed_beta};
pub use itpms_core::inputs::{Welford, WheelInputs};
pub use itpms_core::{DrivenAxle, VehicleGeometry};
pub use pressure::PressureCurve;
pub use radius::{RadiusDeviation, RadiusParams};
