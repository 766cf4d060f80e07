//! Fusion rules: how the weighted evidence of the detectors becomes one belief per wheel and
//! hypothesis.
//!
//! Every rule keeps a *normalised belief*: 1 means "decided", more is surer; and a confidence
//! in [0, 1]. Per tick a rule sees each detector's weight in [0, 1] (operating-zone membership
//! times the detector's quality) and its evidence (log-likelihood-ratio increments for "fault"
//! against "nominal"). Rules are monotone: more fault evidence never lowers the belief. Sums
//! over detectors are taken in sorted order, so the order of the detectors does not matter.
//!
//! - [`WeightedSum`] (default): each detector's weighted increments accumulated as its own
//!   CUSUM (Page's test on its log-likelihood ratio) and the CUSUMs summed, decided at
//!   `threshold`: evidence of several detectors adds, and a detector's evidence against a
//!   fault cancels only its own (with `cross_veto`, one CUSUM on the sum of the increments).
//! - [`MajorityVote`]: each detector keeps its own CUSUM on its weighted increments and votes
//!   when it passes `vote_threshold`; decided when `k` detectors vote (thesis 5.6.5).
//! - [`Bayesian`]: Shiryaev's Bayesian change detection: the posterior odds that the fault has
//!   begun, with a prior hazard of onset per second, `R <- (R + hazard dt) exp(sum w llr)`;
//!   decided at posterior probability `probability`.

use alloc::boxed::Box;
use alloc::vec;
use alloc::vec::Vec;

use itpms_core::{
    ByHypothesis, Error, Evidence, Hypothesis, PerWheel, StateReader, StateWriter, Wheel,
};
use serde::{Deserialize, Serialize};

/// A value per wheel and hypothesis.
pub type PerWheelHypothesis = PerWheel<ByHypothesis<f64>>;

/// The weighted increment of every detector for (`wheel`, `hypothesis`), summed in sorted
/// order (so that the detector order cannot change the result) into `scratch`.
fn fused_increment(
    weights: &[f64],
    evidence: &[Evidence],
    wheel: Wheel,
    hypothesis: Hypothesis,
    scratch: &mut Vec<f64>,
) -> f64 {
    scratch.clear();
    for (weight, e) in weights.iter().zip(evidence) {
        let x = weight * e.llr(wheel, hypothesis);
        if x.is_finite() && x != 0.0 {
            scratch.push(x);
        }
    }
    scratch.sort_by(f64::total_cmp);
    scratch.iter().sum()
}

/// A fusion rule (object safe, so the supervisor holds `Box<dyn FusionRule>`).
pub trait FusionRule: Send {
    /// Stable name (configuration and snapshots).
    fn name(&self) -> &str;
    /// Sizes the rule's state for `detectors` detectors (called when the supervisor is built;
    /// the only place a rule allocates).
    fn prepare(&mut self, detectors: usize);
    /// Folds in one tick: each detector's weight in [0, 1] and evidence, in detector order,
    /// and the time `dt_s` since the previous tick.
    fn update(&mut self, weights: &[f64], evidence: &[Evidence], dt_s: f64);
    /// Normalised belief (1 = decided) per wheel and hypothesis.
    fn belief(&self) -> &PerWheelHypothesis;
    /// Confidence in [0, 1] that (`wheel`, `hypothesis`) holds.
    fn confidence(&self, wheel: Wheel, hypothesis: Hypothesis) -> f64;
    /// Forgets everything (after a reset).
    fn reset(&mut self);
    /// Appends the state.
    fn snapshot(&self, out: &mut Vec<u8>);
    /// Restores the state written by [`snapshot`](Self::snapshot).
    fn restore(&mut self, state: &[u8]) -> Result<(), Error>;
}

fn logistic(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        1.0 / (1.0 + libm::exp(-x))
    }
}

fn write_table(w: &mut StateWriter<'_>, t: &PerWheelHypothesis) {
    for (_, h) in t.iter() {
        w.f64s(&h.0);
    }
}

fn read_table(r: &mut StateReader<'_>, t: &mut PerWheelHypothesis) -> Result<(), Error> {
    for (_, h) in t.iter_mut() {
        r.f64s(&mut h.0)?;
    }
    Ok(())
}

