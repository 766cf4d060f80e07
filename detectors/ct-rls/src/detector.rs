//! The continuous-time RLS detector: each corner's transfer function from road input to
//! chassis acceleration, and the physical ratios it implies, against what was learned.

use itpms_core::estimation::Rls;
use itpms_core::frames::{CornerData, CornerModel, FeedParams, ModelDetector, MonitorParams};
use itpms_core::model::{COEFFICIENTS, Coefficients, QuarterCarParams, Ratios};
use itpms_core::{Axle, Error, PerWheel, StateReader, StateWriter, VehicleDescription};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::estimator::{CtEstimator, Method};

/// Samples after a restart before the prefilter has forgotten its start (5 / lambda at
/// the default 20 rad/s and 500 Hz).
const SETTLE_SAMPLES: u32 = 125;

/// The continuous-time RLS detector (thesis 5.2.2, 5.3) for cars with a road-input signal
/// (road-preview sensor or test rig); built by [`CtParams::build`].
///
/// Per corner, the road input and the chassis acceleration pass the state-variable filter
/// at the sensor rate; a regression equation is taken every `update_every` samples while the
/// car drives above the feed's minimum speed, by recursive instrumental variables (the
/// measured acceleration is noisy) with forgetting. After each block the estimate's implied
/// ratios (`kt/mus`, `ks/Bs`, `ms/mus`) go to a corner monitor, which learns them after a
/// reset and then tests for a tyre (deflation), spring or damper fault and for added load.
/// The tyre test is load-invariant: added sprung mass does not move `kt/mus`.
///
/// ```
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// use itpms_ct_rls::CtParams;
/// let mut d = CtParams::default().build()?;
/// // A car without road input: unavailable, with the reason.
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available() && e.is_neutral());
/// # Ok::<(), itpms_core::Error>(())
/// ```
pub type CtRls = ModelDetector<CtCorner>;

/// Parameters of [`CtRls`]: its own tuning. The corners the estimates start from and the
/// rolling radius are the [`VehicleDescription`]'s ([`build_for`](Self::build_for)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CtParams {
    /// Which data are used and how they are blocked.
    pub feed: FeedParams,
    /// Learning and the tests of the implied ratios.
    pub monitor: MonitorParams,
    /// State-variable filter pole, rad/s.
    pub lambda: f64,
    /// Forgetting factor per regression equation.
    pub forgetting: f64,
    /// High-rate samples between regression equations.
    pub update_every: u32,
    /// Least squares or instrumental variables.
    pub method: Method,
    /// Initial covariance of the (scaled) estimate.
    pub p0: f64,
}

impl Default for CtParams {
    fn default() -> Self {
        CtParams {
            feed: FeedParams::default(),
            monitor: MonitorParams::default(),
            lambda: 20.0,
            forgetting: 0.999,
            update_every: 5,
            method: Method::InstrumentalVariable {
                refresh_updates: 100,
            },
            p0: 1e3,
        }
    }
}

impl CtParams {
    /// Checks the parameters, naming the field in the error, and builds the detector for
    /// the default vehicle.
    pub fn build(self) -> Result<CtRls, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`: each corner's estimate
    /// starts from the vehicle's corner of its axle.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<CtRls, Error> {
        vehicle.check()?;
        self.feed.check()?;
        self.monitor.check()?;
        Error::check_range("lambda", self.lambda, 0.5, 2000.0)?;
        Error::check_range("forgetting", self.forgetting, 0.9, 1.0)?;
        Error::check_range("update_every", f64::from(self.update_every), 1.0, 1e4)?;
        Error::check_positive("p0", self.p0)?;
        let corner = |start: &QuarterCarParams| -> Result<CtCorner, Error> {
            let start = Coefficients::of(start)?;
            let est = CtEstimator::new(
                self.lambda,
                |t| Rls::new(t, self.p0, self.forgetting),
                &start,
            )?
            .with_method(self.method, &start)?;
            Ok(CtCorner {
                est,
                update_every: self.update_every,
                samples: 0,
                settled: 0,
            })
        };
        let front = corner(&vehicle.corner(Axle::Front))?;
        let rear = corner(&vehicle.corner(Axle::Rear))?;
        let models = PerWheel::from_fn(|w| match w.axle() {
            Axle::Front => front,
            Axle::Rear => rear,
        });
        let radius = vehicle.nominal_rolling_radius_m();
        ModelDetector::new("ct-rls", models, self.feed, radius, self.monitor)
    }
}

/// One corner of [`CtRls`]: the continuous-time estimator and its update schedule.
#[derive(Clone, Copy, Debug)]
pub struct CtCorner {
    est: CtEstimator<Rls<COEFFICIENTS>>,
    update_every: u32,
    /// High-rate samples since the last regression equation.
    samples: u32,
    /// Samples since the prefilter restarted.
    settled: u32,
}

impl CtCorner {
    /// The current estimate of the corner's coefficients.
    pub fn coefficients(&self) -> Coefficients {
        self.est.coefficients()
    }
}

impl CornerModel for CtCorner {
    fn feed(&mut self, data: &CornerData<'_>) {
        if data.restart {
            self.est.restart_filter();
            self.settled = 0;
        }
        for (&u, &y) in data.u.iter().zip(data.y) {
            self.est.filter(u, y, data.period_s);
            self.settled = self.settled.saturating_add(1);
            self.samples += 1;
            if self.samples >= self.update_every {
                self.samples = 0;
                if data.valid && self.settled >= SETTLE_SAMPLES {
                    self.est.update();
                }
            }
        }
    }

    fn ratios(&self) -> Option<Ratios> {
        self.est.coefficients().ratios()
    }

    fn snapshot(&self, out: &mut StateWriter<'_>) {
        let e = self.est.estimator();
        out.f64s(e.theta().as_slice())
            .f64s(e.covariance().as_slice());
    }

    fn restore(&mut self, state: &mut StateReader<'_>) -> Result<(), Error> {
        let mut theta = [0.0; COEFFICIENTS];
        let mut cov = [0.0; COEFFICIENTS * COEFFICIENTS];
        state.f64s(&mut theta)?;
        state.f64s(&mut cov)?;
        self.est
            .estimator_mut()
            .set(SVector::from(theta), SMatrix::from_column_slice(&cov))?;
        self.est.restart_filter();
        self.settled = 0;
        self.samples = 0;
        Ok(())
    }
}
