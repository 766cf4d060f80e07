//! [`IndicatorDetector`]: a detector made of one [`CornerIndicators`] per corner, fed the
//! chassis acceleration by a [`CornerFeed::chassis_only`] feed, whose window indicators are
//! each learned and tested for a fall ([`ShiftTest`]), with a k-of-n vote: the frame the
//! detectors that estimate the road from the chassis response share.

use alloc::vec::Vec;

use crate::context::{ContextQuantity, VehicleContext};
use crate::decision::{SHIFT_TEST_PARTS, ShiftParams, ShiftTest};
use crate::detector::Detector;
use crate::error::Error;
use crate::evidence::DECISION_LEVEL;
use crate::evidence::{Evidence, Hypothesis, Magnitude};
use crate::frames::{CornerData, CornerFeed, FeedParams, after_block, between_blocks};
use crate::sample::VehicleSample;
use crate::state::{StateReader, StateWriter};
use crate::wheel::{PerWheel, Wheel, WheelSet};
use crate::zone::{OperatingZone, Trapezoid};

/// One corner's signal processing in an [`IndicatorDetector`]: the chassis acceleration (and
/// whatever else the tick carries) in, `N` indicators per window out.
pub trait CornerIndicators<const N: usize>: Clone + Send {
    /// Takes one tick's data of the corner: restart the filters when `data.restart`, leave
    /// the samples out (and restart) when not `data.valid`.
    fn feed(&mut self, data: &CornerData<'_>, sample: &VehicleSample<'_>);
    /// Closes a window: its indicators, or `None` if it cannot be tested (too little
    /// excitation, too few samples). `learning` tells whether the tests are still learning.
    fn finish(&mut self, learning: bool) -> Option<[f64; N]>;
    /// Drops the window and restarts the filters (after a restore).
    fn restart(&mut self);
    /// The deflation magnitude (relative tyre-stiffness change) the indicators' changes
    /// since learning and their learned standard deviations imply (none by default).
    fn magnitude(&self, _changes: &[f64; N], _sds: &[f64; N]) -> Option<Magnitude> {
        None
    }
    /// Writes what the corner learned (nothing by default).
    fn snapshot(&self, _out: &mut StateWriter<'_>) {}
    /// Reads what [`CornerIndicators::snapshot`] wrote.
    fn restore(&mut self, _state: &mut StateReader<'_>) -> Result<(), Error> {
        Ok(())
    }
}

/// How an [`IndicatorDetector`] tests and votes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IndicatorTests<const N: usize> {
    /// Each indicator's test (a tyre fault moves it in its direction).
    pub tests: [ShiftParams; N],
    /// How many decided tests declare a corner's tyre soft; the evidence per window is the
    /// increment this many tests reach (the median of three for two of three).
    pub votes: usize,
}

#[derive(Clone, Debug)]
struct Corner<C, const N: usize> {
    indicators: C,
    tests: [ShiftTest; N],
    last: Option<[f64; N]>,
}

/// A detector of one [`CornerIndicators`] per corner; see [`IndicatorTests`] for the
/// decision. Its zone is driving above the feed's minimum speed with high-rate chassis
/// acceleration.
#[derive(Clone, Debug)]
pub struct IndicatorDetector<C, const N: usize> {
    name: &'static str,
    zone: OperatingZone,
    feed: CornerFeed,
    tests: IndicatorTests<N>,
    fresh: PerWheel<Corner<C, N>>,
    corners: PerWheel<Corner<C, N>>,
}

impl<C: CornerIndicators<N>, const N: usize> IndicatorDetector<C, N> {
    /// A detector named `name` with `indicators` on the corners, on a car whose ABS ECU's
    /// rolling radius is `rolling_radius_m`.
    pub fn new(
        name: &'static str,
        indicators: PerWheel<C>,
        feed: FeedParams,
        rolling_radius_m: f64,
        tests: IndicatorTests<N>,
    ) -> Result<Self, Error> {
        let corner_feed = CornerFeed::chassis_only(feed, rolling_radius_m)?;
        Error::check_range("votes", tests.votes as f64, 1.0, N as f64)?;
        let v = feed.min_speed_mps;
        let zone = OperatingZone::new()
            .with_range(ContextQuantity::SpeedMps, Trapezoid::at_least(v * 0.8, v)?)
            .requiring(corner_feed.required());
        let mut built = Vec::with_capacity(N);
        for p in tests.tests {
            built.push(ShiftTest::new(p)?);
        }
        let tests_array: [ShiftTest; N] =
            built.try_into().map_err(|_| Error::InvalidParameter {
                name: "tests",
                value: N as f64,
                reason: "one test per indicator",
            })?;
        let fresh = indicators.map(|indicators| Corner {
            indicators,
            tests: tests_array,
            last: None,
        });
        Ok(IndicatorDetector {
            name,
            zone,
            feed: corner_feed,
            tests,
            corners: fresh.clone(),
            fresh,
        })
    }

