//! # itpms-sim
//!
//! The simulator every itpms detection figure comes from: ISO 8608 roads on two partly
//! correlated tracks with potholes, joints and cobbles; a vehicle whose four corners are the
//! quarter car of itpms-core under a body with heave, pitch and roll, load distribution and
//! transfer, steering kinematics and longitudinal slip; tyres whose stiffness and rolling
//! radius follow pressure and load, that warm up, differ from each other and carry a
//! torsional rim-belt mode; sensors with the timing, resolution, noise, bias and outages of
//! real cars; faults and events; drive cycles; ground truth beside every tick.
//!
//! Deterministic from a seed. Detectors only ever see [`Tick::sample`]; [`Tick::truth`] is
//! for scoring.
//!
//! ```
//! use itpms_sim::{Cycle, SimConfig, Simulator};
//! let mut sim = Simulator::new(SimConfig::new(Cycle::Rural, 20.0, 1))?;
//! let mut ticks = 0;
//! while let Some(tick) = sim.next_tick()? {
//!     assert!(tick.sample.time_s <= 20.1);
//!     ticks += 1;
//! }
//! assert!(ticks > 1400 && ticks < 1900); // one CAN message about every 12 ms
//! # Ok::<(), itpms_sim::SimError>(())
//! ```

mod corner;
pub mod csv;
mod cycle;
mod faults;
pub mod fleet;
pub mod harness;
pub mod life;
pub mod procedure;
mod recording;
pub mod rig;
mod rng;
mod road;
mod sim;
mod tyre_wheel;
pub mod vehicle;

pub mod spectrum;
pub mod suspension;

pub use corner::DiscreteCorner;
pub use cycle::{Cycle, Driver, Route, Segment};
pub use faults::{ClockMode, Fault, FaultKind, LoadPlace, SensorId, SensorMode};
pub use itpms_core::{
    AxleDescription, DrivenAxle, SensorFit, TorsionDescription, TyreConstruction, TyreDescription,
    TyreSize, VehicleDescription,
};
pub use recording::Recording;
pub use rng::Stream;
pub use road::{Feature, GRID_STEP_M, Road, Surface, TrackPair};
pub use sim::{STEP_S, SimConfig, Simulator, TREAD_STIFFNESS_PER_MM, Tick, Truth, TyreCondition};
pub use tyre_wheel::WheelRotation;

/// Errors of the simulator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A vehicle file or parameter is invalid.
    #[error("vehicle: {0}")]
    Vehicle(String),
    /// A cycle, fault or procedure spec is invalid.
    #[error("{0}")]
    Spec(String),
    /// A model could not be built.
    #[error("model: {0}")]
    Model(String),
}

impl SimError {
    /// The portable kind.
    pub fn kind(&self) -> itpms_core::ErrorKind {
        match self {
            SimError::Vehicle(_) | SimError::Spec(_) => itpms_core::ErrorKind::InvalidParameter,
            SimError::Model(_) => itpms_core::ErrorKind::Numerical,
        }
    }
}
