//! The unknown-input-observer detector: the road reconstructed per corner, three tests on
//! the reconstruction and their two-of-three vote.

use alloc::vec::Vec;

use itpms_core::{
    ContextQuantity, CornerData, CornerFeed, DECISION_LEVEL, Detector, Direction, Error, Evidence,
    FeedParams, Hypothesis, OperatingZone, PerWheel, SHIFT_TEST_PARTS, ShiftParams, ShiftTest,
    Signal, StateReader, StateWriter, Trapezoid, VehicleContext, VehicleSample, Wheel, WheelSet,
    after_block, between_blocks,
};
use serde::{Deserialize, Serialize};

use crate::indicators::{Bands, IndicatorWindow, WindowIndicators};
use crate::observer::{ObserverParams, RoadObserver};

/// Parameters of [`Uio`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UioParams {
    /// Which data are used; `block_s` is the length of a test window of valid driving.
    pub feed: FeedParams,
    /// The observer.
    pub observer: ObserverParams,
    /// Use the suspension deflection when the car has it.
    pub use_deflection: bool,
    /// Time constant of the deflection's static level (load), s.
    pub static_deflection_time_s: f64,
    /// The indicators' bands.
    pub bands: Bands,
    /// Least RMS of the chassis acceleration over a window for it to be tested, m/s^2.
    pub min_accel_rms_mps2: f64,
    /// Windows ignored after a reset.
    pub settle_windows: u32,
    /// Windows learned after those before testing.
    pub learn_windows: u32,
    /// CUSUM threshold of each test.
    pub cusum_threshold: f64,
    /// Test 1 (tyre compliance in the reconstruction, relative): tolerance and design
    /// fall.
    pub compliance: [f64; 2],
    /// Test 2 (log band-variance ratio): tolerance and design fall.
    pub band_ratio: [f64; 2],
    /// Test 3 (log phase-portrait rate): tolerance and design fall.
    pub portrait: [f64; 2],
}

impl Default for UioParams {
    fn default() -> Self {
        UioParams {
            feed: FeedParams {
                block_s: 20.0,
                ..FeedParams::default()
            },
            observer: ObserverParams::default(),
            use_deflection: true,
            static_deflection_time_s: 20.0,
            bands: Bands::default(),
            min_accel_rms_mps2: 0.1,
            settle_windows: 1,
            learn_windows: 20,
            cusum_threshold: 25.0,
            // About -13 % tyre stiffness each; warm-up (+3 %) moves them the other way.
            compliance: [0.015, 0.06],
            band_ratio: [0.05, 0.25],
            portrait: [0.015, 0.05],
        }
    }
}

impl UioParams {
    /// Checks the parameters, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        self.feed.check()?;
        self.observer.check()?;
        Error::check_range(
            "static_deflection_time_s",
            self.static_deflection_time_s,
            0.1,
            1e4,
        )?;
        for (name, [lo, hi]) in [
            ("bands.hop_hz", self.bands.hop_hz),
            ("bands.reference_hz", self.bands.reference_hz),
        ] {
            Error::check_range(name, lo, 0.1, 200.0)?;
            Error::check_range(name, hi, lo * 1.1, 200.0)?;
        }
        Error::check_range("min_accel_rms_mps2", self.min_accel_rms_mps2, 0.0, 100.0)?;
        for t in self.tests() {
            t.check()?;
        }
        Ok(())
    }

    /// The three tests' settings.
    pub fn tests(&self) -> [ShiftParams; 3] {
        [self.compliance, self.band_ratio, self.portrait].map(|[tolerance, shift]| ShiftParams {
            settle_blocks: self.settle_windows,
            learn_blocks: self.learn_windows,
            tolerance,
            shift,
            sd_floor: 1e-3,
            clip_shifts: 3.0,
            cusum_threshold: self.cusum_threshold,
            direction: Direction::Fall,
        })
    }

    /// Checks the parameters and builds the detector.
    pub fn build(self) -> Result<Uio, Error> {
        Uio::with_params(self)
    }
}

