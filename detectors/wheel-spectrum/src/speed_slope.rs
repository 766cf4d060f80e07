//! The car's common speed dependence of the resonance peak, learned after a reset.
//!
//! The spectral peak of the road-excited torsional mode is not where the mode is: the road's
//! excitation and the wheel's kinematic speed variation underneath it shape it, and both
//! change with speed. Over the fleet the peak rose by 0.017-0.073 Hz per m/s (0.034 on the
//! median car of the tuning half), so a reference learned on the motorway read a town drive
//! 1-2 Hz low, about the drop designed for. The four wheels of a car share the dependence; it is
//! learned as the least-squares line of each window's offset from the references (the median
//! over the wheels) against the window's speed, from the windows of the first hours after a
//! reset (when the tyres are as set), shrunk towards a prior slope while the speeds seen
//! spread little.

/// Running sums of the line fit, and the windows it has learned.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct SpeedSlope {
    pub(crate) windows: u32,
    sx: f64,
    sy: f64,
    sxx: f64,
    sxy: f64,
}

/// The steepest speed dependence taken, Hz per m/s (the fleet's steepest is 0.073).
const MAX_HZ_PER_MPS: f64 = 0.1;

impl SpeedSlope {
    /// Learns one window's offset `y_hz` from the references at a speed `x_mps` from theirs;
    /// non-finite values are left out.
    pub(crate) fn add(&mut self, x_mps: f64, y_hz: f64) {
        if !(x_mps.is_finite() && y_hz.is_finite()) {
            return;
        }
        self.windows = self.windows.saturating_add(1);
        self.sx += x_mps;
        self.sy += y_hz;
        self.sxx += x_mps * x_mps;
        self.sxy += x_mps * y_hz;
    }

    /// The slope, Hz per m/s: the least-squares slope with `prior_hz_per_mps` weighing as
    /// much as `prior_weight` of squared speed deviations ((m/s)^2 summed over windows),
    /// within 0 and [`MAX_HZ_PER_MPS`].
    pub(crate) fn slope(&self, prior_hz_per_mps: f64, prior_weight: f64) -> f64 {
        let n = f64::from(self.windows);
        let (sxx, sxy) = if self.windows >= 2 {
            let (mx, my) = (self.sx / n, self.sy / n);
            ((self.sxx - n * mx * mx).max(0.0), self.sxy - n * mx * my)
        } else {
            (0.0, 0.0)
        };
        let b = (sxy + prior_weight * prior_hz_per_mps) / (sxx + prior_weight);
        if b.is_finite() {
            b.clamp(0.0, MAX_HZ_PER_MPS)
        } else {
            prior_hz_per_mps.clamp(0.0, MAX_HZ_PER_MPS)
        }
    }

    /// The sums, for a snapshot.
    pub(crate) fn parts(&self) -> [f64; 5] {
        [
            f64::from(self.windows),
            self.sx,
            self.sy,
            self.sxx,
            self.sxy,
        ]
    }

    /// From [`parts`](Self::parts); `None` if a value is not finite or the count is not one.
    pub(crate) fn from_parts(p: [f64; 5]) -> Option<Self> {
        let [n, sx, sy, sxx, sxy] = p;
        let count_ok = n >= 0.0 && n <= f64::from(u32::MAX) && libm::trunc(n) == n;
        (count_ok && p.iter().all(|v| v.is_finite()) && sxx >= 0.0).then_some(SpeedSlope {
            windows: n as u32,
            sx,
            sy,
            sxx,
            sxy,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_recovered_whatever_its_level() {
        let mut s = SpeedSlope::default();
        for i in 0..50 {
            let x = -15.0 + 0.6 * f64::from(i);
            s.add(x, 3.0 + 0.04 * x);
        }
        // A prior of no weight leaves the least-squares slope exactly.
        assert!((s.slope(0.0, 0.0) - 0.04).abs() < 1e-12);
    }

    #[test]
    fn without_a_spread_of_speeds_the_prior_holds() {
        let mut s = SpeedSlope::default();
        for _ in 0..100 {
            s.add(3.0, -1.2);
        }
        assert!((s.slope(0.026, 2000.0) - 0.026).abs() < 1e-12);
        // Half the weight from the data, half from the prior: the mean of the two slopes.
        let mut t = SpeedSlope::default();
        t.add(-10.0, -0.5);
        t.add(10.0, 0.5);
        // Sxx = 200, Sxy = 10: (10 + 200 * 0.01) / (200 + 200) = 0.03.
        assert!((t.slope(0.01, 200.0) - 0.03).abs() < 1e-12);
    }

    #[test]
    fn the_slope_stays_within_its_bounds_and_ignores_non_finite_input() {
        let mut s = SpeedSlope::default();
        s.add(-1.0, 1.0);
        s.add(1.0, -1.0);
        s.add(f64::NAN, 5.0);
        s.add(2.0, f64::INFINITY);
        assert_eq!(s.windows, 2);
        assert_eq!(s.slope(0.0, 0.0), 0.0);
        let mut t = SpeedSlope::default();
        t.add(-1.0, -1.0);
        t.add(1.0, 1.0);
        assert_eq!(t.slope(0.0, 0.0), MAX_HZ_PER_MPS);
        assert_eq!(SpeedSlope::default().slope(0.026, 0.0), 0.026);
    }

    #[test]
    fn its_parts_round_trip_and_bad_parts_are_refused() {
        let mut s = SpeedSlope::default();
        s.add(2.0, 0.1);
        s.add(-4.0, -0.2);
        assert_eq!(SpeedSlope::from_parts(s.parts()), Some(s));
        assert_eq!(SpeedSlope::from_parts([1.5, 0.0, 0.0, 0.0, 0.0]), None);
        assert_eq!(SpeedSlope::from_parts([1.0, f64::NAN, 0.0, 0.0, 0.0]), None);
        assert_eq!(SpeedSlope::from_parts([1.0, 0.0, 0.0, -1.0, 0.0]), None);
    }
}
