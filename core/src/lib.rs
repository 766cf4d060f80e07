//! # itpms-core
//!
//! The vocabulary of itpms, an indirect tyre-pressure and suspension fault detection library,
//! and the toolbox its detectors are built from.
//!
//! ## The vocabulary (the crate root)
//!
//! What every detector and integrator speaks:
//!
//! - wheels and per-wheel data: [`Wheel`], [`PerWheel`], [`WheelSet`], [`Axle`], [`Side`],
//!   [`Pattern`];
//! - one tick of bus data: [`VehicleSample`] with its [`Signal`]s (each valid, invalid or
//!   absent), identified by [`SignalId`] and collected in [`SignalSet`]s; high-rate
//!   [`Block`]s, [`ToothTimes`], the [`Gear`];
//! - the driving situation the supervisor estimates, [`VehicleContext`], and the
//!   [`OperatingZone`] in which a detector can be trusted (soft-edged [`Trapezoid`] ranges
//!   over [`ContextQuantity`]s, [`RoadClass`]es);
//! - the object-safe [`Detector`] trait and the [`Evidence`] it gives each tick (per wheel
//!   and [`Hypothesis`], on the scale of [`DECISION_LEVEL`], with [`Magnitude`]s and an
//!   [`Unavailable`] reason);
//! - the fused [`Diagnosis`] with its [`Finding`] of a [`FaultKind`] and each detector's
//!   [`Contribution`];
//! - the car, described once: the [`VehicleDescription`] (masses and weight split, geometry,
//!   the [`DrivenAxle`], [`TyreDescription`]s with their [`TyreSize`] and
//!   [`TyreConstruction`], the [`SensorFit`]), with what is derived from it (the
//!   [`VehicleGeometry`], the [`RoadLoad`], each axle's corner and tyre model);
//! - errors with a portable [`ErrorKind`]; the [`StateWriter`] and [`StateReader`] of a
//!   detector's snapshot.
//!
//! ## The toolbox (modules)
//!
//! What a detector may build on, each module named for what it holds:
//!
//! - [`model`]: the quarter car (transfer functions, poles, discretisation, the regression
//!   of its coefficients, the road as a fifth state) and the tyre;
//! - [`dsp`]: biquads, the decimator, the Goertzel bank;
//! - [`estimation`]: RLS, the parameter Kalman filter, the state-variable filter, the
//!   Riccati solver and the steady-state Kalman filter;
//! - [`decision`]: CUSUM, the Gaussian shift increment, the learned shift test;
//! - [`inputs`]: the tick clock, the wheel-speed inputs and driving limits, block timing
//!   and running statistics;
//! - [`frames`]: the corner feed and monitor, and the frames of the model-based and
//!   chassis-acceleration detectors.
//!
//! The vocabulary never depends on the toolbox; the toolbox is built on the vocabulary.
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

// The vocabulary every detector and integrator speaks.
mod context;
mod detector;
mod diagnosis;
mod error;
mod evidence;
mod geometry;
mod sample;
mod signal;
mod state;
mod vehicle;
mod wheel;
mod zone;

pub use context::{ContextQuantity, RoadClass, RoadClassSet, VehicleContext};
pub use detector::Detector;
pub use diagnosis::{Contribution, Diagnosis, FaultKind, Finding};
pub use error::{Error, ErrorKind};
pub use evidence::{ByHypothesis, DECISION_LEVEL, Evidence, Hypothesis, Magnitude, Unavailable};
pub use geometry::{DrivenAxle, VehicleGeometry};
pub use sample::{Block, Gear, ToothTimes, VehicleSample};
pub use signal::{Signal, SignalId, SignalSet};
pub use state::{StateReader, StateWriter};
pub use vehicle::{
    AxleDescription, BodyAccelerometers, RoadLoad, SensorFit, TorsionDescription, TyreConstruction,
    TyreDescription, TyreSize, VehicleDescription,
};
pub use wheel::{Axle, Pattern, PerWheel, Side, Wheel, WheelSet};
pub use zone::{OperatingZone, Trapezoid};

// The toolbox a detector may build on.
pub mod decision;
pub mod dsp;
pub mod estimation;
pub mod frames;
pub mod inputs;
pub mod model;
