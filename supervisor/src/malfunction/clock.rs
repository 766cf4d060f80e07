//! The bus clock: the time step of each tick, the usual tick period, and how far the bus
//! timeline has moved from the supervisor's own.
//!
//! The supervisor counts its own timeline in ticks of the mean tick period (over the last
//! 10 000 ticks: the bus jitters by a few milliseconds) and follows how far the bus
//! timestamps move from it. A tick whose timestamp does not increase takes a tick off; a jump
//! ahead while driving adds its size (a gap at a standstill is an ignition off), and at any
//! time makes up what the bus clock had fallen behind. A clock that repeats its timestamps
//! on more than half the recent ticks while driving, or whose timeline is more than
//! [`clock_jump_limit_s`](crate::DecisionParams::clock_jump_limit_s) off, is failing; a
//! jump not undone within
//! [`clock_jump_forget_s`](crate::DecisionParams::clock_jump_forget_s) of driving is taken
//! as a gap from then on.

use crate::context::step_s;
use crate::decision::DecisionParams;

/// The weight of a new tick in the mean tick period.
const TICK_GAIN: f64 = 1e-4;

/// What the clock makes of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// Time since the previous tick, s: 0 for a step that is not forwards or a gap (ignition
    /// off) of more than 0.5 s. What the fusion rule integrates over.
    pub dt_s: f64,
    /// What the malfunction timers count, s: `dt_s`, or the usual tick period for a tick
    /// whose timestamp does not increase (so that a stuck or backward clock is indicated).
    pub clock_dt_s: f64,
    /// Whether the car is driving (faster than 1 m/s).
    pub driving: bool,
}

impl Tick {
    /// `clock_dt_s` while driving, else 0: what the driving-time monitors count.
    pub fn driving_dt_s(&self) -> f64 {
        if self.driving { self.clock_dt_s } else { 0.0 }
    }
}

/// The persisted state of a [`BusClock`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ClockState {
    pub(crate) last_time_s: f64,
    pub(crate) tick_s: f64,
    pub(crate) anomaly: f64,
    pub(crate) tick_count: u32,
    pub(crate) lag_s: f64,
    pub(crate) lag_held_s: f64,
    pub(crate) was_driving: bool,
}

impl ClockState {
    /// What a snapshot of a format without the clock's state is read as: a 10 ms tick, no
    /// anomaly, no lag.
    pub(crate) fn before_format(last_time_s: f64) -> Self {
        ClockState {
            last_time_s,
            tick_s: 0.01,
            anomaly: 0.0,
            tick_count: 0,
            lag_s: 0.0,
            lag_held_s: 0.0,
            was_driving: false,
        }
    }
}

/// The bus clock monitor; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct BusClock {
    jump_limit_s: f64,
    jump_forget_s: f64,
    last_time_s: f64,
    /// The usual time between ticks, s.
    tick_s: f64,
    /// Ticks in `tick_s` (up to 1 / `TICK_GAIN` they all weigh alike).
    tick_count: u32,
    /// Share of recent ticks, while driving, whose timestamp did not follow the one before
    /// by a tick (0 to 1, an exponential average over about 50 ticks).
    anomaly: f64,
    /// How far the bus timeline has moved from the supervisor's own, s.
    lag_s: f64,
    /// Driving time with the lag beyond the jump limit, s.
    lag_held_s: f64,
    /// Whether the car was driving at the previous tick.
    was_driving: bool,
}

impl BusClock {
    /// A clock that has seen no tick, with the jump limits of `params`.
    pub fn new(params: &DecisionParams) -> Self {
        let mut clock = BusClock {
            jump_limit_s: params.clock_jump_limit_s,
            jump_forget_s: params.clock_jump_forget_s,
            last_time_s: f64::NAN,
            tick_s: 0.0,
            tick_count: 0,
            anomaly: 0.0,
            lag_s: 0.0,
            lag_held_s: 0.0,
            was_driving: false,
        };
        clock.set_state(ClockState::before_format(f64::NAN));
        clock
    }

