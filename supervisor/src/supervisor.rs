//! The supervisor: context, weighting, fusion and decisions over a set of detectors.

use alloc::boxed::Box;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use itpms_core::{
    ByHypothesis, Contribution, DECISION_LEVEL, Detector, Diagnosis, Error, Evidence, FaultKind,
    Finding, Hypothesis, PerWheel, SignalSet, Unavailable, VehicleContext, VehicleSample, Wheel,
    WheelSet,
};
use serde::{Deserialize, Serialize};

use crate::context::{ContextEstimator, ContextParams};
use crate::fusion::{FusionConfig, FusionRule, PerWheelHypothesis};
use crate::health::{HEALTH_STATE_LEN, HealthParams, SignalHealth};
use crate::presence::{PRESENCE_STATE_LEN, SignalPresence};
use crate::snapshot::{SnapshotReader, SnapshotWriter};

/// Parameters of the decision stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DecisionParams {
    /// Driving time without any healthy detector after which the malfunction indication
    /// lights, s. R141 asks for it within 10 min; the default, 5 min, leaves room for the
    /// signal timeouts that pass before the detectors see a loss.
    pub malfunction_after_s: f64,
    /// Healthy driving time after which the malfunction indication goes off again, s.
    pub malfunction_clear_s: f64,
    /// A deflation of all four tyres must hold this long before it is decided, s: load
    /// evidence in that time makes it a load change instead (added mass shrinks all four
    /// radii as a diffusion does).
    pub diffusion_confirm_s: f64,
    /// For this long after a load-change event (a door opened at a standstill, or a long
    /// stop), and after load evidence was decided until the next reset, a deflated tyre needs
    /// two detectors that each see it, s: added mass shrinks the radii of the wheels that
    /// carry it, as air loss does. Deflation evidence that began to build in that time stays
    /// so after it, until it has fallen back to nothing (a radius that shrank with the load
    /// stays shrunk while the load is carried). The default, 60 min, covers the
    /// load-sensitivity detector's time to tell added load from deflation (median 20 min, up
    /// to 58 min in its acceptance runs).
    pub load_confirm_s: f64,
    /// The share of the decision level each of those two detectors must reach on its own
    /// while a load change is possible. Once load evidence has been decided, each must reach
    /// the whole level: the radius methods' evidence is then explained by the load (thousands
    /// of times the level after an hour with 400 kg), and beside it half the level was
    /// reached by the wheel spectrum's fault-free excursions.
    pub agreement: f64,
    /// Driving time with a failing wheel-speed sensor (see [`crate::health`]) or a failing
    /// bus clock after which the malfunction indication lights, s: a fault seen as such
    /// needs no waiting for the detectors to give up.
    pub sensor_fault_after_s: f64,
    /// Driving time without a valid value of a signal this car has given after which the
    /// signal is lost and the malfunction indication lights, s (see [`crate::presence`]):
    /// the system works on without it, but with less than it was built for. R141 asks for
    /// the indication within 10 min; GPS outages in tunnels longer than this light it too.
    pub signal_lost_after_s: f64,
    /// The bus timeline may be this far from the supervisor's own (the ticks counted at the
    /// usual tick period) while driving, s: a clock that jumped ahead or fell behind by
    /// more is failing, lit after `sensor_fault_after_s`, until the jump has been undone.
    /// A gap in the data while driving cannot be told from a jump ahead, and is taken as
    /// one: ticks do not stop for half a minute on a working bus.
    pub clock_jump_limit_s: f64,
    /// Driving time after which a jump that has not been undone is taken as the timeline
    /// from then on (a gap), s.
    pub clock_jump_forget_s: f64,
}

impl Default for DecisionParams {
    fn default() -> Self {
        DecisionParams {
            malfunction_after_s: 300.0,
            malfunction_clear_s: 60.0,
            diffusion_confirm_s: 300.0,
            load_confirm_s: 3600.0,
            agreement: 0.5,
            sensor_fault_after_s: 60.0,
            signal_lost_after_s: 300.0,
            clock_jump_limit_s: 30.0,
            clock_jump_forget_s: 3600.0,
        }
    }
}