fn finite_or(rule: &str, t: &PerWheelHypothesis) -> Result<(), Error> {
    if t.iter().all(|(_, h)| h.0.iter().all(|x| x.is_finite())) {
        Ok(())
    } else {
        Err(Error::Snapshot {
            detector: rule.into(),
            reason: "state holds a non-finite value".into(),
        })
    }
}

/// Parameters of [`WeightedSum`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WeightedSumParams {
    /// CUSUM threshold of the fused log-likelihood ratio.
    pub threshold: f64,
    /// The CUSUM is held at most at `cap x threshold`, so that it can fall again in finite time.
    pub cap: f64,
    /// Whether a detector's evidence against a fault may cancel another detector's evidence
    /// for it: one CUSUM on the sum of the increments. Then a detector that cannot see a
    /// fault vetoes the ones that can (the radius deviation without GPS, blind to a loss on
    /// all four tyres, against the wheel spectrum, which sees it). Off (the default): each
    /// detector's weighted evidence is its own CUSUM, its evidence against a fault cancels
    /// only its own evidence for it, and the fused statistic is the sum of the detectors'
    /// CUSUMs, so the fused decision comes no later than any single detector's.
    pub cross_veto: bool,
}

impl Default for WeightedSumParams {
    fn default() -> Self {
        WeightedSumParams {
            threshold: itpms_core::DECISION_LEVEL,
            cap: 4.0,
            cross_veto: false,
        }
    }
}

/// Weighted evidence accumulation: see the module documentation.
#[derive(Clone, Debug)]
pub struct WeightedSum {
    params: WeightedSumParams,
    /// The CUSUM of the summed increments (`cross_veto`).
    statistic: PerWheelHypothesis,
    /// Per detector, the CUSUM of its own weighted increments.
    own: Vec<PerWheelHypothesis>,
    belief: PerWheelHypothesis,
    scratch: Vec<f64>,
}

fn zeros() -> PerWheelHypothesis {
    PerWheel::splat(ByHypothesis([0.0; Hypothesis::COUNT]))
}

impl WeightedSum {
    /// Checks the parameters.
    pub fn new(params: WeightedSumParams) -> Result<Self, Error> {
        Error::check_positive("threshold", params.threshold)?;
        Error::check_range("cap", params.cap, 1.0, 1e6)?;
        Ok(WeightedSum {
            params,
            statistic: zeros(),
            own: Vec::new(),
            belief: zeros(),
            scratch: Vec::new(),
        })
    }

    /// The fused statistic of (`wheel`, `hypothesis`): the CUSUM of the sum, or the sum of
    /// the detectors' CUSUMs in sorted order.
    fn fused(&mut self, wheel: Wheel, hypothesis: Hypothesis) -> f64 {
        if self.params.cross_veto {
            return self.statistic[wheel][hypothesis];
        }
        self.scratch.clear();
        self.scratch
            .extend(self.own.iter().map(|s| s[wheel][hypothesis]));
        self.scratch.sort_by(f64::total_cmp);
        self.scratch.iter().sum()
    }

    fn refresh_belief(&mut self) {
        for w in Wheel::ALL {
            for h in Hypothesis::ALL {
                let s = self.fused(w, h);
                self.belief[w][h] = s / self.params.threshold;
            }
        }
    }

    /// The pooled CUSUM of the summed increments.
    fn update_pooled(&mut self, weights: &[f64], evidence: &[Evidence]) {
        let cap = self.params.cap * self.params.threshold;
        // One pass in detector order; a sum of more than two terms is redone in sorted order.
        let mut sum = zeros();
        let mut terms = PerWheel::splat(ByHypothesis([0u32; Hypothesis::COUNT]));
        for (&weight, e) in weights.iter().zip(evidence) {
            if weight == 0.0 {
                continue;
            }
            for w in Wheel::ALL {
                for h in Hypothesis::ALL {
                    let x = weight * e.llr(w, h);
                    if x.is_finite() && x != 0.0 {
                        sum[w][h] += x;
                        terms[w][h] += 1;
                    }
                }
            }
        }
        for w in Wheel::ALL {
            for h in Hypothesis::ALL {
                let x = if terms[w][h] > 2 {
                    fused_increment(weights, evidence, w, h, &mut self.scratch)
                } else {
                    sum[w][h]
                };
                let s = &mut self.statistic[w][h];
                *s = (*s + x).clamp(0.0, cap);
            }
        }
    }

