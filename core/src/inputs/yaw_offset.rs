//! The offset of the yaw-rate sensor, measured while the vehicle stands.
//!
//! A yaw-rate sensor's offset changes from drive to drive (0.003 rad/s is a usual spread),
//! and a detector that divides the cornering geometry out of the wheel speeds reads it as a
//! radius difference between the left and the right wheels: `track * offset / v`, 0.03 % at
//! 15 m/s, the same sign on both axles. Standing, the vehicle does not turn, so the sensor
//! reads its offset and its noise alone: the estimate is the mean of the yaw rate over the
//! ticks of the drive at which every wheel speed read zero, used once it holds
//! [`YAW_MIN_STANDSTILL_S`] of them (about half a second at the usual tick: the noise of
//! 0.004 rad/s averages to a tenth of the offset's spread). ESC units zero their yaw rate
//! the same way. A reading beyond [`YAW_STANDSTILL_LIMIT_RADPS`] is not a standstill (a
//! turntable, a ferry turning) and is left out. Only a gap between samples of more than
//! [`OFFSET_NEW_DRIVE_GAP_S`], an ignition cycle, begins a new drive.

use crate::inputs::OFFSET_NEW_DRIVE_GAP_S;

/// Standstill time before the estimate is used, s.
pub const YAW_MIN_STANDSTILL_S: f64 = 0.5;
/// The largest |yaw rate| read as a standstill's, rad/s (a sensor's offset is a few
/// thousandths).
pub const YAW_STANDSTILL_LIMIT_RADPS: f64 = 0.03;
/// Number of values in [`YawOffset::parts`].
pub const YAW_OFFSET_PARTS: usize = 4;
/// The longest step counted as standstill time, s.
const LONGEST_STEP_S: f64 = 0.1;

/// The yaw-rate sensor's offset this drive, from its standstills; see the module
/// documentation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct YawOffset {
    /// Sum of the yaw rate over the standstill ticks, rad/s.
    sum_radps: f64,
    /// Standstill ticks.
    n: f64,
    /// Standstill time, s.
    standstill_s: f64,
    /// The time of the last sample, s.
    last_time_s: Option<f64>,
}

impl YawOffset {
    /// Takes the sample at `time_s`: `yaw_radps` the yaw-rate sensor's reading where it is
    /// valid, `standing` whether every wheel speed reads zero. More than
    /// [`OFFSET_NEW_DRIVE_GAP_S`] after the last sample, or before it, a new drive begins.
    pub fn add(&mut self, time_s: f64, yaw_radps: Option<f64>, standing: bool) {
        if !time_s.is_finite() {
            return;
        }
        let step_s = match self.last_time_s {
            Some(t0) if time_s >= t0 && time_s - t0 <= OFFSET_NEW_DRIVE_GAP_S => time_s - t0,
            Some(_) => {
                *self = YawOffset::default();
                0.0
            }
            None => 0.0,
        };
        self.last_time_s = Some(time_s);
        if let Some(yaw) = yaw_radps
            && standing
            && yaw.is_finite()
            && libm::fabs(yaw) <= YAW_STANDSTILL_LIMIT_RADPS
        {
            self.sum_radps += yaw;
            self.n += 1.0;
            self.standstill_s += step_s.min(LONGEST_STEP_S);
        }
    }

    /// The estimated offset, rad/s: 0 until [`YAW_MIN_STANDSTILL_S`] of standstill.
    pub fn offset_radps(&self) -> f64 {
        if self.standstill_s < YAW_MIN_STANDSTILL_S || self.n < 1.0 {
            0.0
        } else {
            self.sum_radps / self.n
        }
    }

    /// The state to persist (NaN for no last sample).
    pub fn parts(&self) -> [f64; YAW_OFFSET_PARTS] {
        [
            self.sum_radps,
            self.n,
            self.standstill_s,
            self.last_time_s.unwrap_or(f64::NAN),
        ]
    }

    /// Restores [`parts`](Self::parts); values that are not finite where they must be are
    /// refused (the estimator is left as it was).
    pub fn restore(&mut self, parts: [f64; YAW_OFFSET_PARTS]) -> Result<(), crate::Error> {
        let [sum, n, standstill, last] = parts;
        if !(sum.is_finite() && n.is_finite() && n >= 0.0 && standstill.is_finite()) {
            return Err(crate::Error::Snapshot {
                detector: "yaw-rate offset".into(),
                reason: "a sum or a count is not a finite number".into(),
            });
        }
        *self = YawOffset {
            sum_radps: sum,
            n,
            standstill_s: standstill,
            last_time_s: last.is_finite().then_some(last),
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mean of the standstill readings, once half a second of them is in; driving ticks
    /// and readings too large for a standstill are left out; an ignition cycle forgets it.
    #[test]
    fn measures_the_offset_while_standing() {
        let mut e = YawOffset::default();
        let dt = 0.012;
        let mut t = 0.0;
        // Driving in a curve: nothing measured.
        for _ in 0..1000 {
            e.add(t, Some(0.2), false);
            t += dt;
        }
        assert_eq!(e.offset_radps(), 0.0);
        // A standstill with an offset of 0.003 and alternating noise.
        for i in 0..100 {
            let noise = if i % 2 == 0 { 0.004 } else { -0.004 };
            e.add(t, Some(0.003 + noise), true);
            t += dt;
            if i == 20 {
                assert_eq!(e.offset_radps(), 0.0, "not before half a second");
            }
        }
        assert!(
            (e.offset_radps() - 0.003).abs() < 1e-12,
            "{}",
            e.offset_radps()
        );
        // A turntable is no standstill; a missing yaw rate adds nothing.
        e.add(t, Some(0.3), true);
        e.add(t + dt, None, true);
        assert!((e.offset_radps() - 0.003).abs() < 1e-12);
        // Its state comes back whole; a damaged one is refused.
        let mut back = YawOffset::default();
        back.restore(e.parts()).unwrap();
        assert_eq!(back, e);
        assert!(back.restore([f64::NAN; YAW_OFFSET_PARTS]).is_err());
        // An ignition cycle begins a new drive.
        e.add(t + 100.0, Some(0.0), false);
        assert_eq!(e.offset_radps(), 0.0);
    }
}
