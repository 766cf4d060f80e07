//! [`TickClock`]: the timing checks every detector makes on its input.

use serde::{Deserialize, Serialize};

use crate::evidence::Unavailable;

/// Tracks the timestamps a detector sees: refuses ticks whose time does not increase and
/// reports gaps, so that a detector never integrates across a jump or backwards in time.
///
/// ```
/// use itpms_core::Unavailable;
/// use itpms_core::inputs::TickClock;
/// let mut clock = TickClock::new(0.5);
/// assert_eq!(clock.advance(1.0), Ok(None)); // first tick: no step yet
/// assert_eq!(clock.advance(1.012), Ok(Some(0.012000000000000011)));
/// assert_eq!(clock.advance(1.0), Err(Unavailable::TimeNotIncreasing));
/// assert_eq!(clock.advance(3.0), Err(Unavailable::TimeGap));
/// assert_eq!(clock.advance(3.01), Ok(Some(0.009999999999999787)));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TickClock {
    last_s: f64,
    max_step_s: f64,
}

impl TickClock {
    /// A clock that reports steps longer than `max_step_s` as gaps.
    pub const fn new(max_step_s: f64) -> Self {
        TickClock {
            last_s: f64::NAN,
            max_step_s,
        }
    }

    /// Accepts the time of a new tick: `Ok(None)` for the first tick or the first after a
    /// gap, `Ok(Some(dt))` for a regular step, an error for a time that is not finite, does
    /// not increase (the tick is ignored) or jumps forward by more than the maximum step
    /// (the clock restarts from it).
    pub fn advance(&mut self, time_s: f64) -> Result<Option<f64>, Unavailable> {
        if !time_s.is_finite() {
            return Err(Unavailable::TimeNotIncreasing);
        }
        if self.last_s.is_nan() {
            self.last_s = time_s;
            return Ok(None);
        }
        let dt = time_s - self.last_s;
        if dt <= 0.0 {
            return Err(Unavailable::TimeNotIncreasing);
        }
        self.last_s = time_s;
        if dt > self.max_step_s {
            return Err(Unavailable::TimeGap);
        }
        Ok(Some(dt))
    }

    /// The time of the last accepted tick (NaN before the first).
    pub fn last_s(&self) -> f64 {
        self.last_s
    }

    /// Forgets the last time.
    pub fn reset(&mut self) {
        self.last_s = f64::NAN;
    }

    /// Continues from a last accepted tick at `last_s` (from a snapshot), so that the first
    /// tick after a restore is judged as the original would judge it (a gap after an
    /// ignition-off). A non-finite `last_s` starts afresh.
    pub fn resume_at(&mut self, last_s: f64) {
        self.last_s = if last_s.is_finite() { last_s } else { f64::NAN };
    }
}
