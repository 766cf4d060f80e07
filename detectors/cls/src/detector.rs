//! The cautious-least-squares detector: per corner, the continuous-time estimate is held
//! in a safe region around the learned corner, and the pattern of its resets names the
//! fault.

use alloc::vec::Vec;

use itpms_core::decision::Cusum;
use itpms_core::estimation::Rls;
use itpms_core::frames::{CornerData, CornerFeed, FeedParams};
use itpms_core::inputs::Welford;
use itpms_core::model::{
    COEFFICIENTS, Coefficients, ContinuousRegressor, Instruments, QuarterCarParams,
};
use itpms_core::{
    Axle, ContextQuantity, DECISION_LEVEL, Detector, Error, Evidence, Hypothesis, OperatingZone,
    PerWheel, SignalId, SignalSet, StateReader, StateWriter, Trapezoid, Unavailable,
    VehicleContext, VehicleDescription, VehicleSample, Wheel, WheelSet,
};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::bank::{BANK_PARTS, KalmanBank};
use crate::cautious::{Cautious, CautiousParams};
use crate::signature::{FaultClass, classify};

/// Samples after a restart before the prefilter has forgotten its start.
const SETTLE_SAMPLES: u32 = 125;

/// Parameters of [`ClsDetector`]: its own tuning. The safe set starts from the
/// [`VehicleDescription`]'s corner of each axle, and the rolling radius is the description's
/// ([`build_for`](Self::build_for)); the safe set itself is learned after a reset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ClsParams {
    /// Which data are used and how they are blocked.
    pub feed: FeedParams,
    /// The safe region (relative half-widths, at least) and the resets.
    pub cautious: CautiousParams,
    /// A parameter's safe region is at least this many learned standard deviations wide.
    pub region_sds: f64,
    /// Blocks ignored after a reset or a door opening while the estimate converges.
    pub settle_blocks: u32,
    /// Blocks over which the safe set is learned.
    pub learn_blocks: u32,
    /// State-variable filter pole, rad/s.
    pub lambda: f64,
    /// Forgetting factor per regression equation.
    pub forgetting: f64,
    /// High-rate samples between regression equations.
    pub update_every: u32,
    /// Resets per block expected without a fault (the Poisson background rate).
    pub background_resets: f64,
    /// Resets per block the fault test is designed for.
    pub fault_resets: f64,
    /// Least resets before a block's pattern is classified.
    pub min_counts: u32,
    /// Relative random-walk variance per update of the bank's tuned filters.
    pub bank_drift: f64,
    /// Updates over which the bank's error powers average.
    pub bank_memory: f64,
    /// The bank's parsimony margin.
    pub bank_margin: f64,
    /// CUSUM threshold of the detector's own decisions.
    pub cusum_threshold: f64,
}

impl Default for ClsParams {
    fn default() -> Self {
        ClsParams {
            feed: FeedParams::default(),
            cautious: CautiousParams::default(),
            region_sds: 6.0,
            settle_blocks: 3,
            learn_blocks: 30,
            lambda: 20.0,
            forgetting: 0.999,
            update_every: 5,
            background_resets: 0.5,
            fault_resets: 20.0,
            min_counts: 10,
            bank_drift: 1e-6,
            bank_memory: 3000.0,
            bank_margin: 1.0,
            cusum_threshold: 25.0,
        }
    }
}

impl ClsParams {
    /// The cautious settings while learning: the region wide open, nothing is reset.
    fn open(&self) -> CautiousParams {
        CautiousParams {
            region: [10.0; COEFFICIENTS],
            ..self.cautious
        }
    }

