//! # itpms-core
//!
//! The vocabulary of itpms, an indirect tyre-pressure and suspension fault detection library:
//! wheels and per-wheel data, the [`VehicleSample`] a vehicle bus delivers each tick, the
//! [`VehicleContext`] the supervisor estimates, the [`OperatingZone`] in which each detector
//! can be trusted, the object-safe [`Detector`] trait with its [`Evidence`], the fused
//! [`Diagnosis`], errors with a portable [`ErrorKind`], and the vehicle [`model`]s
//! (quarter car, tyre).
//!
//! The crate is `#![no_std]` with `alloc`; the default `std` feature adds `std` integration
//! of its dependencies. Nothing here panics on any input: NaN and infinities are data.
//!
//! ```
//! use itpms_core::model::QuarterCarParams;
//! use itpms_core::{PerWheel, Wheel};
//!
//! // The thesis's corner (Table 4.1) and its wheel-hop pole.
//! let car = QuarterCarParams::default().check()?;
//! let hop_hz = car.poles()?[0].norm() / (2.0 * core::f64::consts::PI);
//! assert!(hop_hz > 10.0 && hop_hz < 12.0);
//!
//! // Per-wheel data and mirroring.
//! let loads = PerWheel::new(420.0, 400.0, 350.0, 330.0);
//! assert_eq!(loads.mirrored_left_right()[Wheel::FL], 400.0);
//! # Ok::<(), itpms_core::Error>(())
//! ```
#![no_std]
#![cfg_attr(
    test,
    allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)
)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

mod biquad;
mod clock;
mod context;
mod corner_monitor;
mod decimator;
mod decision;
mod detector;
mod diagnosis;
mod error;
mod evidence;
mod geometry;
mod goertzel;
mod indicator_detector;
pub mod model;
mod model_detector;
mod parameter_kalman;
mod riccati;
mod rls;
mod sample;
mod shift_test;
mod signal;
mod state;
mod svf;
mod wheel;
mod wheel_inputs;
mod zone;

pub use biquad::{BandPass, Biquad};
pub use clock::TickClock;
pub use context::{ContextQuantity, RoadClass, RoadClassSet, VehicleContext};
pub use corner_monitor::{
    CornerData, CornerFeed, CornerMonitor, FeedParams, MONITOR_PARTS, MONITORED, MonitorParams,
    after_block, between_blocks,
};
pub use decimator::Decimator;
pub use decision::{Cusum, DECISION_LEVEL, gaussian_shift_llr};
pub use detector::Detector;
pub use diagnosis::{Contribution, Diagnosis, FaultKind, Finding};
pub use error::{Error, ErrorKind};
pub use evidence::{ByHypothesis, Evidence, Hypothesis, Magnitude, Unavailable};
pub use geometry::{DrivenAxle, VehicleGeometry};
pub use goertzel::GoertzelBank;
pub use indicator_detector::{CornerIndicators, IndicatorDetector, IndicatorTests};
pub use model_detector::{CornerModel, ModelDetector};
pub use parameter_kalman::{ParameterKalman, normalised_euclidean_norm_percent};
pub use riccati::{CareSolution, SteadyKalman, care_residual, solve_care, steady_kalman};
pub use rls::{ParameterEstimator, Rls};
pub use sample::{Block, Gear, ToothTimes, VehicleSample};
pub use shift_test::{Direction, SHIFT_TEST_PARTS, ShiftParams, ShiftTest};
pub use signal::{Signal, SignalId, SignalSet};
pub use state::{StateReader, StateWriter};
pub use svf::{StateVariableFilter, expm};
pub use wheel::{Axle, Pattern, PerWheel, Side, Wheel, WheelSet};
pub use wheel_inputs::{
    BlockTimer, DrivingLimits, Welford, WheelInputs, read_accel_long, steady_driving_zone,
};
pub use zone::{OperatingZone, Trapezoid};
