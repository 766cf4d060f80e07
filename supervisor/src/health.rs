//! Signal health: wheel speeds that cannot be true are taken off the bus before any detector
//! sees them, so that a failing sensor lights the malfunction indication instead of a
//! deflation alarm.
//!
//! A tyre, however deflated, changes its wheel's speed by a few per cent at most (about 0.5 %
//! at -20 %), smoothly, and the same on the CAN signal and the high-rate one. Per wheel the
//! monitor flags:
//!
//! - a value that is flagged valid but not finite, on the CAN signal or in its high-rate
//!   block;
//! - a spike: a tick more than `spike_fraction` away from the median of the four, reached
//!   faster than any wheel accelerates (`max_wheel_accel_radps2`; a wheel spinning up under
//!   traction, which also leaves the median, takes several ticks). A spike's tick is always
//!   dropped, but the wheel is flagged only when spikes recur on a smooth road:
//!   `spike_events` of them within `spike_window_s`. A failing sensor or connector spikes
//!   again and again; a wheel that lands after a hop, or strikes a pothole's edge, dips by
//!   half for a tick now and then (the road's push on the tyre turns the rim against the
//!   belt), and on a very rough road several times in ten seconds;
//! - a sustained offset from the other wheel of the same axle: their ratio, smoothed over
//!   about 2 s (afresh after every stretch below `min_speed_mps`), more than
//!   `max_offset_fraction` from 1 for `offset_hold_s` of straight, steady driving (no
//!   braking or slip control, little lateral and longitudinal acceleration) on a smooth road
//!   without a break, and then flagged for as long as it lasts; a biased sensor shows it at
//!   once (traction slip on a slippery road moves both wheels of the driven axle);
//! - a stuck value: the same bits for as long as the other wheels changed theirs on
//!   `stuck_ticks` ticks while driving (a rolling wheel's speed never holds that still);
//! - a wheel speed the bus flags invalid (or whose message timed out).
//!
//! A road is smooth while the ratio of each wheel to its axle partner scatters, tick to tick
//! about its smoothed value, by less than `rough_scatter` (mean absolute deviation; spike
//! ticks left out). On class D-E roads a hopping, driven wheel's slip moves its 2 s average
//! by several per cent for seconds, and its spikes recur: neither is judged there, as an
//! engine's misfire monitor is held off on rough roads. A failing sensor is flagged once
//! the road is smoother.
//!
//! A flagged wheel's speed and high-rate block are handed on as invalid until
//! `recover_after_s` after the last flag: its detectors say so, and after
//! `malfunction_after_s` the supervisor lights the malfunction indication. The checks go on
//! running on the raw signal, so the wheel comes back when its sensor does.

use itpms_core::{Error, PerWheel, Signal, VehicleSample, Wheel};
use serde::{Deserialize, Serialize};

/// Parameters of [`SignalHealth`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HealthParams {
    /// Whether the monitor runs (off: every signal passes as it is).
    pub enabled: bool,
    /// A tick this far from the median of the four wheel speeds is a spike (0.5 = 50 %) if it
    /// got there faster than `max_wheel_accel_radps2` (on very rough roads a hopping wheel
    /// dips 20 % within a tick, now and then by half).
    pub spike_fraction: f64,
    /// This many spikes of one wheel within `spike_window_s` flag it (fewer are dropped
    /// tick by tick, and the wheel stays valid); at most [`MAX_SPIKE_EVENTS`].
    pub spike_events: u32,
    /// The window `spike_events` must fall in, s.
    pub spike_window_s: f64,
    /// A road this rough is not judged for offsets or spikes: the mean absolute deviation,
    /// tick to tick, of a wheel's speed ratio to its axle partner from its smoothed value
    /// (about 0.5 % on class A-B roads, up to 2.5 % on C, 1-6 % on D, 7-17 % on E).
    pub rough_scatter: f64,
    /// The fastest a wheel's speed changes, rad/s^2 (a spinning, locking or hopping wheel
    /// reaches several hundred).
    pub max_wheel_accel_radps2: f64,
    /// A steady offset beyond this from the axle partner is not a tyre (0.03 = 3 %).
    pub max_offset_fraction: f64,
    /// How long the offset must hold in straight, steady driving, s.
    pub offset_hold_s: f64,
    /// A flagged wheel is invalid until this long after its last flag, s.
    pub recover_after_s: f64,
    /// A wheel whose value held while the others changed on this many ticks is stuck.
    pub stuck_ticks: u32,
    /// Lowest speed at which wheel speeds are compared, m/s.
    pub min_speed_mps: f64,
    /// Largest lateral or longitudinal acceleration of steady driving, m/s^2.
    pub steady_accel_mps2: f64,
}

