//! The supervisor: the stages of the flow, one after the other, over a set of detectors.

mod persist;

use alloc::boxed::Box;
use alloc::string::String;
use alloc::vec::Vec;

use itpms_core::{
    Contribution, Detector, Diagnosis, Error, Evidence, Finding, SignalSet, VehicleContext,
    VehicleDescription, VehicleSample,
};
use serde::{Deserialize, Serialize};

use crate::context::{ContextEstimator, ContextParams};
use crate::decision::{Belief, DecisionParams, Decisions};
use crate::fusion::{FusionConfig, FusionRule, PerWheelHypothesis};
use crate::health::{HealthParams, SignalHealth};
use crate::malfunction::{BusClock, InputFaults, MalfunctionMonitor, SignalPresence};
use crate::weighting::{Magnitudes, Weighting};

/// Everything the supervisor is configured with besides its detectors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorParams {
    /// The context stage.
    pub context: ContextParams,
    /// The fusion rule.
    pub fusion: FusionConfig,
    /// The decision stage and the malfunction monitors.
    pub decision: DecisionParams,
    /// The signal-health monitor in front of the detectors.
    pub health: HealthParams,
}

/// The supervisor; see the crate documentation.
pub struct Supervisor {
    params: SupervisorParams,
    detectors: Vec<Box<dyn Detector>>,
    /// Wheel speeds that cannot be true, taken off before the detectors see them.
    health: SignalHealth,
    clock: BusClock,
    context: ContextEstimator,
    /// The signals this car gives, and how long each has been missing.
    presence: SignalPresence,
    weighting: Weighting,
    fusion: Box<dyn FusionRule>,
    malfunction: MalfunctionMonitor,
    decisions: Decisions,
    diagnosis: Diagnosis,
}

impl core::fmt::Debug for Supervisor {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Supervisor")
            .field("detectors", &self.detector_names())
            .field("fusion", &self.fusion.name())
            .field("diagnosis", &self.diagnosis)
            .finish()
    }
}

impl Supervisor {
    /// Builds a supervisor for the default vehicle over `detectors` (their order is the order
    /// of the contributions in the diagnosis). Detector names must be unique: snapshots are
    /// matched by name.
    pub fn new(params: SupervisorParams, detectors: Vec<Box<dyn Detector>>) -> Result<Self, Error> {
        Self::for_vehicle(params, &VehicleDescription::default(), detectors)
    }

    /// Builds a supervisor for `vehicle` over `detectors` (built for the same vehicle): the
    /// context stage takes the vehicle's rolling radius, wheelbase, corners and tyres.
    pub fn for_vehicle(
        params: SupervisorParams,
        vehicle: &VehicleDescription,
        detectors: Vec<Box<dyn Detector>>,
    ) -> Result<Self, Error> {
        params.decision.check()?;
        params.health.check()?;
        let context = params.context.build_for(vehicle)?;
        let mut fusion = params.fusion.build()?;
        for (i, d) in detectors.iter().enumerate() {
            if detectors.iter().take(i).any(|e| e.name() == d.name()) {
                return Err(Error::InvalidModel {
                    model: "supervisor",
                    reason: "two detectors share a name; each needs its own (snapshots are matched by name)",
                });
            }
        }
        let n = detectors.len();
        fusion.prepare(n);
        let mut decisions = Decisions::new(params.decision, n);
        decisions
            .load_mut()
            .set_load_excursions(detectors.iter().map(|d| d.load_excursion()));
        let mut diagnosis = Diagnosis::empty(n);
        diagnosis.contributions = (0..n)
            .map(|i| Contribution {
                detector: i,
                membership: 0.0,
                quality: 0.0,
                weight: 0.0,
                evidence: 0.0,
                unavailable: None,
            })
            .collect();
        Ok(Supervisor {
            params,
            detectors,
            health: SignalHealth::new(params.health),
            clock: BusClock::new(&params.decision),
            context,
            presence: SignalPresence::new(),
            weighting: Weighting::new(n),
            fusion,
            malfunction: MalfunctionMonitor::new(params.decision),
            decisions,
            diagnosis,
        })
    }

    /// Processes one tick and returns the diagnosis.
    pub fn update(&mut self, sample: &VehicleSample<'_>) -> &Diagnosis {
        // 0. Signal health: wheel speeds that cannot be true go on as invalid.
        let filtered = self.health.check(sample);
        let sample = filtered.as_ref().unwrap_or(sample);
        // 1. Context, the bus clock and the signals present.
        let ctx = *self.context.update(sample);
        let tick = self.clock.tick(sample.time_s, ctx.speed_mps > 1.0);
        self.presence.update(ctx.available, tick.driving_dt_s());
        // 2. Every detector, weighted by its zone membership and its own quality.
        let contributions = &mut self.diagnosis.contributions;
        let status = self
            .weighting
            .update(&mut self.detectors, sample, &ctx, contributions);
        // 3. Fusion.
        let weighting = &self.weighting;
        self.fusion
            .update(weighting.weights(), weighting.evidence(), tick.dt_s);
        // 4. The malfunction monitors.
        let inputs = InputFaults {
            sensor_fault: self.health.fault_active() || self.clock.failing(),
            signal_lost: !self.lost_signals().is_empty(),
        };
        let malfunction = self.malfunction.update(&tick, status, inputs);
        // 5. Decisions: the load rule, findings, the tell-tale latch, the report.
        let belief = Belief {
            fusion: self.fusion.as_ref(),
            magnitudes: weighting.magnitudes(),
            relative_sd: self.params.decision.magnitude_relative_sd,
        };
        let accumulated = weighting.accumulated();
        let before = self.diagnosis.finding;
        self.decisions
            .load_mut()
            .set_explained(self.detectors.iter().map(|d| d.load_explained()));
        let report = self
            .decisions
            .update(&ctx, &belief, accumulated, malfunction, before);
        self.publish(ctx.time_s, report, malfunction)
    }

