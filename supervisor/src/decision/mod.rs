//! The decisions: which wheels, what kind, since when, and the tell-tale.
//!
//! From the fused belief ([`Belief`]) per tick:
//!
//! 1. the [load rule](load): while a load change can explain a deflation, a deflated tyre
//!    needs two detectors that each see it;
//! 2. the current finding: two or more deflated wheels with decided load evidence are a
//!    load change (no lamp); all four are a diffusion once held for
//!    [`diffusion_confirm_s`](DecisionParams::diffusion_confirm_s) (added mass shrinks all
//!    four radii as a diffusion does, and the load evidence may come in that time); one to
//!    three are a puncture;
//! 3. the tell-tale latch: a tyre finding lights the tell-tale, which stays lit (over
//!    ignition cycles, through the snapshot) until the reset; more wheels may join the
//!    latched finding, whose first decision time stays;
//! 4. the report: the latched tyre finding, else a spring or damper finding, else a load
//!    change, else the malfunction indication's finding; a report that persists keeps its
//!    first decision time.

mod findings;
pub mod load;

pub use findings::{Belief, Estimate};
pub use load::LoadRule;
pub(crate) use load::LoadState;

use itpms_core::{Error, FaultKind, Finding, Hypothesis, VehicleContext, WheelSet};
use serde::{Deserialize, Serialize};

use crate::fusion::PerWheelHypothesis;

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
    /// of times the level after an hour with 400 kg). The default, 0.75, stands above the
    /// wheel spectrum's fault-free excursions on loaded cars: on the fleet's tuning half it
    /// reached 0.54 of the level on a rear wheel of a large SUV with a trailer (variant 44),
    /// beside the radius evidence of the hitch load on the rear axle; on the test half 0.50,
    /// 0.56 and 0.62 (variants 35, 9, 23 with luggage, 50 % overload and a trailer), which
    /// lit the tell-tale at the former 0.5.
    pub agreement: f64,
    /// Driving time with a failing wheel-speed sensor (see [`crate::health`]) or a failing
    /// bus clock after which the malfunction indication lights, s: a fault seen as such
    /// needs no waiting for the detectors to give up.
    pub sensor_fault_after_s: f64,
    /// Driving time without a valid value of a signal this car has given after which the
    /// signal is lost and the malfunction indication lights, s (see [`crate::malfunction`]):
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
    /// The relative standard deviation of a finding's magnitude beyond its detectors' own
    /// spread: how far the pressure sensitivities of the vehicle description may be from
    /// the tyres' (see [`Belief::magnitude`]).
    pub magnitude_relative_sd: f64,
    /// While a load change is possible, a detector that declares its load excursion
    /// ([`Detector::load_excursion`](itpms_core::Detector)) decides a tyre alone once its
    /// evidence reaches this many times it (and at least the whole decision level): the
    /// margin between what it was measured to do without a fault on the fleet's tuning
    /// half and what it must do to count alone.
    pub load_excursion_margin: f64,
}

impl Default for DecisionParams {
    fn default() -> Self {
        DecisionParams {
            malfunction_after_s: 300.0,
            malfunction_clear_s: 60.0,
            diffusion_confirm_s: 300.0,
            load_confirm_s: 3600.0,
            agreement: 0.75,
            sensor_fault_after_s: 60.0,
            signal_lost_after_s: 300.0,
            clock_jump_limit_s: 30.0,
            clock_jump_forget_s: 3600.0,
            magnitude_relative_sd: 0.1,
            load_excursion_margin: 3.0,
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
        Error::check_range(
            "decision.load_excursion_margin",
            self.load_excursion_margin,
            1.0,
            1e6,
        )?;
        Error::check_range(
            "decision.magnitude_relative_sd",
            self.magnitude_relative_sd,
            0.0,
            10.0,
        )?;
        Ok(())
    }
}

/// The latched state of the decisions, for snapshots.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct DecisionState {
    pub(crate) tell_tale: bool,
    pub(crate) finding: Option<Finding>,
    pub(crate) all_four_since_s: f64,
    pub(crate) load: LoadState,
}

/// The decision stage; see the module documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Decisions {
    params: DecisionParams,
    load: LoadRule,
    /// Since when all four tyres have been held deflated (not yet decided).
    all_four_since_s: Option<f64>,
    /// The tell-tale, and the tyre finding it was lit for.
    tell_tale: bool,
    latched: Option<Finding>,
}

impl Decisions {
    /// The stage for `detectors` detectors, with nothing decided.
    pub fn new(params: DecisionParams, detectors: usize) -> Self {
        Decisions {
            params,
            load: LoadRule::new(detectors),
            all_four_since_s: None,
            tell_tale: false,
            latched: None,
        }
    }

    /// Whether the tell-tale is lit.
    pub fn tell_tale(&self) -> bool {
        self.tell_tale
    }

    /// The load rule.
    pub fn load(&self) -> &LoadRule {
        &self.load
    }

    /// The load rule, to set the detectors' declared load excursions.
    pub fn load_mut(&mut self) -> &mut LoadRule {
        &mut self.load
    }

