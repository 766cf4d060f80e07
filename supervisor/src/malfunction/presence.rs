//! Signal presence: a signal this car has given that then stays missing while driving.
//!
//! The detectors say when a signal they need is missing, and the supervisor lights the
//! malfunction indication when none of them can work. A signal that only some need, or
//! that only the context uses (the brake and slip-control flags that leave braking out, the
//! steering angle, the door switches that start a load-change period, the GPS speed that
//! references all four tyres), leaves the system working on with less: it no longer does
//! what it was built and approved to do. A production ECU treats such a message timeout as
//! a fault of its inputs; so does itpms. Every signal seen valid since the supervisor was
//! built (kept in its snapshot over ignition cycles, so that a connector pulled in the
//! workshop is seen at the next drive) is watched: once it has been missing for
//! `signal_lost_after_s` of driving without a valid value, it is lost, and the supervisor
//! lights the malfunction indication until it has come back (see
//! [`DecisionParams`](crate::DecisionParams)). A signal the car never gave is not watched:
//! a car without GPS or chassis accelerometers is not faulty.
//!
//! A signal that is valid only now and then (a GPS fix at a few hertz, a message sent on
//! change) counts as present at each valid value; a GPS outage in a tunnel counts as
//! missing, so a tunnel longer than `signal_lost_after_s` of driving lights the indication
//! until the fix is back.

use itpms_core::{SignalId, SignalSet};

/// Number of persisted values of [`SignalPresence`] besides the seen set: one missing time
/// per signal.
pub(crate) const PRESENCE_STATE_LEN: usize = SignalId::ALL.len();

/// Which signals this car gives, and how long each has been missing while driving.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalPresence {
    seen: SignalSet,
    /// The signals whose missing time is not 0.
    counting: SignalSet,
    missing_s: [f64; PRESENCE_STATE_LEN],
}

/// Calls `f` with the index of every signal in `set`.
fn for_each_bit(set: SignalSet, mut f: impl FnMut(usize)) {
    let mut bits = set.bits();
    while bits != 0 {
        f(bits.trailing_zeros() as usize);
        bits &= bits - 1;
    }
}

impl Default for SignalPresence {
    fn default() -> Self {
        SignalPresence::new()
    }
}

impl SignalPresence {
    /// Nothing seen yet.
    pub const fn new() -> Self {
        SignalPresence {
            seen: SignalSet::EMPTY,
            counting: SignalSet::EMPTY,
            missing_s: [0.0; PRESENCE_STATE_LEN],
        }
    }

    /// One tick: `available` are the signals valid in it; `driving_dt_s` is the time since
    /// the last tick if the car is driving, else 0 (a parked car's silent bus is no fault).
    pub fn update(&mut self, available: SignalSet, driving_dt_s: f64) {
        self.seen = self.seen.union(available);
        let dt = if driving_dt_s.is_finite() && driving_dt_s > 0.0 {
            driving_dt_s
        } else {
            0.0
        };
        // Most ticks miss nothing, or a signal sent now and then: only those are visited.
        let missing = self.seen.difference(available);
        for_each_bit(self.counting.difference(missing), |i| {
            if let Some(m) = self.missing_s.get_mut(i) {
                *m = 0.0;
            }
        });
        for_each_bit(missing, |i| {
            if let Some(m) = self.missing_s.get_mut(i) {
                *m += dt;
            }
        });
        self.counting = missing;
    }

    /// The signals seen valid since the start.
    pub fn seen(&self) -> SignalSet {
        self.seen
    }

    /// The seen signals missing for at least `after_s` of driving.
    pub fn lost(&self, after_s: f64) -> SignalSet {
        // Only the signals missing now have a missing time.
        let mut lost = SignalSet::EMPTY;
        for_each_bit(self.counting, |i| {
            if let (Some(id), Some(m)) = (SignalId::ALL.get(i), self.missing_s.get(i))
                && *m >= after_s
            {
                lost = lost.with(*id);
            }
        });
        lost
    }

    /// Driving time `signal` has been missing, s (0 if present or never seen).
    pub fn missing_s(&self, signal: SignalId) -> f64 {
        self.missing_s.get(signal as usize).copied().unwrap_or(0.0)
    }

    /// The state to persist: the seen set and the missing times.
    pub(crate) fn state(&self) -> (SignalSet, [f64; PRESENCE_STATE_LEN]) {
        (self.seen, self.missing_s)
    }

    /// Restores a state from [`state`](Self::state); missing times that are not finite and
    /// not positive are taken as 0.
    pub(crate) fn set_state(&mut self, seen: SignalSet, missing_s: [f64; PRESENCE_STATE_LEN]) {
        self.seen = seen;
        self.missing_s = missing_s.map(|m| if m.is_finite() && m > 0.0 { m } else { 0.0 });
        self.counting = SignalId::ALL
            .iter()
            .zip(&self.missing_s)
            .filter(|(_, m)| **m > 0.0)
            .fold(SignalSet::EMPTY, |set, (id, _)| set.with(*id));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GPS: SignalSet = SignalSet::of(&[SignalId::GpsSpeed]);
    const WHEELS_GPS: SignalSet = SignalSet::of(&[SignalId::WheelSpeed, SignalId::GpsSpeed]);
    const WHEELS: SignalSet = SignalSet::of(&[SignalId::WheelSpeed]);

    #[test]
    fn a_signal_never_seen_is_never_lost() {
        let mut p = SignalPresence::new();
        for _ in 0..100_000 {
            p.update(WHEELS, 0.01);
        }
        assert_eq!(p.lost(300.0), SignalSet::EMPTY);
        assert_eq!(p.seen(), WHEELS);
    }

    #[test]
    fn a_seen_signal_missing_while_driving_is_lost_after_the_time() {
        let mut p = SignalPresence::new();
        p.update(WHEELS_GPS, 0.01);
        // 299 s missing: not yet (steps exact in binary).
        for _ in 0..1196 {
            p.update(WHEELS, 0.25);
        }
        assert_eq!(p.lost(300.0), SignalSet::EMPTY);
        assert!((p.missing_s(SignalId::GpsSpeed) - 299.0).abs() < 1e-6);
        // Standing still does not count.
        for _ in 0..100_000 {
            p.update(WHEELS, 0.0);
        }
        assert_eq!(p.lost(300.0), SignalSet::EMPTY);
        for _ in 0..4 {
            p.update(WHEELS, 0.25);
        }
        assert_eq!(p.lost(300.0), GPS);
        // One valid value and it is back.
        p.update(WHEELS_GPS, 0.01);
        assert_eq!(p.lost(300.0), SignalSet::EMPTY);
        assert_eq!(p.missing_s(SignalId::GpsSpeed), 0.0);
    }

    #[test]
    fn the_state_round_trips_and_bad_times_are_taken_as_zero() {
        let mut p = SignalPresence::new();
        p.update(WHEELS_GPS, 0.01);
        p.update(WHEELS, 400.0);
        let (seen, times) = p.state();
        let mut q = SignalPresence::new();
        q.set_state(seen, times);
        assert_eq!(q, p);
        assert_eq!(q.lost(300.0), GPS);
        let mut bad = times;
        bad[SignalId::GpsSpeed as usize] = f64::NAN;
        q.set_state(seen, bad);
        assert_eq!(q.lost(300.0), SignalSet::EMPTY);
        // A NaN or negative step counts nothing.
        q.update(WHEELS, f64::NAN);
        q.update(WHEELS, -5.0);
        assert_eq!(q.missing_s(SignalId::GpsSpeed), 0.0);
    }
}