    /// Checks the parameters, naming the field in the error, and builds the detector for
    /// the default vehicle.
    pub fn build(self) -> Result<ClsDetector, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<ClsDetector, Error> {
        vehicle.check()?;
        self.feed.check()?;
        self.cautious.check()?;
        Error::check_range("region_sds", self.region_sds, 1.0, 100.0)?;
        Error::check_range("learn_blocks", f64::from(self.learn_blocks), 3.0, 1e6)?;
        Error::check_range("settle_blocks", f64::from(self.settle_blocks), 0.0, 1e6)?;
        Error::check_range("lambda", self.lambda, 0.5, 2000.0)?;
        Error::check_range("forgetting", self.forgetting, 0.9, 1.0)?;
        Error::check_range("update_every", f64::from(self.update_every), 1.0, 1e4)?;
        Error::check_positive("background_resets", self.background_resets)?;
        Error::check_range(
            "fault_resets",
            self.fault_resets,
            self.background_resets * 1.01,
            1e6,
        )?;
        Error::check_positive("cusum_threshold", self.cusum_threshold)?;
        let front = self.corner(&vehicle.corner(Axle::Front))?;
        let rear = self.corner(&vehicle.corner(Axle::Rear))?;
        let fresh = PerWheel::from_fn(|w| match w.axle() {
            Axle::Front => front,
            Axle::Rear => rear,
        });
        let zone = OperatingZone::new()
            .with_range(
                ContextQuantity::SpeedMps,
                Trapezoid::at_least(self.feed.min_speed_mps * 0.8, self.feed.min_speed_mps)?,
            )
            .requiring(SignalSet::of(&[
                SignalId::HighRateChassisAccel,
                SignalId::HighRateRoadInput,
            ]));
        Ok(ClsDetector {
            params: self,
            zone,
            feed: CornerFeed::new(self.feed, vehicle.nominal_rolling_radius_m())?,
            fresh,
            corners: fresh,
            door_opened: false,
        })
    }

    /// One corner starting from `start`.
    fn corner(&self, nominal: &QuarterCarParams) -> Result<ClsCorner, Error> {
        let start = Coefficients::of(nominal)?;
        let regressor = ContinuousRegressor::new(self.lambda)?;
        let instruments =
            Instruments::new(&start, self.lambda)?.ok_or(Error::InvalidParameter {
                name: "start",
                value: f64::NAN,
                reason: "not a physical corner",
            })?;
        let safe = regressor.scaled(&start);
        let open = self.open();
        let estimator = Cautious::new(
            Rls::new(safe, self.cautious.reset_variance, self.forgetting)?,
            safe,
            open,
        )?;
        let cusum = Cusum::new(self.cusum_threshold)?;
        let corner = ClsCorner {
            start: *nominal,
            regressor,
            instruments,
            estimator,
            learning: [Welford::default(); COEFFICIENTS],
            blocks: 0,
            learned: false,
            block_counts: [0; COEFFICIENTS],
            counts: [0; COEFFICIENTS],
            tests: [cusum; 3],
            samples: 0,
            settled: 0,
            bank: None,
            errors: Welford::default(),
        };
        Ok(corner)
    }
}

/// One corner of [`ClsDetector`].
#[derive(Clone, Copy, Debug)]
struct ClsCorner {
    /// The corner the estimates start from, and whose coefficients the reset patterns and
    /// the bank's tuned filters are taken around.
    start: QuarterCarParams,
    regressor: ContinuousRegressor,
    instruments: Instruments,
    estimator: Cautious<Rls<COEFFICIENTS>>,
    /// Scaled coefficients over the learning blocks.
    learning: [Welford; COEFFICIENTS],
    /// Blocks since the last (re)start of learning.
    blocks: u32,
    learned: bool,
    /// Resets counted at the start of the current block.
    block_counts: [u32; COEFFICIENTS],
    /// Resets since learning.
    counts: [u32; COEFFICIENTS],
    /// Tyre, spring, damper.
    tests: [Cusum; 3],
    samples: u32,
    settled: u32,
    /// The bank of filters tuned per fault, built around the learned safe set.
    bank: Option<KalmanBank>,
    /// Prediction errors while learning (the bank's measurement noise).
    errors: Welford,
}

impl ClsCorner {
    fn feed(&mut self, data: &CornerData<'_>, every: u32) {
        if data.restart {
            self.regressor.reset();
            self.instruments.reset();
            self.settled = 0;
        }
        for (&u, &y) in data.u.iter().zip(data.y) {
            self.regressor.step(u, y, data.period_s);
            self.instruments.step(u, data.period_s);
            self.settled = self.settled.saturating_add(1);
            self.samples += 1;
            if self.samples >= every {
                self.samples = 0;
                if data.valid && self.settled >= SETTLE_SAMPLES {
                    let phi = self.regressor.regressor();
                    let zeta = self.instruments.vector(&self.regressor);
                    let y = self.regressor.target();
                    let e = self.estimator.update_instrumental(&phi, &zeta, y);
                    if !self.learned {
                        self.errors.add(e);
                    }
                    if let Some(bank) = &mut self.bank {
                        bank.update(&phi, y);
                    }
                }
            }
        }
    }

