//! When the radii changed: added mass steps the rolling radii of the wheels that carry it at
//! the stop where it goes in (about 0.25 % for 50 kg more on a corner of the default car),
//! while a leak shrinks a radius over days of driving and parking (at 10 % of the air a
//! week, about 0.02 % a day). [`LoadSteps`] measures each wheel's radius step across every
//! load-change event (the context's `load_changed`: a door opened at a standstill, a long
//! stop without door signals) and keeps the sum of the steps large enough to be a load: the radius decrease the
//! loads on board explain. A wheel whose decrease beyond that would by itself be evidence of
//! a deflation (past the level the caller names: the radius deviation's is midway between
//! its tolerated band and its designed decrease, where its test turns positive) shrank
//! while it was driven or parked, not with a load. Measured against the band itself, a
//! drift of half the band before the stop and a load a little over the band made a false
//! alarm: +150 kg on a rear seat, on the fault-free hours' seed 5008.
//!
//! The step of an event is the radius change between the moment the car moves off (the
//! radii of the drive before) and [`SETTLE_SMOOTHING`] smoothing times of valid driving
//! later (the smoothed radii have then followed a step to within 5 %; with GPS the slower
//! average of the absolute radius sets the time: read earlier, a load on all four was seen
//! at 70 % and its rest read as a deflation); what changes later in the drive is not a
//! load's, but for [`STEP_READ_MARGIN`] of the step read: the latest step explains that
//! much more, and a step is counted at the radius change over its whole drive within that
//! share of the step read (a heavy load goes on moving the radii after the read: the GPS
//! average's last few percent, the axle contrast of a heavier driven axle). An event
//! before the last one settled is merged into it. A step
//! smaller than [`STEP_SHARE`] of the wheel's tolerated band is taken as the estimate's own
//! wander from drive to drive (the accelerometer's offset, the road's grade) and not counted,
//! unless it is one of several stops of an outing (events less than [`OUTING_S`] apart):
//! there it is merged into the next, and the latest step of an outing counts whatever its
//! size, so that luggage and then a passenger, each under the share, count together (a
//! leak's growth comes over nights and weekends, not within an hour; +40 kg in the trunk and
//! then +75 kg on the rear seat made a false alarm, seed 5006). The sum is kept between zero and the wheel's present decrease (a load taken out steps
//! the radius back).
//!
//! A load is carried for some stops and then taken out; a leak never steps back. So the sum
//! fades by `1/e` over [`LOAD_MEMORY_EVENTS`] events at which the radius did not step back:
//! without that, a leak's own growth over a weekend's parking (at 20 % down a tyre loses
//! radius faster: 0.1-0.2 % over two days) and the drive-to-drive wander of the estimate
//! (0.055-0.06 % sd per wheel on the compacts of the fleet, 8 % of steps beyond half the
//! band) pile up into a load as large as the leak, and a tyre 30 % down went unwarned. A
//! load of 57 kg on each rear corner (0.28 %, with the band at 0.2 %) stays explained for
//! about 13 stops.

use itpms_core::{PerWheel, Wheel, WheelSet};

/// Smoothing times of valid driving after an event at which its step is read.
pub const SETTLE_SMOOTHING: f64 = 3.0;

/// Share of a wheel's tolerated radius decrease below which a step is not counted as a load.
pub const STEP_SHARE: f64 = 0.5;

/// Load-change events less than this apart are one outing's stops, s: a step under the share
/// is merged into the next one's.
pub const OUTING_S: f64 = 3600.0;

/// Events over which a counted load fades by `1/e` (see the module documentation).
pub const LOAD_MEMORY_EVENTS: f64 = 10.0;

/// Share of a read step by which the radius may still move with the load after the step is
/// read (see the module documentation): the latest step explains up to this much more, and
/// a step is counted at the radius change over its whole drive, within this share of the
/// step read. 0.25: chosen on the fleet soak's tuning half, where a 655 kg overload on a
/// rear-drive sports car on run-flat tyres (vehicle 24, seed 1900303) went on shrinking
/// the rear radii after the read, by 0.10-0.12 % beyond the 0.38-0.39 % read (27-32 %): the
/// GPS average had followed the common part to 94 %, the axle contrast moved with the
/// heavier driven axle, and on run-flat tyres the rest passed the level.
pub const STEP_READ_MARGIN: f64 = 0.25;

/// How far the radius may still move with a load after its step `step` was read.
fn read_margin(step: f64) -> f64 {
    STEP_READ_MARGIN * libm::fabs(step)
}

