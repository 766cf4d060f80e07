//! The discrete-time RLS detector: each corner's ARX model at a reduced rate, its poles
//! mapped back to continuous time, and the physical ratios they imply against what was
//! learned.

use itpms_core::estimation::Rls;
use itpms_core::frames::{CornerData, CornerModel, FeedParams, ModelDetector, MonitorParams};
use itpms_core::model::{Discretisation, QuarterCarParams, Ratios};
use itpms_core::{Axle, Error, PerWheel, StateReader, StateWriter, VehicleDescription};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::estimator::{ArxEstimator, PARAMETERS};

/// The discrete-time RLS detector (thesis 5.2) for cars with a road-input signal; built by
/// [`DtParams::build`].
///
/// Per corner, the means of every `decimation` high-rate samples of road input and chassis
/// acceleration (the same averaging on both keeps their relation and stops aliasing) update
/// an ARX model by recursive least squares with forgetting, the thesis's estimator, at 50 Hz
/// by default. After each block the model's wheel-hop pole `z` is mapped back to continuous
/// time (`s = ln z / T`) and `|s|^2`, about `(kt + ks) / mus`, is learned and tested for a
/// drop by a corner monitor (tyre test only). The rest of a discrete-time model of this stiff
/// system is not trustworthy: its coefficients change with the sampling rate and the road
/// (thesis 5.3), and its slow poles crowd `z = 1`.
///
/// ```
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// use itpms_dt_rls::DtParams;
/// let mut d = DtParams::default().build()?;
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available());
/// # Ok::<(), itpms_core::Error>(())
/// ```
pub type DtRls = ModelDetector<DtCorner>;

/// Parameters of [`DtRls`]: its own tuning. The corners the estimates start from and the
/// rolling radius are the [`VehicleDescription`]'s ([`build_for`](Self::build_for)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DtParams {
    /// Which data are used and how they are blocked.
    pub feed: FeedParams,
    /// Learning and the tests of the implied ratios.
    pub monitor: MonitorParams,
    /// High-rate samples per model sample (10: 50 Hz from 500 Hz, which resolves wheel hop;
    /// at 25 Hz, the compromise rate of thesis 5.3, the hop sits near the Nyquist frequency
    /// of the stiffer cars).
    pub decimation: u32,
    /// The high-rate sensors' sample period, s (the model's period is `decimation` times it).
    pub sensor_period_s: f64,
    /// Forgetting factor per model sample.
    pub forgetting: f64,
    /// Initial covariance of the (scaled) estimate.
    pub p0: f64,
    /// Scale of the road input inside the estimator.
    pub input_scale: f64,
    /// Estimate by instrumental variables (else least squares).
    pub instrumental: bool,
    /// Model samples between refreshes of the instrumental variables' auxiliary model.
    pub refresh_updates: u32,
}

impl Default for DtParams {
    fn default() -> Self {
        DtParams {
            // Blocks as long as the estimator's memory, so that they are nearly independent.
            feed: FeedParams {
                block_s: 40.0,
                ..FeedParams::default()
            },
            monitor: MonitorParams {
                settle_blocks: 2,
                learn_blocks: 15,
                test_suspension: false,
                ..MonitorParams::default()
            },
            decimation: 10,
            sensor_period_s: 1.0 / 500.0,
            forgetting: 0.999,
            p0: 1e3,
            input_scale: 100.0,
            instrumental: false,
            refresh_updates: 50,
        }
    }
}

