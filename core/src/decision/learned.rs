//! The snapshot layout the block monitors share: what they learned after a reset and their
//! CUSUM tests, as numbers.

use crate::decision::Cusum;
use crate::error::Error;
use crate::inputs::Welford;

/// What a block monitor keeps: the indicators learned after a reset (`L` of them), whether
/// learning has ended, the blocks left out while settling, and its `T` CUSUM tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LearnedTests<const L: usize, const T: usize> {
    /// The learned indicators.
    pub learning: [Welford; L],
    /// Whether learning has ended.
    pub learned: bool,
    /// Blocks seen while settling.
    pub settled: u32,
    /// The tests.
    pub tests: [Cusum; T],
}

impl<const L: usize, const T: usize> LearnedTests<L, T> {
    /// Numbers in [`LearnedTests::to_parts`]: three per learned indicator, two flags, two
    /// per test.
    pub const PARTS: usize = 3 * L + 2 + 2 * T;

    /// Nothing learned, every test with `threshold`.
    pub fn new(threshold: f64) -> Result<Self, Error> {
        Ok(LearnedTests {
            learning: [Welford::default(); L],
            learned: false,
            settled: 0,
            tests: [Cusum::new(threshold)?; T],
        })
    }

    /// Writes the state into `out` (at most [`Self::PARTS`] numbers; the rest of `out` is
    /// left as it is).
    pub fn to_parts(&self, out: &mut [f64]) {
        let values = self
            .learning
            .iter()
            .flat_map(|w| w.to_parts())
            .chain([
                if self.learned { 1.0 } else { 0.0 },
                f64::from(self.settled),
            ])
            .chain(
                self.tests
                    .iter()
                    .flat_map(|t| [t.statistic(), t.change_time_s()]),
            );
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
    }

    /// Reads what [`LearnedTests::to_parts`] wrote (missing numbers read as NaN); a test
    /// state out of range is an error and leaves `self` as it was.
    pub fn restore(&mut self, parts: &[f64]) -> Result<(), Error> {
        let mut next = *self;
        let mut it = parts.iter().copied();
        let mut take = || it.next().unwrap_or(f64::NAN);
        for w in next.learning.iter_mut() {
            *w = Welford::from_parts([take(), take(), take()]);
        }
        next.learned = take() == 1.0;
        let settled = take();
        next.settled = if settled.is_finite() && settled >= 0.0 {
            settled.min(f64::from(u32::MAX)) as u32
        } else {
            0
        };
        for t in next.tests.iter_mut() {
            let (s, c) = (take(), take());
            t.restore(s, c)?;
        }
        *self = next;
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_parts_restore_the_state() {
        let mut a = LearnedTests::<2, 3>::new(5.0).unwrap();
        for x in [1.0, 2.0, 4.0] {
            a.learning[0].add(x);
            a.learning[1].add(-x);
        }
        a.learned = true;
        a.settled = 3;
        a.tests[1].update(7.0, 12.0);
        let mut parts = [0.0; LearnedTests::<2, 3>::PARTS];
        a.to_parts(&mut parts);
        let mut b = LearnedTests::<2, 3>::new(5.0).unwrap();
        b.restore(&parts).unwrap();
        assert_eq!(b.learning, a.learning);
        assert_eq!((b.learned, b.settled), (true, 3));
        assert!(b.tests[1].alarm() && !b.tests[0].alarm());
        // A negative statistic is refused.
        parts[3 * 2 + 2] = -1.0;
        assert!(b.restore(&parts).is_err());
        assert!(b.tests[1].alarm());
    }
}