/// Number of `f64` in [`LoadSteps::parts`].
pub const LOAD_STEPS_PARTS: usize = 16;

/// The radius steps at load-change events; see the module documentation. Radii are radius
/// changes since the reset (fractions; negative = smaller).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadSteps {
    /// The radii when the car moved off after the latest event (NaN: no event since
    /// learning).
    stop_radius: PerWheel<f64>,
    /// The radius decrease the loads on board explain (fractions, >= 0).
    load_decrease: PerWheel<f64>,
    /// Valid driving since the latest event, s.
    since_s: f64,
    /// The latest event's step (decrease), once settled (NaN before).
    step: PerWheel<f64>,
    /// Whether the context's load-change flag was set on the latest tick.
    event_active: bool,
    /// When the latest event began, s (NaN: none).
    event_s: f64,
    /// Whether the latest event came less than [`OUTING_S`] after the one before.
    outing: bool,
}

impl Default for LoadSteps {
    fn default() -> Self {
        LoadSteps {
            stop_radius: PerWheel::splat(f64::NAN),
            load_decrease: PerWheel::splat(0.0),
            since_s: 0.0,
            step: PerWheel::splat(f64::NAN),
            event_active: false,
            event_s: f64::NAN,
            outing: false,
        }
    }
}

impl LoadSteps {
    /// After learning: the learned radii (zero) are the radii of the latest stop, with no
    /// load on board beyond the learned one.
    pub fn learned(&mut self) {
        *self = LoadSteps {
            stop_radius: PerWheel::splat(0.0),
            event_active: self.event_active,
            ..LoadSteps::default()
        };
    }

    /// Resumed from a state that did not keep the steps, with the tyres learned and the
    /// radii `now`: every present decrease is taken as a load's (fading as a counted one does).
    pub fn resumed(&mut self, now: PerWheel<f64>) {
        self.learned();
        self.stop_radius = now;
        self.load_decrease = now.map(|r| if r < 0.0 { -r } else { 0.0 });
    }

    /// One tick's load-change flag of the context: whether a load-change event starts that
    /// [`event`](Self::event) must be told of (with the tyres learned).
    pub fn starts(&mut self, load_changed: bool) -> bool {
        let starts = load_changed && !self.event_active;
        self.event_active = load_changed;
        starts && !self.stop_radius.fl.is_nan()
    }

    /// A load-change event starts at `time_s` with the radii `now`: the settled step of the
    /// one before is counted (or, unsettled or under the share within an outing, merged
    /// into this one).
    pub fn event(&mut self, time_s: f64, now: PerWheel<f64>, tolerance: PerWheel<f64>) {
        let apart_s = time_s - self.event_s;
        let outing = (0.0..OUTING_S).contains(&apart_s);
        self.event_s = time_s;
        self.outing = outing;
        if self.settled() {
            let fade = libm::exp(-1.0 / LOAD_MEMORY_EVENTS);
            for w in Wheel::ALL {
                let step = self.step[w];
                let counted = step.is_finite() && libm::fabs(step) >= STEP_SHARE * tolerance[w];
                if outing && !counted {
                    continue;
                }
                self.load_decrease[w] *= fade;
                if counted {
                    // What the radius did over the whole drive, as long as it stays near
                    // the step read (a deflation later in the drive is not the load's).
                    let margin = read_margin(step);
                    let whole = self.stop_radius[w] - now[w];
                    self.load_decrease[w] += if whole.is_finite() {
                        whole.clamp(step - margin, step + margin)
                    } else {
                        step
                    };
                }
                self.load_decrease[w] = self.load_decrease[w].clamp(0.0, (-now[w]).max(0.0));
                self.stop_radius[w] = now[w];
            }
        }
        self.since_s = 0.0;
        self.step = PerWheel::splat(f64::NAN);
    }

    /// After a block of `elapsed_s` of valid driving, with the radii `now` and the smoothing
    /// time they follow a step with.
    pub fn block(&mut self, elapsed_s: f64, now: PerWheel<f64>, smoothing_s: f64) {
        if self.stop_radius.fl.is_nan() {
            return;
        }
        self.since_s += elapsed_s.max(0.0);
        if !self.settled() && self.since_s >= SETTLE_SMOOTHING * smoothing_s {
            self.step = PerWheel::from_fn(|w| self.stop_radius[w] - now[w]);
        }
    }

    fn settled(&self) -> bool {
        self.step.fl.is_finite()
    }

