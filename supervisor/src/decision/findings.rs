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
    /// The relative standard deviation of every magnitude estimate beyond its detectors'
    /// own spread ([`DecisionParams::magnitude_relative_sd`](super::DecisionParams)).
    pub relative_sd: f64,
}

/// The normal quantile of a two-sided 90 % interval.
const Z90: f64 = 1.644_853_626_951_472_2;

/// A magnitude estimate and its 90 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The estimated relative change.
    pub value: f64,
    /// The interval's lower end.
    pub low: f64,
    /// The interval's upper end.
    pub high: f64,
}

impl Estimate {
    /// No estimate: NaN throughout.
    pub const NONE: Estimate = Estimate {
        value: f64::NAN,
        low: f64::NAN,
        high: f64::NAN,
    };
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

    /// The magnitude of a finding on `wheels` under `hypothesis`. Per wheel, the detectors'
    /// latest estimates averaged by inverse variance; over the wheels, their mean. Its
    /// variance adds three parts: the detectors' stated variances carried through the two
    /// means, the scatter of the estimates about the mean (inverse-variance weighted: the
    /// detectors and wheels that disagree widen it), and `relative_sd` of the estimate
    /// itself (the pressure sensitivities of radius and spectrum are the vehicle
    /// description's, not this tyre's). The interval is the estimate +- 1.645 standard
    /// deviations.
    pub fn magnitude(&self, hypothesis: Hypothesis, wheels: WheelSet) -> Estimate {
        let mut mean_sum = 0.0;
        let mut stated = 0.0;
        let mut scatter = 0.0;
        let mut counted = 0.0;
        for w in wheels.iter() {
            let (mut sum, mut weight, mut square) = (0.0, 0.0, 0.0);
            for m in self.magnitudes {
                if let Some(x) = m[w][hypothesis] {
                    let v = if x.sd.is_finite() && x.sd > 0.0 {
                        1.0 / (x.sd * x.sd)
                    } else {
                        1.0
                    };
                    sum += v * x.relative_change;
                    square += v * x.relative_change * x.relative_change;
                    weight += v;
                }
            }
            if weight > 0.0 {
                let mean = sum / weight;
                mean_sum += mean;
                stated += 1.0 / weight;
                scatter += (square / weight - mean * mean).max(0.0);
                counted += 1.0;
            }
        }
        if counted == 0.0 {
            return Estimate::NONE;
        }
        let value = mean_sum / counted;
        let relative = self.relative_sd * value;
        let variance = (stated + scatter) / (counted * counted) + relative * relative;
        let half = Z90 * libm::sqrt(variance);
        if !(value.is_finite() && half.is_finite()) {
            return Estimate::NONE;
        }
        Estimate {
            value,
            low: value - half,
            high: value + half,
        }
    }

    /// The finding for `wheels` under `hypothesis`, decided at `time_s`: its magnitude as
    /// [`magnitude`](Self::magnitude), its confidence the fused confidence averaged over the
    /// wheels.
    pub fn finding(
        &self,
        kind: FaultKind,
        hypothesis: Hypothesis,
        wheels: WheelSet,
        time_s: f64,
    ) -> Finding {
        let m = self.magnitude(hypothesis, wheels);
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
            magnitude: m.value,
            magnitude_low: m.low,
            magnitude_high: m.high,
            confidence: confidence.clamp(0.0, 1.0),
            since_s: time_s,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use crate::fusion::{WeightedSum, WeightedSumParams};
    use crate::weighting::Magnitudes;
    use itpms_core::{ByHypothesis, Magnitude, PerWheel};

    fn table(wheel: Wheel, change: f64, sd: f64) -> Magnitudes {
        let mut m: Magnitudes = PerWheel::splat(ByHypothesis([None; Hypothesis::COUNT]));
        m[wheel][Hypothesis::Deflation] = Some(Magnitude {
            relative_change: change,
            sd,
        });
        m
    }

    #[test]
    fn the_magnitude_is_the_inverse_variance_mean_with_three_spreads() {
        let fusion = WeightedSum::new(WeightedSumParams::default()).unwrap();
        let magnitudes = [table(Wheel::FL, -0.20, 0.01), table(Wheel::FL, -0.24, 0.02)];
        let belief = Belief {
            fusion: &fusion,
            magnitudes: &magnitudes,
            relative_sd: 0.1,
        };
        let e = belief.magnitude(Hypothesis::Deflation, WheelSet::single(Wheel::FL));
        // Weights 1/0.01^2 = 10 000 and 1/0.02^2 = 2 500.
        let mean: f64 = (-0.20 * 10_000.0 - 0.24 * 2_500.0) / 12_500.0;
        let stated = 1.0 / 12_500.0;
        let scatter = (10_000.0 * 0.04 + 2_500.0 * 0.0576) / 12_500.0 - mean * mean;
        let relative = (0.1 * mean) * (0.1 * mean);
        let half = 1.644_853_626_951_472_2 * libm::sqrt(stated + scatter + relative);
        assert!((e.value - mean).abs() < 1e-12);
        assert!((e.value - -0.208).abs() < 1e-12);
        assert!((e.high - e.value - half).abs() < 1e-12);
        assert!((e.value - e.low - half).abs() < 1e-12);
        // No estimate on the wheel asked for: none at all.
        let none = belief.magnitude(Hypothesis::Deflation, WheelSet::single(Wheel::RR));
        assert!(none.value.is_nan() && none.low.is_nan() && none.high.is_nan());
    }

    #[test]
    fn over_wheels_the_magnitude_is_the_mean_and_its_variance_shrinks() {
        let fusion = WeightedSum::new(WeightedSumParams::default()).unwrap();
        let magnitudes = [table(Wheel::FL, -0.2, 0.02), table(Wheel::RR, -0.3, 0.02)];
        let belief = Belief {
            fusion: &fusion,
            magnitudes: &magnitudes,
            relative_sd: 0.0,
        };
        let both = WheelSet::single(Wheel::FL).with(Wheel::RR);
        let e = belief.magnitude(Hypothesis::Deflation, both);
        assert!((e.value - -0.25).abs() < 1e-12);
        // Two stated variances of 0.02^2 through a mean of two: 0.02^2 / 2.
        let half = 1.644_853_626_951_472_2 * libm::sqrt(0.02 * 0.02 / 2.0);
        assert!((e.high - e.value - half).abs() < 1e-12);
    }
}
