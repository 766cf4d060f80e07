//! Findings from the fused belief: which wheels are decided under a hypothesis, and a
//! finding's magnitude and confidence.

use itpms_core::{FaultKind, Finding, Hypothesis, Wheel, WheelSet};

use crate::fusion::FusionRule;
use crate::weighting::Magnitudes;

/// What the findings are made from: the fusion rule's belief and the detectors' latest
/// magnitudes.
#[derive(Clone, Copy)]
pub struct Belief<'a> {
    /// The fusion rule.
    pub fusion: &'a dyn FusionRule,
    /// Each detector's latest magnitude per wheel and hypothesis.
    pub magnitudes: &'a [Magnitudes],
}

impl Belief<'_> {
    /// The wheels whose fused belief in `hypothesis` is decided (1 or more).
    pub fn wheels_at(&self, hypothesis: Hypothesis) -> WheelSet {
        let belief = self.fusion.belief();
        Wheel::ALL
            .into_iter()
            .filter(|&w| belief[w][hypothesis] >= 1.0)
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// The finding for `wheels` under `hypothesis`, decided at `time_s`: its magnitude is
    /// the detectors' estimates averaged by inverse variance, its confidence the fused
    /// confidence averaged over the wheels.
    pub fn finding(
        &self,
        kind: FaultKind,
        hypothesis: Hypothesis,
        wheels: WheelSet,
        time_s: f64,
    ) -> Finding {
        let mut sum = 0.0;
        let mut weight = 0.0;
        for m in self.magnitudes {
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
}