impl Default for HealthParams {
    fn default() -> Self {
        HealthParams {
            enabled: true,
            spike_fraction: 0.5,
            spike_events: 3,
            spike_window_s: 10.0,
            rough_scatter: 0.03,
            max_wheel_accel_radps2: 2000.0,
            max_offset_fraction: 0.03,
            offset_hold_s: 5.0,
            recover_after_s: 60.0,
            stuck_ticks: 50,
            min_speed_mps: 8.0,
            steady_accel_mps2: 1.0,
        }
    }
}

impl HealthParams {
    /// Checks every value, naming the field.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("health.spike_fraction", self.spike_fraction, 0.01, 10.0)?;
        Error::check_range(
            "health.spike_events",
            f64::from(self.spike_events),
            1.0,
            MAX_SPIKE_EVENTS as f64,
        )?;
        Error::check_range("health.spike_window_s", self.spike_window_s, 0.0, 3600.0)?;
        Error::check_range("health.rough_scatter", self.rough_scatter, 0.001, 1.0)?;
        Error::check_range(
            "health.max_wheel_accel_radps2",
            self.max_wheel_accel_radps2,
            1.0,
            1e6,
        )?;
        Error::check_range(
            "health.max_offset_fraction",
            self.max_offset_fraction,
            0.005,
            1.0,
        )?;
        Error::check_range("health.offset_hold_s", self.offset_hold_s, 0.0, 3600.0)?;
        Error::check_range("health.recover_after_s", self.recover_after_s, 0.0, 1e5)?;
        Error::check_range("health.min_speed_mps", self.min_speed_mps, 0.0, 100.0)?;
        Error::check_range("health.stuck_ticks", f64::from(self.stuck_ticks), 2.0, 1e6)?;
        Error::check_range(
            "health.steady_accel_mps2",
            self.steady_accel_mps2,
            0.0,
            20.0,
        )?;
        Ok(())
    }
}

/// The monitor; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalHealth {
    params: HealthParams,
    /// Per wheel: invalid until this time, s.
    bad_until_s: PerWheel<f64>,
    /// Per wheel: time the current sustained offset began, s (NaN: none).
    offset_since_s: PerWheel<f64>,
    last_time_s: f64,
    /// Per wheel: the previous value, and ticks the others changed while it held.
    previous: PerWheel<f64>,
    held: PerWheel<u32>,
    fault: bool,
    /// Per wheel: its speed over its axle partner's, less 1, smoothed.
    offset: PerWheel<f64>,
    /// Per wheel: its recent spikes.
    spikes: PerWheel<SpikeLog>,
    /// Per wheel: the mean absolute deviation of its ratio from the smoothed offset,
    /// smoothed alike.
    scatter: PerWheel<f64>,
}

/// The most `spike_events` [`HealthParams`] may ask for.
pub const MAX_SPIKE_EVENTS: usize = 8;

/// The recent spikes of one wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SpikeLog {
    /// Times of the latest spikes, s (a ring; NaN: none).
    times_s: [f64; MAX_SPIKE_EVENTS],
    /// Spikes recorded so far (the ring's next slot is this modulo its length).
    count: usize,
}

impl SpikeLog {
    const EMPTY: SpikeLog = SpikeLog {
        times_s: [f64::NAN; MAX_SPIKE_EVENTS],
        count: 0,
    };

