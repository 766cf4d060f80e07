//! Recorded drives through the itpms supervisor, as `itpms replay` and the Python package
//! run them.
//!
//! - [`LogDrive`]: several logs (candump, Vector ASC or BLF, ASAM MDF4 with a DBC and a
//!   signal map, or the simulator's CSV) read in order as one drive, on one timeline, with
//!   one sample builder.
//! - [`Replay`]: a supervisor fed sample by sample, recording each diagnosis change
//!   ([`DiagnosisChange`]) and each lasting change of a detector's status
//!   ([`StatusChange`], a missing signal named), and each detector's share of time
//!   available, learning, outside its zone, missing a signal or in a data gap
//!   ([`Availability`]).
//! - [`drive`]: a simulated drive through a supervisor as an ECU application runs it
//!   (snapshots at every ignition restart, a reset when the driver presses it).
//! - [`Ecu`]: a car's ECU over many simulated drives, the supervisor restored from its
//!   snapshot slots at every ignition on and stored at every ignition off.
//! - [`restore_state`] and [`store_state`]: the supervisor's state over ignition cycles in
//!   snapshot slots, as an ECU keeps it.
//!
//! ```
//! use itpms_core::{Signal, VehicleSample, Wheel};
//! use itpms_detectors::{Config, Registry};
//! use itpms_replay::{Event, Replay};
//!
//! let supervisor = Config::default_set()?.build(&Registry::builtin())?;
//! let mut replay = Replay::new(supervisor);
//! let mut events = Vec::new();
//! for k in 0..200 {
//!     let mut s = VehicleSample::default();
//!     s.time_s = k as f64 * 0.01;
//!     for w in Wheel::ALL {
//!         s.wheel_speed_radps[w] = Signal::Valid(80.0);
//!     }
//!     replay.push(&s, &mut events);
//! }
//! // Two seconds of straight driving on healthy tyres: the lamp stays off.
//! assert!(!events.iter().any(|e| matches!(e, Event::Diagnosis(d) if d.lamp)));
//! assert_eq!(replay.samples(), 200);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod availability;
mod drive;
mod ecu;
mod session;
mod simulated;
mod state;

pub use availability::{Availability, Change, Status};
pub use drive::{LogDrive, LogStats, sample_builder};
pub use ecu::{DriveEnd, Ecu, MemorySlots};
pub use session::{DiagnosisChange, Event, Replay, StatusChange, contributors, wheels_of};
pub use simulated::{CANDUMP_EPOCH_S, drive, write_log};
pub use state::{restore_state, store_state};

/// What went wrong in a replay: the message names the file, line or setting.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReplayError {
    /// A log could not be opened or read (its path and the problem).
    #[error("{0}")]
    Log(String),
    /// CAN logs were given without a DBC file or a signal map.
    #[error("a CAN log needs a DBC file and a signal map")]
    NoDbcOrMap,
    /// The DBC file, the signal map or the configuration was refused.
    #[error("{0}")]
    Setup(String),
    /// The simulator refused its configuration or failed.
    #[error("{0}")]
    Simulation(String),
    /// The stored state could not be read, was refused, or could not be written.
    #[error("{0}")]
    State(String),
}