    /// Each detector's own CUSUM of its weighted increments.
    fn update_own(&mut self, weights: &[f64], evidence: &[Evidence]) {
        let cap = self.params.cap * self.params.threshold;
        for ((s, &weight), e) in self.own.iter_mut().zip(weights).zip(evidence) {
            if weight == 0.0 || e.is_neutral() {
                continue;
            }
            for w in Wheel::ALL {
                for h in Hypothesis::ALL {
                    let x = weight * e.llr(w, h);
                    if x.is_finite() {
                        let v = &mut s[w][h];
                        *v = (*v + x).clamp(0.0, cap);
                    }
                }
            }
        }
    }
}

impl FusionRule for WeightedSum {
    fn name(&self) -> &str {
        "weighted-sum"
    }

    fn prepare(&mut self, detectors: usize) {
        self.scratch = Vec::with_capacity(detectors.max(4));
        self.own = vec![zeros(); detectors];
    }

    fn update(&mut self, weights: &[f64], evidence: &[Evidence], _dt_s: f64) {
        // No increments this tick (most ticks): every statistic stays as it is.
        if weights
            .iter()
            .zip(evidence)
            .all(|(&weight, e)| weight == 0.0 || e.is_neutral())
        {
            return;
        }
        if self.params.cross_veto {
            self.update_pooled(weights, evidence);
        } else {
            self.update_own(weights, evidence);
        }
        self.refresh_belief();
    }

    fn belief(&self) -> &PerWheelHypothesis {
        &self.belief
    }

    fn confidence(&self, wheel: Wheel, hypothesis: Hypothesis) -> f64 {
        logistic(self.belief[wheel][hypothesis] * self.params.threshold)
    }

    fn reset(&mut self) {
        self.statistic = zeros();
        for s in &mut self.own {
            *s = zeros();
        }
        self.belief = zeros();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        write_table(&mut w, &self.statistic);
        w.u64(self.own.len() as u64);
        for s in &self.own {
            write_table(&mut w, s);
        }
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("weighted-sum", state);
        let mut s = self.statistic;
        read_table(&mut r, &mut s)?;
        // A state of before the detectors' own CUSUMs holds the pooled one alone: their
        // evidence in progress starts afresh (a decision already latched is the decision
        // stage's, and stays).
        let mut own = vec![zeros(); self.own.len()];
        if !r.is_empty() {
            let n = r.u64()?;
            if n != self.own.len() as u64 {
                return Err(Error::Snapshot {
                    detector: "weighted-sum".into(),
                    reason: "the number of detectors differs".into(),
                });
            }
            for t in &mut own {
                read_table(&mut r, t)?;
                finite_or("weighted-sum", t)?;
            }
        }
        r.finish()?;
        finite_or("weighted-sum", &s)?;
        // Within [0, cap], as `update` keeps them (it leaves the statistics alone on ticks
        // without increments).
        let cap = self.params.cap * self.params.threshold;
        for table in core::iter::once(&mut s).chain(own.iter_mut()) {
            for (_, h) in table.iter_mut() {
                for x in &mut h.0 {
                    *x = x.clamp(0.0, cap);
                }
            }
        }
        self.statistic = s;
        self.own = own;
        self.refresh_belief();
        Ok(())
    }
}

/// Parameters of [`MajorityVote`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MajorityVoteParams {
    /// Votes needed.
    pub k: u32,
    /// CUSUM threshold at which one detector votes.
    pub vote_threshold: f64,
    /// Each detector's CUSUM is held at most at `cap x vote_threshold`.
    pub cap: f64,
}

impl Default for MajorityVoteParams {
    fn default() -> Self {
        MajorityVoteParams {
            k: 2,
            vote_threshold: itpms_core::DECISION_LEVEL,
            cap: 4.0,
        }
    }
}

