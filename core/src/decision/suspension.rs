//! [`SuspensionMonitor`]: one corner's `ks/ms` and `Bs/ms` learned after a reset and then
//! tested for a weak spring, a worn damper and added load.

use super::{LearnedTests, gaussian_shift_llr};
use crate::{
    DECISION_LEVEL, Error, Evidence, Hypothesis, Magnitude, PerWheel, StateReader, StateWriter,
    Wheel,
};

/// The hypotheses a [`SuspensionMonitor`] tests, in its order.
pub const SUSPENSION_TESTED: [Hypothesis; 3] = [
    Hypothesis::Spring,
    Hypothesis::Damper,
    Hypothesis::LoadIncrease,
];

/// Numbers in a [`SuspensionMonitor`] snapshot.
pub const SUSPENSION_MONITOR_PARTS: usize = LearnedTests::<3, 3>::PARTS;

/// The settings of a [`SuspensionMonitor`]: each detector that feeds one derives them from
/// its own parameters (the force-balance and body-mode detectors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonitorSettings {
    /// Blocks ignored after a reset.
    pub settle_blocks: u32,
    /// Blocks learned after those before testing.
    pub learn_blocks: u32,
    /// Relative change still taken as nominal.
    pub tolerance: f64,
    /// Relative fall of `ks` the spring test is designed for.
    pub spring_shift: f64,
    /// Relative fall of `Bs` the damper test is designed for.
    pub damper_shift: f64,
    /// Relative rise of the corner's sprung mass the load test is designed for.
    pub load_shift: f64,
    /// Least standard deviation of a block's indicator (log ratio).
    pub sd_floor: f64,
    /// A block indicator farther than this many design shifts from the learned mean counts
    /// at this distance.
    pub clip_shifts: f64,
    /// CUSUM threshold.
    pub cusum_threshold: f64,
    /// The most one block adds to a test, as a share of `cusum_threshold`.
    pub max_block_share: f64,
}

/// Learns a corner's `ln(ks/ms)` and `ln(Bs/ms)` after a reset, then tests each block:
///
/// - spring: `ks/Bs` falls (a weak spring lowers `ks/ms` alone; added mass lowers both
///   ratios alike and leaves it);
/// - damper: `ks/Bs` rises (a worn damper lowers `Bs/ms` alone);
/// - load: both ratios fall, by the smaller of their two falls (a spring or damper fault
///   moves one of them only).
///
/// Each with a one-sided CUSUM of Gaussian mean-shift log-likelihood ratios against the
/// learned scatter, each block's increment at most `max_block_share` of the threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuspensionMonitor {
    /// `ln(ks/ms)`, `ln(Bs/ms)` and their difference over the learning blocks, and the
    /// tests.
    state: LearnedTests<3, 3>,
    /// The last tested block's changes since learning: `ks/Bs`, and the corner's sprung
    /// mass (relative, from the smaller fall), as log ratios.
    last: [f64; 2],
}

impl SuspensionMonitor {
    /// A monitor that learns first.
    pub fn new(params: &MonitorSettings) -> Result<Self, Error> {
        Ok(SuspensionMonitor {
            state: LearnedTests::new(params.cusum_threshold)?,
            last: [f64::NAN; 2],
        })
    }

    /// Whether learning has ended.
    pub fn learned(&self) -> bool {
        self.state.learned
    }

    /// Whether the test of `hypothesis` has decided.
    pub fn alarm(&self, hypothesis: Hypothesis) -> bool {
        SUSPENSION_TESTED
            .iter()
            .zip(&self.state.tests)
            .any(|(h, t)| *h == hypothesis && t.alarm())
    }

    /// The learned mean of `ln(ks/ms)` and `ln(Bs/ms)` (NaN before any block).
    pub fn learned_means(&self) -> [f64; 2] {
        [0, 1].map(|i| match self.state.learning.get(i) {
            Some(w) if w.n > 0 => w.mean,
            _ => f64::NAN,
        })
    }

    /// The last tested block's relative changes: `ks/Bs` (a spring fault's, and minus a
    /// damper fault's) and the sprung mass (NaN before the first tested block).
    pub fn changes(&self) -> [f64; 2] {
        self.last.map(|d| libm::exp(d) - 1.0)
    }

    /// The learned standard deviations of `ln(ks/Bs)` and of the load indicator, at least
    /// `sd_floor`.
    pub fn learned_sd(&self, params: &MonitorSettings) -> [f64; 2] {
        let sd = |i: usize| {
            self.state
                .learning
                .get(i)
                .map_or(f64::NAN, |w| libm::sqrt(w.variance()))
                .max(params.sd_floor)
        };
        [sd(2), sd(0).max(sd(1))]
    }