impl DecisionParams {
    /// Checks every value, naming the field.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_positive("decision.malfunction_after_s", self.malfunction_after_s)?;
        Error::check_range(
            "decision.malfunction_clear_s",
            self.malfunction_clear_s,
            0.0,
            1e6,
        )?;
        Error::check_range(
            "decision.diffusion_confirm_s",
            self.diffusion_confirm_s,
            0.0,
            1e6,
        )?;
        Error::check_range("decision.load_confirm_s", self.load_confirm_s, 0.0, 1e6)?;
        Error::check_range("decision.agreement", self.agreement, 0.0, 10.0)?;
        Error::check_range(
            "decision.sensor_fault_after_s",
            self.sensor_fault_after_s,
            0.0,
            1e5,
        )?;
        Error::check_positive("decision.signal_lost_after_s", self.signal_lost_after_s)?;
        Error::check_positive("decision.clock_jump_limit_s", self.clock_jump_limit_s)?;
        Error::check_positive("decision.clock_jump_forget_s", self.clock_jump_forget_s)?;
        Ok(())
    }
}

/// Everything the supervisor is configured with besides its detectors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorParams {
    /// The context stage.
    pub context: ContextParams,
    /// The fusion rule.
    pub fusion: FusionConfig,
    /// The decision stage.
    pub decision: DecisionParams,
    /// The signal-health monitor in front of the detectors.
    pub health: HealthParams,
}

/// The weight of a new tick in the mean tick period.
const TICK_GAIN: f64 = 1e-4;

/// Whether an unavailable reason is a matter of conditions (benign) rather than of the system
/// (a missing, invalid or stale signal, or timestamps that do not increase).
fn benign(reason: Unavailable) -> bool {
    matches!(
        reason,
        Unavailable::Learning
            | Unavailable::OutsideConditions
            | Unavailable::InsufficientExcitation
            | Unavailable::TimeGap
    )
}

/// The decision state that persists across ignition cycles.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Latched {
    tell_tale: bool,
    finding: Option<Finding>,
    malfunction: bool,
}

