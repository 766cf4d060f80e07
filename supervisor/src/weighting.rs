//! The weighting stage: every detector updates on the sample and context, and its evidence
//! is weighted by its operating-zone membership times its own quality.
//!
//! Per detector it keeps the latest evidence and weight (what the fusion rule folds in),
//! the latest magnitude per wheel and hypothesis (what a finding reports), and its weighted
//! evidence accumulated as a CUSUM per wheel and hypothesis since the last reset: what the
//! detector alone would conclude, which the decisions ask when two detectors must agree and
//! the diagnosis shows as each detector's contribution.

use alloc::boxed::Box;
use alloc::vec;
use alloc::vec::Vec;

use itpms_core::{
    ByHypothesis, Contribution, Detector, Evidence, FaultKind, Finding, Hypothesis, Magnitude,
    PerWheel, Unavailable, VehicleContext, VehicleSample, Wheel,
};

use crate::fusion::PerWheelHypothesis;
use crate::malfunction::DetectorStatus;

/// The latest magnitude per wheel and hypothesis of one detector.
pub type Magnitudes = PerWheel<ByHypothesis<Option<Magnitude>>>;

/// A table of zeros.
pub(crate) fn zero_table() -> PerWheelHypothesis {
    PerWheel::splat(ByHypothesis([0.0; Hypothesis::COUNT]))
}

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

/// The quality a detector gives its evidence, in [0, 1] (0 when unavailable).
fn quality(e: &Evidence) -> f64 {
    if e.is_available() && e.quality.is_finite() {
        e.quality.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The weighting stage; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Weighting {
    evidence: Vec<Evidence>,
    weights: Vec<f64>,
    magnitudes: Vec<Magnitudes>,
    accumulated: Vec<PerWheelHypothesis>,
}

impl Weighting {
    /// The stage for `detectors` detectors (the only place it allocates).
    pub fn new(detectors: usize) -> Self {
        Weighting {
            evidence: vec![Evidence::unavailable(Unavailable::Learning); detectors],
            weights: vec![0.0; detectors],
            magnitudes: vec![PerWheel::splat(ByHypothesis([None; Hypothesis::COUNT])); detectors],
            accumulated: vec![zero_table(); detectors],
        }
    }

    /// Updates every detector on `sample` and `ctx`, weighs its evidence and accumulates
    /// it; writes each detector's membership, quality, weight and unavailability into
    /// `contributions`.
    pub fn update(
        &mut self,
        detectors: &mut [Box<dyn Detector>],
        sample: &VehicleSample<'_>,
        ctx: &VehicleContext,
        contributions: &mut [Contribution],
    ) -> DetectorStatus {
        let mut status = DetectorStatus::default();
        for (i, d) in detectors.iter_mut().enumerate() {
            // Written straight into its slot (one copy of the evidence less per detector).
            let Some(e) = self.evidence.get_mut(i) else {
                continue;
            };
            *e = d.update(sample, ctx);
            let e = &*e;
            let membership = d.zone().membership(ctx);
            let quality = quality(e);
            let weight = (membership * quality).clamp(0.0, 1.0);
            let weight = if weight.is_finite() { weight } else { 0.0 };
            status.healthy |= e.is_available() || e.unavailable.is_some_and(benign);
            status.available |= e.is_available();
            if let Some(m) = self.magnitudes.get_mut(i) {
                keep_magnitudes(m, e);
            }
            if let Some(a) = self.accumulated.get_mut(i) {
                accumulate(a, e, weight);
            }
            if let Some(c) = contributions.get_mut(i) {
                c.membership = membership;
                c.quality = quality;
                c.weight = weight;
                c.unavailable = e.unavailable;
            }
            if let Some(slot) = self.weights.get_mut(i) {
                *slot = weight;
            }
        }
        status
    }

    /// Each detector's evidence accumulated for `report` (its wheels under its hypothesis),
    /// into `contributions`; 0 without a finding.
    pub fn explain(&self, report: Option<Finding>, contributions: &mut [Contribution]) {
        let hypothesis = report.map(|f| carried_by(f.kind));
        for (c, a) in contributions.iter_mut().zip(&self.accumulated) {
            c.evidence = match (report, hypothesis) {
                (Some(f), Some(h)) => f.wheels.iter().map(|w| a[w][h]).sum(),
                _ => 0.0,
            };
        }
    }

    /// Forgets the accumulated evidence (after a reset); the magnitudes stay.
    pub fn reset(&mut self) {
        for a in &mut self.accumulated {
            *a = zero_table();
        }
    }

    /// The latest weight of each detector, in order.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The latest evidence of each detector, in order.
    pub fn evidence(&self) -> &[Evidence] {
        &self.evidence
    }

    /// The latest magnitudes of each detector, in order.
    pub fn magnitudes(&self) -> &[Magnitudes] {
        &self.magnitudes
    }

    /// Each detector's weighted evidence accumulated since the last reset, in order.
    pub fn accumulated(&self) -> &[PerWheelHypothesis] {
        &self.accumulated
    }

    /// Sets the accumulated evidence and the magnitudes (from a snapshot; the lengths are the
    /// caller's to check).
    pub(crate) fn set_state(
        &mut self,
        accumulated: Vec<PerWheelHypothesis>,
        magnitudes: Vec<Magnitudes>,
    ) {
        self.accumulated = accumulated;
        self.magnitudes = magnitudes;
    }
}

/// The hypothesis whose evidence carries a finding of `kind`.
fn carried_by(kind: FaultKind) -> Hypothesis {
    match kind {
        FaultKind::Spring => Hypothesis::Spring,
        FaultKind::Damper => Hypothesis::Damper,
        FaultKind::LoadChange => Hypothesis::LoadIncrease,
        _ => Hypothesis::Deflation,
    }
}

/// Keeps the finite magnitudes of `e` (most ticks carry none: the table is skipped then).
fn keep_magnitudes(m: &mut Magnitudes, e: &Evidence) {
    if !e.has_magnitude() {
        return;
    }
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

/// Adds the weighted increments of `e` to the CUSUMs in `a` (most ticks carry none).
fn accumulate(a: &mut PerWheelHypothesis, e: &Evidence, weight: f64) {
    if e.is_neutral() {
        return;
    }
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