    /// The wheels whose decrease (`-now`) the loads on board could explain: the decrease
    /// beyond the counted steps (and the latest event's, once settled) is short of
    /// `evidence_at`. Every wheel until the latest event's step is settled; `None` before
    /// the tyres are learned. `tolerance` is the band the step share is of.
    pub fn explained(
        &self,
        now: PerWheel<f64>,
        tolerance: PerWheel<f64>,
        evidence_at: PerWheel<f64>,
    ) -> Option<WheelSet> {
        if self.stop_radius.fl.is_nan() {
            return None;
        }
        if !self.settled() {
            return Some(WheelSet::ALL);
        }
        Some(
            Wheel::ALL
                .into_iter()
                .filter(|&w| {
                    let step = self.step[w];
                    let latest = if self.outing || libm::fabs(step) >= STEP_SHARE * tolerance[w] {
                        step + read_margin(step)
                    } else {
                        0.0
                    };
                    let decrease = -now[w];
                    // NaN-safe: a wheel whose figures are not finite stays explained.
                    let beyond = decrease - (self.load_decrease[w] + latest).max(0.0);
                    matches!(
                        beyond.partial_cmp(&evidence_at[w]),
                        None | Some(core::cmp::Ordering::Less)
                    )
                })
                .fold(WheelSet::EMPTY, WheelSet::with),
        )
    }

    /// The radius decrease the loads on board explain, per wheel (fractions).
    pub fn load_decrease(&self) -> PerWheel<f64> {
        self.load_decrease
    }

    /// The state, to persist.
    pub fn parts(&self) -> [f64; LOAD_STEPS_PARTS] {
        let mut p = [0.0; LOAD_STEPS_PARTS];
        let values = self
            .stop_radius
            .into_array()
            .into_iter()
            .chain(self.load_decrease.into_array())
            .chain([self.since_s])
            .chain(self.step.into_array())
            .chain([
                if self.event_active { 1.0 } else { 0.0 },
                self.event_s,
                if self.outing { 1.0 } else { 0.0 },
            ]);
        for (slot, v) in p.iter_mut().zip(values) {
            *slot = v;
        }
        p
    }

