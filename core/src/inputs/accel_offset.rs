//! The offset of the longitudinal accelerometer, estimated over a drive against the wheel
//! speeds.
//!
//! The accelerometer measures the vehicle's acceleration plus the road's grade (`g sin`
//! of it) plus an offset: the sensor's own, and the body's pitch on its springs with the
//! load of the day (a bag in the trunk pitches the car by a few tenths of a degree, 0.05 m/s^2).
//! The offset changes from drive to drive, and a detector that multiplies the tractive
//! acceleration by a slip slope reads it as a radius difference between the axles. Over a
//! drive the mean of `a_x - dv/dt` is the offset plus the mean grade, the height gained over
//! the distance. The mean grade is not small early in a drive: over the simulator's roads its
//! spread after `T` seconds of driving is about `GRADE_WANDER_M2PS3 / T` in variance (0.06
//! m/s^2 after 5 min, 0.02 after 35 min), more than the sensor's own spread (0.05) for the
//! first ten minutes. The estimate is that mean shrunk towards zero by the two variances,
//! `mean * s^2 / (s^2 + GRADE_WANDER_M2PS3 / T)` with the sensor's spread `s` (the posterior
//! mean of a Gaussian offset seen through a Gaussian mean grade), limited to
//! [`OFFSET_LIMIT_SDS`] times `s` (a drive up a pass is not read as an offset larger than the
//! sensor can have). It is kept through standstills and waits at lights: only a gap between
//! samples of more than [`OFFSET_NEW_DRIVE_GAP_S`], an ignition cycle, begins a new drive.
//! A load put in at a stop pitches the body, which the estimate follows only as fast as its
//! mean does.

/// The mean grade's variance times the driving time it is averaged over, (m/s^2)^2 s:
/// measured over the simulator's drives of every cycle (0.060 m/s^2 rms after 5 min, 0.021
/// after 35 min: about `1.1 / T`).
pub const GRADE_WANDER_M2PS3: f64 = 1.1;
/// The estimate's limit, in standard deviations of the sensor's offset.
pub const OFFSET_LIMIT_SDS: f64 = 3.0;
/// Number of values in [`AccelOffset::parts`].
pub const ACCEL_OFFSET_PARTS: usize = 6;
/// The longest step that continues a segment of the integral, s.
const LONGEST_STEP_S: f64 = 0.1;
/// A gap between samples longer than this is an ignition cycle: a new drive, s.
pub const OFFSET_NEW_DRIVE_GAP_S: f64 = 30.0;

/// The longitudinal-accelerometer offset since the ignition was switched on; see the module
/// documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelOffset {
    /// The sensor's offset spread, m/s^2.
    offset_sd_mps2: f64,
    /// Integral of the measured acceleration over the segments, m/s.
    accel_integral_mps: f64,
    /// Speed gained over the same segments, m/s.
    speed_gain_mps: f64,
    /// Time of the segments, s.
    time_s: f64,
    /// The last sample of the current segment: time, speed.
    last: Option<(f64, f64)>,
    /// The time of the last sample of any segment, s.
    last_time_s: Option<f64>,
}

impl AccelOffset {
    /// An estimator for a sensor whose offset spreads by `offset_sd_mps2` (sd) from drive to
    /// drive.
    pub fn new(offset_sd_mps2: f64) -> Self {
        AccelOffset {
            offset_sd_mps2: if offset_sd_mps2.is_finite() {
                offset_sd_mps2.max(0.0)
            } else {
                0.0
            },
            accel_integral_mps: 0.0,
            speed_gain_mps: 0.0,
            time_s: 0.0,
            last: None,
            last_time_s: None,
        }
    }

    /// A sample at `time_s` that is not added (standing, braking, outside the conditions):
    /// the drive goes on. More than [`OFFSET_NEW_DRIVE_GAP_S`] after the last sample, or
    /// before it, a new drive begins: then it returns true.
    pub fn tick(&mut self, time_s: f64) -> bool {
        if !time_s.is_finite() {
            return false;
        }
        let new_drive = self
            .last_time_s
            .is_some_and(|t0| !(time_s >= t0 && time_s - t0 <= OFFSET_NEW_DRIVE_GAP_S));
        if new_drive {
            self.restart();
        }
        self.last_time_s = Some(time_s);
        new_drive
    }

    /// Takes the sample at `time_s`: measured acceleration `accel_mps2`, vehicle speed from
    /// the wheels `speed_mps`. A sample more than 0.1 s after the last added one begins a
    /// new segment (the time between is left out); see [`tick`](Self::tick) for a new
    /// drive. Call [`interrupt`](Self::interrupt) where the wheel speeds do not give the
    /// vehicle's speed (wheels locking or spinning).
    pub fn add(&mut self, time_s: f64, accel_mps2: f64, speed_mps: f64) {
        if !(time_s.is_finite() && accel_mps2.is_finite() && speed_mps.is_finite()) {
            self.last = None;
            return;
        }
        self.tick(time_s);
        if let Some((t0, v0)) = self.last {
            let dt = time_s - t0;
            if dt > 0.0 && dt <= LONGEST_STEP_S {
                self.accel_integral_mps += accel_mps2 * dt;
                self.speed_gain_mps += speed_mps - v0;
                self.time_s += dt;
            }
        }
        self.last = Some((time_s, speed_mps));
    }

    /// Ends the current segment.
    pub fn interrupt(&mut self) {
        self.last = None;
    }

    /// A new drive (the ignition was switched on): the offset is estimated afresh.
    pub fn restart(&mut self) {
        *self = AccelOffset::new(self.offset_sd_mps2);
    }

