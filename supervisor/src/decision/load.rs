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
//! decided.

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
}

impl LoadRule {
    /// The rule for `detectors` detectors, with no load change seen.
    pub fn new(detectors: usize) -> Self {
        LoadRule {
            event_s: f64::NEG_INFINITY,
            event_active: false,
            confounded: false,
            suspect: vec![WheelSet::EMPTY; detectors],
        }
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
        // Deflation evidence that began to build in that period stays suspect until it has
        // gone again, however long that takes.
        let mut suspect = WheelSet::EMPTY;
        for (a, s) in accumulated.iter().zip(&mut self.suspect) {
            *s = Wheel::ALL
                .into_iter()
                .filter(|&w| a[w][Hypothesis::Deflation] > 0.0 && (possible || s.contains(w)))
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
        deflated
            .iter()
            .filter(|&w| {
                !needs_two.contains(w)
                    || accumulated
                        .iter()
                        .filter(|a| a[w][Hypothesis::Deflation] >= level)
                        .count()
                        >= 2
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
