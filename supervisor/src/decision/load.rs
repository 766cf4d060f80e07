//! The load rule: added mass shrinks the radii of the wheels that carry it, as air loss
//! does, so while a load change can explain a deflation, a deflated tyre needs two
//! detectors that each see it on their own (added mass moves the radii, not the torsional
//! resonance).
//!
//! A load-change event (a door opened at a standstill, or a long stop: the context's
//! `load_changed`) opens a period of
//! [`load_confirm_s`](crate::DecisionParams::load_confirm_s) in which that holds; once load
//! evidence has been decided it holds until the next reset. Deflation evidence that began
//! to build in such a period stays suspect after it, until it has fallen back to nothing: a
//! radius that shrank with the load stays shrunk while the load is carried. Each of the two
//! detectors must reach [`agreement`](crate::DecisionParams::agreement) of the decision
//! level while a load change is possible, and the whole level once load evidence has been
//! decided. A detector that declares how far its evidence goes on tyres without a fault
//! while a load change is possible ([`Detector::load_excursion`](itpms_core::Detector)),
//! measured offline on the fleet's tuning half and shipped with the detector, decides a
//! tyre alone there once its evidence reaches
//! [`load_excursion_margin`](crate::DecisionParams::load_excursion_margin) times that (and
//! at least the whole level): its calibrated reliability in that context. A detector
//! without one (the radius methods: added mass moves the radii without bound) needs a
//! second, unless it measures when its evidence arose
//! ([`Detector::load_explained`](itpms_core::Detector)): a wheel whose deflation such a
//! detector reports no load on board can explain (its radius shrank further than the steps
//! it took at the stops: a leak over days of short drives, each of which opens a period) is
//! not suspect, and the detector decides it alone at the whole level.

use alloc::vec;
use alloc::vec::Vec;

use itpms_core::{DECISION_LEVEL, Hypothesis, Wheel, WheelSet};

use crate::decision::DecisionParams;
use crate::fusion::PerWheelHypothesis;

/// The persisted state of a [`LoadRule`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LoadState {
    pub(crate) event_s: f64,
    pub(crate) event_active: bool,
    pub(crate) confounded: bool,
    pub(crate) suspect: Vec<WheelSet>,
}

/// The load rule; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadRule {
    /// When the latest load-change event began, s.
    event_s: f64,
    event_active: bool,
    /// Load evidence was decided since the last reset.
    confounded: bool,
    /// Per detector: the wheels whose deflation evidence began to build while a load change
    /// could explain it.
    suspect: Vec<WheelSet>,
    /// Per detector, its declared load excursion (share of the decision level).
    excursions: Vec<Option<f64>>,
    /// Whether a load change was possible on the latest tick.
    possible: bool,
    /// Per detector, the wheels whose deflation it measures a load could explain (`None`:
    /// it cannot tell), as reported on the latest tick.
    explained: Vec<Option<WheelSet>>,
}

impl LoadRule {
    /// The rule for `detectors` detectors, with no load change seen.
    pub fn new(detectors: usize) -> Self {
        LoadRule {
            event_s: f64::NEG_INFINITY,
            event_active: false,
            confounded: false,
            suspect: vec![WheelSet::EMPTY; detectors],
            excursions: vec![None; detectors],
            possible: false,
            explained: vec![None; detectors],
        }
    }

    /// Sets each detector's declared load excursion
    /// ([`Detector::load_excursion`](itpms_core::Detector), in detector order; a finite,
    /// non-negative value counts, anything else is taken as none).
    pub fn set_load_excursions(&mut self, excursions: impl IntoIterator<Item = Option<f64>>) {
        for (slot, x) in self.excursions.iter_mut().zip(excursions) {
            *slot = x.filter(|x| x.is_finite() && *x >= 0.0);
        }
    }