    /// Starts learning the safe set afresh (after a reset or a load change); the tests keep
    /// their state.
    fn relearn(&mut self, open: CautiousParams) {
        self.learning = [Welford::default(); COEFFICIENTS];
        self.blocks = 0;
        self.learned = false;
        let theta = *self.estimator.estimator().theta();
        if let Ok(c) = Cautious::new(*self.estimator.estimator(), theta, open) {
            self.estimator = c;
        }
        self.block_counts = [0; COEFFICIENTS];
    }
}

/// The cautious-least-squares detector (thesis 5.4) for cars with a road-input signal.
///
/// Per corner the continuous-time regression (state-variable filter, instrumental
/// variables) feeds a cautious recursive estimator. After a reset it learns the corner's
/// coefficients, which become the safe set, and each coefficient's safe region is the
/// thesis's relative half-width or `region_sds` learned standard deviations, whichever is
/// wider. Then a coefficient leaving its region is reset and counted. Per block, the number
/// of resets against a background rate is a Poisson log-likelihood ratio, given to the fault
/// whose signature the pattern of the resets since learning matches (tyre: `a2 a3 a4 b1 b2`; spring:
/// `a4 b2`; damper: `a1 a3 b1`) and taken from the others.
///
/// Added sprung mass also moves the coefficients (`a3`, `a4`, `b1`, `b2` fall with `1/ms`),
/// which the pattern cannot tell from a tyre: a door opening at a standstill, where people
/// and luggage get in and out, starts the learning again (thesis 5.4.3.2 asks for exactly
/// this use of other information on the bus). A tyre that deflates while the car stands with
/// a door open is therefore learned as nominal; the load-invariant `ct-rls` detector keeps it.
///
/// ```
/// use itpms_cls::ClsParams;
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// let mut d = ClsParams::default().build()?;
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available());
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct ClsDetector {
    params: ClsParams,
    zone: OperatingZone,
    feed: CornerFeed,
    fresh: PerWheel<ClsCorner>,
    corners: PerWheel<ClsCorner>,
    door_opened: bool,
}

/// The hypotheses of the three tests, in order.
const TESTED: [(FaultClass, Hypothesis); 3] = [
    (FaultClass::Tyre, Hypothesis::Deflation),
    (FaultClass::Spring, Hypothesis::Spring),
    (FaultClass::Damper, Hypothesis::Damper),
];

impl ClsDetector {
    /// The parameters.
    pub fn params(&self) -> &ClsParams {
        &self.params
    }

    /// Resets per coefficient since each corner learned its safe set.
    pub fn counts(&self) -> PerWheel<[u32; COEFFICIENTS]> {
        self.corners.map(|c| c.counts)
    }

    /// Each corner's fault class from its reset pattern since learning, if enough resets.
    pub fn classification(&self) -> PerWheel<Option<FaultClass>> {
        let p = &self.params;
        self.corners
            .map(|c| classify(&c.counts, &c.start, p.min_counts).map(|(f, _)| f))
    }

    /// Each corner's bank verdict (`Some(None)`: no fault) and how strongly the data ask for
    /// a fault; `None` before learning.
    pub fn bank_verdicts(&self) -> PerWheel<Option<(Option<FaultClass>, f64)>> {
        self.corners.map(|c| c.bank.map(|b| b.verdict()))
    }

    /// Whether every corner has learned its safe set.
    pub fn learned(&self) -> bool {
        self.corners.iter().all(|(_, c)| c.learned)
    }

    /// The wheels whose test of `hypothesis` has decided.
    pub fn alarms(&self, hypothesis: Hypothesis) -> WheelSet {
        let Some(i) = TESTED.iter().position(|(_, h)| *h == hypothesis) else {
            return WheelSet::EMPTY;
        };
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.corners[w].tests.get(i).is_some_and(Cusum::alarm))
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// The wheels whose tyre test has decided.
    pub fn alarm(&self) -> WheelSet {
        self.alarms(Hypothesis::Deflation)
    }

