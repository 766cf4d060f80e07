//! # itpms-supervisor
//!
//! The supervisor of itpms weighs independent detectors by the vehicle context and issues one
//! fused diagnosis (DOMAIN.md 8, thesis 6.1):
//!
//! 0. the [signal-health monitor](health) takes wheel speeds that cannot be true (a failing
//!    sensor) off the bus before anything else sees them;
//! 1. the [context stage](context) estimates speed, steering, accelerations, braking and
//!    slipping, the road class (from chassis acceleration), load-change events (long stops)
//!    and the time since reset;
//! 2. every detector updates on the sample and context; its weight is its operating-zone
//!    membership times its own quality, and goes into the diagnosis so a person can see why;
//! 3. a [fusion rule](fusion) (weighted sum by default, k-of-n vote, or Bayesian) folds the
//!    weighted evidence into a belief per wheel and hypothesis;
//! 4. decisions: which wheels, what kind (puncture, diffusion, spring, damper, load change,
//!    malfunction), how large, how sure, since when. The tell-tale latches and stays on over
//!    ignition cycles (through [`Supervisor::snapshot`]) until [`Supervisor::reset`]; a
//!    deflation of all four tyres is held for `diffusion_confirm_s` so that load evidence can
//!    call it a load change; the malfunction indication lights after
//!    `malfunction_after_s` of driving with no healthy detector, after
//!    `sensor_fault_after_s` with a failing sensor or bus clock, after
//!    `signal_lost_after_s` without a signal this car gives ([presence]), and at once when
//!    the stored state was lost ([`Supervisor::restore_or_relearn`]; snapshots survive power loss in
//!    [`SnapshotSlots`]).
//!
//! The supervisor knows detectors only through [`itpms_core::Detector`].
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
pub mod fusion;
pub mod health;
pub mod presence;
pub mod snapshot;
mod supervisor;

pub use context::{ContextEstimator, ContextParams};
pub use fusion::{
    Bayesian, BayesianParams, FusionConfig, FusionRule, MajorityVote, MajorityVoteParams,
    PerWheelHypothesis, WeightedSum, WeightedSumParams,
};
pub use health::{HealthParams, SignalHealth};
pub use presence::SignalPresence;
#[cfg(feature = "std")]
pub use snapshot::FileSlots;
#[cfg(feature = "std")]
pub use snapshot::write_atomically;
pub use snapshot::{
    FORMAT_VERSION, MAGIC, OLDEST_FORMAT_VERSION, SlotStorage, SnapshotSlots, Stored,
};
pub use supervisor::{DecisionParams, Supervisor, SupervisorParams};