    /// One tick at bus time `time_s`, `driving` or not.
    pub fn tick(&mut self, time_s: f64, driving: bool) -> Tick {
        let increasing =
            time_s.is_finite() && (self.last_time_s.is_nan() || time_s > self.last_time_s);
        let raw_dt = time_s - self.last_time_s;
        let dt = step_s(time_s, &mut self.last_time_s);
        let clock_dt = if increasing { dt } else { self.tick_s };
        if dt > 0.0 {
            // The mean of the ticks so far, then of about the last 10 000.
            self.tick_count = self.tick_count.saturating_add(1);
            let gain = (1.0 / f64::from(self.tick_count)).max(TICK_GAIN);
            self.tick_s += gain * (dt - self.tick_s);
        }
        if driving {
            let anomalous = if increasing && dt > 0.0 { 0.0 } else { 1.0 };
            self.anomaly += 0.02 * (anomalous - self.anomaly);
        }
        let tick = Tick {
            dt_s: dt,
            clock_dt_s: clock_dt,
            driving,
        };
        self.track_lag(driving, increasing, raw_dt, tick.driving_dt_s());
        tick
    }

    /// The bus timeline against the supervisor's own: a tick whose timestamp does not
    /// increase takes a tick; a jump ahead while driving adds its size, and at any time
    /// makes up what the bus clock had fallen behind. A jump undone brings it back to
    /// about 0.
    fn track_lag(&mut self, driving: bool, increasing: bool, raw_dt: f64, driving_dt: f64) {
        if !increasing {
            self.lag_s -= self.tick_s;
        } else if raw_dt.is_finite() && raw_dt > 0.5 {
            let jump = raw_dt - self.tick_s;
            if driving && self.was_driving {
                self.lag_s += jump;
            } else if self.lag_s < 0.0 {
                self.lag_s = (self.lag_s + jump).min(0.0);
            }
        }
        self.was_driving = driving;
        if !self.lag_s.is_finite() {
            self.lag_s = 0.0;
        }
        if self.lag_s.abs() > self.jump_limit_s {
            self.lag_held_s += driving_dt;
            if self.lag_held_s >= self.jump_forget_s {
                self.lag_s = 0.0;
                self.lag_held_s = 0.0;
            }
        } else {
            self.lag_held_s = 0.0;
        }
    }

    /// Whether the clock is failing: its timestamps stop increasing on most ticks while
    /// driving, or its timeline is off by more than the jump limit.
    pub fn failing(&self) -> bool {
        self.anomaly > 0.5 || self.lag_s.abs() > self.jump_limit_s
    }

    /// The usual time between ticks, s.
    pub fn tick_s(&self) -> f64 {
        self.tick_s
    }

    /// How far the bus timeline is from the supervisor's own, s (positive: ahead).
    pub fn lag_s(&self) -> f64 {
        self.lag_s
    }

    /// The state to persist.
    pub(crate) fn state(&self) -> ClockState {
        ClockState {
            last_time_s: self.last_time_s,
            tick_s: self.tick_s,
            anomaly: self.anomaly,
            tick_count: self.tick_count,
            lag_s: self.lag_s,
            lag_held_s: self.lag_held_s,
            was_driving: self.was_driving,
        }
    }

    /// Restores [`state`](Self::state); values that cannot be are taken as none.
    pub(crate) fn set_state(&mut self, s: ClockState) {
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        self.last_time_s = s.last_time_s;
        self.tick_s = if s.tick_s.is_finite() && s.tick_s > 0.0 {
            s.tick_s
        } else {
            0.01
        };
        self.anomaly = if s.anomaly.is_finite() {
            s.anomaly.clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.tick_count = s.tick_count;
        self.lag_s = finite(s.lag_s);
        self.lag_held_s = finite(s.lag_held_s).max(0.0);
        self.was_driving = s.was_driving;
    }
}