    /// Sets, for this tick, the wheels whose deflation each detector measures a load could
    /// explain ([`Detector::load_explained`](itpms_core::Detector), in detector order).
    pub fn set_explained(&mut self, explained: impl IntoIterator<Item = Option<WheelSet>>) {
        for (slot, x) in self.explained.iter_mut().zip(explained) {
            *slot = x;
        }
    }

    /// Whether a load change could explain a deflation on the latest tick.
    pub fn possible(&self) -> bool {
        self.possible
    }

    /// Forgets every load change (after a reset).
    pub fn reset(&mut self) {
        self.confounded = false;
        self.suspect.fill(WheelSet::EMPTY);
        self.event_s = f64::NEG_INFINITY;
    }

    /// Whether load evidence has been decided since the last reset.
    pub fn confounded(&self) -> bool {
        self.confounded
    }

    /// One tick at `time_s`: `load_changed` is the context's flag, `loaded` whether load
    /// evidence is decided now, `accumulated` each detector's weighted evidence. Returns the
    /// wheels of `deflated` (those the fused belief decided) that keep their deflation.
    pub fn filter(
        &mut self,
        p: &DecisionParams,
        time_s: f64,
        load_changed: bool,
        loaded: bool,
        accumulated: &[PerWheelHypothesis],
        deflated: WheelSet,
    ) -> WheelSet {
        if load_changed && !self.event_active {
            self.event_s = time_s;
        }
        self.event_active = load_changed;
        if loaded {
            self.confounded = true;
        }
        let possible = self.confounded || time_s - self.event_s < p.load_confirm_s;
        self.possible = possible;
        // Deflation evidence that began to build in that period stays suspect until it has
        // gone again, however long that takes.
        // A wheel that a detector measures no load can explain is not suspect there.
        let mut suspect = WheelSet::EMPTY;
        for ((a, s), x) in accumulated
            .iter()
            .zip(&mut self.suspect)
            .zip(&self.explained)
        {
            let explainable = x.unwrap_or(WheelSet::ALL);
            *s = Wheel::ALL
                .into_iter()
                .filter(|&w| {
                    a[w][Hypothesis::Deflation] > 0.0
                        && explainable.contains(w)
                        && (possible || s.contains(w))
                })
                .fold(WheelSet::EMPTY, WheelSet::with);
            suspect = suspect.union(*s);
        }
        let needs_two = if possible { WheelSet::ALL } else { suspect };
        if needs_two.is_empty() {
            return deflated;
        }
        let level = if self.confounded {
            DECISION_LEVEL
        } else {
            p.agreement * DECISION_LEVEL
        };
        let alone = |a: &PerWheelHypothesis, x: &Option<f64>, w: Wheel| {
            x.is_some_and(|x| {
                a[w][Hypothesis::Deflation]
                    >= (p.load_excursion_margin * x).max(1.0) * DECISION_LEVEL
            })
        };
        deflated
            .iter()
            .filter(|&w| {
                !needs_two.contains(w)
                    || accumulated
                        .iter()
                        .filter(|a| a[w][Hypothesis::Deflation] >= level)
                        .count()
                        >= 2
                    || accumulated
                        .iter()
                        .zip(&self.excursions)
                        .any(|(a, x)| alone(a, x, w))
                    || accumulated.iter().zip(&self.explained).any(|(a, x)| {
                        x.is_some_and(|x| !x.contains(w))
                            && a[w][Hypothesis::Deflation] >= DECISION_LEVEL
                    })
            })
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// The state to persist.
    pub(crate) fn state(&self) -> LoadState {
        LoadState {
            event_s: self.event_s,
            event_active: self.event_active,
            confounded: self.confounded,
            suspect: self.suspect.clone(),
        }
    }

    /// Restores [`state`](Self::state) (the caller checks the number of detectors).
    pub(crate) fn set_state(&mut self, s: LoadState) {
        self.event_s = if s.event_s.is_nan() {
            f64::NEG_INFINITY
        } else {
            s.event_s
        };
        self.event_active = s.event_active;
        self.confounded = s.confounded;
        self.suspect = s.suspect;
    }
}