    /// The tyres were re-inflated and reset: nothing is decided any more.
    pub fn reset(&mut self) {
        self.tell_tale = false;
        self.latched = None;
        self.all_four_since_s = None;
        self.load.reset();
    }

    /// One tick: the report for the diagnosis, given the fused `belief`, each detector's
    /// `accumulated` evidence, whether the malfunction indication is lit, and the finding
    /// `reported` on the tick before.
    pub fn update(
        &mut self,
        ctx: &VehicleContext,
        belief: &Belief<'_>,
        accumulated: &[PerWheelHypothesis],
        malfunction: bool,
        reported: Option<Finding>,
    ) -> Option<Finding> {
        let t = ctx.time_s;
        let loaded = !belief.wheels_at(Hypothesis::LoadIncrease).is_empty();
        let deflated = self.load.filter(
            &self.params,
            t,
            ctx.load_changed,
            loaded,
            accumulated,
            belief.wheels_at(Hypothesis::Deflation),
        );
        let current = self.current(belief, deflated, loaded, t);
        if let Some(f) = current
            && f.kind.is_tyre_fault()
        {
            self.latch(belief, f);
        }
        let report = self.report(belief, current, loaded, malfunction, t);
        // Keep the first decision time of a finding that persists.
        match (report, reported) {
            (Some(mut new), Some(old)) if new.kind == old.kind && new.wheels == old.wheels => {
                new.since_s = old.since_s;
                Some(new)
            }
            (r, _) => r,
        }
    }

    /// The finding of this tick from the `deflated` wheels: a load change, a diffusion
    /// once confirmed, or a puncture.
    fn current(
        &mut self,
        belief: &Belief<'_>,
        deflated: WheelSet,
        loaded: bool,
        t: f64,
    ) -> Option<Finding> {
        if deflated.len() >= 2 && loaded {
            // Added mass, not a deflation.
            Some(belief.finding(FaultKind::LoadChange, Hypothesis::LoadIncrease, deflated, t))
        } else if deflated == WheelSet::ALL {
            let since = *self.all_four_since_s.get_or_insert(t);
            (t - since >= self.params.diffusion_confirm_s).then(|| {
                belief.finding(
                    FaultKind::Diffusion,
                    Hypothesis::Deflation,
                    WheelSet::ALL,
                    t,
                )
            })
        } else {
            self.all_four_since_s = None;
            (!deflated.is_empty())
                .then(|| belief.finding(FaultKind::Puncture, Hypothesis::Deflation, deflated, t))
        }
    }

    /// Lights the tell-tale for the tyre finding `f`. More wheels may join the latched
    /// finding; its first decision time stays.
    fn latch(&mut self, belief: &Belief<'_>, f: Finding) {
        self.tell_tale = true;
        self.latched = Some(match self.latched {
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
                    ..belief.finding(kind, Hypothesis::Deflation, wheels, old.since_s)
                }
            }
            _ => f,
        });
    }

    /// What to report: a latched tyre finding, else a suspension finding, else a load
    /// change, else a malfunction.
    fn report(
        &self,
        belief: &Belief<'_>,
        current: Option<Finding>,
        loaded: bool,
        malfunction: bool,
        t: f64,
    ) -> Option<Finding> {
        if let Some(f) = self.latched {
            // The tyres it names stay; the estimate of their loss follows the detectors.
            let m = belief.magnitude(Hypothesis::Deflation, f.wheels);
            return Some(Finding {
                magnitude: m.value,
                magnitude_low: m.low,
                magnitude_high: m.high,
                ..f
            });
        }
        let spring = belief.wheels_at(Hypothesis::Spring);
        let damper = belief.wheels_at(Hypothesis::Damper);
        if !spring.is_empty() {
            Some(belief.finding(FaultKind::Spring, Hypothesis::Spring, spring, t))
        } else if !damper.is_empty() {
            Some(belief.finding(FaultKind::Damper, Hypothesis::Damper, damper, t))
        } else if let Some(f) = current.filter(|f| f.kind == FaultKind::LoadChange) {
            Some(f)
        } else if loaded {
            let wheels = belief.wheels_at(Hypothesis::LoadIncrease);
            Some(belief.finding(FaultKind::LoadChange, Hypothesis::LoadIncrease, wheels, t))
        } else if malfunction {
            Some(Finding {
                kind: FaultKind::Malfunction,
                wheels: WheelSet::EMPTY,
                magnitude: f64::NAN,
                magnitude_low: f64::NAN,
                magnitude_high: f64::NAN,
                confidence: 1.0,
                since_s: t,
            })
        } else {
            None
        }
    }

    /// The state to persist.
    pub(crate) fn state(&self) -> DecisionState {
        DecisionState {
            tell_tale: self.tell_tale,
            finding: self.latched,
            all_four_since_s: self.all_four_since_s.unwrap_or(f64::NAN),
            load: self.load.state(),
        }
    }

    /// Restores [`state`](Self::state).
    pub(crate) fn set_state(&mut self, s: DecisionState) {
        self.tell_tale = s.tell_tale;
        self.latched = s.finding;
        self.all_four_since_s = s.all_four_since_s.is_finite().then_some(s.all_four_since_s);
        self.load.set_state(s.load);
    }
}