    /// Writes the tick's outcome into the diagnosis: the report, the lamps, and each
    /// detector's evidence for the report.
    fn publish(&mut self, time_s: f64, report: Option<Finding>, malfunction: bool) -> &Diagnosis {
        let d = &mut self.diagnosis;
        self.weighting.explain(report, &mut d.contributions);
        d.time_s = time_s;
        d.tell_tale = self.decisions.tell_tale();
        d.malfunction = malfunction;
        d.finding = report;
        d
    }

    /// The parameters.
    pub fn params(&self) -> &SupervisorParams {
        &self.params
    }

    /// The detectors' names, in order.
    pub fn detector_names(&self) -> Vec<String> {
        self.detectors.iter().map(|d| d.name().into()).collect()
    }

    /// The detectors, in order (to read their own state).
    pub fn detectors(&self) -> &[Box<dyn Detector>] {
        &self.detectors
    }

    /// The fusion rule.
    pub fn fusion(&self) -> &dyn FusionRule {
        self.fusion.as_ref()
    }

    /// The context of the latest tick.
    pub fn context(&self) -> &VehicleContext {
        self.context.context()
    }

    /// The latest diagnosis.
    pub fn diagnosis(&self) -> &Diagnosis {
        &self.diagnosis
    }

    /// Detector `index`'s own weighted evidence, accumulated as a CUSUM per wheel and
    /// hypothesis since the last reset (what it alone would conclude; `None` past the end).
    pub fn detector_evidence(&self, index: usize) -> Option<&PerWheelHypothesis> {
        self.weighting.accumulated().get(index)
    }

    /// Whether a load change could explain a deflation on the latest tick (the load rule
    /// holds: see [`crate::decision::load`]).
    pub fn load_change_possible(&self) -> bool {
        self.decisions.load().possible()
    }

    /// Detector `index`'s latest magnitude estimate per wheel and hypothesis (`None` past
    /// the end).
    pub fn detector_magnitudes(&self, index: usize) -> Option<&Magnitudes> {
        self.weighting.magnitudes().get(index)
    }

    /// The latest evidence of each detector, in order.
    pub fn evidence(&self) -> &[Evidence] {
        self.weighting.evidence()
    }

    /// The signals this car has given that have been missing for
    /// [`signal_lost_after_s`](DecisionParams::signal_lost_after_s) of driving: why the
    /// malfunction indication is lit, if they are not empty (see [`crate::malfunction`]).
    pub fn lost_signals(&self) -> SignalSet {
        self.presence.lost(self.params.decision.signal_lost_after_s)
    }

    /// The signals this car has given since the supervisor was built (kept in snapshots).
    pub fn seen_signals(&self) -> SignalSet {
        self.presence.seen()
    }

    /// Whether the supervisor is relearning after lost state (see [`relearn`](Self::relearn)).
    pub fn is_relearning(&self) -> bool {
        self.malfunction.relearning()
    }

    /// The driver re-inflated the tyres and pressed reset: every detector learns afresh, the
    /// belief is forgotten and the tell-tale goes off.
    pub fn reset(&mut self) {
        for d in &mut self.detectors {
            d.reset();
        }
        self.context.reset();
        self.fusion.reset();
        self.weighting.reset();
        self.decisions.reset();
        self.diagnosis.tell_tale = false;
        self.diagnosis.finding = None;
    }

    /// Starts over after the stored state was lost (a damaged, truncated or unreadable
    /// snapshot, or one this build cannot read): every detector relearns from nothing, as
    /// after a [`reset`](Self::reset), and the malfunction indication is lit at once and
    /// stays lit until a detector gives evidence again for `malfunction_clear_s` of
    /// driving: the driver is told the system cannot vouch for the tyres, rather than
    /// given a diagnosis from a wrong calibration.
    pub fn relearn(&mut self) {
        self.reset();
        self.malfunction.relearn();
        self.diagnosis.malfunction = true;
    }

    /// [`restore`](Self::restore), and on any error [`relearn`](Self::relearn); the error
    /// is returned for the host to log. What an ECU calls at ignition on with the bytes
    /// it stored.
    pub fn restore_or_relearn(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let result = self.restore(bytes);
        if result.is_err() {
            self.relearn();
        }
        result
    }
}