    /// Records a spike at `t_s`; true when it makes `events` spikes within `window_s`.
    fn record(&mut self, t_s: f64, events: usize, window_s: f64) -> bool {
        if let Some(slot) = self.times_s.get_mut(self.count % MAX_SPIKE_EVENTS) {
            *slot = t_s;
        }
        self.count += 1;
        let events = events.clamp(1, MAX_SPIKE_EVENTS);
        if self.count < events {
            return false;
        }
        // The spike `events - 1` before this one.
        let first = (self.count - events) % MAX_SPIKE_EVENTS;
        self.times_s
            .get(first)
            .is_some_and(|&t0| t_s - t0 <= window_s)
    }
}

/// Number of values in [`SignalHealth::state`].
pub const HEALTH_STATE_LEN: usize = 9;

impl SignalHealth {
    /// A monitor with nothing flagged.
    pub fn new(params: HealthParams) -> Self {
        SignalHealth {
            params,
            bad_until_s: PerWheel::splat(f64::NEG_INFINITY),
            offset_since_s: PerWheel::splat(f64::NAN),
            last_time_s: f64::NAN,
            previous: PerWheel::splat(f64::NAN),
            held: PerWheel::splat(0),
            fault: false,
            offset: PerWheel::splat(f64::NAN),
            spikes: PerWheel::splat(SpikeLog::EMPTY),
            scatter: PerWheel::splat(f64::NAN),
        }
    }

    /// Whether a wheel-speed sensor is failing now: flagged, or flagged invalid by the bus.
    pub fn fault_active(&self) -> bool {
        self.fault
    }

    /// Whether `wheel`'s speed is being handed on as invalid.
    pub fn flagged(&self, wheel: Wheel) -> bool {
        self.last_time_s < self.bad_until_s[wheel]
    }

    /// The state to persist (flags survive an ignition cycle).
    pub fn state(&self) -> [f64; HEALTH_STATE_LEN] {
        let [a, b, c, d] = self.bad_until_s.into_array();
        let [e, f, g, h] = self.offset_since_s.into_array();
        [a, b, c, d, e, f, g, h, self.last_time_s]
    }

    /// Sets the state from [`state`](Self::state).
    pub fn set_state(&mut self, s: [f64; HEALTH_STATE_LEN]) {
        let [a, b, c, d, e, f, g, h, t] = s;
        self.bad_until_s = PerWheel::from_array([a, b, c, d]);
        self.offset_since_s = PerWheel::from_array([e, f, g, h]);
        self.last_time_s = t;
    }

    /// Forgets every flag.
    pub fn reset(&mut self) {
        *self = SignalHealth::new(self.params);
    }

