//! # itpms-supervisor
//!
//! The supervisor of itpms weighs independent detectors by the vehicle context and issues one
//! fused diagnosis (DOMAIN.md 8, thesis 6.1). A sample flows one way through its stages, each
//! a type in its own module, in the order [`Supervisor::update`] calls them:
//!
//! 0. [`health`] ([`SignalHealth`]): wheel speeds that cannot be true (a failing sensor) are
//!    taken off the bus before anything else sees them;
//! 1. [`context`] ([`ContextEstimator`]): speed, steering, accelerations, braking and
//!    slipping, the road class (from chassis acceleration or the wheel speeds), load-change
//!    events (a door opened at a standstill, or a long stop) and the time since reset; beside
//!    it the bus clock ([`BusClock`]: the tick's time step) and the signals present
//!    ([`SignalPresence`]);
//! 2. [`weighting`] ([`Weighting`]): every detector updates on the sample and context; its
//!    weight is its operating-zone membership times its own quality, and its weighted
//!    evidence is accumulated per wheel and hypothesis (what it alone would conclude), all of
//!    it in the diagnosis so a person can see why;
//! 3. [`fusion`] ([`FusionRule`]: weighted sum by default, k-of-n vote, or Bayesian): the
//!    weighted evidence becomes one belief per wheel and hypothesis;
//! 4. [`malfunction`] ([`MalfunctionMonitor`]): the malfunction indication lights after
//!    `malfunction_after_s` of driving with no healthy detector, after
//!    `sensor_fault_after_s` with a failing sensor or bus clock, after
//!    `signal_lost_after_s` without a signal this car gives, and at once when the stored
//!    state was lost ([`Supervisor::restore_or_relearn`]; snapshots survive power loss in
//!    [`SnapshotSlots`]);
//! 5. [`decision`] ([`Decisions`]): which wheels, what kind (puncture, diffusion, spring,
//!    damper, load change, malfunction), how large, how sure, since when: the load rule, the
//!    diffusion confirmation, the tell-tale latch (kept over ignition cycles through
//!    [`Supervisor::snapshot`] until [`Supervisor::reset`]) and the report.
//!
//! The supervisor knows detectors only through [`itpms_core::Detector`]; nothing flows back
//! up but the reset and the snapshot ([`snapshot`]).
//!
//! ```
//! use itpms_core::{Detector, PerWheel, Signal, VehicleSample};
//! use itpms_supervisor::{Supervisor, SupervisorParams};
//!
//! // A supervisor without detectors sees nothing: after ten minutes of driving it says so.
//! let mut s = Supervisor::new(SupervisorParams::default(), Vec::new())?;
//! let mut t = 0.0;
//! while t < 700.0 {
//!     t += 0.1;
//!     s.update(&VehicleSample {
//!         time_s: t,
//!         wheel_speed_radps: PerWheel::splat(Signal::Valid(60.0)),
//!         ..VehicleSample::default()
//!     });
//! }
//! assert!(s.diagnosis().malfunction && !s.diagnosis().tell_tale);
//! // The snapshot restores into a supervisor with the same detectors.
//! let bytes = s.snapshot();
//! let mut again = Supervisor::new(SupervisorParams::default(), Vec::new())?;
//! again.restore(&bytes)?;
//! assert!(again.diagnosis().malfunction);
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

pub mod context;
pub mod decision;
pub mod fusion;
pub mod health;
pub mod malfunction;
pub mod snapshot;
mod supervisor;
pub mod weighting;

pub use context::{ContextEstimator, ContextParams};
pub use decision::{DecisionParams, Decisions};
pub use fusion::{
    Bayesian, BayesianParams, FusionConfig, FusionRule, MajorityVote, MajorityVoteParams,
    PerWheelHypothesis, WeightedSum, WeightedSumParams,
};
pub use health::{HealthParams, SignalHealth};
pub use malfunction::{BusClock, MalfunctionMonitor, SignalPresence};
pub use snapshot::{
    FORMAT_VERSION, MAGIC, OLDEST_FORMAT_VERSION, SlotStorage, SnapshotSlots, Stored,
};
#[cfg(feature = "std")]
pub use snapshot::{FileSlots, write_atomically};
pub use supervisor::{Supervisor, SupervisorParams};
pub use weighting::Weighting;
