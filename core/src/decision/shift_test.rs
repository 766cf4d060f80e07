//! [`ShiftTest`]: one block indicator learned after a reset and then tested for a one-sided
//! shift with a CUSUM, the decision most of the block-wise detectors share.

use serde::{Deserialize, Serialize};

use crate::decision::{Cusum, gaussian_shift_llr};
use crate::error::Error;
use crate::inputs::Welford;

/// Which way the tested change moves the indicator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// The fault lowers the indicator.
    Fall,
    /// The fault raises the indicator.
    Rise,
}

/// Settings of [`ShiftTest`]; shifts and tolerances in the indicator's units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftParams {
    /// Blocks ignored after a reset (filters settling).
    pub settle_blocks: u32,
    /// Blocks learned after those before testing.
    pub learn_blocks: u32,
    /// Change still taken as nominal.
    pub tolerance: f64,
    /// The change the test is designed for (larger than `tolerance`).
    pub shift: f64,
    /// Least standard deviation of a block's indicator.
    pub sd_floor: f64,
    /// A block farther than this many design shifts from the learned mean counts at this
    /// distance (one block cannot decide alone).
    pub clip_shifts: f64,
    /// CUSUM threshold of the test's decision.
    pub cusum_threshold: f64,
    /// Which way the fault moves the indicator.
    pub direction: Direction,
}

impl ShiftParams {
    /// A test for a fall of `[tolerance, shift]`, learned over `learn_blocks` after
    /// `settle_blocks`, with a standard-deviation floor of 1e-3 and clipping at three design
    /// shifts (the settings the window-indicator detectors share).
    pub fn falling(
        settle_blocks: u32,
        learn_blocks: u32,
        [tolerance, shift]: [f64; 2],
        cusum_threshold: f64,
    ) -> Self {
        ShiftParams {
            settle_blocks,
            learn_blocks,
            tolerance,
            shift,
            sd_floor: 1e-3,
            clip_shifts: 3.0,
            cusum_threshold,
            direction: Direction::Fall,
        }
    }

    /// Checks the settings, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("settle_blocks", f64::from(self.settle_blocks), 0.0, 1e6)?;
        Error::check_range("learn_blocks", f64::from(self.learn_blocks), 3.0, 1e6)?;
        Error::check_range("tolerance", self.tolerance, 0.0, 1e6)?;
        Error::check_range(
            "shift",
            self.shift,
            self.tolerance * (1.0 + 1e-9) + 1e-12,
            1e6,
        )?;
        Error::check_positive("sd_floor", self.sd_floor)?;
        Error::check_range("clip_shifts", self.clip_shifts, 1.0, 100.0)?;
        Error::check_positive("cusum_threshold", self.cusum_threshold)?;
        Ok(())
    }
}

/// Numbers in a [`ShiftTest`] snapshot ([`ShiftTest::to_parts`]).
pub const SHIFT_TEST_PARTS: usize = 7;

/// Learns the mean and standard deviation of a block indicator over `learn_blocks` blocks
/// (after `settle_blocks`), then adds each block's Gaussian log-likelihood ratio of a
/// `shift` beyond `tolerance` against no change to a one-sided CUSUM.
///
/// ```
/// use itpms_core::decision::{Direction, ShiftParams, ShiftTest};
/// let params = ShiftParams {
///     settle_blocks: 1,
///     learn_blocks: 10,
///     tolerance: 0.01,
///     shift: 0.05,
///     sd_floor: 0.005,
///     clip_shifts: 3.0,
///     cusum_threshold: 20.0,
///     direction: Direction::Fall,
/// };
/// let mut t = ShiftTest::new(params)?;
/// for k in 0..11 {
///     assert!(t.add(1.0 + 0.003 * ((k % 3) as f64 - 1.0), k as f64).is_none()); // learning
/// }
/// assert!(t.learned());
/// assert!(t.add(1.0, 11.0).unwrap() < 0.0 && !t.alarm()); // nominal
/// let mut k = 12.0;
/// while !t.alarm() {
///     t.add(0.9, k); // the indicator fell by 0.1
///     k += 1.0;
/// }
/// assert!(k < 16.0);
/// assert!((t.last_change() + 0.1).abs() < 1e-3);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShiftTest {
    params: ShiftParams,
    learning: Welford,
    learned: bool,
    settled: u32,
    cusum: Cusum,
    last: f64,
}

impl ShiftTest {
    /// A test that learns first.
    pub fn new(params: ShiftParams) -> Result<Self, Error> {
        params.check()?;
        Ok(ShiftTest {
            params,
            learning: Welford::default(),
            learned: false,
            settled: 0,
            cusum: Cusum::new(params.cusum_threshold)?,
            last: f64::NAN,
        })
    }

