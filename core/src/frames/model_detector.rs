//! [`ModelDetector`]: a detector made of one estimator per corner ([`CornerModel`]), a
//! [`CornerFeed`] and a [`CornerMonitor`] per corner: the frame the model-based detectors
//! (continuous-time and discrete-time RLS) share.

use alloc::vec::Vec;

use crate::context::{ContextQuantity, VehicleContext};
use crate::detector::Detector;
use crate::error::Error;
use crate::evidence::{Evidence, Hypothesis};
use crate::frames::{
    CornerData, CornerFeed, CornerMonitor, FeedParams, MONITOR_PARTS, MonitorParams, after_block,
    between_blocks,
};
use crate::model::Ratios;
use crate::sample::VehicleSample;
use crate::state::{StateReader, StateWriter};
use crate::wheel::{PerWheel, Wheel, WheelSet};
use crate::zone::{OperatingZone, Trapezoid};

/// One corner's estimator in a [`ModelDetector`].
pub trait CornerModel: Clone + Send {
    /// Takes one tick's data of the corner (restart the filters when `data.restart`; update
    /// the estimate only when `data.valid`).
    fn feed(&mut self, data: &CornerData<'_>);
    /// The physical ratios the current estimate implies (`None` if not physical yet).
    fn ratios(&self) -> Option<Ratios>;
    /// Writes the estimator's state.
    fn snapshot(&self, out: &mut StateWriter<'_>);
    /// Reads what [`CornerModel::snapshot`] wrote; the filters restart.
    fn restore(&mut self, state: &mut StateReader<'_>) -> Result<(), Error>;
}

/// A detector of one [`CornerModel`] per corner whose block estimates a [`CornerMonitor`]
/// tests; see [`CornerMonitor`] for the hypotheses. Its zone is driving above the feed's
/// minimum speed with high-rate chassis acceleration and road input.
#[derive(Clone, Debug)]
pub struct ModelDetector<M> {
    name: &'static str,
    zone: OperatingZone,
    feed: CornerFeed,
    monitor: MonitorParams,
    fresh: PerWheel<M>,
    models: PerWheel<M>,
    monitors: PerWheel<CornerMonitor>,
}

impl<M: CornerModel> ModelDetector<M> {
    /// A detector named `name` with `models` on the corners, on a car whose ABS ECU's
    /// rolling radius is `rolling_radius_m`.
    pub fn new(
        name: &'static str,
        models: PerWheel<M>,
        feed: FeedParams,
        rolling_radius_m: f64,
        monitor: MonitorParams,
    ) -> Result<Self, Error> {
        let corner_feed = CornerFeed::new(feed, rolling_radius_m)?;
        let zone = OperatingZone::new()
            .with_range(
                ContextQuantity::SpeedMps,
                Trapezoid::at_least(feed.min_speed_mps * 0.8, feed.min_speed_mps)?,
            )
            .requiring(corner_feed.required());
        Ok(ModelDetector {
            name,
            zone,
            feed: corner_feed,
            monitor,
            fresh: models.clone(),
            models,
            monitors: PerWheel::splat(CornerMonitor::new(monitor)?),
        })
    }

    /// The corner models.
    pub fn models(&self) -> &PerWheel<M> {
        &self.models
    }

    /// The corner monitors.
    pub fn monitors(&self) -> &PerWheel<CornerMonitor> {
        &self.monitors
    }

    /// Whether every corner has learned its reference.
    pub fn learned(&self) -> bool {
        self.monitors.iter().all(|(_, m)| m.learned())
    }

    /// Each corner's last relative changes since learning: `kt/mus`, `ks/Bs`, `ms/mus`.
    pub fn changes(&self) -> PerWheel<[f64; 3]> {
        self.monitors.map(|m| m.changes())
    }

    /// The wheels whose tyre test has decided.
    pub fn alarm(&self) -> WheelSet {
        self.alarms(Hypothesis::Deflation)
    }

    /// The wheels whose test of `hypothesis` has decided.
    pub fn alarms(&self, hypothesis: Hypothesis) -> WheelSet {
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.monitors[w].alarm(hypothesis))
            .fold(WheelSet::EMPTY, WheelSet::with)
    }
}

impl<M: CornerModel> Detector for ModelDetector<M> {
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
        let models = &mut self.models;
        let closed = match self
            .feed
            .feed(sample, |data| models[data.wheel].feed(&data))
        {
            Ok(closed) => closed,
            Err(reason) => return Evidence::unavailable(reason),
        };
        let learning = !self.learned();
        if !closed {
            return between_blocks(learning);
        }
        let mut e = Evidence::available(1.0);
        for w in Wheel::ALL {
            let Some(ratios) = self.models[w].ratios() else {
                continue;
            };
            let m = &mut self.monitors[w];
            if let Some(llr) = m.add(&ratios, sample.time_s) {
                m.add_evidence(&mut e, w, &llr);
            }
        }
        after_block(e, learning, true)
    }

    fn reset(&mut self) {
        self.models = self.fresh.clone();
        if let Ok(m) = CornerMonitor::new(self.monitor) {
            self.monitors = PerWheel::splat(m);
        }
        self.feed.reset();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        for wheel in Wheel::ALL {
            self.models[wheel].snapshot(&mut w);
            w.f64s(&self.monitors[wheel].to_parts());
        }
        w.f64(self.feed.last_time_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new(self.name, state);
        let mut next = self.clone();
        for wheel in Wheel::ALL {
            next.models[wheel].restore(&mut r)?;
            let mut parts = [0.0; MONITOR_PARTS];
            r.f64s(&mut parts)?;
            next.monitors[wheel].restore(&parts)?;
        }
        let last = r.f64()?;
        r.finish()?;
        next.feed.resume_at(last);
        *self = next;
        Ok(())
    }
}
