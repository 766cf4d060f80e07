//! The enhanced-Kalman-filter detector: per corner the filter's tyre-deflection estimate,
//! its gain over the chassis acceleration and its rate in the wheel-hop band, each learned
//! and tested for a fall.

use itpms_core::decision::ShiftParams;
use itpms_core::dsp::BandPass;
use itpms_core::frames::{
    CornerData, CornerIndicators, FeedParams, IndicatorDetector, IndicatorTests,
};
use itpms_core::{Axle, Error, Magnitude, PerWheel, VehicleDescription, VehicleSample};
use serde::{Deserialize, Serialize};

use crate::filter::{FilterParams, RoadKalman};

/// The sampling rate the filters are built for until the data say otherwise, Hz.
const DEFAULT_RATE_HZ: f64 = 500.0;

/// Parameters of [`KalmanInput`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KalmanInputParams {
    /// Which data are used; `block_s` is the length of a test window of valid driving.
    pub feed: FeedParams,
    /// The filter.
    pub filter: FilterParams,
    /// Wheel-hop band, Hz.
    pub hop_band_hz: [f64; 2],
    /// Least RMS of the chassis acceleration over a window for it to be tested, m/s^2.
    pub min_accel_rms_mps2: f64,
    /// Windows ignored after a reset.
    pub settle_windows: u32,
    /// Windows learned after those before testing.
    pub learn_windows: u32,
    /// CUSUM threshold of each test.
    pub cusum_threshold: f64,
    /// The gain test (log band RMS of the tyre-deflection estimate over the acceleration's):
    /// tolerance and design fall.
    pub gain: [f64; 2],
    /// The rate test (log RMS frequency of the tyre-deflection estimate in the band):
    /// tolerance and design fall.
    pub rate: [f64; 2],
}

impl Default for KalmanInputParams {
    fn default() -> Self {
        KalmanInputParams {
            feed: FeedParams {
                block_s: 20.0,
                ..FeedParams::default()
            },
            filter: FilterParams::default(),
            hop_band_hz: [7.0, 15.0],
            min_accel_rms_mps2: 0.1,
            settle_windows: 1,
            learn_windows: 20,
            cusum_threshold: 25.0,
            // About -13 % tyre stiffness each.
            gain: [0.015, 0.05],
            rate: [0.015, 0.05],
        }
    }
}

impl KalmanInputParams {
    /// Checks the parameters, naming the field in the error, and builds the detector for
    /// the default vehicle.
    pub fn build(self) -> Result<KalmanInput, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`: each corner's filter
    /// models the vehicle's corner of its axle.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<KalmanInput, Error> {
        vehicle.check()?;
        self.feed.check()?;
        let [lo, hi] = self.hop_band_hz;
        Error::check_range("hop_band_hz", lo, 0.5, 200.0)?;
        Error::check_range("hop_band_hz", hi, lo * 1.1, 200.0)?;
        Error::check_range("min_accel_rms_mps2", self.min_accel_rms_mps2, 0.0, 100.0)?;
        let test = |band: [f64; 2]| {
            ShiftParams::falling(
                self.settle_windows,
                self.learn_windows,
                band,
                self.cusum_threshold,
            )
        };
        let corner = |axle| {
            let mut p = self;
            p.filter.corner = vehicle.corner(axle);
            KalmanCorner::new(&p, DEFAULT_RATE_HZ)
        };
        let (front, rear) = (corner(Axle::Front)?, corner(Axle::Rear)?);
        IndicatorDetector::new(
            "kalman-input",
            PerWheel::from_fn(|w| match w.axle() {
                Axle::Front => front,
                Axle::Rear => rear,
            }),
            self.feed,
            vehicle.nominal_rolling_radius_m(),
            IndicatorTests {
                tests: [test(self.gain), test(self.rate)],
                votes: 2,
            },
        )
    }
}

/// The enhanced-Kalman-filter detector (thesis 5.5) for cars with per-corner chassis
/// accelerometers: no road input needed; built by [`KalmanInputParams::build`].
///
/// Per corner the steady-state filter of the five-state model ([`RoadKalman`]: the nominal
/// corner with the road as a state, pole `k`) estimates the tyre deflection from the chassis
/// acceleration. A static shift of the deflection is not observable from accelerations (the
/// model is linear about equilibrium); what the estimate carries is dynamic. Per window of
/// valid driving (20 s) in the wheel-hop band: the estimate's RMS over the measured
/// acceleration's (the gain, normalised by the road's excitation) and its RMS frequency
/// (the rate). A soft tyre lowers both (its wheel hop moves down the band, where the nominal
/// filter turns acceleration into less deflection); added load moves neither. Each is
/// learned after a reset and tested for a fall with a CUSUM; both must decide, and the
/// evidence is the smaller increment. The innovation's share of the acceleration is
/// reported per window ([`KalmanCorner::innovation_share`]).
///
/// ```
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// use itpms_kalman_input::KalmanInputParams;
/// let mut d = KalmanInputParams::default().build()?;
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available() && e.is_neutral()); // no chassis accelerometers
/// # Ok::<(), itpms_core::Error>(())
/// ```
pub type KalmanInput = IndicatorDetector<KalmanCorner, 2>;

