//! [`CornerMonitor`]: testing a corner's estimated physical ratios against what was learned
//! after a reset, the decision the model-based detectors share.

use serde::{Deserialize, Serialize};

use crate::decision::{LearnedTests, gaussian_shift_llr};
use crate::error::Error;
use crate::evidence::{DECISION_LEVEL, Evidence, Hypothesis, Magnitude};
use crate::model::Ratios;
use crate::wheel::Wheel;

/// Settings of [`CornerMonitor`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonitorParams {
    /// Blocks ignored after a reset while the estimator converges.
    pub settle_blocks: u32,
    /// Blocks learned after those before testing.
    pub learn_blocks: u32,
    /// Relative change still taken as nominal (tyre warm-up moves `kt` by about 3 %).
    pub tolerance: f64,
    /// Relative drop of `kt/mus` the tyre test is designed for.
    pub tyre_shift: f64,
    /// Relative drop of `ks` (against `Bs`) the spring test is designed for.
    pub spring_shift: f64,
    /// Relative drop of `Bs` (against `ks`) the damper test is designed for.
    pub damper_shift: f64,
    /// Relative rise of `ms/mus` the load test is designed for.
    pub load_shift: f64,
    /// Least standard deviation of a block's indicator (log ratio).
    pub sd_floor: f64,
    /// A block indicator farther than this from the learned mean counts at this distance
    /// (one block cannot decide alone), in design shifts.
    pub clip_shifts: f64,
    /// CUSUM threshold of the detector's own decisions.
    pub cusum_threshold: f64,
    /// Test the spring, damper and load hypotheses too (an estimator whose `ks/Bs` and
    /// `ms/mus` are too scattered to test leaves them out).
    pub test_suspension: bool,
}

impl Default for MonitorParams {
    fn default() -> Self {
        MonitorParams {
            settle_blocks: 3,
            learn_blocks: 30,
            tolerance: 0.05,
            tyre_shift: 0.15,
            spring_shift: 0.2,
            damper_shift: 0.2,
            load_shift: 0.1,
            sd_floor: 0.005,
            clip_shifts: 3.0,
            cusum_threshold: 25.0,
            test_suspension: true,
        }
    }
}

impl MonitorParams {
    /// Checks the settings, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("settle_blocks", f64::from(self.settle_blocks), 0.0, 1e6)?;
        Error::check_range("learn_blocks", f64::from(self.learn_blocks), 3.0, 1e6)?;
        Error::check_range("tolerance", self.tolerance, 0.0, 0.5)?;
        for (name, s) in [
            ("tyre_shift", self.tyre_shift),
            ("spring_shift", self.spring_shift),
            ("damper_shift", self.damper_shift),
            ("load_shift", self.load_shift),
        ] {
            Error::check_range(name, s, self.tolerance + 1e-6, 0.95)?;
        }
        Error::check_positive("sd_floor", self.sd_floor)?;
        Error::check_range("clip_shifts", self.clip_shifts, 1.0, 100.0)?;
        Error::check_positive("cusum_threshold", self.cusum_threshold)?;
        Ok(())
    }
}

/// Numbers in a [`CornerMonitor`] snapshot ([`CornerMonitor::to_parts`]).
pub const MONITOR_PARTS: usize = LearnedTests::<3, 4>::PARTS;

/// The hypotheses a [`CornerMonitor`] tests, in its order.
pub const MONITORED: [Hypothesis; 4] = [
    Hypothesis::Deflation,
    Hypothesis::Spring,
    Hypothesis::Damper,
    Hypothesis::LoadIncrease,
];

/// Learns a corner's physical ratios after a reset and then tests each block's estimate for
/// a tyre, spring or damper fault and for added load, each with a one-sided CUSUM.
///
/// The indicators are load-invariant where they can be: `ln(kt/mus)` for the tyre (load
/// does not move it); `ln(ks/Bs)` for spring (down) and damper (up), since added sprung mass
/// lowers `ks/ms` and `Bs/ms` alike; `ln(ms/mus)` for load.
///
/// ```
/// use itpms_core::model::{Coefficients, QuarterCarParams};
/// use itpms_core::Hypothesis;
/// use itpms_core::frames::{CornerMonitor, MonitorParams};
/// let mut m = CornerMonitor::new(MonitorParams::default())?;
/// let nominal = QuarterCarParams::default();
/// // Three blocks to settle, thirty to learn.
/// for k in 0..33 {
///     let kt = 200e3 * (1.0 + 0.002 * ((k % 3) as f64 - 1.0)); // estimation noise
///     let c = Coefficients::of(&QuarterCarParams { kt_n_per_m: kt, ..nominal })?;
///     m.add(&c.ratios().unwrap(), k as f64 * 10.0);
/// }
/// assert!(m.learned());
/// let soft = Coefficients::of(&QuarterCarParams { kt_n_per_m: 140e3, ..nominal })?;
/// let llr = m.add(&soft.ratios().unwrap(), 340.0).unwrap();
/// assert!(llr[0] > 0.0 && m.alarm(Hypothesis::Deflation)); // -30 % kt: decided at once
/// assert!(!m.alarm(Hypothesis::LoadIncrease));
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerMonitor {
    params: MonitorParams,
    state: LearnedTests<3, 4>,
    last: [f64; 3],
}