    /// Takes one block's `ln(ks/ms)` and `ln(Bs/ms)`. While settling or learning, `None`;
    /// then the block's log-likelihood-ratio increments for [`SUSPENSION_TESTED`] (already added to
    /// the CUSUMs).
    pub fn add(
        &mut self,
        params: &MonitorSettings,
        log_k: f64,
        log_b: f64,
        time_s: f64,
    ) -> Option<[f64; 3]> {
        if !(log_k.is_finite() && log_b.is_finite()) {
            return None;
        }
        let state = &mut self.state;
        if state.settled < params.settle_blocks {
            state.settled += 1;
            return None;
        }
        let [k, b, kb] = &mut state.learning;
        if !state.learned {
            k.add(log_k);
            b.add(log_b);
            kb.add(log_k - log_b);
            state.learned = kb.n >= u64::from(params.learn_blocks);
            return None;
        }
        let contrast = (log_k - log_b) - kb.mean;
        let load = -(log_k - k.mean).max(log_b - b.mean);
        self.last = [contrast, load];
        let [sd_contrast, sd_load] = self.learned_sd(params);
        let tol = libm::log(1.0 + params.tolerance);
        let cases = [
            (
                -contrast,
                libm::log(1.0 / (1.0 - params.spring_shift)),
                sd_contrast,
            ),
            (
                contrast,
                libm::log(1.0 / (1.0 - params.damper_shift)),
                sd_contrast,
            ),
            (load, libm::log(1.0 + params.load_shift), sd_load),
        ];
        let mut llr = [0.0; 3];
        for ((l, (x, shift, sd)), test) in
            llr.iter_mut().zip(cases).zip(self.state.tests.iter_mut())
        {
            let x = x.min(params.clip_shifts * shift);
            *l = gaussian_shift_llr(x - tol, shift - tol, sd)
                .min(params.max_block_share * params.cusum_threshold);
            test.update(*l, time_s);
        }
        Some(llr)
    }

    /// Adds a tested block's increments `llr` (from [`SuspensionMonitor::add`]) to the
    /// evidence of corner `wheel`, scaled so that the CUSUM threshold is the supervisor's
    /// decision level, with the magnitudes of the last changes; added load only with
    /// `load_evidence`.
    pub fn give_evidence(
        &self,
        evidence: &mut Evidence,
        wheel: Wheel,
        llr: [f64; 3],
        params: &MonitorSettings,
        load_evidence: bool,
    ) {
        for (h, l) in SUSPENSION_TESTED.iter().zip(llr) {
            if *h == Hypothesis::LoadIncrease && !load_evidence {
                continue;
            }
            evidence.add(wheel, *h, l * DECISION_LEVEL / params.cusum_threshold);
        }
        let [contrast, load] = self.changes();
        let [sd_contrast, sd_load] = self.learned_sd(params);
        let magnitude = |relative_change, sd| Magnitude {
            relative_change,
            sd,
        };
        evidence.set_magnitude(wheel, Hypothesis::Spring, magnitude(contrast, sd_contrast));
        evidence.set_magnitude(
            wheel,
            Hypothesis::Damper,
            magnitude(1.0 / (1.0 + contrast) - 1.0, sd_contrast),
        );
        evidence.set_magnitude(wheel, Hypothesis::LoadIncrease, magnitude(load, sd_load));
    }

    /// The state as numbers, for snapshots.
    pub fn to_parts(&self) -> [f64; SUSPENSION_MONITOR_PARTS] {
        let mut out = [f64::NAN; SUSPENSION_MONITOR_PARTS];
        self.state.to_parts(&mut out);
        out
    }

    /// Rebuilds from [`SuspensionMonitor::to_parts`].
    pub fn restore(&mut self, parts: &[f64; SUSPENSION_MONITOR_PARTS]) -> Result<(), Error> {
        self.state.restore(parts)?;
        self.last = [f64::NAN; 2];
        Ok(())
    }
}

/// A [`SuspensionMonitor`] per corner, as the spring and damper detectors keep them: one
/// block's estimates tested at once, and their snapshot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuspensionMonitors {
    /// The corners' monitors.
    pub corners: PerWheel<SuspensionMonitor>,
}

impl SuspensionMonitors {
    /// Monitors that learn first.
    pub fn new(params: &MonitorSettings) -> Result<Self, Error> {
        Ok(SuspensionMonitors {
            corners: PerWheel::splat(SuspensionMonitor::new(params)?),
        })
    }

    /// Takes one block's `[ks/ms, Bs/ms]` estimates (or their proxies) per corner: the
    /// evidence of the block's increments (see [`SuspensionMonitor::give_evidence`]) and
    /// whether any corner was tested.
    pub fn test_block(
        &mut self,
        params: &MonitorSettings,
        estimates: &PerWheel<Option<[f64; 2]>>,
        time_s: f64,
        load_evidence: bool,
    ) -> (Evidence, bool) {
        let mut e = Evidence::available(1.0);
        let mut tested = false;
        for w in Wheel::ALL {
            let Some([k, b]) = estimates[w] else { continue };
            let m = &mut self.corners[w];
            let Some(llr) = m.add(params, libm::log(k), libm::log(b), time_s) else {
                continue;
            };
            tested = true;
            m.give_evidence(&mut e, w, llr, params, load_evidence);
        }
        (e, tested)
    }

    /// Writes every corner's monitor.
    pub fn write(&self, w: &mut StateWriter<'_>) {
        for wheel in Wheel::ALL {
            w.f64s(&self.corners[wheel].to_parts());
        }
    }