    /// The settings.
    pub fn params(&self) -> &ShiftParams {
        &self.params
    }

    /// Whether learning has ended.
    pub fn learned(&self) -> bool {
        self.learned
    }

    /// Takes one block's indicator `x`: `None` while settling or learning (or for a
    /// non-finite `x`), then the block's log-likelihood-ratio increment (already added to
    /// the CUSUM).
    pub fn add(&mut self, x: f64, time_s: f64) -> Option<f64> {
        if !x.is_finite() {
            return None;
        }
        if self.settled < self.params.settle_blocks {
            self.settled += 1;
            return None;
        }
        if !self.learned {
            self.learning.add(x);
            self.learned = self.learning.n >= u64::from(self.params.learn_blocks);
            return None;
        }
        let p = &self.params;
        let d = x - self.learning.mean;
        self.last = d;
        let toward = match p.direction {
            Direction::Fall => -d,
            Direction::Rise => d,
        };
        let x = toward.min(p.clip_shifts * p.shift);
        let llr = gaussian_shift_llr(x - p.tolerance, p.shift - p.tolerance, self.learned_sd());
        self.cusum.update(llr, time_s);
        Some(llr)
    }

    /// Whether the test has decided.
    pub fn alarm(&self) -> bool {
        self.cusum.alarm()
    }

    /// The CUSUM statistic.
    pub fn statistic(&self) -> f64 {
        self.cusum.statistic()
    }

    /// The last tested block's indicator minus the learned mean (NaN before one).
    pub fn last_change(&self) -> f64 {
        self.last
    }

    /// The learned mean (NaN before any block was learned).
    pub fn learned_mean(&self) -> f64 {
        if self.learning.n == 0 {
            f64::NAN
        } else {
            self.learning.mean
        }
    }

    /// The standard deviation over the learning blocks, at least `sd_floor`.
    pub fn learned_sd(&self) -> f64 {
        libm::sqrt(self.learning.variance()).max(self.params.sd_floor)
    }

    /// The state as numbers, for snapshots.
    pub fn to_parts(&self) -> [f64; SHIFT_TEST_PARTS] {
        let [n, mean, m2] = self.learning.to_parts();
        [
            n,
            mean,
            m2,
            if self.learned { 1.0 } else { 0.0 },
            f64::from(self.settled),
            self.cusum.statistic(),
            self.cusum.change_time_s(),
        ]
    }

    /// Rebuilds from [`ShiftTest::to_parts`].
    pub fn restore(&mut self, parts: &[f64; SHIFT_TEST_PARTS]) -> Result<(), Error> {
        let [n, mean, m2, learned, settled, statistic, change] = *parts;
        let mut next = *self;
        next.learning = Welford::from_parts([n, mean, m2]);
        next.learned = learned == 1.0;
        next.settled = if settled.is_finite() && settled >= 0.0 {
            settled.min(f64::from(u32::MAX)) as u32
        } else {
            0
        };
        next.cusum.restore(statistic, change)?;
        next.last = f64::NAN;
        *self = next;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::string::ToString;

    fn params() -> ShiftParams {
        ShiftParams {
            settle_blocks: 2,
            learn_blocks: 5,
            tolerance: 0.0,
            shift: 1.0,
            sd_floor: 1.0,
            clip_shifts: 3.0,
            cusum_threshold: 10.0,
            direction: Direction::Rise,
        }
    }

    #[test]
    fn the_increment_is_the_gaussian_llr_of_the_change() {
        let mut t = ShiftTest::new(params()).unwrap();
        for k in 0..7 {
            assert_eq!(t.add(5.0, k as f64), None);
        }
        // Change 2 sd, shift 1 sd: (1 * 2 - 0.5) / 1 = 1.5.
        assert_eq!(t.add(7.0, 7.0), Some(1.5));
        // Clipped at 3 shifts: (3 - 0.5) = 2.5.
        assert_eq!(t.add(100.0, 8.0), Some(2.5));
        assert_eq!(t.statistic(), 4.0);
    }

    #[test]
    fn snapshots_round_trip_and_bad_parts_are_refused() {
        let mut t = ShiftTest::new(params()).unwrap();
        for k in 0..9 {
            t.add(k as f64, k as f64);
        }
        let mut u = ShiftTest::new(params()).unwrap();
        u.restore(&t.to_parts()).unwrap();
        assert_eq!(u.to_parts(), t.to_parts());
        let mut bad = t.to_parts();
        bad[5] = f64::NAN;
        assert!(u.restore(&bad).is_err());
    }

    #[test]
    fn bad_settings_name_the_field() {
        let e = ShiftTest::new(ShiftParams {
            shift: 0.0,
            ..params()
        })
        .unwrap_err();
        assert!(e.to_string().contains("shift"), "{e}");
    }
}