    /// Each corner's indicator processing.
    pub fn corners(&self) -> PerWheel<&C> {
        PerWheel::from_fn(|w| &self.corners[w].indicators)
    }

    /// Whether every corner has learned its indicators.
    pub fn learned(&self) -> bool {
        self.corners
            .iter()
            .all(|(_, c)| c.tests.iter().all(|t| t.learned()))
    }

    /// How many tests have decided, per corner.
    pub fn votes(&self) -> PerWheel<usize> {
        PerWheel::from_fn(|w| self.corners[w].tests.iter().filter(|t| t.alarm()).count())
    }

    /// The corners where enough tests have decided.
    pub fn alarm(&self) -> WheelSet {
        let votes = self.votes();
        Wheel::ALL
            .into_iter()
            .filter(|&w| votes[w] >= self.tests.votes)
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// Each corner's last testable window's indicators.
    pub fn last_windows(&self) -> PerWheel<Option<[f64; N]>> {
        PerWheel::from_fn(|w| self.corners[w].last)
    }

    /// Each corner's indicators' learned means (NaN before learning began).
    pub fn learned_means(&self) -> PerWheel<[f64; N]> {
        PerWheel::from_fn(|w| self.corners[w].tests.map(|t| t.learned_mean()))
    }

    /// Each corner's last changes of the indicators since learning (NaN before a test).
    pub fn changes(&self) -> PerWheel<[f64; N]> {
        PerWheel::from_fn(|w| self.corners[w].tests.map(|t| t.last_change()))
    }
}

impl<C: CornerIndicators<N>, const N: usize> Detector for IndicatorDetector<C, N> {
    fn name(&self) -> &str {
        self.name
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let corners = &mut self.corners;
        let closed = match self.feed.feed(sample, |data| {
            corners[data.wheel].indicators.feed(&data, sample);
        }) {
            Ok(closed) => closed,
            Err(reason) => return Evidence::unavailable(reason),
        };
        let learning = !self.learned();
        if !closed {
            return between_blocks(learning);
        }
        let mut e = Evidence::available(1.0);
        let mut tested = false;
        for w in Wheel::ALL {
            let c = &mut self.corners[w];
            let corner_learning = !c.tests.iter().all(|t| t.learned());
            let Some(x) = c.indicators.finish(corner_learning) else {
                continue;
            };
            c.last = Some(x);
            tested = true;
            let mut llr = [0.0; N];
            let mut all = true;
            for ((l, t), x) in llr.iter_mut().zip(c.tests.iter_mut()).zip(x) {
                // On the evidence scale: each test's own threshold maps to DECISION_LEVEL.
                let scale = DECISION_LEVEL / t.params().cusum_threshold;
                match t.add(x, sample.time_s) {
                    Some(v) => *l = v * scale,
                    None => all = false,
                }
            }
            if !all {
                continue;
            }
            // The increment `votes` tests reach: the votes-th largest.
            llr.sort_by(|a, b| b.total_cmp(a));
            let increment = llr
                .get(self.tests.votes.saturating_sub(1))
                .copied()
                .unwrap_or(0.0);
            e.add(w, Hypothesis::Deflation, increment);
            let changes = c.tests.map(|t| t.last_change());
            let sds = c.tests.map(|t| t.learned_sd());
            if let Some(mag) = c.indicators.magnitude(&changes, &sds) {
                e.set_magnitude(w, Hypothesis::Deflation, mag);
            }
        }
        after_block(e, learning, tested)
    }

    fn reset(&mut self) {
        self.corners = self.fresh.clone();
        self.feed.reset();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        for wheel in Wheel::ALL {
            let c = &self.corners[wheel];
            for t in &c.tests {
                w.f64s(&t.to_parts());
            }
            c.indicators.snapshot(&mut w);
        }
        w.f64(self.feed.last_time_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new(self.name, state);
        let mut next = self.clone();
        for wheel in Wheel::ALL {
            let c = &mut next.corners[wheel];
            for t in &mut c.tests {
                let mut parts = [0.0; SHIFT_TEST_PARTS];
                r.f64s(&mut parts)?;
                t.restore(&parts)?;
            }
            c.indicators.restore(&mut r)?;
            c.indicators.restart();
            c.last = None;
        }
        let last = r.f64()?;
        r.finish()?;
        next.feed.resume_at(last);
        *self = next;
        Ok(())
    }
}