/// The supervisor; see the crate documentation.
pub struct Supervisor {
    params: SupervisorParams,
    detectors: Vec<Box<dyn Detector>>,
    context: ContextEstimator,
    fusion: Box<dyn FusionRule>,
    evidence: Vec<Evidence>,
    weights: Vec<f64>,
    /// Per detector: the last magnitude per wheel and hypothesis.
    magnitudes: Vec<PerWheel<ByHypothesis<Option<itpms_core::Magnitude>>>>,
    /// Per detector: its weighted evidence accumulated (CUSUM-like) per wheel and hypothesis.
    accumulated: Vec<PerWheelHypothesis>,
    latched: Latched,
    /// Since when all four tyres have been held deflated (not yet decided).
    all_four_since_s: Option<f64>,
    /// When the latest load-change event began, s.
    load_event_s: f64,
    load_event_active: bool,
    /// Load evidence was decided since the last reset.
    load_confounded: bool,
    /// Per detector: the wheels whose deflation evidence began to build while a load change
    /// could explain it. It stays suspect after the load-change period, until it has fallen
    /// back to nothing: a radius that shrank with added mass stays shrunk.
    load_suspect: Vec<WheelSet>,
    unhealthy_s: f64,
    healthy_s: f64,
    /// The stored state was lost (a damaged or unreadable snapshot): everything relearns,
    /// and the malfunction indication stays lit until a detector gives evidence again for
    /// `malfunction_clear_s` of driving.
    relearning: bool,
    /// Driving time with available evidence since relearning began, s.
    relearned_s: f64,
    /// Wheel speeds that cannot be true, taken off before the detectors see them.
    health: SignalHealth,
    /// The usual time between ticks, s: what the malfunction timer counts for a tick whose
    /// timestamp does not increase (so that a stuck or backward clock is indicated too).
    tick_s: f64,
    /// Ticks in `tick_s` (up to 1 / `TICK_GAIN` they all weigh alike).
    tick_count: u32,
    /// Share of recent ticks, while driving, whose timestamp did not follow the one before
    /// by a tick (0 to 1, an exponential average over about 50 ticks).
    clock_anomaly: f64,
    /// How far the bus timeline has moved from the supervisor's own, s: forward gaps while
    /// driving add, ticks whose timestamps do not increase take a tick each.
    clock_lag_s: f64,
    /// Driving time with the lag beyond `clock_jump_limit_s`, s.
    clock_lag_held_s: f64,
    /// Whether the car was driving at the previous tick.
    was_driving: bool,
    /// Driving time with a sensor or clock fault seen, s.
    sensor_fault_s: f64,
    /// The signals this car gives, and how long each has been missing.
    presence: SignalPresence,
    last_time_s: f64,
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

fn zero_table() -> PerWheelHypothesis {
    PerWheel::splat(ByHypothesis([0.0; Hypothesis::COUNT]))
}

impl Supervisor {
    /// Builds a supervisor over `detectors` (their order is the order of the contributions
    /// in the diagnosis). Detector names must be unique: snapshots are matched by name.
    pub fn new(params: SupervisorParams, detectors: Vec<Box<dyn Detector>>) -> Result<Self, Error> {
        params.decision.check()?;
        params.health.check()?;
        let context = params.context.build()?;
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
            context,
            fusion,
            evidence: vec![Evidence::unavailable(Unavailable::Learning); n],
            weights: vec![0.0; n],
            magnitudes: vec![PerWheel::splat(ByHypothesis([None; Hypothesis::COUNT])); n],
            accumulated: vec![zero_table(); n],
            latched: Latched {
                tell_tale: false,
                finding: None,
                malfunction: false,
            },
            all_four_since_s: None,
            load_event_s: f64::NEG_INFINITY,
            load_event_active: false,
            load_confounded: false,
            load_suspect: vec![WheelSet::EMPTY; n],
            unhealthy_s: 0.0,
            healthy_s: 0.0,
            relearning: false,
            relearned_s: 0.0,
            health: SignalHealth::new(params.health),
            tick_s: 0.01,
            tick_count: 0,
            clock_anomaly: 0.0,
            clock_lag_s: 0.0,
            clock_lag_held_s: 0.0,
            was_driving: false,
            sensor_fault_s: 0.0,
            presence: SignalPresence::new(),
            last_time_s: f64::NAN,
            diagnosis,
        })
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
        self.accumulated.get(index)
    }

    /// The latest evidence of each detector, in order.
    pub fn evidence(&self) -> &[Evidence] {
        &self.evidence
    }

    /// The driver re-inflated the tyres and pressed reset: every detector learns afresh, the
    /// belief is forgotten and the tell-tale goes off.
    pub fn reset(&mut self) {
        for d in &mut self.detectors {
            d.reset();
        }
        self.context.reset();
        self.fusion.reset();
        for a in &mut self.accumulated {
            *a = zero_table();
        }
        self.latched.tell_tale = false;
        self.latched.finding = None;
        self.all_four_since_s = None;
        self.load_confounded = false;
        self.load_suspect.fill(WheelSet::EMPTY);
        self.load_event_s = f64::NEG_INFINITY;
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
        self.relearning = true;
        self.relearned_s = 0.0;
        self.latched.malfunction = true;
        self.diagnosis.malfunction = true;
    }

    /// The signals this car has given that have been missing for
    /// [`signal_lost_after_s`](DecisionParams::signal_lost_after_s) of driving: why the
    /// malfunction indication is lit, if they are not empty (see [`crate::presence`]).
    pub fn lost_signals(&self) -> SignalSet {
        self.presence.lost(self.params.decision.signal_lost_after_s)
    }

    /// The signals this car has given since the supervisor was built (kept in snapshots).
    pub fn seen_signals(&self) -> SignalSet {
        self.presence.seen()
    }

    /// Whether the supervisor is relearning after lost state (see [`relearn`](Self::relearn)).
    pub fn is_relearning(&self) -> bool {
        self.relearning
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

    /// Processes one tick and returns the diagnosis.
    pub fn update(&mut self, sample: &VehicleSample<'_>) -> &Diagnosis {
        let filtered = self.health.check(sample);
        let sample = filtered.as_ref().unwrap_or(sample);
        let increasing = sample.time_s.is_finite()
            && (self.last_time_s.is_nan() || sample.time_s > self.last_time_s);
        let raw_dt = sample.time_s - self.last_time_s;
        let ctx = *self.context.update(sample);
        let dt = crate::context::step_s(sample.time_s, &mut self.last_time_s);
        // The malfunction timer goes on counting ticks whose timestamps do not increase.
        let clock_dt = if increasing { dt } else { self.tick_s };
        if dt > 0.0 {
            // The mean of the ticks so far, then of about the last 10 000: the bus jitters
            // by a few milliseconds, and the clock's lag counts in these ticks.
            self.tick_count = self.tick_count.saturating_add(1);
            let gain = (1.0 / f64::from(self.tick_count)).max(TICK_GAIN);
            self.tick_s += gain * (dt - self.tick_s);
        }
        let driving = ctx.speed_mps > 1.0;
        if driving {
            let anomalous = if increasing && dt > 0.0 { 0.0 } else { 1.0 };
            self.clock_anomaly += 0.02 * (anomalous - self.clock_anomaly);
        }
        let driving_dt = if driving { clock_dt } else { 0.0 };
        self.presence.update(ctx.available, driving_dt);
        self.track_clock_lag(driving, increasing, raw_dt, driving_dt);
        let mut healthy = false;
        let mut available = false;
        for (i, d) in self.detectors.iter_mut().enumerate() {
            // Written straight into its slot (one copy of the evidence less per detector).
            let Some(e) = self.evidence.get_mut(i) else {
                continue;
            };
            *e = d.update(sample, &ctx);
            let e = &*e;
            let membership = d.zone().membership(&ctx);
            let quality = if e.is_available() && e.quality.is_finite() {
                e.quality.clamp(0.0, 1.0)
            } else {
                0.0
            };
            let weight = (membership * quality).clamp(0.0, 1.0);
            let weight = if weight.is_finite() { weight } else { 0.0 };
            healthy |= e.is_available() || e.unavailable.is_some_and(benign);
            available |= e.is_available();
            // Most ticks carry neither magnitudes nor increments: skip the tables then.
            if let Some(m) = self.magnitudes.get_mut(i)
                && e.has_magnitude()
            {
                for w in Wheel::ALL {
                    for h in Hypothesis::ALL {
                        if let Some(x) = e.magnitude[w][h]
                            && x.relative_change.is_finite()
                        {
                            m[w][h] = Some(x);
                        }
                    }
                }
            }
            if let Some(a) = self.accumulated.get_mut(i)
                && !e.is_neutral()
            {
                for w in Wheel::ALL {
                    for h in Hypothesis::ALL {
                        let x = weight * e.llr(w, h);
                        if x.is_finite() {
                            let v = &mut a[w][h];
                            *v = (*v + x).max(0.0);
                        }
                    }
                }
            }
            if let Some(c) = self.diagnosis.contributions.get_mut(i) {
                c.membership = membership;
                c.quality = quality;
                c.weight = weight;
                c.unavailable = e.unavailable;
            }
            if let Some(slot) = self.weights.get_mut(i) {
                *slot = weight;
            }
        }
        self.fusion.update(&self.weights, &self.evidence, dt);
        self.decide(&ctx, healthy, available, clock_dt);
        &self.diagnosis
    }

    /// The bus timeline against the supervisor's own: a tick whose timestamp does not
    /// increase takes a tick; a jump ahead while driving adds its size (a gap at a
    /// standstill is an ignition off), and at any time makes up what the bus clock had
    /// fallen behind. A jump undone brings it back to about 0.
    fn track_clock_lag(&mut self, driving: bool, increasing: bool, raw_dt: f64, driving_dt: f64) {
        let p = self.params.decision;
        if !increasing {
            self.clock_lag_s -= self.tick_s;
        } else if raw_dt.is_finite() && raw_dt > 0.5 {
            let jump = raw_dt - self.tick_s;
            if driving && self.was_driving {
                self.clock_lag_s += jump;
            } else if self.clock_lag_s < 0.0 {
                self.clock_lag_s = (self.clock_lag_s + jump).min(0.0);
            }
        }
        self.was_driving = driving;
        if !self.clock_lag_s.is_finite() {
            self.clock_lag_s = 0.0;
        }
        if self.clock_lag_s.abs() > p.clock_jump_limit_s {
            self.clock_lag_held_s += driving_dt;
            if self.clock_lag_held_s >= p.clock_jump_forget_s {
                self.clock_lag_s = 0.0;
                self.clock_lag_held_s = 0.0;
            }
        } else {
            self.clock_lag_held_s = 0.0;
        }
    }

    fn wheels_at(&self, hypothesis: Hypothesis) -> WheelSet {
        let belief = self.fusion.belief();
        Wheel::ALL
            .into_iter()
            .filter(|&w| belief[w][hypothesis] >= 1.0)
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// The finding for `wheels` under `hypothesis`, decided at `time_s`.
    fn finding(
        &self,
        kind: FaultKind,
        hypothesis: Hypothesis,
        wheels: WheelSet,
        time_s: f64,
    ) -> Finding {
        let mut sum = 0.0;
        let mut weight = 0.0;
        for m in &self.magnitudes {
            for w in wheels.iter() {
                if let Some(x) = m[w][hypothesis] {
                    let v = if x.sd.is_finite() && x.sd > 0.0 {
                        1.0 / (x.sd * x.sd)
                    } else {
                        1.0
                    };
                    sum += v * x.relative_change;
                    weight += v;
                }
            }
        }
        let confidence = if wheels.is_empty() {
            0.0
        } else {
            wheels
                .iter()
                .map(|w| self.fusion.confidence(w, hypothesis))
                .sum::<f64>()
                / wheels.len() as f64
        };
        Finding {
            kind,
            wheels,
            magnitude: if weight > 0.0 { sum / weight } else { f64::NAN },
            confidence: confidence.clamp(0.0, 1.0),
            since_s: time_s,
        }
    }

    fn decide(&mut self, ctx: &VehicleContext, healthy: bool, available: bool, clock_dt: f64) {
        let p = self.params.decision;
        let t = ctx.time_s;
        // Malfunction: no healthy detector while driving.
        if ctx.speed_mps > 1.0 && !healthy {
            self.unhealthy_s += clock_dt;
            self.healthy_s = 0.0;
        } else if healthy {
            self.healthy_s += clock_dt;
            if self.healthy_s >= p.malfunction_clear_s {
                self.unhealthy_s = 0.0;
            }
        }
        if self.unhealthy_s >= p.malfunction_after_s {
            self.latched.malfunction = true;
        } else if self.healthy_s >= p.malfunction_clear_s {
            self.latched.malfunction = false;
        }
        // A failing sensor or clock, seen as such.
        let sensor_fault = self.health.fault_active()
            || self.clock_anomaly > 0.5
            || self.clock_lag_s.abs() > p.clock_jump_limit_s;
        if sensor_fault && ctx.speed_mps > 1.0 {
            self.sensor_fault_s += clock_dt;
        } else if !sensor_fault {
            self.sensor_fault_s = 0.0;
        }
        if self.sensor_fault_s >= p.sensor_fault_after_s {
            self.latched.malfunction = true;
            self.healthy_s = 0.0;
        }
        // A signal this car gives, lost.
        if !self.presence.lost(p.signal_lost_after_s).is_empty() {
            self.latched.malfunction = true;
            self.healthy_s = 0.0;
        }
        // After lost state: lit until the detectors have learned again.
        if self.relearning {
            if available && ctx.speed_mps > 1.0 {
                self.relearned_s += clock_dt;
            }
            if self.relearned_s >= p.malfunction_clear_s {
                self.relearning = false;
            } else {
                self.latched.malfunction = true;
            }
        }

        let loaded = !self.wheels_at(Hypothesis::LoadIncrease).is_empty();
        // A load-change event (a door opened at a standstill, or a long stop) starts a
        // period in which radii that shrank may be added mass; once load evidence has been
        // decided, that stays so until the next reset.
        if ctx.load_changed && !self.load_event_active {
            self.load_event_s = t;
        }
        self.load_event_active = ctx.load_changed;
        if loaded {
            self.load_confounded = true;
        }
        let confounded = self.load_confounded || t - self.load_event_s < p.load_confirm_s;
        // Deflation evidence that began to build in that period stays suspect until it has
        // gone again, however long that takes.
        let mut suspect = WheelSet::EMPTY;
        for (a, s) in self.accumulated.iter().zip(&mut self.load_suspect) {
            *s = Wheel::ALL
                .into_iter()
                .filter(|&w| a[w][Hypothesis::Deflation] > 0.0 && (confounded || s.contains(w)))
                .fold(WheelSet::EMPTY, WheelSet::with);
            suspect = suspect.union(*s);
        }
        let needs_two = if confounded { WheelSet::ALL } else { suspect };
        let mut deflated = self.wheels_at(Hypothesis::Deflation);
        if !needs_two.is_empty() {
            // Then a deflated tyre needs two detectors that each see it on their own (added
            // mass moves the radii, not the torsional resonance).
            let level = if self.load_confounded {
                DECISION_LEVEL
            } else {
                p.agreement * DECISION_LEVEL
            };
            deflated = deflated
                .iter()
                .filter(|&w| {
                    !needs_two.contains(w)
                        || self
                            .accumulated
                            .iter()
                            .filter(|a| a[w][Hypothesis::Deflation] >= level)
                            .count()
                            >= 2
                })
                .fold(WheelSet::EMPTY, WheelSet::with);
        }
        let mut current: Option<Finding> = None;
        if deflated.len() >= 2 && loaded {
            // Added mass, not a deflation.
            current =
                Some(self.finding(FaultKind::LoadChange, Hypothesis::LoadIncrease, deflated, t));
        } else if deflated == WheelSet::ALL {
            let since = *self.all_four_since_s.get_or_insert(t);
            if t - since >= p.diffusion_confirm_s {
                current = Some(self.finding(
                    FaultKind::Diffusion,
                    Hypothesis::Deflation,
                    WheelSet::ALL,
                    t,
                ));
            }
        } else {
            self.all_four_since_s = None;
            if !deflated.is_empty() {
                current =
                    Some(self.finding(FaultKind::Puncture, Hypothesis::Deflation, deflated, t));
            }
        }
        if let Some(f) = current
            && f.kind.is_tyre_fault()
        {
            self.latched.tell_tale = true;
            self.latched.finding = Some(match self.latched.finding {
                // More wheels may follow; the first decision time stays.
                Some(old) if old.kind.is_tyre_fault() => {
                    let wheels = old.wheels.union(f.wheels);
                    let kind = if wheels == WheelSet::ALL {
                        FaultKind::Diffusion
                    } else {
                        old.kind
                    };
                    Finding {
                        kind,
                        wheels,
                        since_s: old.since_s,
                        ..self.finding(kind, Hypothesis::Deflation, wheels, old.since_s)
                    }
                }
                _ => f,
            });
        }
        // What to report: a latched tyre finding, else a suspension finding, else a load
        // change, else a malfunction.
        let report = if let Some(f) = self.latched.finding {
            Some(f)
        } else {
            let spring = self.wheels_at(Hypothesis::Spring);
            let damper = self.wheels_at(Hypothesis::Damper);
            if !spring.is_empty() {
                Some(self.finding(FaultKind::Spring, Hypothesis::Spring, spring, t))
            } else if !damper.is_empty() {
                Some(self.finding(FaultKind::Damper, Hypothesis::Damper, damper, t))
            } else if let Some(f) = current.filter(|f| f.kind == FaultKind::LoadChange) {
                Some(f)
            } else if loaded {
                let wheels = self.wheels_at(Hypothesis::LoadIncrease);
                Some(self.finding(FaultKind::LoadChange, Hypothesis::LoadIncrease, wheels, t))
            } else if self.latched.malfunction {
                Some(Finding {
                    kind: FaultKind::Malfunction,
                    wheels: WheelSet::EMPTY,
                    magnitude: f64::NAN,
                    confidence: 1.0,
                    since_s: t,
                })
            } else {
                None
            }
        };
        // Keep the first decision time of a finding that persists.
        let report = match (report, self.diagnosis.finding) {
            (Some(mut new), Some(old)) if new.kind == old.kind && new.wheels == old.wheels => {
                new.since_s = old.since_s;
                Some(new)
            }
            (r, _) => r,
        };
        let hypothesis = report.map(|f| match f.kind {
            FaultKind::Spring => Hypothesis::Spring,
            FaultKind::Damper => Hypothesis::Damper,
            FaultKind::LoadChange => Hypothesis::LoadIncrease,
            _ => Hypothesis::Deflation,
        });
        for (c, a) in self
            .diagnosis
            .contributions
            .iter_mut()
            .zip(&self.accumulated)
        {
            c.evidence = match (report, hypothesis) {
                (Some(f), Some(h)) => f.wheels.iter().map(|w| a[w][h]).sum(),
                _ => 0.0,
            };
        }
        self.diagnosis.time_s = t;
        self.diagnosis.tell_tale = self.latched.tell_tale;
        self.diagnosis.malfunction = self.latched.malfunction;
        self.diagnosis.finding = report;
    }

    /// The supervisor's state with every detector's learned state and the lamp state:
    /// versioned, checksummed bytes for the host application to store (at ignition off).
    pub fn snapshot(&self) -> Vec<u8> {
        let mut w = SnapshotWriter::new();
        w.u64(self.detectors.len() as u64);
        let mut state = Vec::new();
        for d in &self.detectors {
            state.clear();
            d.snapshot(&mut state);
            w.str(d.name()).u64(u64::from(d.version())).bytes(&state);
        }
        state.clear();
        self.fusion.snapshot(&mut state);
        w.str(self.fusion.name()).bytes(&state);
        w.bool(self.latched.tell_tale)
            .bool(self.latched.malfunction);
        write_finding(&mut w, self.latched.finding);
        write_finding(&mut w, self.diagnosis.finding);
        for x in self.context.state() {
            w.f64(x);
        }
        w.f64(self.unhealthy_s)
            .f64(self.healthy_s)
            .f64(self.all_four_since_s.unwrap_or(f64::NAN))
            .f64(self.last_time_s)
            .f64(self.load_event_s)
            .bool(self.load_event_active)
            .bool(self.load_confounded);
        for a in &self.accumulated {
            for (_, h) in a.iter() {
                for x in h.0 {
                    w.f64(x);
                }
            }
        }
        for m in &self.magnitudes {
            for (_, h) in m.iter() {
                for x in h.0 {
                    match x {
                        Some(x) => w.bool(true).f64(x.relative_change).f64(x.sd),
                        None => w.bool(false),
                    };
                }
            }
        }
        // Format 2.
        w.bool(self.relearning)
            .f64(self.relearned_s)
            .f64(self.tick_s)
            .f64(self.clock_anomaly)
            .f64(self.sensor_fault_s);
        for x in self.health.state() {
            w.f64(x);
        }
        // Format 3.
        for s in &self.load_suspect {
            w.u64(u64::from(s.bits()));
        }
        // Format 4.
        let (seen, missing) = self.presence.state();
        w.u64(u64::from(seen.bits())).u64(missing.len() as u64);
        for x in missing {
            w.f64(x);
        }
        w.u64(u64::from(self.tick_count))
            .f64(self.clock_lag_s)
            .f64(self.clock_lag_held_s)
            .bool(self.was_driving);
        w.finish()
    }

    /// Restores a snapshot taken by [`snapshot`](Self::snapshot) of a supervisor with the
    /// same detectors (names and versions) and fusion rule. On any error nothing changes.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let mut r = SnapshotReader::new(bytes)?;
        let n = r.u64()?;
        if n != self.detectors.len() as u64 {
            return Err(snapshot_error(
                "supervisor",
                "the number of detectors differs",
            ));
        }
        // Check everything before changing anything: restore into clones of the states.
        let mut states = Vec::with_capacity(self.detectors.len());
        for d in &self.detectors {
            let name = r.str()?;
            let version = r.u64()?;
            let state = r.bytes()?;
            if name != d.name() {
                return Err(snapshot_error(
                    d.name(),
                    "the snapshot holds another detector here",
                ));
            }
            if version != u64::from(d.version()) {
                return Err(snapshot_error(
                    d.name(),
                    &alloc::format!(
                        "the snapshot holds state version {version} of this detector; this \
                         build has version {}",
                        d.version()
                    ),
                ));
            }
            states.push(state);
        }
        let fusion_name = r.str()?;
        let fusion_state = r.bytes()?;
        if fusion_name != self.fusion.name() {
            return Err(snapshot_error(
                "supervisor",
                "the snapshot is of another fusion rule",
            ));
        }
        let tell_tale = r.bool()?;
        let malfunction = r.bool()?;
        let finding = read_finding(&mut r)?;
        let reported = read_finding(&mut r)?;
        let mut context = [0.0; crate::context::CONTEXT_STATE_LEN];
        for x in &mut context {
            *x = r.f64()?;
        }
        let unhealthy = r.f64()?;
        let healthy = r.f64()?;
        let all_four = r.f64()?;
        let last_time = r.f64()?;
        let load_event = r.f64()?;
        let load_event_active = r.bool()?;
        let load_confounded = r.bool()?;
        let mut accumulated = self.accumulated.clone();
        for a in &mut accumulated {
            for (_, h) in a.iter_mut() {
                for x in &mut h.0 {
                    *x = r.f64()?;
                }
            }
        }
        let mut magnitudes = self.magnitudes.clone();
        for m in &mut magnitudes {
            for (_, h) in m.iter_mut() {
                for x in &mut h.0 {
                    *x = if r.bool()? {
                        Some(itpms_core::Magnitude {
                            relative_change: r.f64()?,
                            sd: r.f64()?,
                        })
                    } else {
                        None
                    };
                }
            }
        }
        // Format 1 had no relearning state: a format-1 snapshot was taken in normal running.
        let mut health = SignalHealth::new(self.params.health);
        let (relearning, relearned, tick, anomaly, fault_s) = if r.version() >= 2 {
            let v = (r.bool()?, r.f64()?, r.f64()?, r.f64()?, r.f64()?);
            let mut state = [0.0; HEALTH_STATE_LEN];
            for x in &mut state {
                *x = r.f64()?;
            }
            health.set_state(state);
            v
        } else {
            (false, 0.0, 0.01, 0.0, 0.0)
        };
        // Formats 1 and 2 had no suspect evidence: what was accumulated in a load-change
        // period still open is suspect anyway, and evidence from before it is taken as it
        // was then.
        let mut load_suspect = vec![WheelSet::EMPTY; self.detectors.len()];
        if r.version() >= 3 {
            for s in &mut load_suspect {
                let bits = r.u64()?;
                *s = u8::try_from(bits)
                    .ok()
                    .filter(|b| *b <= WheelSet::ALL.bits())
                    .map(WheelSet::from_bits)
                    .ok_or_else(|| snapshot_error("supervisor", "a wheel set is out of range"))?;
            }
        }
        // Formats 1 to 3 had no signal presence (the signals are seen afresh) and no clock
        // lag (none).
        let mut presence = SignalPresence::new();
        let mut clock = (0, 0.0, 0.0, false);
        if r.version() >= 4 {
            let seen = u32::try_from(r.u64()?)
                .ok()
                .and_then(SignalSet::from_bits)
                .ok_or_else(|| snapshot_error("supervisor", "a signal set is out of range"))?;
            let n = r.u64()?;
            if n != PRESENCE_STATE_LEN as u64 {
                return Err(snapshot_error(
                    "supervisor",
                    "the number of signals watched differs",
                ));
            }
            let mut missing = [0.0; PRESENCE_STATE_LEN];
            for x in &mut missing {
                *x = r.f64()?;
            }
            presence.set_state(seen, missing);
            let count = u32::try_from(r.u64()?).unwrap_or(u32::MAX);
            clock = (count, r.f64()?, r.f64()?, r.bool()?);
        }
        r.finish()?;
        // Detector states are checked by the detectors themselves; a failure leaves the
        // already restored ones restored, so restore into a scratch copy first is not
        // possible through the trait: take the snapshot of each first to roll back.
        let mut backups = Vec::with_capacity(self.detectors.len());
        for d in &self.detectors {
            let mut b = Vec::new();
            d.snapshot(&mut b);
            backups.push(b);
        }
        let mut fusion_backup = Vec::new();
        self.fusion.snapshot(&mut fusion_backup);
        let mut result = Ok(());
        for (d, s) in self.detectors.iter_mut().zip(&states) {
            result = d.restore(s);
            if result.is_err() {
                break;
            }
        }
        if result.is_ok() {
            result = self.fusion.restore(fusion_state);
        }
        if let Err(e) = result {
            for (d, b) in self.detectors.iter_mut().zip(&backups) {
                let _ = d.restore(b);
            }
            let _ = self.fusion.restore(&fusion_backup);
            return Err(e);
        }
        self.latched = Latched {
            tell_tale,
            finding,
            malfunction,
        };
        self.context.set_state(context);
        self.last_time_s = last_time;
        self.load_event_s = if load_event.is_nan() {
            f64::NEG_INFINITY
        } else {
            load_event
        };
        self.load_event_active = load_event_active;
        self.load_confounded = load_confounded;
        self.load_suspect = load_suspect;
        self.magnitudes = magnitudes;
        self.unhealthy_s = if unhealthy.is_finite() {
            unhealthy
        } else {
            0.0
        };
        self.healthy_s = if healthy.is_finite() { healthy } else { 0.0 };
        self.relearning = relearning;
        self.health = health;
        self.presence = presence;
        let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
        (
            self.tick_count,
            self.clock_lag_s,
            self.clock_lag_held_s,
            self.was_driving,
        ) = (clock.0, finite(clock.1), finite(clock.2).max(0.0), clock.3);
        self.clock_anomaly = if anomaly.is_finite() {
            anomaly.clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.sensor_fault_s = if fault_s.is_finite() { fault_s } else { 0.0 };
        self.tick_s = if tick.is_finite() && tick > 0.0 {
            tick
        } else {
            0.01
        };
        self.relearned_s = if relearned.is_finite() {
            relearned
        } else {
            0.0
        };
        self.all_four_since_s = all_four.is_finite().then_some(all_four);
        self.accumulated = accumulated;
        self.diagnosis.tell_tale = tell_tale;
        self.diagnosis.malfunction = malfunction;
        self.diagnosis.finding = reported;
        Ok(())
    }
}

fn write_finding(w: &mut SnapshotWriter, finding: Option<Finding>) {
    match finding {
        Some(f) => {
            w.bool(true)
                .u64(kind_code(f.kind))
                .u64(u64::from(f.wheels.bits()))
                .f64(f.magnitude)
                .f64(f.confidence)
                .f64(f.since_s);
        }
        None => {
            w.bool(false);
        }
    }
}

fn read_finding(r: &mut SnapshotReader<'_>) -> Result<Option<Finding>, Error> {
    if !r.bool()? {
        return Ok(None);
    }
    let kind = kind_from_code(r.u64()?)?;
    let bits = u8::try_from(r.u64()?).map_err(|_| snapshot_error("supervisor", "bad wheel set"))?;
    Ok(Some(Finding {
        kind,
        wheels: WheelSet::from_bits(bits),
        magnitude: r.f64()?,
        confidence: r.f64()?,
        since_s: r.f64()?,
    }))
}

fn snapshot_error(owner: &str, reason: &str) -> Error {
    Error::Snapshot {
        detector: owner.into(),
        reason: reason.into(),
    }
}

fn kind_code(kind: FaultKind) -> u64 {
    match kind {
        FaultKind::Puncture => 0,
        FaultKind::Diffusion => 1,
        FaultKind::Spring => 2,
        FaultKind::Damper => 3,
        FaultKind::LoadChange => 4,
        FaultKind::Malfunction => 5,
    }
}

fn kind_from_code(code: u64) -> Result<FaultKind, Error> {
    Ok(match code {
        0 => FaultKind::Puncture,
        1 => FaultKind::Diffusion,
        2 => FaultKind::Spring,
        3 => FaultKind::Damper,
        4 => FaultKind::LoadChange,
        5 => FaultKind::Malfunction,
        _ => return Err(snapshot_error("supervisor", "unknown finding kind")),
    })
}
