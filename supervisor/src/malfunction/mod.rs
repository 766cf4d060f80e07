//! The malfunction monitors: when the system cannot vouch for the tyres, the malfunction
//! indication lights (R141: within 10 min; FMVSS 138: within 20 min).
//!
//! - [`BusClock`]: a bus clock that stops or jumps;
//! - [`SignalPresence`]: a signal this car gives that stays missing;
//! - [`MalfunctionMonitor`]: the indication itself. It lights after
//!   [`malfunction_after_s`](crate::DecisionParams::malfunction_after_s) of driving with no
//!   healthy detector (missing, invalid or stale signals; learning and driving outside a zone
//!   are not malfunctions), after
//!   [`sensor_fault_after_s`](crate::DecisionParams::sensor_fault_after_s) with a failing
//!   wheel-speed sensor ([`crate::health`]) or bus clock, at once with a lost signal, and
//!   while relearning after the stored state was lost; it goes off after
//!   [`malfunction_clear_s`](crate::DecisionParams::malfunction_clear_s) of healthy
//!   evidence.

mod clock;
mod presence;

pub(crate) use clock::ClockState;
pub use clock::{BusClock, Tick};
pub(crate) use presence::PRESENCE_STATE_LEN;
pub use presence::SignalPresence;

use crate::decision::DecisionParams;

/// What the detectors said on one tick, as the malfunction monitor reads it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DetectorStatus {
    /// Some detector gave evidence, or is unavailable for a benign reason (learning,
    /// outside its conditions, too little excitation, a time gap).
    pub healthy: bool,
    /// Some detector gave evidence.
    pub available: bool,
}

/// What was seen of the system's inputs on one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InputFaults {
    /// A wheel-speed sensor or the bus clock is failing.
    pub sensor_fault: bool,
    /// A signal this car gives has been lost.
    pub signal_lost: bool,
}

/// The persisted state of a [`MalfunctionMonitor`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MalfunctionState {
    pub(crate) lit: bool,
    pub(crate) unhealthy_s: f64,
    pub(crate) healthy_s: f64,
    pub(crate) sensor_fault_s: f64,
    pub(crate) relearning: bool,
    pub(crate) relearned_s: f64,
}

/// The malfunction indication; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct MalfunctionMonitor {
    params: DecisionParams,
    lit: bool,
    /// Driving time without a healthy detector, s.
    unhealthy_s: f64,
    /// Time with a healthy detector since the last unhealthy tick or input fault, s.
    healthy_s: f64,
    /// Driving time with a sensor or clock fault seen, s.
    sensor_fault_s: f64,
    /// The stored state was lost: lit until a detector gives evidence again for
    /// `malfunction_clear_s` of driving.
    relearning: bool,
    /// Driving time with available evidence since relearning began, s.
    relearned_s: f64,
}

impl MalfunctionMonitor {
    /// A monitor with the indication off.
    pub fn new(params: DecisionParams) -> Self {
        MalfunctionMonitor {
            params,
            lit: false,
            unhealthy_s: 0.0,
            healthy_s: 0.0,
            sensor_fault_s: 0.0,
            relearning: false,
            relearned_s: 0.0,
        }
    }

    /// Whether the indication is lit.
    pub fn lit(&self) -> bool {
        self.lit
    }

    /// Whether the monitor is waiting for the detectors to learn again after lost state.
    pub fn relearning(&self) -> bool {
        self.relearning
    }

    /// The stored state was lost: lit at once, until the detectors have learned again.
    pub fn relearn(&mut self) {
        self.relearning = true;
        self.relearned_s = 0.0;
        self.lit = true;
    }

    /// One tick; returns whether the indication is lit.
    pub fn update(&mut self, tick: &Tick, detectors: DetectorStatus, inputs: InputFaults) -> bool {
        let p = self.params;
        let dt = tick.clock_dt_s;
        // No healthy detector while driving.
        if tick.driving && !detectors.healthy {
            self.unhealthy_s += dt;
            self.healthy_s = 0.0;
        } else if detectors.healthy {
            self.healthy_s += dt;
            if self.healthy_s >= p.malfunction_clear_s {
                self.unhealthy_s = 0.0;
            }
        }
        if self.unhealthy_s >= p.malfunction_after_s {
            self.lit = true;
        } else if self.healthy_s >= p.malfunction_clear_s {
            self.lit = false;
        }
        // A failing sensor or clock, seen as such.
        if inputs.sensor_fault && tick.driving {
            self.sensor_fault_s += dt;
        } else if !inputs.sensor_fault {
            self.sensor_fault_s = 0.0;
        }
        if self.sensor_fault_s >= p.sensor_fault_after_s || inputs.signal_lost {
            self.lit = true;
            self.healthy_s = 0.0;
        }
        // After lost state: lit until the detectors have learned again.
        if self.relearning {
            if detectors.available && tick.driving {
                self.relearned_s += dt;
            }
            if self.relearned_s >= p.malfunction_clear_s {
                self.relearning = false;
            } else {
                self.lit = true;
            }
        }
        self.lit
    }

    /// The state to persist.
    pub(crate) fn state(&self) -> MalfunctionState {
        MalfunctionState {
            lit: self.lit,
            unhealthy_s: self.unhealthy_s,
            healthy_s: self.healthy_s,
            sensor_fault_s: self.sensor_fault_s,
            relearning: self.relearning,
            relearned_s: self.relearned_s,
        }
    }

    /// Restores [`state`](Self::state); times that are not finite are taken as 0.
    pub(crate) fn set_state(&mut self, s: MalfunctionState) {
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        self.lit = s.lit;
        self.unhealthy_s = finite(s.unhealthy_s);
        self.healthy_s = finite(s.healthy_s);
        self.sensor_fault_s = finite(s.sensor_fault_s);
        self.relearning = s.relearning;
        self.relearned_s = finite(s.relearned_s);
    }
}