    /// Checks one tick and returns it with the wheel speeds of flagged wheels invalid and
    /// their high-rate blocks removed.
    pub fn filter<'a>(&mut self, sample: &VehicleSample<'a>) -> VehicleSample<'a> {
        self.check(sample).unwrap_or(*sample)
    }

    /// Checks one tick; `Some` with the changed sample only when a wheel is flagged (most
    /// ticks pass as they are, without a copy).
    pub fn check<'a>(&mut self, sample: &VehicleSample<'a>) -> Option<VehicleSample<'a>> {
        if !self.params.enabled {
            return None;
        }
        let t = sample.time_s;
        let dt = t - self.last_time_s;
        // Held values and jumps are judged over consecutive ticks only.
        let continuous = dt > 0.0 && dt <= 0.5;
        if !continuous {
            self.held = PerWheel::splat(0);
            self.offset = PerWheel::splat(f64::NAN);
            self.scatter = PerWheel::splat(f64::NAN);
        }
        if t.is_finite() && (self.last_time_s.is_nan() || t >= self.last_time_s) {
            self.last_time_s = t;
        }
        let speeds = sample.wheel_speed_radps;
        let mut flag = PerWheel::from_fn(|w| {
            let can_bad = matches!(speeds[w], Signal::Valid(v) if !v.is_finite());
            let block_bad = sample.wheel_speed_high_rate[w]
                .is_some_and(|b| !b.values.iter().sum::<f64>().is_finite());
            can_bad || block_bad
        });
        let tick = TickConditions::of(sample, &self.params, if continuous { dt } else { f64::NAN });
        let changed = PerWheel::from_fn(|w| speeds[w].finite() != Some(self.previous[w]));
        let drop = PerWheel::from_fn(|w| self.is_spike(w, &speeds, &tick));
        for w in Wheel::ALL {
            let spike = drop[w];
            flag[w] |= spike
                && self.smooth_road(w)
                && self.spikes[w].record(
                    t,
                    self.params.spike_events as usize,
                    self.params.spike_window_s,
                );
            flag[w] |= self.check_wheel(
                w,
                &speeds,
                &changed,
                &tick,
                spike || drop[w.mirror_left_right()],
            );
        }
        self.previous = speeds.map(|s| s.finite().unwrap_or(f64::NAN));
        self.hand_on(sample, flag, drop)
    }

    /// Whether `w`'s speed this tick is a spike: far from the median of the four, and
    /// reached faster than a wheel accelerates.
    #[inline]
    fn is_spike(&self, w: Wheel, speeds: &PerWheel<Signal<f64>>, tick: &TickConditions) -> bool {
        let p = self.params;
        let Some(v) = speeds[w].finite() else {
            return false;
        };
        // The jump first: it is cheap and rarely large.
        let jump = (v - self.previous[w]).abs();
        tick.comparable
            && jump > p.max_wheel_accel_radps2 * tick.dt_s
            && (v / tick.median - 1.0).abs() > p.spike_fraction
    }

    /// The checks of one wheel that need its history: stuck, sustained offset.
    fn check_wheel(
        &mut self,
        w: Wheel,
        speeds: &PerWheel<Signal<f64>>,
        changed: &PerWheel<bool>,
        tick: &TickConditions,
        spike: bool,
    ) -> bool {
        let p = self.params;
        let Some(v) = speeds[w].finite() else {
            self.offset_since_s[w] = f64::NAN;
            self.held[w] = 0;
            return false;
        };
        let mut flag = false;
        if changed[w] || !tick.comparable {
            self.held[w] = 0;
        } else if Wheel::ALL.into_iter().any(|o| o != w && changed[o]) {
            self.held[w] += 1;
            flag |= self.held[w] >= p.stuck_ticks;
        }
        if !tick.comparable {
            // Below the speed the wheels are compared at (a hairpin, say) the ratio is not
            // followed: it starts afresh when they are compared again, so the inner and
            // outer wheels of the curve are not held against a straight.
            self.offset[w] = f64::NAN;
            self.offset_since_s[w] = f64::NAN;
            return flag;
        }
        let continuous = !tick.dt_s.is_nan();
        if let Some(other) = speeds[w.mirror_left_right()].finite()
            && continuous
            && !spike
        {
            let ratio = v / other - 1.0;
            if self.offset[w].is_finite() {
                let a = (tick.dt_s / 2.0).min(1.0);
                // Until it is measured, the road counts as rough.
                let scatter = self.scatter[w];
                let scatter = if scatter.is_nan() {
                    2.0 * p.rough_scatter
                } else {
                    scatter
                };
                self.scatter[w] = scatter + a * ((ratio - self.offset[w]).abs() - scatter);
                self.offset[w] += a * (ratio - self.offset[w]);
            } else {
                self.offset[w] = ratio;
            }
        }
        let judged = tick.steady && self.smooth_road(w);
        flag | self.check_offset(w, judged)
    }

    /// Whether the road under `w`'s axle is smooth enough to judge offsets and spikes
    /// (not while its scatter is unknown).
    fn smooth_road(&self, w: Wheel) -> bool {
        self.scatter[w] < self.params.rough_scatter
    }

    /// Whether `wheel`'s smoothed offset from its axle partner has held beyond the limit
    /// through `offset_hold_s` of steady driving on a smooth road (`judged`), or lasts on
    /// a wheel flagged for it.
    fn check_offset(&mut self, w: Wheel, judged: bool) -> bool {
        let p = self.params;
        let beyond = self.offset[w].abs() > p.max_offset_fraction;
        // A wheel flagged for its offset stays flagged while the offset lasts.
        let mut flag = beyond && self.flagged(w);
        if !judged {
            // The offset must hold through steady driving without a break (on a winding
            // road the inner and outer wheels differ by more than 3 %, and the smoothed
            // ratio carries a curve into the straight after it), on a smooth road (on a
            // very rough one a hopping, driven wheel's slip moves its average for seconds).
            self.offset_since_s[w] = f64::NAN;
            return flag;
        }
        if beyond {
            if self.offset_since_s[w].is_nan() {
                self.offset_since_s[w] = self.last_time_s;
            }
            flag |= self.last_time_s - self.offset_since_s[w] >= p.offset_hold_s;
        } else {
            self.offset_since_s[w] = f64::NAN;
        }
        flag
    }

    /// Marks the `flag`ged wheels, and hands on the sample with every flagged wheel's
    /// speed invalid and its high-rate block removed, and so too every wheel whose tick is
    /// to be `drop`ped (`None`: nothing to change).
    fn hand_on<'a>(
        &mut self,
        sample: &VehicleSample<'a>,
        flag: PerWheel<bool>,
        drop: PerWheel<bool>,
    ) -> Option<VehicleSample<'a>> {
        let now = self.last_time_s;
        self.fault = sample
            .wheel_speed_radps
            .iter()
            .any(|(_, s)| matches!(s, Signal::Invalid));
        let mut out: Option<VehicleSample<'a>> = None;
        for w in Wheel::ALL {
            if flag[w] {
                self.bad_until_s[w] = now + self.params.recover_after_s;
            }
            let flagged = self.flagged(w);
            self.fault |= flagged;
            if flagged || drop[w] {
                let o = out.get_or_insert(*sample);
                o.wheel_speed_radps[w] = Signal::Invalid;
                o.wheel_speed_high_rate[w] = None;
            }
        }
        out
    }
}