/// k-of-n majority vote: see the module documentation.
#[derive(Clone, Debug)]
pub struct MajorityVote {
    params: MajorityVoteParams,
    /// Per detector, per wheel and hypothesis.
    statistics: Vec<PerWheelHypothesis>,
    belief: PerWheelHypothesis,
}

impl MajorityVote {
    /// Checks the parameters.
    pub fn new(params: MajorityVoteParams) -> Result<Self, Error> {
        Error::check_range("k", f64::from(params.k), 1.0, 64.0)?;
        Error::check_positive("vote_threshold", params.vote_threshold)?;
        Error::check_range("cap", params.cap, 1.0, 1e6)?;
        Ok(MajorityVote {
            params,
            statistics: Vec::new(),
            belief: PerWheel::splat(ByHypothesis([0.0; Hypothesis::COUNT])),
        })
    }

    fn votes(&self, wheel: Wheel, hypothesis: Hypothesis) -> usize {
        self.statistics
            .iter()
            .filter(|s| s[wheel][hypothesis] >= self.params.vote_threshold)
            .count()
    }
}

impl FusionRule for MajorityVote {
    fn name(&self) -> &str {
        "majority-vote"
    }

    fn prepare(&mut self, detectors: usize) {
        self.statistics = vec![PerWheel::splat(ByHypothesis([0.0; Hypothesis::COUNT])); detectors];
    }

    fn update(&mut self, weights: &[f64], evidence: &[Evidence], _dt_s: f64) {
        let cap = self.params.cap * self.params.vote_threshold;
        for ((s, weight), e) in self.statistics.iter_mut().zip(weights).zip(evidence) {
            for w in Wheel::ALL {
                for h in Hypothesis::ALL {
                    let x = weight * e.llr(w, h);
                    if x.is_finite() {
                        let v = &mut s[w][h];
                        *v = (*v + x).clamp(0.0, cap);
                    }
                }
            }
        }
        for w in Wheel::ALL {
            for h in Hypothesis::ALL {
                self.belief[w][h] = self.votes(w, h) as f64 / f64::from(self.params.k);
            }
        }
    }

    fn belief(&self) -> &PerWheelHypothesis {
        &self.belief
    }

    fn confidence(&self, wheel: Wheel, hypothesis: Hypothesis) -> f64 {
        if self.statistics.is_empty() {
            0.0
        } else {
            self.votes(wheel, hypothesis) as f64 / self.statistics.len() as f64
        }
    }

    fn reset(&mut self) {
        let n = self.statistics.len();
        self.prepare(n);
        self.belief = PerWheel::splat(ByHypothesis([0.0; Hypothesis::COUNT]));
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        w.u64(self.statistics.len() as u64);
        for s in &self.statistics {
            write_table(&mut w, s);
        }
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("majority-vote", state);
        let n = r.u64()?;
        if n != self.statistics.len() as u64 {
            return Err(Error::Snapshot {
                detector: "majority-vote".into(),
                reason: "the number of detectors differs".into(),
            });
        }
        let mut next = self.statistics.clone();
        for s in &mut next {
            read_table(&mut r, s)?;
            finite_or("majority-vote", s)?;
        }
        r.finish()?;
        self.statistics = next;
        for w in Wheel::ALL {
            for h in Hypothesis::ALL {
                self.belief[w][h] = self.votes(w, h) as f64 / f64::from(self.params.k);
            }
        }
        Ok(())
    }
}

/// Parameters of [`Bayesian`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BayesianParams {
    /// Prior rate of fault onset, per second of driving (1e-5: about one per 28 h).
    pub hazard_per_s: f64,
    /// Posterior probability at which the change is decided.
    pub probability: f64,
    /// Largest posterior log-odds kept, so that the belief can fall again in finite time.
    pub max_log_odds: f64,
}

impl Default for BayesianParams {
    fn default() -> Self {
        BayesianParams {
            hazard_per_s: 1e-5,
            probability: 0.999,
            max_log_odds: 40.0,
        }
    }
}

/// Shiryaev's Bayesian change detection: see the module documentation.
#[derive(Clone, Debug)]
pub struct Bayesian {
    params: BayesianParams,
    decide_log_odds: f64,
    log_odds: PerWheelHypothesis,
    belief: PerWheelHypothesis,
    scratch: Vec<f64>,
}