/// One corner of [`KalmanInput`]: the filter and the window's sums.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanCorner {
    params: FilterParams,
    band: [f64; 2],
    min_accel_rms: f64,
    filter: RoadKalman,
    deflection_band: BandPass,
    accel_band: BandPass,
    previous: f64,
    settle: u32,
    /// Sums of: band deflection^2, band acceleration^2, band deflection rate^2,
    /// innovation^2, acceleration^2.
    sums: [f64; 5],
    samples: u64,
    innovation_share: f64,
}

impl KalmanCorner {
    fn new(p: &KalmanInputParams, rate_hz: f64) -> Result<Self, Error> {
        let mut c = KalmanCorner {
            params: p.filter,
            band: p.hop_band_hz,
            min_accel_rms: p.min_accel_rms_mps2,
            filter: RoadKalman::new(&p.filter, rate_hz)?,
            deflection_band: BandPass::new(p.hop_band_hz, rate_hz),
            accel_band: BandPass::new(p.hop_band_hz, rate_hz),
            previous: f64::NAN,
            settle: 0,
            sums: [0.0; 5],
            samples: 0,
            innovation_share: f64::NAN,
        };
        c.restart_filters();
        Ok(c)
    }

    /// The filter.
    pub fn filter(&self) -> &RoadKalman {
        &self.filter
    }

    /// The last tested window's innovation variance over the acceleration's (NaN before
    /// one).
    pub fn innovation_share(&self) -> f64 {
        self.innovation_share
    }

    fn restart_filters(&mut self) {
        self.filter.restart();
        self.deflection_band.clear();
        self.accel_band.clear();
        self.previous = f64::NAN;
        // One second: the filter's slowest error pole and the band passes settle.
        self.settle = libm::ceil(self.filter.sample_rate_hz()).min(1e6) as u32;
    }
}

impl CornerIndicators<2> for KalmanCorner {
    fn feed(&mut self, data: &CornerData<'_>, _sample: &VehicleSample<'_>) {
        let rate = 1.0 / data.period_s;
        if libm::fabs(rate / self.filter.sample_rate_hz() - 1.0) > 1e-6
            && let Ok(f) = RoadKalman::new(&self.params, rate)
        {
            self.filter = f;
            self.deflection_band = BandPass::new(self.band, rate);
            self.accel_band = BandPass::new(self.band, rate);
            self.restart_filters();
        }
        if data.restart || !data.valid {
            self.restart_filters();
        }
        if !data.valid {
            return;
        }
        let fs = self.filter.sample_rate_hz();
        for &y in data.y {
            let out = self.filter.step(y);
            if !out.tyre_deflection_m.is_finite() {
                self.restart_filters();
                continue;
            }
            let d = self.deflection_band.step(out.tyre_deflection_m);
            let a = self.accel_band.step(y);
            let rate = (d - self.previous) * fs;
            self.previous = d;
            if self.settle > 0 {
                self.settle -= 1;
                continue;
            }
            let terms = [
                d * d,
                a * a,
                rate * rate,
                out.innovation_mps2 * out.innovation_mps2,
                y * y,
            ];
            for (s, t) in self.sums.iter_mut().zip(terms) {
                *s += t;
            }
            self.samples += 1;
        }
    }

    fn finish(&mut self, _learning: bool) -> Option<[f64; 2]> {
        let [dd, aa, rr, ee, yy] = core::mem::take(&mut self.sums);
        let n = core::mem::take(&mut self.samples);
        if n == 0 || libm::sqrt(yy / n as f64) < self.min_accel_rms || !(dd > 0.0 && aa > 0.0) {
            return None;
        }
        self.innovation_share = ee / yy;
        let x = [
            0.5 * libm::log(dd / aa),
            libm::log(libm::sqrt(rr / dd) / (2.0 * core::f64::consts::PI)),
        ];
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    fn restart(&mut self) {
        self.restart_filters();
        self.sums = [0.0; 5];
        self.samples = 0;
    }

    /// From the rate's change: the wheel hop `~ sqrt(ks + kt)`.
    fn magnitude(&self, changes: &[f64; 2], sds: &[f64; 2]) -> Option<Magnitude> {
        let c = &self.params.corner;
        let q = c.ks_n_per_m / c.kt_n_per_m;
        let r = libm::exp(changes[1]);
        r.is_finite().then(|| Magnitude {
            relative_change: itpms_core::model::tyre_stiffness_change(r, q),
            sd: 2.0 * (1.0 + q) * sds[1],
        })
    }
}
