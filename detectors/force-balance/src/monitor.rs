//! [`SuspensionMonitor`]: one corner's `ks/ms` and `Bs/ms` learned after a reset and then
//! tested for a weak spring, a worn damper and added load.

use itpms_core::decision::{LearnedTests, gaussian_shift_llr};
use itpms_core::{Error, Hypothesis};

use crate::detector::ForceBalanceParams;

/// The hypotheses a [`SuspensionMonitor`] tests, in its order.
pub const TESTED: [Hypothesis; 3] = [
    Hypothesis::Spring,
    Hypothesis::Damper,
    Hypothesis::LoadIncrease,
];

/// Numbers in a [`SuspensionMonitor`] snapshot.
pub const MONITOR_PARTS: usize = LearnedTests::<3, 3>::PARTS;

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
    pub fn new(params: &ForceBalanceParams) -> Result<Self, Error> {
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
        TESTED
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
    pub fn learned_sd(&self, params: &ForceBalanceParams) -> [f64; 2] {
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
    /// then the block's log-likelihood-ratio increments for [`TESTED`] (already added to
    /// the CUSUMs).
    pub fn add(
        &mut self,
        params: &ForceBalanceParams,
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

    /// The state as numbers, for snapshots.
    pub fn to_parts(&self) -> [f64; MONITOR_PARTS] {
        let mut out = [f64::NAN; MONITOR_PARTS];
        self.state.to_parts(&mut out);
        out
    }

    /// Rebuilds from [`SuspensionMonitor::to_parts`].
    pub fn restore(&mut self, parts: &[f64; MONITOR_PARTS]) -> Result<(), Error> {
        self.state.restore(parts)?;
        self.last = [f64::NAN; 2];
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;
    use alloc::vec::Vec;

    /// Learns `(ln 100, ln 10)` with a small scatter, then returns the monitor.
    fn learned(p: &ForceBalanceParams) -> SuspensionMonitor {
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

    fn decided(p: &ForceBalanceParams, k: f64, b: f64) -> Vec<Hypothesis> {
        let mut m = learned(p);
        for i in 0..20 {
            m.add(p, k.ln(), b.ln(), 1000.0 + 10.0 * i as f64);
        }
        TESTED.into_iter().filter(|&h| m.alarm(h)).collect()
    }

    #[test]
    fn a_spring_a_damper_and_added_mass_are_told_apart() {
        let p = ForceBalanceParams::default();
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
            let p = ForceBalanceParams::default();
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
        let p = ForceBalanceParams::default();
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
        let p = ForceBalanceParams::default();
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