impl DtParams {
    /// Checks the parameters, naming the field in the error, and builds the detector for
    /// the default vehicle.
    pub fn build(self) -> Result<DtRls, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`: each corner's estimate
    /// starts from the vehicle's corner of its axle.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<DtRls, Error> {
        vehicle.check()?;
        self.feed.check()?;
        self.monitor.check()?;
        Error::check_range("decimation", f64::from(self.decimation), 1.0, 1000.0)?;
        Error::check_range("sensor_period_s", self.sensor_period_s, 1e-5, 1.0)?;
        Error::check_range("forgetting", self.forgetting, 0.9, 1.0)?;
        Error::check_positive("p0", self.p0)?;
        Error::check_positive("input_scale", self.input_scale)?;
        let ts = self.sensor_period_s * f64::from(self.decimation);
        let corner = |start: QuarterCarParams| -> Result<DtCorner, Error> {
            let tf = start.check()?.discretise(Discretisation::Zoh, ts)?;
            let theta = ArxEstimator::<Rls<PARAMETERS>>::scaled(&tf, self.input_scale);
            let mut arx =
                ArxEstimator::new(Rls::new(theta, self.p0, self.forgetting)?, self.input_scale);
            if self.instrumental {
                arx = arx.instrumental(self.refresh_updates);
            }
            Ok(DtCorner {
                arx,
                decimation: self.decimation,
                ts_s: ts,
                count: 0,
                sum_u: 0.0,
                sum_y: 0.0,
            })
        };
        let front = corner(vehicle.corner(Axle::Front))?;
        let rear = corner(vehicle.corner(Axle::Rear))?;
        let models = PerWheel::from_fn(|w| match w.axle() {
            Axle::Front => front,
            Axle::Rear => rear,
        });
        let radius = vehicle.nominal_rolling_radius_m();
        ModelDetector::new("dt-rls", models, self.feed, radius, self.monitor)
    }
}

/// One corner of [`DtRls`]: the ARX estimator at the reduced rate.
#[derive(Clone, Copy, Debug)]
pub struct DtCorner {
    arx: ArxEstimator<Rls<PARAMETERS>>,
    decimation: u32,
    ts_s: f64,
    count: u32,
    /// Sums of the samples in the current decimation window (the same averaging filter on
    /// input and output keeps their relation and stops aliasing).
    sum_u: f64,
    sum_y: f64,
}

impl CornerModel for DtCorner {
    fn feed(&mut self, data: &CornerData<'_>) {
        if data.restart {
            self.arx.restart();
            self.count = 0;
            self.sum_u = 0.0;
            self.sum_y = 0.0;
        }
        for (&u, &y) in data.u.iter().zip(data.y) {
            self.count += 1;
            self.sum_u += u;
            self.sum_y += y;
            if self.count >= self.decimation {
                let n = f64::from(self.count);
                let (u, y) = (self.sum_u / n, self.sum_y / n);
                self.count = 0;
                self.sum_u = 0.0;
                self.sum_y = 0.0;
                if data.valid {
                    self.arx.update(u, y);
                } else {
                    // Outside the conditions the history is not kept.
                    self.arx.restart();
                }
            }
        }
    }

    /// A modal stand-in for `kt/mus`: `|s|^2` of the wheel-hop pole (`~ (kt + ks) / mus`;
    /// it falls by about 28 % when `kt` falls by 30 % on the default corner), the complex
    /// pole pair inside the unit circle of highest frequency, mapped by `s = ln z / T`. The
    /// fast poles are the well-conditioned part of a discrete-time model: the coefficients
    /// `a3`, `a4` that the other ratios need are not (the body-mode poles crowd `z = 1`),
    /// and noise makes spurious real poles, so only this one is reported (the other ratios
    /// are NaN and the detector tests the tyre only).
    fn ratios(&self) -> Option<Ratios> {
        let poles = self.arx.transfer_function().poles()?;
        let hop = poles
            .iter()
            .filter(|z| z.im > 0.0 && libm::hypot(z.re, z.im) < 1.0)
            .map(|z| {
                let m = libm::hypot(z.re, z.im);
                nalgebra::Complex::new(libm::log(m), libm::atan2(z.im, z.re)) / self.ts_s
            })
            .max_by(|a, b| a.im.total_cmp(&b.im))?;
        let h2 = hop.re * hop.re + hop.im * hop.im;
        (h2.is_finite() && h2 > 0.0).then_some(Ratios {
            kt_over_mus: h2,
            ks_over_ms: f64::NAN,
            bs_over_ms: f64::NAN,
            ms_over_mus: f64::NAN,
        })
    }

    fn snapshot(&self, out: &mut StateWriter<'_>) {
        let e = self.arx.estimator();
        out.f64s(e.theta().as_slice())
            .f64s(e.covariance().as_slice());
    }

    fn restore(&mut self, state: &mut StateReader<'_>) -> Result<(), Error> {
        let mut theta = [0.0; PARAMETERS];
        let mut cov = [0.0; PARAMETERS * PARAMETERS];
        state.f64s(&mut theta)?;
        state.f64s(&mut cov)?;
        self.arx
            .estimator_mut()
            .set(SVector::from(theta), SMatrix::from_column_slice(&cov))?;
        self.arx.restart();
        self.count = 0;
        self.sum_u = 0.0;
        self.sum_y = 0.0;
        Ok(())
    }
}