    /// Closes a block on corner `w`: learning, or the count test; adds evidence.
    fn close_block(&mut self, w: Wheel, time_s: f64, e: &mut Evidence) {
        let p = self.params;
        let c = &mut self.corners[w];
        c.blocks += 1;
        if !c.learned {
            if c.blocks <= p.settle_blocks {
                return;
            }
            for (l, t) in c
                .learning
                .iter_mut()
                .zip(c.estimator.estimator().theta().iter())
            {
                l.add(*t);
            }
            if c.blocks >= p.settle_blocks + p.learn_blocks {
                let safe =
                    SVector::<f64, COEFFICIENTS>::from_iterator(c.learning.iter().map(|l| l.mean));
                let mut region = p.cautious.region;
                for ((r, l), s) in region.iter_mut().zip(&c.learning).zip(safe.iter()) {
                    let sd = libm::sqrt(l.variance());
                    *r = r.max(p.region_sds * sd / libm::fabs(*s));
                }
                let cautious = CautiousParams {
                    region,
                    ..p.cautious
                };
                if let Ok(est) = Cautious::new(*c.estimator.estimator(), safe, cautious) {
                    c.estimator = est;
                    c.learned = true;
                    c.block_counts = [0; COEFFICIENTS];
                    let rv = c.errors.variance().max(1e-12);
                    let wide = CautiousParams {
                        region: [0.9; COEFFICIENTS],
                        reset_whole: false,
                        reset_variance: p.cautious.reset_variance,
                        ..p.cautious
                    };
                    c.bank = KalmanBank::new(
                        &c.start,
                        safe,
                        p.bank_drift,
                        rv,
                        p.bank_memory,
                        p.bank_margin,
                        wide,
                    )
                    .ok();
                }
            }
            return;
        }
        let now = *c.estimator.counts();
        let mut block = [0u32; COEFFICIENTS];
        for ((b, n), was) in block.iter_mut().zip(now).zip(c.block_counts) {
            *b = n.saturating_sub(was);
        }
        c.block_counts = now;
        for (total, b) in c.counts.iter_mut().zip(block) {
            *total = total.saturating_add(b);
        }
        let n: u32 = block.iter().sum();
        let (r0, r1) = (p.background_resets, p.fault_resets);
        let llr_n = f64::from(n) * libm::log(r1 / r0) - (r1 - r0);
        let llr_none = -(r1 - r0);
        // The bank of tuned filters names the fault; without its verdict, the pattern of all
        // resets since learning does.
        let class = match c.bank.map(|b| b.verdict()) {
            Some((Some(fault), _)) => Some(fault),
            _ => classify(&c.counts, &c.start, p.min_counts).map(|(f, _)| f),
        };
        for ((fault, h), test) in TESTED.iter().zip(c.tests.iter_mut()) {
            let llr = if class == Some(*fault) {
                llr_n
            } else {
                llr_none
            };
            test.update(llr, time_s);
            e.add(w, *h, llr * DECISION_LEVEL / p.cusum_threshold);
        }
    }
}

impl Detector for ClsDetector {
    fn name(&self) -> &str {
        "cls"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        if sample.door_open.get() == Some(true) {
            self.door_opened = true;
        }
        let every = self.params.update_every;
        let corners = &mut self.corners;
        let closed = match self
            .feed
            .feed(sample, |data| corners[data.wheel].feed(&data, every))
        {
            Ok(closed) => closed,
            Err(reason) => return Evidence::unavailable(reason),
        };
        if self.door_opened {
            // Driving again after a door was open: the load may have changed.
            self.door_opened = false;
            let open = self.params.open();
            for (_, c) in self.corners.iter_mut() {
                c.relearn(open);
            }
        }
        let learning = !self.learned();
        if !closed {
            return if learning {
                Evidence::unavailable(Unavailable::Learning)
            } else {
                Evidence::available(1.0)
            };
        }
        let mut e = Evidence::available(1.0);
        for w in Wheel::ALL {
            self.close_block(w, sample.time_s, &mut e);
        }
        if learning {
            return Evidence::unavailable(Unavailable::Learning);
        }
        e
    }