    /// Restores [`parts`](Self::parts); `None` when they cannot be a state.
    pub fn from_parts(p: [f64; LOAD_STEPS_PARTS]) -> Option<Self> {
        let [
            s0,
            s1,
            s2,
            s3,
            l0,
            l1,
            l2,
            l3,
            since_s,
            t0,
            t1,
            t2,
            t3,
            active,
            event_s,
            outing,
        ] = p;
        let s = LoadSteps {
            stop_radius: PerWheel::new(s0, s1, s2, s3),
            load_decrease: PerWheel::new(l0, l1, l2, l3),
            since_s,
            step: PerWheel::new(t0, t1, t2, t3),
            event_active: active != 0.0,
            event_s,
            outing: outing != 0.0,
        };
        let ok = s
            .load_decrease
            .iter()
            .all(|(_, x)| x.is_finite() && *x >= 0.0)
            && s.since_s.is_finite()
            && s.since_s >= 0.0
            && s.stop_radius.iter().all(|(_, x)| !x.is_infinite())
            && s.step.iter().all(|(_, x)| !x.is_infinite())
            && !s.event_s.is_infinite();
        ok.then_some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 0.002;
    /// Midway between the band and a designed decrease of 2.5 bands.
    const LEVEL: f64 = 1.75 * TOL;
    const SMOOTHING_S: f64 = 120.0;

    fn tol() -> PerWheel<f64> {
        PerWheel::splat(TOL)
    }

    fn rear(decrease: f64) -> PerWheel<f64> {
        PerWheel::new(0.0, 0.0, -decrease, -decrease)
    }

    /// A learned car whose radii follow the drives.
    struct Car {
        steps: LoadSteps,
        radii: PerWheel<f64>,
        /// The time of the next stop, s.
        time_s: f64,
        /// Time between stops, s.
        gap_s: f64,
    }

    impl Car {
        fn new() -> Self {
            let mut steps = LoadSteps::default();
            assert_eq!(
                steps.explained(rear(0.003), tol(), PerWheel::splat(LEVEL)),
                None
            );
            steps.learned();
            Car {
                steps,
                radii: rear(0.0),
                time_s: 0.0,
                gap_s: 86_400.0,
            }
        }

        /// A stop with a load-change event, then `driven_s` of valid driving on `radii`.
        fn drive(&mut self, radii: PerWheel<f64>, driven_s: usize) {
            if self.steps.starts(true) {
                self.steps.event(self.time_s, self.radii, tol());
            }
            assert!(!self.steps.starts(false));
            self.time_s += self.gap_s;
            for _ in 0..driven_s {
                self.steps.block(1.0, radii, SMOOTHING_S);
            }
            self.radii = radii;
        }

        fn explained(&self) -> Option<WheelSet> {
            self.steps
                .explained(self.radii, tol(), PerWheel::splat(LEVEL))
        }
    }

    #[test]
    fn a_load_step_explains_its_decrease_over_the_drives_it_is_carried() {
        let mut car = Car::new();
        car.drive(rear(0.0), 400);
        // A wheel within the band is trivially explained.
        assert_eq!(car.explained(), Some(WheelSet::ALL));
        // 57 kg more on each rear corner: 0.28 %; unsettled, then settled.
        car.drive(rear(0.0028), 100);
        assert_eq!(car.explained(), Some(WheelSet::ALL));
        car.drive(rear(0.0028), 0);
        car.steps.block(400.0, rear(0.0028), SMOOTHING_S);
        // Merged into this event; settled.
        assert_eq!(car.explained(), Some(WheelSet::ALL));
        // Carried over five more drives, then taken out: it fades from 0.28 % by 1/e per ten
        // stops.
        for _ in 0..5 {
            car.drive(rear(0.0028), 400);
            assert_eq!(car.explained(), Some(WheelSet::ALL));
        }
        let faded = 0.0028 * (-4.0 / LOAD_MEMORY_EVENTS).exp();
        assert!((car.steps.load_decrease().rl - faded).abs() < 1e-12);
        car.drive(rear(0.0), 400);
        car.drive(rear(0.0), 400);
        assert_eq!(car.steps.load_decrease(), PerWheel::splat(0.0));
        // A decrease on the rear that did not step at the stop is not the load's.
        car.drive(rear(0.0), 400);
        car.radii = rear(0.004);
        let front = WheelSet::axle(itpms_core::Axle::Front);
        assert_eq!(car.explained(), Some(front));
    }

    #[test]
    fn a_heavy_load_may_go_on_moving_the_radii_after_its_step_is_read() {
        // 0.4 % read at the settle time, then the rear radii go on shrinking within the
        // drive, to 0.45, 0.58 or 0.65 %. With the level set low (a run-flat tyre's: 0.12 %),
        // 0.58 % is 0.18 % beyond the read step and would pass it: within the margin (0.4 %
        // + 25 % = 0.5 %) it is the load's; 0.65 % is 0.15 % beyond the margin and is not.
        for (then, explained, counted) in [
            (0.0045, WheelSet::ALL, 0.0045),
            (0.0058, WheelSet::ALL, 0.005),
            (0.0065, WheelSet::axle(itpms_core::Axle::Front), 0.005),
        ] {
            let mut car = Car::new();
            car.drive(rear(0.0), 400);
            car.drive(rear(0.004), 400);
            let level = PerWheel::splat(0.0012);
            car.radii = rear(then);
            car.steps.block(600.0, car.radii, SMOOTHING_S);
            assert_eq!(
                car.steps.explained(car.radii, tol(), level),
                Some(explained),
                "rear at {then}"
            );
            // At the next stop the load is counted at its whole drive's change, within the
            // margin of the read step.
            car.drive(rear(then), 0);
            let l = car.steps.load_decrease().rl;
            assert!((l - counted).abs() < 1e-12, "rear at {then}: counted {l}");
        }
    }

    #[test]
    fn a_slow_leak_is_not_explained_once_beyond_the_band() {
        let mut car = Car::new();
        // 0.021 % a day, one drive a day, with a wander of +-0.03 % from drive to drive (its
        // steps, up to 0.081 %, stay below the step share of the band).
        let mut cleared_at = None;
        for day in 0..60 {
            let wander = if day % 2 == 0 { 0.0003 } else { -0.0003 };
            car.drive(rear(0.00021 * day as f64 + wander), 400);
            if cleared_at.is_none() && car.explained().is_some_and(|e| !e.contains(Wheel::RL)) {
                cleared_at = Some(day);
            }
        }
        // Past the level (0.35 %) from day 16 (0.366 %; 0.324 % on day 14): cleared then.
        assert_eq!(cleared_at, Some(16));
        assert_eq!(car.steps.load_decrease(), PerWheel::splat(0.0));
    }

    #[test]
    fn loads_in_small_steps_are_counted_when_their_stops_come_close() {
        let mut car = Car::new();
        car.drive(rear(0.0), 400);
        // 0.14 % at one stop, a short drive, 0.14 % more at the next: each below the step
        // share alone, together a load.
        car.drive(rear(0.0014), 100);
        car.drive(rear(0.0028), 400);
        assert_eq!(car.steps.load_decrease(), PerWheel::splat(0.0));
        assert_eq!(car.explained(), Some(WheelSet::ALL));
        car.drive(rear(0.0028), 400);
        assert!((car.steps.load_decrease().rl - 0.0028).abs() < 1e-12);
        assert_eq!(car.explained(), Some(WheelSet::ALL));
    }

    #[test]
    fn loads_in_small_steps_at_the_stops_of_an_outing_count_together() {
        for (gap_s, counted) in [(1800.0, true), (86_400.0, false)] {
            let mut car = Car::new();
            car.drive(rear(0.0), 400);
            car.gap_s = gap_s;
            car.drive(rear(0.0), 400);
            // 0.09 % at one stop, 0.09 % more at the next, each with a settled drive.
            car.drive(rear(0.0009), 400);
            car.drive(rear(0.0018), 400);
            car.drive(rear(0.0018), 400);
            let l = car.steps.load_decrease().rl;
            if counted {
                assert!((l - 0.0018).abs() < 1e-12, "{l}");
            } else {
                assert_eq!(l, 0.0);
            }
        }
    }

    #[test]
    fn a_load_carried_for_many_stops_is_no_longer_explained() {
        let mut car = Car::new();
        car.drive(rear(0.0), 400);
        // An overload: 0.5 % on each rear corner.
        car.drive(rear(0.005), 400);
        let mut explained_for = 0;
        while car.explained() == Some(WheelSet::ALL) && explained_for < 100 {
            car.drive(rear(0.005), 400);
            explained_for += 1;
        }
        // Counted at the first stop after it went in, 0.5 % fading by 1/e per ten stops
        // leaves at most 0.15 % (the decrease beyond it reaching the 0.35 % level) after
        // 10 ln(0.5 / 0.15) = 12.04 more stops: the fourteenth.
        assert_eq!(explained_for, 14);
    }

    #[test]
    fn the_latest_step_of_an_outing_counts_whatever_its_size() {
        for (outing, explained) in [
            (true, WheelSet::ALL),
            (false, WheelSet::axle(itpms_core::Axle::Front)),
        ] {
            let mut car = Car::new();
            // A drift of 0.09 % a day for three days (each step under the share), then
            // 0.2 % of load at a stop and 0.09 % more at the next, 20 min or a day later:
            // 0.56 % in all, 0.36 % beyond the counted load (past the 0.35 % level) unless
            // the second step counts.
            for d in [0.0009, 0.0018, 0.0027] {
                car.drive(rear(d), 400);
            }
            if outing {
                car.gap_s = 1200.0;
            }
            car.drive(rear(0.0047), 400);
            car.drive(rear(0.0056), 400);
            assert!((car.steps.load_decrease().rl - 0.002).abs() < 1e-12);
            assert_eq!(car.explained(), Some(explained), "outing {outing}");
        }
    }

    #[test]
    fn a_state_without_the_steps_takes_the_present_decrease_as_a_load() {
        let mut car = Car::new();
        car.steps.resumed(rear(0.005));
        car.radii = rear(0.005);
        assert_eq!(car.explained(), Some(WheelSet::ALL));
        car.drive(rear(0.005), 400);
        assert!((car.steps.load_decrease().rl - 0.005).abs() < 1e-12);
        assert_eq!(car.explained(), Some(WheelSet::ALL));
    }

    #[test]
    fn parts_round_trip_and_bad_parts_are_refused() {
        let mut car = Car::new();
        car.drive(rear(0.003), 400);
        car.drive(rear(0.003), 400);
        let s = car.steps;
        let back = LoadSteps::from_parts(s.parts());
        assert_eq!(back.map(|b| b.parts()), Some(s.parts()));
        assert!(LoadSteps::from_parts(LoadSteps::default().parts()).is_some());
        let mut bad = s.parts();
        bad[4] = -1.0;
        assert!(LoadSteps::from_parts(bad).is_none());
        bad[4] = f64::NAN;
        assert!(LoadSteps::from_parts(bad).is_none());
    }
}