impl CornerMonitor {
    /// A monitor that learns first.
    pub fn new(params: MonitorParams) -> Result<Self, Error> {
        params.check()?;
        Ok(CornerMonitor {
            params,
            state: LearnedTests::new(params.cusum_threshold)?,
            last: [f64::NAN; 3],
        })
    }

    /// The settings.
    pub fn params(&self) -> &MonitorParams {
        &self.params
    }

    /// Whether learning has ended.
    pub fn learned(&self) -> bool {
        self.state.learned
    }

    fn indicators(r: &Ratios) -> [f64; 3] {
        [
            libm::log(r.kt_over_mus),
            libm::log(r.ks_over_ms / r.bs_over_ms),
            libm::log(r.ms_over_mus),
        ]
    }

    /// Takes one block's estimate. While learning, `None`; then the block's
    /// log-likelihood-ratio increments for [`MONITORED`] (already added to the CUSUMs).
    pub fn add(&mut self, ratios: &Ratios, time_s: f64) -> Option<[f64; 4]> {
        let mut x = Self::indicators(ratios);
        if !self.params.test_suspension {
            // Only the tyre indicator is needed.
            for v in x.iter_mut().skip(1) {
                *v = 0.0;
            }
        }
        if x.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let state = &mut self.state;
        if state.settled < self.params.settle_blocks {
            state.settled += 1;
            return None;
        }
        if !state.learned {
            for (w, v) in state.learning.iter_mut().zip(x) {
                w.add(v);
            }
            if state
                .learning
                .iter()
                .all(|w| w.n >= u64::from(self.params.learn_blocks))
            {
                state.learned = true;
            }
            return None;
        }
        let p = &self.params;
        let mut d = [0.0; 3];
        for ((d, x), w) in d.iter_mut().zip(x).zip(&self.state.learning) {
            *d = x - w.mean;
        }
        self.last = d;
        let [d0, d1, d2] = d;
        let [sd0, sd1, sd2] = self.learned_sd();
        // Signed so that each hypothesis's change is positive; shifts in log units.
        let cases = [
            (-d0, libm::log(1.0 / (1.0 - p.tyre_shift)), sd0),
            (-d1, libm::log(1.0 / (1.0 - p.spring_shift)), sd1),
            (d1, libm::log(1.0 / (1.0 - p.damper_shift)), sd1),
            (d2, libm::log(1.0 + p.load_shift), sd2),
        ];
        let tol = libm::log(1.0 + p.tolerance);
        let mut llr = [0.0; 4];
        for (i, ((l, (x, shift, sd)), test)) in llr
            .iter_mut()
            .zip(cases)
            .zip(self.state.tests.iter_mut())
            .enumerate()
        {
            if i > 0 && !p.test_suspension {
                continue;
            }
            let x = x.min(p.clip_shifts * shift);
            *l = gaussian_shift_llr(x - tol, shift - tol, sd);
            test.update(*l, time_s);
        }
        Some(llr)
    }

    /// Whether the test of `hypothesis` has decided.
    pub fn alarm(&self, hypothesis: Hypothesis) -> bool {
        MONITORED
            .iter()
            .zip(&self.state.tests)
            .any(|(h, t)| *h == hypothesis && t.alarm())
    }

    /// The last block's relative changes since learning: `kt/mus`, `ks/Bs`, `ms/mus`
    /// (NaN before the first tested block).
    pub fn changes(&self) -> [f64; 3] {
        self.last.map(|d| libm::exp(d) - 1.0)
    }

    /// Puts a block's increments `llr` (from [`CornerMonitor::add`]) into `evidence` for
    /// `wheel`, scaled to [`DECISION_LEVEL`], with the changes as magnitudes.
    pub fn add_evidence(&self, evidence: &mut Evidence, wheel: Wheel, llr: &[f64; 4]) {
        let p = &self.params;
        for (h, l) in MONITORED.iter().zip(llr) {
            evidence.add(wheel, *h, l * DECISION_LEVEL / p.cusum_threshold);
        }
        let [kt, _, load] = self.changes();
        let [sd_kt, _, sd_load] = self.learned_sd();
        for (h, change, sd) in [
            (Hypothesis::Deflation, kt, sd_kt),
            (Hypothesis::LoadIncrease, load, sd_load),
        ] {
            evidence.set_magnitude(
                wheel,
                h,
                Magnitude {
                    relative_change: change,
                    sd,
                },
            );
        }
    }

    /// The standard deviation of each indicator over the learning blocks, at least
    /// `sd_floor` (log units: about a relative change).
    fn learned_sd(&self) -> [f64; 3] {
        self.state
            .learning
            .map(|w| libm::sqrt(w.variance()).max(self.params.sd_floor))
    }

    /// The state as numbers, for snapshots.
    pub fn to_parts(&self) -> [f64; MONITOR_PARTS] {
        let mut out = [f64::NAN; MONITOR_PARTS];
        self.state.to_parts(&mut out);
        out
    }

    /// Rebuilds from [`CornerMonitor::to_parts`].
    pub fn restore(&mut self, parts: &[f64; MONITOR_PARTS]) -> Result<(), Error> {
        self.state.restore(parts)?;
        self.last = [f64::NAN; 3];
        Ok(())
    }
}