impl Bayesian {
    /// Checks the parameters.
    pub fn new(params: BayesianParams) -> Result<Self, Error> {
        Error::check_range("hazard_per_s", params.hazard_per_s, 1e-12, 1.0)?;
        Error::check_range("probability", params.probability, 0.5 + 1e-9, 1.0 - 1e-12)?;
        let decide = libm::log(params.probability / (1.0 - params.probability));
        Error::check_range("max_log_odds", params.max_log_odds, decide, 700.0)?;
        Ok(Bayesian {
            params,
            decide_log_odds: decide,
            log_odds: PerWheel::splat(ByHypothesis([f64::NEG_INFINITY; Hypothesis::COUNT])),
            belief: PerWheel::splat(ByHypothesis([0.0; Hypothesis::COUNT])),
            scratch: Vec::new(),
        })
    }

    fn refresh(&mut self) {
        for w in Wheel::ALL {
            for h in Hypothesis::ALL {
                let l = self.log_odds[w][h];
                self.belief[w][h] = (l / self.decide_log_odds).max(0.0);
            }
        }
    }
}

/// `ln(e^a + e^b)` without overflow; `a` may be minus infinity.
fn log_add_exp(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    if lo == f64::NEG_INFINITY {
        hi
    } else {
        hi + libm::log1p(libm::exp(lo - hi))
    }
}

impl FusionRule for Bayesian {
    fn name(&self) -> &str {
        "bayesian"
    }

    fn prepare(&mut self, detectors: usize) {
        self.scratch = Vec::with_capacity(detectors);
    }

    fn update(&mut self, weights: &[f64], evidence: &[Evidence], dt_s: f64) {
        let prior = if dt_s > 0.0 && dt_s.is_finite() {
            libm::log(self.params.hazard_per_s * dt_s)
        } else {
            f64::NEG_INFINITY
        };
        for w in Wheel::ALL {
            for h in Hypothesis::ALL {
                let x = fused_increment(weights, evidence, w, h, &mut self.scratch);
                let l = &mut self.log_odds[w][h];
                let next = log_add_exp(*l, prior) + x;
                *l = if next.is_nan() {
                    *l
                } else {
                    next.min(self.params.max_log_odds)
                };
            }
        }
        self.refresh();
    }

    fn belief(&self) -> &PerWheelHypothesis {
        &self.belief
    }

    fn confidence(&self, wheel: Wheel, hypothesis: Hypothesis) -> f64 {
        logistic(self.log_odds[wheel][hypothesis])
    }

    fn reset(&mut self) {
        self.log_odds = PerWheel::splat(ByHypothesis([f64::NEG_INFINITY; Hypothesis::COUNT]));
        self.refresh();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        write_table(&mut StateWriter::new(out), &self.log_odds);
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("bayesian", state);
        let mut l = self.log_odds;
        read_table(&mut r, &mut l)?;
        r.finish()?;
        if l.iter()
            .any(|(_, h)| h.0.iter().any(|x| x.is_nan() || *x == f64::INFINITY))
        {
            return Err(Error::Snapshot {
                detector: "bayesian".into(),
                reason: "state holds a non-finite value".into(),
            });
        }
        self.log_odds = l;
        self.refresh();
        Ok(())
    }
}

/// Which fusion rule, with its parameters (configuration).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "kebab-case")]
pub enum FusionConfig {
    /// [`WeightedSum`].
    WeightedSum(WeightedSumParams),
    /// [`MajorityVote`].
    MajorityVote(MajorityVoteParams),
    /// [`Bayesian`].
    Bayesian(BayesianParams),
}

impl Default for FusionConfig {
    fn default() -> Self {
        FusionConfig::WeightedSum(WeightedSumParams::default())
    }
}

impl FusionConfig {
    /// Builds the rule.
    pub fn build(&self) -> Result<Box<dyn FusionRule>, Error> {
        Ok(match *self {
            FusionConfig::WeightedSum(p) => Box::new(WeightedSum::new(p)?),
            FusionConfig::MajorityVote(p) => Box::new(MajorityVote::new(p)?),
            FusionConfig::Bayesian(p) => Box::new(Bayesian::new(p)?),
        })
    }
}