/// The sampling rate the observers are built for until the data say otherwise, Hz.
const DEFAULT_RATE_HZ: f64 = 500.0;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Corner {
    observer: RoadObserver,
    window: IndicatorWindow,
    deflection: bool,
    /// The deflection's static level, m (NaN before the first value).
    static_m: f64,
    /// Sum of squared chassis acceleration over the window, and its samples.
    accel: (f64, u64),
    tests: [ShiftTest; 3],
    last: Option<WindowIndicators>,
}

impl Corner {
    fn new(p: &UioParams, rate_hz: f64, deflection: bool) -> Result<Self, Error> {
        let [t1, t2, t3] = p.tests();
        Ok(Corner {
            observer: RoadObserver::new(&p.observer, rate_hz, deflection)?,
            window: IndicatorWindow::new(p.bands, p.observer.corner.kt_n_per_m, rate_hz),
            deflection,
            static_m: f64::NAN,
            accel: (0.0, 0),
            tests: [
                ShiftTest::new(t1)?,
                ShiftTest::new(t2)?,
                ShiftTest::new(t3)?,
            ],
            last: None,
        })
    }

    fn votes(&self) -> usize {
        self.tests.iter().filter(|t| t.alarm()).count()
    }
}

/// The unknown-input-observer detector (thesis 5.6) for cars with per-corner chassis
/// accelerometers: no road input needed.
///
/// Per corner a reduced-order unknown input observer ([`RoadObserver`]) reconstructs the
/// road under the wheel from the chassis acceleration (and the suspension deflection when
/// fitted), inverting the nominal corner. Over each window of valid driving (20 s) three
/// indicators of the reconstruction are formed ([`WindowIndicators`]): a tyre-compliance
/// estimate on the reconstructed input, a band-variance ratio of the input estimate, and
/// its phase-portrait rate. Each is learned after a reset and then tested for a fall with a
/// CUSUM; a corner's tyre is declared soft when two of the three tests have decided. The
/// evidence per window is the median of the three increments, so two tests must agree for
/// it to grow.
///
/// ```
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// use itpms_uio::Uio;
/// let mut d = Uio::new()?;
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available() && e.is_neutral()); // no chassis accelerometers
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Uio {
    params: UioParams,
    zone: OperatingZone,
    feed: CornerFeed,
    corners: PerWheel<Corner>,
}

impl Uio {
    /// The detector with default parameters.
    pub fn new() -> Result<Self, Error> {
        Self::with_params(UioParams::default())
    }