/// What one tick allows the wheels to be compared in.
struct TickConditions {
    /// The time since the previous tick if it follows it closely, s (NaN: not continuous).
    dt_s: f64,
    /// The median of the four wheel speeds, rad/s (NaN unless all four are valid).
    median: f64,
    /// Fast enough, without slip control: the wheels can be compared.
    comparable: bool,
    /// Comparable and steady: no braking, little lateral and longitudinal acceleration.
    steady: bool,
}

impl TickConditions {
    fn of(sample: &VehicleSample<'_>, p: &HealthParams, dt_s: f64) -> Self {
        // Compared with the median of the four (robust to one bad wheel).
        let mut finite = [0.0; 4];
        let mut n = 0;
        for (_, s) in sample.wheel_speed_radps.iter() {
            if let Signal::Valid(v) = s
                && v.is_finite()
                && let Some(slot) = finite.get_mut(n)
            {
                *slot = *v;
                n += 1;
            }
        }
        let median = if n == 4 {
            finite.sort_by(f64::total_cmp);
            0.5 * (finite[1] + finite[2])
        } else {
            f64::NAN
        };
        let speed_mps_hint = median * 0.3; // a wheel of about 0.3 m
        let comparable = median.is_finite()
            && speed_mps_hint >= p.min_speed_mps
            && sample.abs_active.get() != Some(true)
            && sample.esc_active.get() != Some(true);
        let steady = comparable
            && sample.brake_active.get() != Some(true)
            && [sample.accel_lat_mps2, sample.accel_long_mps2]
                .iter()
                .all(|a| a.finite().is_none_or(|a| a.abs() <= p.steady_accel_mps2))
            && sample
                .yaw_rate_radps
                .finite()
                .is_none_or(|r| (r * speed_mps_hint).abs() <= p.steady_accel_mps2);
        TickConditions {
            dt_s,
            median,
            comparable,
            steady,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tick(t: f64, speeds: [f64; 4]) -> VehicleSample<'static> {
        VehicleSample {
            time_s: t,
            wheel_speed_radps: PerWheel::from_array(speeds).map(Signal::Valid),
            accel_lat_mps2: Signal::Valid(0.0),
            accel_long_mps2: Signal::Valid(0.0),
            yaw_rate_radps: Signal::Valid(0.0),
            ..VehicleSample::default()
        }
    }

    #[test]
    fn a_deflated_tyre_passes_and_a_biased_sensor_does_not() {
        let mut h = SignalHealth::new(HealthParams::default());
        // -20 % pressure: about 0.5 % faster; a flat tyre: 2.5 %.
        for k in 0..2000 {
            let out = h.filter(&tick(f64::from(k) * 0.01, [70.35, 70.0, 71.75, 70.0]));
            assert!(out.wheel_speed_radps.iter().all(|(_, s)| s.is_valid()));
        }
        // 5 % off for 5 s: flagged, and stays so for a minute after it ends.
        let mut flagged_at = None;
        for k in 2000..3000 {
            let t = f64::from(k) * 0.01;
            let out = h.filter(&tick(t, [73.5, 70.0, 70.0, 70.0]));
            if !out.wheel_speed_radps.fl.is_valid() && flagged_at.is_none() {
                flagged_at = Some(t);
            }
        }
        // The smoothed ratio (0.5 % per tick of the way) climbs from 0.5 % past 3 % after
        // n ticks, then 5 s of holding.
        let ticks = |from: f64, to: f64, level: f64| {
            ((to - level) / (to - from)).ln() / (1.0f64 - 0.005).ln()
        };
        let rise_s = ticks(70.35 / 70.0 - 1.0, 0.05, 0.03) * 0.01;
        let at = flagged_at.unwrap();
        assert!(
            (at - (20.0 + rise_s + 5.0)).abs() < 0.02,
            "{at} vs {rise_s}"
        );
        let mut back_at = None;
        for k in 3000..12_000 {
            let t = f64::from(k) * 0.01;
            let out = h.filter(&tick(t, [70.0; 4]));
            if out.wheel_speed_radps.fl.is_valid() && back_at.is_none() {
                back_at = Some(t);
            }
        }
        // Flagged until the smoothed ratio falls back under 3 %, then a minute more.
        let fall_s = ticks(0.05, 0.0, 0.03) * 0.01;
        let back = back_at.unwrap();
        assert!(
            (back - (30.0 + fall_s + 60.0)).abs() < 0.02,
            "{back} vs {fall_s}"
        );
    }

    #[test]
    fn a_stuck_wheel_is_flagged_while_the_others_change() {
        let mut h = SignalHealth::new(HealthParams::default());
        for k in 0..50 {
            let v = 70.0 + 0.01 * f64::from(k % 7);
            let out = h.filter(&tick(f64::from(k) * 0.01, [70.0, v, v, v]));
            assert!(out.wheel_speed_radps.fl.is_valid(), "{k}");
        }
        let out = h.filter(&tick(0.5, [70.0, 70.5, 70.5, 70.5]));
        assert!(!out.wheel_speed_radps.fl.is_valid() && h.fault_active());
        // All four holding still (a standstill, or a steady speed below the resolution):
        // nothing is stuck.
        let mut h = SignalHealth::new(HealthParams::default());
        for k in 0..500 {
            let out = h.filter(&tick(f64::from(k) * 0.01, [70.0; 4]));
            assert!(out.wheel_speed_radps.iter().all(|(_, s)| s.is_valid()));
        }
        assert!(!h.fault_active());
    }

    #[test]
    fn a_lone_spike_is_dropped_and_recurring_spikes_flag_the_wheel() {
        let p = HealthParams::default();
        let mut h = SignalHealth::new(p);
        let spike = [70.0, 150.0, 70.0, 70.0];
        let mut t = 0.0;
        let mut step = |h: &mut SignalHealth, speeds: [f64; 4]| {
            t += 0.01;
            h.filter(&tick(t, speeds))
        };
        // Three seconds to measure the road's scatter.
        for _ in 0..300 {
            step(&mut h, [70.0; 4]);
        }
        // One spike: that tick is dropped, the wheel stays.
        let out = step(&mut h, spike);
        assert!(!out.wheel_speed_radps.fr.is_valid() && out.wheel_speed_radps.fl.is_valid());
        assert!(!h.flagged(Wheel::FR) && !h.fault_active());
        let out = step(&mut h, [70.0; 4]);
        assert!(out.wheel_speed_radps.fr.is_valid());
        // The second spike, 4 s later: still only dropped.
        for _ in 0..400 {
            step(&mut h, [70.0; 4]);
        }
        assert!(!step(&mut h, spike).wheel_speed_radps.fr.is_valid());
        assert!(!h.flagged(Wheel::FR));
        // The third within `spike_window_s` of the first flags the wheel for a minute.
        for _ in 0..500 {
            step(&mut h, [70.0; 4]);
        }
        step(&mut h, spike);
        assert!(h.flagged(Wheel::FR) && h.fault_active());
        for _ in 0..5000 {
            assert!(!step(&mut h, [70.0; 4]).wheel_speed_radps.fr.is_valid());
        }
        for _ in 0..1100 {
            step(&mut h, [70.0; 4]);
        }
        assert!(!h.flagged(Wheel::FR));
        // Three spikes spread wider than the window flag nothing.
        for _ in 0..3 {
            step(&mut h, spike);
            for _ in 0..600 {
                assert!(step(&mut h, [70.0; 4]).wheel_speed_radps.fr.is_valid());
            }
        }
        assert!(!h.flagged(Wheel::FR));
    }

    #[test]
    fn on_a_very_rough_road_spikes_are_dropped_and_offsets_not_judged() {
        let mut h = SignalHealth::new(HealthParams::default());
        // Each wheel hops about its speed by up to 15 % (a class E road: the ratio to the
        // axle partner scatters by about 10 % tick to tick); the front left runs 5 % fast
        // for a minute and spikes by half every second.
        let mut rng = 12345u64;
        let mut hop = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            0.3 * ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
        };
        for k in 0..6000 {
            let mut v = [70.0 * 1.05, 70.0, 70.0, 70.0].map(|v| v * (1.0 + hop()));
            if k % 100 == 50 {
                v[0] = 30.0;
            }
            let out = h.filter(&tick(f64::from(k) * 0.01, v));
            assert_eq!(out.wheel_speed_radps.fl.is_valid(), k % 100 != 50, "{k}");
            assert!(!h.flagged(Wheel::FL), "{k}");
        }
        // The same on a smooth road: the offset is judged, the spikes counted.
        let mut h = SignalHealth::new(HealthParams::default());
        for k in 0..6000 {
            let t = f64::from(k) * 0.01;
            let fl = if k % 100 == 50 { 30.0 } else { 73.5 };
            h.filter(&tick(t, [fl, 70.0, 70.0, 70.0]));
        }
        assert!(h.flagged(Wheel::FL));
    }

