//! The unknown-input-observer detector: the road reconstructed per corner, three tests on
//! the reconstruction and their two-of-three vote.

use itpms_core::decision::ShiftParams;
use itpms_core::frames::{
    CornerData, CornerIndicators, FeedParams, IndicatorDetector, IndicatorTests,
};
use itpms_core::{Axle, Error, PerWheel, VehicleDescription, VehicleSample};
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
        [self.compliance, self.band_ratio, self.portrait].map(|band| {
            ShiftParams::falling(
                self.settle_windows,
                self.learn_windows,
                band,
                self.cusum_threshold,
            )
        })
    }

    /// Checks the parameters and builds the detector for the default vehicle.
    pub fn build(self) -> Result<Uio, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`: each corner's observer
    /// inverts the vehicle's corner of its axle.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<Uio, Error> {
        vehicle.check()?;
        self.check()?;
        let corner = |axle| {
            let mut p = self;
            p.observer.corner = vehicle.corner(axle);
            UioCorner::new(&p, DEFAULT_RATE_HZ, false)
        };
        let (front, rear) = (corner(Axle::Front)?, corner(Axle::Rear)?);
        IndicatorDetector::new(
            "uio",
            PerWheel::from_fn(|w| match w.axle() {
                Axle::Front => front,
                Axle::Rear => rear,
            }),
            self.feed,
            vehicle.nominal_rolling_radius_m(),
            IndicatorTests {
                tests: self.tests(),
                votes: 2,
            },
        )
    }
}

/// The sampling rate the observers are built for until the data say otherwise, Hz.
const DEFAULT_RATE_HZ: f64 = 500.0;

/// The unknown-input-observer detector (thesis 5.6) for cars with per-corner chassis
/// accelerometers: no road input needed; built by [`UioParams::build`].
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
/// use itpms_uio::UioParams;
/// let mut d = UioParams::default().build()?;
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available() && e.is_neutral()); // no chassis accelerometers
/// # Ok::<(), itpms_core::Error>(())
/// ```
pub type Uio = IndicatorDetector<UioCorner, 3>;

/// One corner of [`Uio`]: the observer and the window of its indicators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UioCorner {
    params: UioParams,
    observer: RoadObserver,
    window: IndicatorWindow,
    deflection: bool,
    /// The deflection's static level, m (NaN before the first value).
    static_m: f64,
    /// Sum of squared chassis acceleration over the window, and its samples.
    accel: (f64, u64),
    last: Option<WindowIndicators>,
}

impl UioCorner {
    fn new(p: &UioParams, rate_hz: f64, deflection: bool) -> Result<Self, Error> {
        Ok(UioCorner {
            params: *p,
            observer: RoadObserver::new(&p.observer, rate_hz, deflection)?,
            window: IndicatorWindow::new(p.bands, p.observer.corner.kt_n_per_m, rate_hz),
            deflection,
            static_m: f64::NAN,
            accel: (0.0, 0),
            last: None,
        })
    }

    /// The observer.
    pub fn observer(&self) -> &RoadObserver {
        &self.observer
    }

    /// The last tested window's indicators.
    pub fn last(&self) -> Option<WindowIndicators> {
        self.last
    }

    /// Whether the observer uses the suspension deflection.
    pub fn uses_deflection(&self) -> bool {
        self.deflection
    }
}

impl CornerIndicators<3> for UioCorner {
    fn feed(&mut self, data: &CornerData<'_>, sample: &VehicleSample<'_>) {
        let params = &self.params;
        let deflection = sample.suspension_deflection_m[data.wheel];
        let rate = 1.0 / data.period_s;
        let fitted = params.use_deflection && deflection.finite().is_some();
        if (libm::fabs(rate / self.observer.sample_rate_hz() - 1.0) > 1e-6
            || fitted != self.deflection)
            && let Ok(o) = RoadObserver::new(&params.observer, rate, fitted)
        {
            self.observer = o;
            self.window =
                IndicatorWindow::new(params.bands, params.observer.corner.kt_n_per_m, rate);
            self.deflection = fitted;
        }
        if data.restart || !data.valid {
            self.observer.restart();
            self.window.restart();
        }
        if !data.valid {
            return;
        }
        let dynamic = deflection.finite().filter(|_| fitted).map(|d| {
            let span = data.y.len() as f64 * data.period_s;
            if self.static_m.is_finite() {
                let alpha = (span / params.static_deflection_time_s).min(1.0);
                self.static_m += alpha * (d - self.static_m);
            } else {
                self.static_m = d;
            }
            d - self.static_m
        });
        for &y in data.y {
            let e = self.observer.step(y, dynamic);
            self.window.push(e.road_m, e.tyre_force_n);
            if y.is_finite() {
                self.accel.0 += y * y;
                self.accel.1 += 1;
            }
        }
    }

    fn finish(&mut self, _learning: bool) -> Option<[f64; 3]> {
        let (sum, n) = core::mem::take(&mut self.accel);
        let rms = libm::sqrt(sum / n.max(1) as f64);
        let ind = self.window.finish()?;
        if rms < self.params.min_accel_rms_mps2 {
            return None;
        }
        self.last = Some(ind);
        Some([
            ind.compliance,
            ind.band_ratio_ln,
            libm::log(ind.portrait_hz),
        ])
    }

    fn restart(&mut self) {
        self.observer.restart();
        self.window.restart();
        self.window.finish();
        self.accel = (0.0, 0);
        self.static_m = f64::NAN;
        self.last = None;
    }
}