    /// The detector with `params`.
    pub fn with_params(params: UioParams) -> Result<Self, Error> {
        params.check()?;
        let feed = CornerFeed::chassis_only(params.feed)?;
        let v = params.feed.min_speed_mps;
        let zone = OperatingZone::new()
            .with_range(ContextQuantity::SpeedMps, Trapezoid::at_least(v * 0.8, v)?)
            .requiring(feed.required());
        let corner = Corner::new(&params, DEFAULT_RATE_HZ, false)?;
        Ok(Uio {
            params,
            zone,
            feed,
            corners: PerWheel::splat(corner),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &UioParams {
        &self.params
    }

    /// Whether every corner has learned its indicators.
    pub fn learned(&self) -> bool {
        self.corners
            .iter()
            .all(|(_, c)| c.tests.iter().all(|t| t.learned()))
    }

    /// The corners where two of the three tests have decided.
    pub fn alarm(&self) -> WheelSet {
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.corners[w].votes() >= 2)
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// How many of the three tests have decided, per corner.
    pub fn votes(&self) -> PerWheel<usize> {
        self.corners.map(|c| c.votes())
    }

    /// Each corner's last window's indicators.
    pub fn last_windows(&self) -> PerWheel<Option<WindowIndicators>> {
        self.corners.map(|c| c.last)
    }

    /// Each corner's last changes of the three indicators since learning.
    pub fn changes(&self) -> PerWheel<[f64; 3]> {
        self.corners.map(|c| c.tests.map(|t| t.last_change()))
    }

    fn feed_corner(
        corner: &mut Corner,
        params: &UioParams,
        data: &CornerData<'_>,
        deflection: Signal<f64>,
    ) {
        let rate = 1.0 / data.period_s;
        let fitted = params.use_deflection && deflection.finite().is_some();
        if (libm::fabs(rate / corner.observer.sample_rate_hz() - 1.0) > 1e-6
            || fitted != corner.deflection)
            && let Ok(o) = RoadObserver::new(&params.observer, rate, fitted)
        {
            corner.observer = o;
            corner.window =
                IndicatorWindow::new(params.bands, params.observer.corner.kt_n_per_m, rate);
            corner.deflection = fitted;
        }
        if data.restart || !data.valid {
            corner.observer.restart();
            corner.window.restart();
        }
        if !data.valid {
            return;
        }
        let dynamic = deflection.finite().filter(|_| fitted).map(|d| {
            let span = data.y.len() as f64 * data.period_s;
            if corner.static_m.is_finite() {
                let alpha = (span / params.static_deflection_time_s).min(1.0);
                corner.static_m += alpha * (d - corner.static_m);
            } else {
                corner.static_m = d;
            }
            d - corner.static_m
        });
        for &y in data.y {
            let e = corner.observer.step(y, dynamic);
            corner.window.push(e.road_m, e.tyre_force_n);
            if y.is_finite() {
                corner.accel.0 += y * y;
                corner.accel.1 += 1;
            }
        }
    }
}

impl Detector for Uio {
    fn name(&self) -> &str {
        "uio"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let (corners, params) = (&mut self.corners, &self.params);
        let deflection = sample.suspension_deflection_m;
        let closed = match self.feed.feed(sample, |data| {
            Self::feed_corner(
                &mut corners[data.wheel],
                params,
                &data,
                deflection[data.wheel],
            );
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
        let scale = DECISION_LEVEL / self.params.cusum_threshold;
        for w in Wheel::ALL {
            let c = &mut self.corners[w];
            let (sum, n) = core::mem::take(&mut c.accel);
            let rms = libm::sqrt(sum / n.max(1) as f64);
            let window = c.window.finish();
            let Some(ind) = window.filter(|_| rms >= self.params.min_accel_rms_mps2) else {
                continue;
            };
            c.last = Some(ind);
            tested = true;
            let x = [
                ind.compliance,
                ind.band_ratio_ln,
                libm::log(ind.portrait_hz),
            ];
            let mut llr = [0.0; 3];
            let mut all = true;
            for ((l, t), x) in llr.iter_mut().zip(c.tests.iter_mut()).zip(x) {
                match t.add(x, sample.time_s) {
                    Some(v) => *l = v,
                    None => all = false,
                }
            }
            if all {
                llr.sort_by(f64::total_cmp);
                e.add(w, Hypothesis::Deflation, llr[1] * scale);
            }
        }
        after_block(e, learning, tested)
    }

    fn reset(&mut self) {
        for (_, c) in self.corners.iter_mut() {
            if let Ok(fresh) = Corner::new(&self.params, c.observer.sample_rate_hz(), false) {
                *c = fresh;
            }
        }
        self.feed.reset();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        for wheel in Wheel::ALL {
            for t in &self.corners[wheel].tests {
                w.f64s(&t.to_parts());
            }
        }
        w.f64(self.feed.last_time_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("uio", state);
        let mut next = self.clone();
        for wheel in Wheel::ALL {
            let c = &mut next.corners[wheel];
            for t in &mut c.tests {
                let mut parts = [0.0; SHIFT_TEST_PARTS];
                r.f64s(&mut parts)?;
                t.restore(&parts)?;
            }
            c.observer.restart();
            c.window.restart();
            c.window.finish();
            c.accel = (0.0, 0);
            c.static_m = f64::NAN;
            c.last = None;
        }
        let last = r.f64()?;
        r.finish()?;
        next.feed.resume_at(last);
        *self = next;
        Ok(())
    }
}