    #[test]
    fn non_finite_values_are_flagged_at_once() {
        let mut h = SignalHealth::new(HealthParams::default());
        h.filter(&tick(0.0, [70.0; 4]));
        let out = h.filter(&tick(0.01, [70.0, 70.0, f64::INFINITY, 70.0]));
        assert!(!out.wheel_speed_radps.rl.is_valid() && h.flagged(Wheel::RL));
        assert!(out.wheel_speed_radps.fr.is_valid());
        // A wheel spinning up 20 % over ten ticks (300 rad/s^2) is no spike.
        let mut h = SignalHealth::new(HealthParams::default());
        for k in 0..=10 {
            let fr = 70.0 + 1.4 * f64::from(k);
            let mut s = tick(f64::from(k) * 0.01, [70.0, fr, 70.0, 70.0]);
            s.accel_long_mps2 = Signal::Valid(3.0);
            assert!(h.filter(&s).wheel_speed_radps.fr.is_valid(), "{k}");
        }
        // Slow or in a turn: offsets are not judged.
        let mut h = SignalHealth::new(HealthParams::default());
        for k in 0..1000 {
            let mut s = tick(f64::from(k) * 0.01, [74.0, 70.0, 74.0, 70.0]);
            s.accel_lat_mps2 = Signal::Valid(4.0);
            assert!(h.filter(&s).wheel_speed_radps.fl.is_valid());
            let slow = tick(10.0 + f64::from(k) * 0.01, [20.0, 19.0, 20.0, 19.0]);
            assert!(h.filter(&slow).wheel_speed_radps.fl.is_valid());
        }
    }
}
