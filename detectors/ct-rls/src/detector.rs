//! The continuous-time RLS detector: each corner's transfer function from road input to
//! chassis acceleration, and the physical ratios it implies, against what was learned.

use alloc::vec::Vec;

use itpms_core::model::{COEFFICIENTS, Coefficients, QuarterCarParams};
use itpms_core::{
    ContextQuantity, CornerFeed, CornerMonitor, DECISION_LEVEL, Detector, Error, Evidence,
    FeedParams, MONITORED, Magnitude, MonitorParams, OperatingZone, PerWheel, Rls, SignalId,
    SignalSet, StateReader, StateWriter, Trapezoid, Unavailable, VehicleContext, VehicleSample,
    Wheel, WheelSet,
};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::estimator::{CtEstimator, Method};

/// Samples after a restart before the prefilter has forgotten its start (5 / lambda at
/// the default 20 rad/s and 500 Hz).
const SETTLE_SAMPLES: u32 = 125;

/// Parameters of [`CtRls`].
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
    /// The corner the estimates start from (any physical corner near the car's).
    pub start: QuarterCarParams,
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
            start: QuarterCarParams::default(),
        }
    }
}

impl CtParams {
    /// Checks the parameters, naming the field in the error, and builds the detector.
    pub fn build(self) -> Result<CtRls, Error> {
        self.feed.check()?;
        self.monitor.check()?;
        Error::check_range("lambda", self.lambda, 0.5, 2000.0)?;
        Error::check_range("forgetting", self.forgetting, 0.9, 1.0)?;
        Error::check_range("update_every", f64::from(self.update_every), 1.0, 1e4)?;
        Error::check_positive("p0", self.p0)?;
        let start = Coefficients::of(&self.start)?;
        let est = CtEstimator::new(
            self.lambda,
            |t| Rls::new(t, self.p0, self.forgetting),
            &start,
        )?
        .with_method(self.method, &start)?;
        let corner = Corner {
            fresh: est,
            est,
            monitor: CornerMonitor::new(self.monitor)?,
            samples: 0,
            settled: 0,
        };
        let zone = OperatingZone::new()
            .with_range(
                ContextQuantity::SpeedMps,
                Trapezoid::at_least(self.feed.min_speed_mps * 0.8, self.feed.min_speed_mps)?,
            )
            .requiring(SignalSet::of(&[
                SignalId::HighRateChassisAccel,
                SignalId::HighRateRoadInput,
            ]));
        Ok(CtRls {
            params: self,
            zone,
            feed: CornerFeed::new(self.feed)?,
            corners: PerWheel::splat(corner),
        })
    }
}

#[derive(Clone, Copy, Debug)]
struct Corner {
    /// The estimator as built (for resets).
    fresh: CtEstimator<Rls<COEFFICIENTS>>,
    est: CtEstimator<Rls<COEFFICIENTS>>,
    monitor: CornerMonitor,
    /// High-rate samples since the last regression equation.
    samples: u32,
    /// Samples since the prefilter restarted.
    settled: u32,
}

/// The continuous-time RLS detector (thesis 5.2.2, 5.3) for cars with a road-input signal
/// (road-preview sensor or test rig).
///
/// Per corner, the road input and the chassis acceleration pass the state-variable filter
/// at the sensor rate; a regression equation is taken every `update_every` samples while the
/// car drives above `min_speed_mps`, by recursive instrumental variables (the measured
/// acceleration is noisy) with forgetting. After each block the estimate's implied ratios
/// (`kt/mus`, `ks/Bs`, `ms/mus`) go to a [`CornerMonitor`], which learns them after a reset
/// and then tests for a tyre (deflation), spring or damper fault and for added load. The
/// tyre test is load-invariant: added sprung mass does not move `kt/mus`.
///
/// ```
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// use itpms_ct_rls::CtRls;
/// let mut d = CtRls::new()?;
/// // A car without road input: unavailable, with the reason.
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available() && e.is_neutral());
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct CtRls {
    params: CtParams,
    zone: OperatingZone,
    feed: CornerFeed,
    corners: PerWheel<Corner>,
}

impl CtRls {
    /// The detector with default parameters.
    pub fn new() -> Result<Self, Error> {
        CtParams::default().build()
    }

    /// The parameters.
    pub fn params(&self) -> &CtParams {
        &self.params
    }