    fn reset(&mut self) {
        self.corners = self.fresh;
        self.feed.reset();
        self.door_opened = false;
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        for (_, c) in self.corners.iter() {
            let est = c.estimator.estimator();
            w.f64s(est.theta().as_slice())
                .f64s(est.covariance().as_slice())
                .f64s(c.estimator.safe_set().as_slice())
                .f64s(&c.estimator_region())
                .u64(u64::from(c.blocks))
                .bool(c.learned);
            for l in c.learning.iter().chain([&c.errors]) {
                w.f64s(&l.to_parts());
            }
            for n in &c.counts {
                w.u64(u64::from(*n));
            }
            for t in &c.tests {
                w.f64(t.statistic()).f64(t.change_time_s());
            }
            w.bool(c.bank.is_some())
                .f64s(&c.bank.map_or([0.0; BANK_PARTS], |b| b.to_parts()));
        }
        w.bool(self.door_opened).f64(self.feed.last_time_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("cls", state);
        let mut next = self.clone();
        for (_, c) in next.corners.iter_mut() {
            let mut theta = [0.0; COEFFICIENTS];
            let mut cov = [0.0; COEFFICIENTS * COEFFICIENTS];
            let mut safe = [0.0; COEFFICIENTS];
            let mut region = [0.0; COEFFICIENTS];
            r.f64s(&mut theta)?;
            r.f64s(&mut cov)?;
            r.f64s(&mut safe)?;
            r.f64s(&mut region)?;
            let blocks = r.u64()?;
            let learned = r.bool()?;
            let mut est = *c.estimator.estimator();
            est.set(SVector::from(theta), SMatrix::from_column_slice(&cov))?;
            let cautious = CautiousParams {
                region,
                ..self.params.cautious
            };
            let mut cls = Cautious::new(est, SVector::from(safe), cautious)?;
            cls.clear_counts();
            c.estimator = cls;
            c.blocks = u32::try_from(blocks).unwrap_or(u32::MAX);
            c.learned = learned;
            for l in c.learning.iter_mut().chain([&mut c.errors]) {
                let mut parts = [0.0; 3];
                r.f64s(&mut parts)?;
                *l = Welford::from_parts(parts);
            }
            c.bank = if learned {
                make_bank(&self.params, &c.start, SVector::from(safe), &c.errors)
            } else {
                None
            };
            for n in c.counts.iter_mut() {
                *n = u32::try_from(r.u64()?).unwrap_or(u32::MAX);
            }
            // The cautious estimator's counts restart from zero, and so does the block's.
            c.block_counts = [0; COEFFICIENTS];
            for t in c.tests.iter_mut() {
                let (s, ch) = (r.f64()?, r.f64()?);
                t.restore(s, ch)?;
            }
            let has_bank = r.bool()?;
            let mut bank_parts = [0.0; BANK_PARTS];
            r.f64s(&mut bank_parts)?;
            if has_bank && let Some(b) = &mut c.bank {
                b.restore_parts(&bank_parts)?;
            }
            c.regressor.reset();
            c.instruments.reset();
            c.settled = 0;
            c.samples = 0;
        }
        next.door_opened = r.bool()?;
        let last = r.f64()?;
        r.finish()?;
        next.feed.resume_at(last);
        *self = next;
        Ok(())
    }
}

/// The bank of tuned filters around the safe set `safe`, its measurement noise from the
/// learning's prediction errors; only gross departures are reset in it.
fn make_bank(
    p: &ClsParams,
    start: &QuarterCarParams,
    safe: SVector<f64, COEFFICIENTS>,
    errors: &Welford,
) -> Option<KalmanBank> {
    let wide = CautiousParams {
        region: [0.9; COEFFICIENTS],
        reset_whole: false,
        ..p.cautious
    };
    let rv = errors.variance().max(1e-12);
    KalmanBank::new(
        start,
        safe,
        p.bank_drift,
        rv,
        p.bank_memory,
        p.bank_margin,
        wide,
    )
    .ok()
}

impl ClsCorner {
    fn estimator_region(&self) -> [f64; COEFFICIENTS] {
        self.estimator.params().region
    }
}