    /// Reads what [`SuspensionMonitors::write`] wrote.
    pub fn read(&mut self, r: &mut StateReader<'_>) -> Result<(), Error> {
        for wheel in Wheel::ALL {
            let mut parts = [0.0; SUSPENSION_MONITOR_PARTS];
            r.f64s(&mut parts)?;
            self.corners[wheel].restore(&parts)?;
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use alloc::vec::Vec;

    /// The force-balance detector's defaults.
    fn settings() -> MonitorSettings {
        MonitorSettings {
            settle_blocks: 3,
            learn_blocks: 30,
            tolerance: 0.08,
            spring_shift: 0.25,
            damper_shift: 0.3,
            load_shift: 0.15,
            sd_floor: 0.01,
            clip_shifts: 3.0,
            cusum_threshold: 25.0,
            max_block_share: 0.34,
        }
    }

    /// Learns `(ln 100, ln 10)` with a small scatter, then returns the monitor.
    fn learned(p: &MonitorSettings) -> SuspensionMonitor {
        let mut m = SuspensionMonitor::new(p).unwrap();
        for i in 0..(p.settle_blocks + p.learn_blocks) {
            let e = 0.02 * ((i % 5) as f64 - 2.0);
            assert!(
                m.add(p, 100f64.ln() + e, 10f64.ln() - e, 10.0 * i as f64)
                    .is_none()
            );
        }
        assert!(m.learned());
        m
    }

    fn decided(p: &MonitorSettings, k: f64, b: f64) -> Vec<Hypothesis> {
        let mut m = learned(p);
        for i in 0..20 {
            m.add(p, k.ln(), b.ln(), 1000.0 + 10.0 * i as f64);
        }
        SUSPENSION_TESTED
            .into_iter()
            .filter(|&h| m.alarm(h))
            .collect()
    }

    #[test]
    fn a_spring_a_damper_and_added_mass_are_told_apart() {
        let p = settings();
        assert_eq!(decided(&p, 70.0, 10.0), [Hypothesis::Spring]);
        assert_eq!(decided(&p, 100.0, 5.0), [Hypothesis::Damper]);
        // +40 % sprung mass on the corner lowers both ratios alike.
        assert_eq!(
            decided(&p, 100.0 / 1.4, 10.0 / 1.4),
            [Hypothesis::LoadIncrease]
        );
        assert!(decided(&p, 100.0, 10.0).is_empty());
        // Less mass (a passenger out) is nothing.
        assert!(decided(&p, 100.0 * 1.3, 10.0 * 1.3).is_empty());
    }

    proptest::proptest! {
        /// Any change of the corner's sprung mass moves both ratios alike: never a spring
        /// or damper decision; a spring or damper fault at its design size is decided
        /// whatever the load.
        #[test]
        fn load_is_never_a_spring_or_a_damper(
            mass in 0.5..2.5f64,
            spring in 0.7..0.75f64,
            damper in 0.5..0.7f64,
        ) {
            let p = settings();
            let loaded = decided(&p, 100.0 / mass, 10.0 / mass);
            proptest::prop_assert!(
                !loaded.contains(&Hypothesis::Spring) && !loaded.contains(&Hypothesis::Damper)
            );
            let weak = decided(&p, 100.0 * spring / mass, 10.0 / mass);
            proptest::prop_assert!(weak.contains(&Hypothesis::Spring));
            proptest::prop_assert!(!weak.contains(&Hypothesis::Damper));
            let worn = decided(&p, 100.0 / mass, 10.0 * damper / mass);
            proptest::prop_assert!(worn.contains(&Hypothesis::Damper));
            proptest::prop_assert!(!worn.contains(&Hypothesis::Spring));
        }
    }

    #[test]
    fn the_changes_are_the_relative_ones() {
        let p = settings();
        let mut m = learned(&p);
        m.add(&p, 70f64.ln(), 10f64.ln(), 1000.0);
        let [spring, load] = m.changes();
        assert!(
            (spring + 0.3).abs() < 1e-9 && load.abs() < 1e-9,
            "{spring} {load}"
        );
        m.add(&p, 50f64.ln(), 5f64.ln(), 1010.0);
        let [spring, load] = m.changes();
        assert!(
            spring.abs() < 1e-9 && (load - 1.0).abs() < 1e-9,
            "{spring} {load}"
        );
    }

    #[test]
    fn a_snapshot_restores_the_monitor() {
        let p = settings();
        let mut m = learned(&p);
        m.add(&p, 80f64.ln(), 10f64.ln(), 1000.0);
        let mut back = SuspensionMonitor::new(&p).unwrap();
        back.restore(&m.to_parts()).unwrap();
        // Bit for bit (a CUSUM that has not started keeps a NaN change time).
        let bits = |m: &SuspensionMonitor| m.to_parts().map(f64::to_bits);
        assert_eq!(bits(&back), bits(&m));
        let a = m.add(&p, 75f64.ln(), 10f64.ln(), 1010.0);
        let b = back.add(&p, 75f64.ln(), 10f64.ln(), 1010.0);
        assert_eq!(a, b);
    }
}