    /// The current estimate of each corner's coefficients.
    pub fn coefficients(&self) -> PerWheel<Coefficients> {
        self.corners.map(|c| c.est.coefficients())
    }

    /// Whether every corner has learned its reference.
    pub fn learned(&self) -> bool {
        self.corners.iter().all(|(_, c)| c.monitor.learned())
    }

    /// Each corner's last relative changes since learning: `kt/mus`, `ks/Bs`, `ms/mus`.
    pub fn changes(&self) -> PerWheel<[f64; 3]> {
        self.corners.map(|c| c.monitor.changes())
    }

    /// The wheels whose tyre test has decided.
    pub fn alarm(&self) -> WheelSet {
        self.alarms(itpms_core::Hypothesis::Deflation)
    }

    /// The wheels whose test of `hypothesis` has decided.
    pub fn alarms(&self, hypothesis: itpms_core::Hypothesis) -> WheelSet {
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.corners[w].monitor.alarm(hypothesis))
            .fold(WheelSet::EMPTY, WheelSet::with)
    }
}

impl Detector for CtRls {
    fn name(&self) -> &str {
        "ct-rls"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let every = self.params.update_every;
        let corners = &mut self.corners;
        let closed = self.feed.feed(sample, |data| {
            let c = &mut corners[data.wheel];
            if data.restart {
                c.est.restart_filter();
                c.settled = 0;
            }
            for (&u, &y) in data.u.iter().zip(data.y) {
                c.est.filter(u, y, data.period_s);
                c.settled = c.settled.saturating_add(1);
                c.samples += 1;
                if c.samples >= every {
                    c.samples = 0;
                    if data.valid && c.settled >= SETTLE_SAMPLES {
                        c.est.update();
                    }
                }
            }
        });
        let closed = match closed {
            Ok(closed) => closed,
            Err(reason) => return Evidence::unavailable(reason),
        };
        let learning = !self.learned();
        if !closed {
            return if learning {
                Evidence::unavailable(Unavailable::Learning)
            } else {
                Evidence::available(1.0)
            };
        }
        let threshold = self.params.monitor.cusum_threshold;
        let mut e = Evidence::available(1.0);
        for w in Wheel::ALL {
            let c = &mut self.corners[w];
            let Some(ratios) = c.est.coefficients().ratios() else {
                continue;
            };
            let Some(llr) = c.monitor.add(&ratios, sample.time_s) else {
                continue;
            };
            for (h, l) in MONITORED.iter().zip(llr) {
                e.add(w, *h, l * DECISION_LEVEL / threshold);
            }
            let [kt, _, load] = c.monitor.changes();
            e.set_magnitude(
                w,
                itpms_core::Hypothesis::Deflation,
                Magnitude {
                    relative_change: kt,
                    sd: self.params.monitor.sd_floor,
                },
            );
            e.set_magnitude(
                w,
                itpms_core::Hypothesis::LoadIncrease,
                Magnitude {
                    relative_change: load,
                    sd: self.params.monitor.sd_floor,
                },
            );
        }
        if learning {
            return Evidence::unavailable(Unavailable::Learning);
        }
        e
    }

    fn reset(&mut self) {
        for (_, c) in self.corners.iter_mut() {
            c.est = c.fresh;
            c.samples = 0;
            c.settled = 0;
            if let Ok(m) = CornerMonitor::new(self.params.monitor) {
                c.monitor = m;
            }
        }
        self.feed.reset();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        for (_, c) in self.corners.iter() {
            w.f64s(c.est.estimator().theta().as_slice())
                .f64s(c.est.estimator().covariance().as_slice())
                .f64s(&c.monitor.to_parts());
        }
        w.f64(self.feed.last_time_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("ct-rls", state);
        let mut next = self.clone();
        for (_, c) in next.corners.iter_mut() {
            let mut theta = [0.0; COEFFICIENTS];
            let mut cov = [0.0; COEFFICIENTS * COEFFICIENTS];
            let mut parts = [0.0; 18];
            r.f64s(&mut theta)?;
            r.f64s(&mut cov)?;
            r.f64s(&mut parts)?;
            c.est
                .estimator_mut()
                .set(SVector::from(theta), SMatrix::from_column_slice(&cov))?;
            c.monitor.restore(&parts)?;
            c.est.restart_filter();
            c.settled = 0;
            c.samples = 0;
        }
        let last = r.f64()?;
        r.finish()?;
        next.feed.resume_at(last);
        *self = next;
        Ok(())
    }
}