    /// The state to persist: the integrals, the segments' time and the last sample (NaN
    /// where there is none).
    pub fn parts(&self) -> [f64; ACCEL_OFFSET_PARTS] {
        let (t, v) = self.last.unwrap_or((f64::NAN, f64::NAN));
        [
            self.accel_integral_mps,
            self.speed_gain_mps,
            self.time_s,
            t,
            v,
            self.last_time_s.unwrap_or(f64::NAN),
        ]
    }

    /// Restores [`parts`](Self::parts); values that are not finite where they must be are
    /// refused (the estimator is left as it was).
    pub fn restore(&mut self, parts: [f64; ACCEL_OFFSET_PARTS]) -> Result<(), crate::Error> {
        let [a, dv, time, t, v, last] = parts;
        if !(a.is_finite() && dv.is_finite() && time.is_finite() && time >= 0.0) {
            return Err(crate::Error::Snapshot {
                detector: "accelerometer offset".into(),
                reason: "an integral or the time is not a finite number".into(),
            });
        }
        self.accel_integral_mps = a;
        self.speed_gain_mps = dv;
        self.time_s = time;
        self.last = (t.is_finite() && v.is_finite()).then_some((t, v));
        self.last_time_s = last.is_finite().then_some(last);
        Ok(())
    }

    /// The estimated offset, m/s^2: the drive's mean of `a_x - dv/dt` shrunk by the mean
    /// grade's variance (0 before any driving).
    pub fn offset_mps2(&self) -> f64 {
        let sd2 = self.offset_sd_mps2 * self.offset_sd_mps2;
        if self.time_s <= 0.0 || sd2 <= 0.0 {
            return 0.0;
        }
        let mean = (self.accel_integral_mps - self.speed_gain_mps) / self.time_s;
        let shrink = sd2 / (sd2 + GRADE_WANDER_M2PS3 / self.time_s);
        let limit = OFFSET_LIMIT_SDS * self.offset_sd_mps2;
        (mean * shrink).clamp(-limit, limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shrink of a mean over `time_s` of driving, for a sensor spread of 0.05.
    fn shrink(time_s: f64) -> f64 {
        0.0025 / (0.0025 + GRADE_WANDER_M2PS3 / time_s)
    }

    /// Stop-and-go with an offset of 0.07 m/s^2 and a grade that goes up and back down: the
    /// mean of `a_x - dv/dt` is the offset, and the estimate that mean shrunk by the mean
    /// grade's variance over the driving time.
    #[test]
    fn finds_the_offset_of_a_drive_that_ends_as_high_as_it_began() {
        let mut e = AccelOffset::new(0.05);
        let (dt, offset) = (0.012, 0.07);
        let mut v = 10.0;
        let n = 50_000;
        for i in 0..n {
            let t = i as f64 * dt;
            let a = 0.8 * libm::sin(t / 7.0);
            let grade_accel = 0.4 * libm::sin(2.0 * core::f64::consts::PI * t / (n as f64 * dt));
            v += a * dt;
            e.add(t, a + grade_accel + offset, v);
            if i == 100 {
                assert!(e.offset_mps2().abs() < 1e-3, "a second is no estimate");
            }
        }
        let expected = offset * shrink((n - 1) as f64 * dt);
        assert!(
            (e.offset_mps2() - expected).abs() < 0.002,
            "{} against {expected}",
            e.offset_mps2()
        );
        // Limited to three offset spreads.
        let mut big = AccelOffset::new(0.05);
        for i in 0..20_000 {
            big.add(i as f64 * 0.01, 1.0, 10.0);
        }
        assert!((big.offset_mps2() - 0.15).abs() < 1e-12);
        big.restart();
        assert_eq!(big.offset_mps2(), 0.0);
        // Gaps are left out: the speed gained over a gap is not counted.
        let mut gap = AccelOffset::new(0.05);
        for i in 0..20_000 {
            let t = i as f64 * 0.01 + if i >= 10_000 { 20.0 } else { 0.0 };
            let v = if i >= 10_000 { 20.0 } else { 10.0 };
            gap.add(t, 0.02, v);
        }
        let expected = 0.02 * shrink(2.0 * 9_999.0 * 0.01);
        assert!(
            (gap.offset_mps2() - expected).abs() < 1e-9,
            "{} against {expected}",
            gap.offset_mps2()
        );
        gap.add(f64::NAN, 0.0, 0.0);
        // Its state comes back whole; a damaged one is refused.
        let mut back = AccelOffset::new(0.05);
        back.restore(gap.parts()).unwrap();
        assert_eq!(back, gap);
        assert!(back.restore([f64::NAN; ACCEL_OFFSET_PARTS]).is_err());
        // An ignition cycle begins a new drive.
        assert!(gap.tick(1e4));
        assert_eq!(gap.offset_mps2(), 0.0);
        // No sensor spread, no offset.
        let mut none = AccelOffset::new(0.0);
        for i in 0..20_000 {
            none.add(i as f64 * 0.01, 1.0, 10.0);
        }
        assert_eq!(none.offset_mps2(), 0.0);
    }

    /// A wait of a minute at a light, its ticks seen, keeps the drive; the same minute
    /// without a tick is an ignition cycle.
    #[test]
    fn keeps_the_drive_through_a_standstill() {
        let drive = |ticks_while_standing: bool| {
            let mut e = AccelOffset::new(0.05);
            let mut t = 0.0;
            for _ in 0..30_000 {
                e.add(t, 0.05, 10.0);
                t += 0.01;
            }
            let before = e.offset_mps2();
            for _ in 0..6_000 {
                if ticks_while_standing {
                    assert!(!e.tick(t));
                }
                t += 0.01;
            }
            e.add(t, 0.05, 10.0);
            (before, e.offset_mps2())
        };
        let (before, after) = drive(true);
        assert!(before > 0.0 && (after - before).abs() < 1e-12);
        assert_eq!(drive(false).1, 0.0);
    }
}
