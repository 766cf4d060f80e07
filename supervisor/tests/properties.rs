//! Property tests of the supervisor's fusion and decision logic, with scripted detectors (a
//! mock detector that exists only in these tests).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_core::{
    ContextQuantity, Detector, Error, Evidence, Hypothesis, Magnitude, OperatingZone, PerWheel,
    Signal, SignalId, SignalSet, StateReader, StateWriter, Trapezoid, Unavailable, VehicleContext,
    VehicleSample, Wheel,
};
use itpms_supervisor::{
    BayesianParams, FusionConfig, HealthParams, MajorityVoteParams, Supervisor, SupervisorParams,
    WeightedSumParams,
};
use proptest::prelude::*;

/// A scripted detector: per wheel, evidence `gain * (w - 60) / 10` for `hypothesis` from the
/// wheel's own speed `w` (so it is mirror-equivariant), within a speed zone.
#[derive(Clone, Debug)]
struct Scripted {
    name: &'static str,
    gain: f64,
    hypothesis: Hypothesis,
    zone: OperatingZone,
    ticks: u64,
    load_excursion: Option<f64>,
    load_explained: Option<itpms_core::WheelSet>,
}

impl Scripted {
    fn new(name: &'static str, gain: f64, hypothesis: Hypothesis, speed: (f64, f64)) -> Self {
        let zone = OperatingZone::new().with_range(
            ContextQuantity::SpeedMps,
            Trapezoid::new(speed.0, speed.0 + 1.0, speed.1, speed.1 + 1.0).unwrap(),
        );
        Scripted {
            name,
            gain,
            hypothesis,
            zone,
            ticks: 0,
            load_excursion: None,
            load_explained: None,
        }
    }

    fn with_load_explained(mut self, wheels: itpms_core::WheelSet) -> Self {
        self.load_explained = Some(wheels);
        self
    }

    fn with_load_excursion(mut self, x: f64) -> Self {
        self.load_excursion = Some(x);
        self
    }
}

impl Detector for Scripted {
    fn name(&self) -> &str {
        self.name
    }
    fn version(&self) -> u32 {
        1
    }
    fn zone(&self) -> &OperatingZone {
        &self.zone
    }
    fn load_excursion(&self) -> Option<f64> {
        self.load_excursion
    }
    fn load_explained(&self) -> Option<itpms_core::WheelSet> {
        self.load_explained
    }
    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        self.ticks += 1;
        let mut e = Evidence::available(1.0);
        for w in Wheel::ALL {
            let Some(v) = sample.wheel_speed_radps[w].finite() else {
                return Evidence::unavailable(Unavailable::InvalidSignal(
                    itpms_core::SignalId::WheelSpeed,
                ));
            };
            e.add(w, self.hypothesis, self.gain * (v - 60.0) / 10.0);
            e.set_magnitude(
                w,
                self.hypothesis,
                Magnitude {
                    relative_change: -(v - 60.0) / 100.0,
                    sd: 0.05,
                },
            );
        }
        e
    }
    fn reset(&mut self) {
        self.ticks = 0;
    }
    fn snapshot(&self, out: &mut Vec<u8>) {
        StateWriter::new(out).u64(self.ticks);
    }
    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new(self.name, state);
        let t = r.u64()?;
        r.finish()?;
        self.ticks = t;
        Ok(())
    }
}

/// What an [`Unscripted`] detector says, whatever the wheels do.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Says {
    /// Nothing (available, no evidence).
    Nothing,
    /// Noise from its own generator, uniform in [-0.5, 0.5) per wheel.
    Noise,
    /// Evidence against a deflation on every wheel, in [-1, 0).
    Against,
}

/// A detector whose evidence carries no information about the wheels.
#[derive(Clone, Debug)]
struct Unscripted {
    says: Says,
    state: u64,
    zone: OperatingZone,
}

impl Unscripted {
    fn new(says: Says, seed: u64) -> Self {
        Unscripted {
            says,
            state: seed | 1,
            zone: OperatingZone::new(),
        }
    }

    fn uniform(&mut self) -> f64 {
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        (self.state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

impl Detector for Unscripted {
    fn name(&self) -> &str {
        "unscripted"
    }
    fn version(&self) -> u32 {
        1
    }
    fn zone(&self) -> &OperatingZone {
        &self.zone
    }
    fn update(&mut self, _sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let mut e = Evidence::available(1.0);
        for w in Wheel::ALL {
            let x = match self.says {
                Says::Nothing => continue,
                Says::Noise => self.uniform(),
                Says::Against => self.uniform() - 0.5,
            };
            e.add(w, Hypothesis::Deflation, x);
        }
        e
    }
    fn reset(&mut self) {}
    fn snapshot(&self, out: &mut Vec<u8>) {
        StateWriter::new(out).u64(self.state);
    }
    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("unscripted", state);
        let s = r.u64()?;
        r.finish()?;
        self.state = s;
        Ok(())
    }
}

fn rules() -> Vec<FusionConfig> {
    vec![
        FusionConfig::WeightedSum(WeightedSumParams::default()),
        FusionConfig::MajorityVote(MajorityVoteParams::default()),
        FusionConfig::Bayesian(BayesianParams::default()),
    ]
}

/// The scripted detectors read their script from the wheel speeds, which need not be
/// plausible: the signal-health monitor (tested on its own) is off.
fn params(fusion: FusionConfig) -> SupervisorParams {
    SupervisorParams {
        fusion,
        health: HealthParams {
            enabled: false,
            ..HealthParams::default()
        },
        ..SupervisorParams::default()
    }
}

fn detectors() -> Vec<Box<dyn Detector>> {
    vec![
        Box::new(Scripted::new("a", 1.0, Hypothesis::Deflation, (5.0, 40.0))),
        Box::new(Scripted::new("b", 0.5, Hypothesis::Deflation, (10.0, 30.0))),
        Box::new(Scripted::new(
            "c",
            0.8,
            Hypothesis::LoadIncrease,
            (5.0, 40.0),
        )),
    ]
}

/// One tick of input: time step, four wheel speeds (rad/s, may be invalid).
type Tick = (f64, [Signal<f64>; 4]);

fn speed() -> impl Strategy<Value = Signal<f64>> {
    prop_oneof![
        8 => (40.0..90.0f64).prop_map(Signal::Valid),
        1 => Just(Signal::Valid(f64::NAN)),
        1 => Just(Signal::Invalid),
        1 => any::<f64>().prop_map(Signal::Valid),
    ]
}

fn ticks() -> impl Strategy<Value = Vec<Tick>> {
    prop::collection::vec(
        (
            prop_oneof![9 => Just(0.1), 1 => -1.0..20.0f64],
            prop::array::uniform4(speed()),
        ),
        1..300,
    )
}

fn sample(t: f64, speeds: [Signal<f64>; 4]) -> VehicleSample<'static> {
    VehicleSample {
        time_s: t,
        wheel_speed_radps: PerWheel::from_array(speeds),
        ..VehicleSample::default()
    }
}

/// Tell-tale, finding (kind, wheels) and flattened belief after one tick.
type Output = (bool, Option<(itpms_core::FaultKind, u8)>, Vec<f64>);

/// Runs `ticks` through `s`, returning the output after each tick.
fn run(s: &mut Supervisor, ticks: &[Tick]) -> Vec<Output> {
    let mut t = 0.0;
    ticks
        .iter()
        .map(|(dt, speeds)| {
            t += dt;
            let d = s.update(&sample(t, *speeds)).clone();
            let belief = s.fusion().belief();
            let flat: Vec<f64> = Wheel::ALL
                .iter()
                .flat_map(|&w| Hypothesis::ALL.map(|h| belief[w][h]))
                .collect();
            (
                d.tell_tale,
                d.finding.map(|f| (f.kind, f.wheels.bits())),
                flat,
            )
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn weights_are_in_the_unit_interval_and_nothing_is_nan(ticks in ticks()) {
        for rule in rules() {
            let mut s = Supervisor::new(params(rule), detectors()).unwrap();
            let mut t = 0.0;
            for (dt, speeds) in &ticks {
                t += dt;
                let d = s.update(&sample(t, *speeds));
                for c in &d.contributions {
                    prop_assert!((0.0..=1.0).contains(&c.weight));
                    prop_assert!((0.0..=1.0).contains(&c.membership));
                    prop_assert!((0.0..=1.0).contains(&c.quality));
                    prop_assert!(c.evidence.is_finite() && c.evidence >= 0.0);
                }
                if let Some(f) = d.finding {
                    prop_assert!((0.0..=1.0).contains(&f.confidence));
                    prop_assert!(!f.since_s.is_nan() || !t.is_finite());
                }
                let b = s.fusion().belief();
                prop_assert!(b.iter().all(|(_, h)| h.0.iter().all(|x| x.is_finite() && *x >= 0.0)));
            }
        }
    }

    #[test]
    fn a_detector_outside_its_zone_changes_nothing(ticks in ticks()) {
        for rule in rules() {
            let mut with = detectors();
            // It needs GPS speed, which these samples never carry.
            let mut outside = Scripted::new("outside", 5.0, Hypothesis::Deflation, (0.0, 1e9));
            outside.zone = outside.zone.requiring(SignalSet::of(&[SignalId::GpsSpeed]));
            with.push(Box::new(outside));
            let mut a = Supervisor::new(params(rule), detectors()).unwrap();
            let mut b = Supervisor::new(params(rule), with).unwrap();
            let ra = run(&mut a, &ticks);
            let rb = run(&mut b, &ticks);
            prop_assert_eq!(ra, rb);
        }
    }

    #[test]
    fn detector_order_does_not_matter(ticks in ticks()) {
        for rule in rules() {
            let mut reversed = detectors();
            reversed.reverse();
            let mut a = Supervisor::new(params(rule), detectors()).unwrap();
            let mut b = Supervisor::new(params(rule), reversed).unwrap();
            prop_assert_eq!(run(&mut a, &ticks), run(&mut b, &ticks));
        }
    }

    #[test]
    fn mirroring_the_wheels_mirrors_the_diagnosis(ticks in ticks()) {
        for rule in rules() {
            let mut a = Supervisor::new(params(rule), detectors()).unwrap();
            let mut b = Supervisor::new(params(rule), detectors()).unwrap();
            let mut t = 0.0;
            for (dt, speeds) in &ticks {
                t += dt;
                let s = sample(t, *speeds);
                let da = a.update(&s).clone();
                let db = b.update(&s.mirrored_left_right()).clone();
                prop_assert_eq!(da.tell_tale, db.tell_tale);
                prop_assert_eq!(
                    da.finding.map(|f| (f.kind, f.wheels.mirrored_left_right())),
                    db.finding.map(|f| (f.kind, f.wheels))
                );
                let (ba, bb) = (a.fusion().belief(), b.fusion().belief());
                prop_assert_eq!(ba.mirrored_left_right(), *bb);
            }
        }
    }

    #[test]
    fn more_fault_evidence_never_lowers_the_belief(ticks in ticks()) {
        for rule in rules() {
            let mut with = detectors();
            with.push(Box::new(Scripted::new("extra", 0.3, Hypothesis::Deflation, (0.0, 500.0))));
            let mut a = Supervisor::new(params(rule), detectors()).unwrap();
            let mut b = Supervisor::new(params(rule), with).unwrap();
            let mut t = 0.0;
            for (dt, speeds) in &ticks {
                t += dt;
                // The extra detector only ever adds positive deflation evidence: feed it
                // speeds above 60 rad/s by shifting every valid speed up.
                let up = speeds.map(|s| match s {
                    Signal::Valid(v) if v.is_finite() => Signal::Valid(v.max(60.0)),
                    other => other,
                });
                a.update(&sample(t, up));
                b.update(&sample(t, up));
                for w in Wheel::ALL {
                    let (x, y) = (a.fusion().belief()[w][Hypothesis::Deflation], b.fusion().belief()[w][Hypothesis::Deflation]);
                    prop_assert!(y >= x, "{x} > {y}");
                }
            }
        }
    }

    #[test]
    fn a_detector_without_information_never_delays_the_lamp(ticks in ticks(), seed in any::<u64>()) {
        for rule in rules() {
            // Zero evidence, or noise that does not depend on the wheels at all (not for
            // the Bayesian rule, whose one posterior noise against a fault can hold back).
            let bayesian = matches!(rule, FusionConfig::Bayesian(_));
            for says in [Says::Nothing, Says::Noise].into_iter().filter(|&s| !(s == Says::Noise && bayesian)) {
                let mut with = detectors();
                with.push(Box::new(Unscripted::new(says, seed)));
                let mut a = Supervisor::new(params(rule), detectors()).unwrap();
                let mut b = Supervisor::new(params(rule), with).unwrap();
                let (ra, rb) = (run(&mut a, &ticks), run(&mut b, &ticks));
                let first = |r: &[Output]| r.iter().position(|o| o.0);
                if let Some(at) = first(&ra) {
                    prop_assert!(first(&rb).is_some_and(|bt| bt <= at), "{rule:?} {says:?}");
                }
                if says == Says::Nothing {
                    prop_assert_eq!(
                        ra.iter().map(|o| (o.0, o.1)).collect::<Vec<_>>(),
                        rb.iter().map(|o| (o.0, o.1)).collect::<Vec<_>>()
                    );
                }
            }
        }
    }

    #[test]
    fn a_detector_against_the_fault_does_not_delay_the_others(ticks in ticks(), seed in any::<u64>()) {
        // The weighted sum (default) and the vote: a detector's evidence against a fault
        // cancels only its own. (The Bayesian rule sums every increment into one
        // posterior: there a detector that cannot see a fault holds back one that can.)
        for rule in [
            FusionConfig::WeightedSum(WeightedSumParams::default()),
            FusionConfig::MajorityVote(MajorityVoteParams::default()),
        ] {
            let mut with = detectors();
            with.push(Box::new(Unscripted::new(Says::Against, seed)));
            let mut a = Supervisor::new(params(rule), detectors()).unwrap();
            let mut b = Supervisor::new(params(rule), with).unwrap();
            let (ra, rb) = (run(&mut a, &ticks), run(&mut b, &ticks));
            let lamp = |r: &[Output]| r.iter().map(|o| o.0).collect::<Vec<_>>();
            prop_assert_eq!(lamp(&ra), lamp(&rb), "{:?}", rule);
        }
    }

    #[test]
    fn a_copy_of_a_detector_adds_its_own_evidence_once_more_and_no_more(ticks in ticks()) {
        // The weighted sum treats its detectors as independent witnesses: the same method
        // under a second name (the configuration refuses a repeated type, the supervisor a
        // repeated name) adds its own CUSUM once more, capped at `cap` times the level, and
        // never more than that.
        let params_ws = WeightedSumParams::default();
        let rule = FusionConfig::WeightedSum(params_ws);
        let mut with = detectors();
        with.push(Box::new(Scripted::new("a-copy", 1.0, Hypothesis::Deflation, (5.0, 40.0))));
        let mut one = Supervisor::new(params(rule), detectors()).unwrap();
        let mut two = Supervisor::new(params(rule), with).unwrap();
        let mut t = 0.0;
        let cap = params_ws.cap * params_ws.threshold;
        for (dt, speeds) in &ticks {
            t += dt;
            one.update(&sample(t, *speeds));
            two.update(&sample(t, *speeds));
            let own = one.detector_evidence(0).unwrap();
            for w in Wheel::ALL {
                let h = Hypothesis::Deflation;
                let (x, y) = (one.fusion().belief()[w][h], two.fusion().belief()[w][h]);
                let added = (y - x) * params_ws.threshold;
                prop_assert!(added >= -1e-9, "a copy lowered the belief: {x} -> {y}");
                prop_assert!(added <= own[w][h].min(cap) + 1e-9, "the copy added {added}, the original has {}", own[w][h]);
            }
            if one.diagnosis().tell_tale {
                prop_assert!(two.diagnosis().tell_tale);
            }
        }
    }

    #[test]
    fn the_lamp_never_goes_off_without_a_reset(ticks in ticks(), cycles in prop::collection::vec(any::<bool>(), 300)) {
        let mut s = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
        let mut t = 0.0;
        let mut lit = false;
        for ((dt, speeds), cycle) in ticks.iter().zip(&cycles) {
            t += dt;
            if *cycle && lit {
                // Ignition off and on: store and restore.
                let bytes = s.snapshot();
                s = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
                s.restore(&bytes).unwrap();
            }
            let d = s.update(&sample(t, *speeds));
            prop_assert!(!lit || d.tell_tale, "the lamp went off without a reset");
            lit = d.tell_tale;
        }
        s.reset();
        prop_assert!(!s.diagnosis().tell_tale);
    }

    #[test]
    fn snapshot_round_trip_is_exact(ticks in ticks(), more in ticks()) {
        for rule in rules() {
            let mut a = Supervisor::new(params(rule), detectors()).unwrap();
            run(&mut a, &ticks);
            let bytes = a.snapshot();
            let mut b = Supervisor::new(params(rule), detectors()).unwrap();
            b.restore(&bytes).unwrap();
            prop_assert_eq!(b.snapshot(), bytes.clone());
            // Both continue after a gap (the ignition was off): the same outputs.
            let shifted: Vec<Tick> = core::iter::once((100.0, [Signal::Valid(60.0); 4]))
                .chain(more.iter().copied())
                .collect();
            prop_assert_eq!(run(&mut a, &shifted), run(&mut b, &shifted));
            // A damaged byte is refused and changes nothing.
            let mut bad = bytes.clone();
            let i = bad.len() / 2;
            bad[i] ^= 0x40;
            let before = b.snapshot();
            prop_assert!(b.restore(&bad).is_err());
            prop_assert_eq!(b.snapshot(), before);
        }
    }
}

/// Each detector's own state bytes.
fn detector_states(s: &Supervisor) -> Vec<(String, Vec<u8>)> {
    s.detectors()
        .iter()
        .map(|d| {
            let mut b = Vec::new();
            d.snapshot(&mut b);
            (d.name().to_string(), b)
        })
        .collect()
}

#[test]
fn a_snapshot_of_other_detectors_restores_those_it_holds() {
    let mut a = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
    for k in 0..50 {
        a.update(&sample(0.01 * k as f64, [Signal::Valid(61.0); 4]));
    }
    let bytes = a.snapshot();
    let held = detector_states(&a);
    // Fewer detectors (one taken out of the configuration): the others come through.
    let mut fewer = Supervisor::new(
        SupervisorParams::default(),
        detectors().into_iter().take(2).collect(),
    )
    .unwrap();
    fewer.restore(&bytes).unwrap();
    assert_eq!(detector_states(&fewer), held[..2]);
    // Another order, and one more detector (added since): matched by name; the new one
    // starts afresh.
    let mut more = detectors();
    more.reverse();
    more.push(Box::new(Scripted::new(
        "d",
        1.0,
        Hypothesis::Spring,
        (5.0, 40.0),
    )));
    let mut other = Supervisor::new(params(FusionConfig::default()), more).unwrap();
    other.restore(&bytes).unwrap();
    let states = detector_states(&other);
    for (name, state) in &held {
        assert!(states.contains(&(name.clone(), state.clone())), "{name}");
    }
    let mut fresh = Vec::new();
    Scripted::new("d", 1.0, Hypothesis::Spring, (5.0, 40.0)).snapshot(&mut fresh);
    assert_eq!(states[3], ("d".to_string(), fresh));
    // None in common, or cut short: refused with a reason, nothing changed.
    let mut unrelated = Supervisor::new(
        params(FusionConfig::default()),
        vec![Box::new(Scripted::new(
            "x",
            1.0,
            Hypothesis::Deflation,
            (5.0, 40.0),
        ))],
    )
    .unwrap();
    let e = unrelated.restore(&bytes).unwrap_err().to_string();
    assert!(e.contains("none of this supervisor's detectors"), "{e}");
    let e = other.restore(&bytes[..10]).unwrap_err().to_string();
    assert!(e.contains("short") || e.contains("checksum"), "{e}");
    assert_eq!(detector_states(&other), states);
}

#[test]
fn duplicate_detector_names_are_an_error() {
    let mut d = detectors();
    d.push(Box::new(Scripted::new(
        "a",
        1.0,
        Hypothesis::Deflation,
        (0.0, 10.0),
    )));
    let e = Supervisor::new(params(FusionConfig::default()), d)
        .unwrap_err()
        .to_string();
    assert!(e.contains("share a name"), "{e}");
}

/// Evidence for all four wheels with load evidence beside it is a load change, not a
/// diffusion; without load evidence it is a diffusion after the confirmation time.
#[test]
fn all_four_with_load_evidence_is_a_load_change() {
    let fast = [Signal::Valid(80.0); 4];
    for (with_load, want) in [
        (true, itpms_core::FaultKind::LoadChange),
        (false, itpms_core::FaultKind::Diffusion),
    ] {
        let mut d: Vec<Box<dyn Detector>> = vec![Box::new(Scripted::new(
            "radius",
            1.0,
            Hypothesis::Deflation,
            (0.0, 100.0),
        ))];
        if with_load {
            d.push(Box::new(Scripted::new(
                "load",
                1.0,
                Hypothesis::LoadIncrease,
                (0.0, 100.0),
            )));
        }
        let mut s = Supervisor::new(params(FusionConfig::default()), d).unwrap();
        let mut t = 0.0;
        for _ in 0..4000 {
            t += 0.1;
            s.update(&sample(t, fast));
        }
        let f = s.diagnosis().finding.unwrap();
        assert_eq!(f.kind, want);
        assert_eq!(s.diagnosis().tell_tale, !with_load);
        // Magnitude: the scripted detectors say -(80 - 60)/100 = -0.2.
        if !with_load {
            assert!((f.magnitude + 0.2).abs() < 1e-12, "{}", f.magnitude);
        }
    }
}

/// After a door was opened at a standstill, one load-sensitive detector alone does not light
/// the lamp for a tyre; two that each see it do.
#[test]
fn after_a_door_event_a_tyre_needs_two_detectors() {
    for two in [false, true] {
        let mut d: Vec<Box<dyn Detector>> = vec![Box::new(Scripted::new(
            "radius",
            1.0,
            Hypothesis::Deflation,
            (5.0, 100.0),
        ))];
        if two {
            d.push(Box::new(Scripted::new(
                "spectrum",
                1.0,
                Hypothesis::Deflation,
                (5.0, 100.0),
            )));
        }
        let mut s = Supervisor::new(params(FusionConfig::default()), d).unwrap();
        let mut t = 0.0;
        let mut feed = |s: &mut Supervisor, speeds: [f64; 4], door: bool, n: usize| {
            for _ in 0..n {
                t += 0.1;
                s.update(&VehicleSample {
                    door_open: Signal::Valid(door),
                    ..sample(t, speeds.map(Signal::Valid))
                });
            }
        };
        // Drive, stop with a door open, drive on with the rear right turning faster.
        feed(&mut s, [60.0; 4], false, 100);
        feed(&mut s, [0.0; 4], true, 100);
        feed(&mut s, [60.0, 60.0, 60.0, 80.0], false, 600);
        assert_eq!(s.diagnosis().tell_tale, two, "two detectors: {two}");
    }
}

/// Drives 10 s, stops 10 s with a door open, then drives `ticks` of 0.1 s with the rear right
/// at `rr_speed`: when the first detector's own evidence on it reached `level`, and when the
/// tell-tale lit.
fn after_a_door_event(
    s: &mut Supervisor,
    rr_speed: f64,
    ticks: usize,
    level: f64,
) -> (Option<f64>, Option<f64>) {
    let (mut t, mut level_at, mut lit_at) = (0.0, None, None);
    for (speeds, door, n) in [
        ([60.0; 4], false, 100),
        ([0.0; 4], true, 100),
        ([60.0, 60.0, 60.0, rr_speed], false, ticks),
    ] {
        for _ in 0..n {
            t += 0.1;
            s.update(&VehicleSample {
                door_open: Signal::Valid(door),
                ..sample(t, speeds.map(Signal::Valid))
            });
            let own = s.detector_evidence(0).unwrap()[Wheel::RR][Hypothesis::Deflation];
            if own >= level && level_at.is_none() {
                level_at = Some(t);
            }
            if s.diagnosis().tell_tale && lit_at.is_none() {
                lit_at = Some(t);
            }
        }
    }
    (level_at, lit_at)
}

/// After a door event, a detector that declares how far its evidence goes without a fault
/// while a load change is possible decides a tyre alone, on the tick its own evidence
/// reaches the margin (3) times that share of the level, and not before; one that declares
/// a share beyond what it reaches, or none, does not.
#[test]
fn after_a_door_event_a_detector_with_a_declared_load_excursion_decides_alone_past_its_margin() {
    for excursion in [Some(0.5), Some(100.0), None] {
        let mut scripted = Scripted::new("spectrum", 1.0, Hypothesis::Deflation, (5.0, 100.0));
        if let Some(x) = excursion {
            scripted = scripted.with_load_excursion(x);
        }
        let mut s =
            Supervisor::new(params(FusionConfig::default()), vec![Box::new(scripted)]).unwrap();
        let (level_at, lit_at) =
            after_a_door_event(&mut s, 80.0, 600, 1.5 * itpms_core::DECISION_LEVEL);
        assert!(s.load_change_possible());
        match excursion {
            Some(x) if x < 1.0 => {
                assert!(level_at.is_some());
                assert_eq!(lit_at, level_at, "declared {x}");
            }
            _ => assert_eq!(lit_at, None, "declared {excursion:?}"),
        }
    }
}

/// Deflation evidence that began to build in the load-change period after a door event stays
/// suspect after that period (a radius that shrank with added mass stays shrunk): one
/// detector alone does not light the lamp for it, however long it lasts. Once that evidence
/// has gone, a new deflation seen by one detector does.
#[test]
fn evidence_that_began_with_a_load_change_stays_suspect_until_it_has_gone() {
    let d: Vec<Box<dyn Detector>> = vec![Box::new(Scripted::new(
        "radius",
        1.0,
        Hypothesis::Deflation,
        (5.0, 100.0),
    ))];
    let mut p = params(FusionConfig::default());
    p.decision.load_confirm_s = 30.0;
    let mut s = Supervisor::new(p, d).unwrap();
    let mut t = 0.0;
    let mut feed = |s: &mut Supervisor, speeds: [f64; 4], door: bool, seconds: f64| {
        let end = t + seconds;
        while t < end {
            t += 0.1;
            s.update(&VehicleSample {
                door_open: Signal::Valid(door),
                ..sample(t, speeds.map(Signal::Valid))
            });
        }
    };
    feed(&mut s, [60.0; 4], false, 10.0);
    feed(&mut s, [0.0; 4], true, 10.0);
    // The rear right's evidence starts at once and lasts ten times the period.
    feed(&mut s, [60.0, 60.0, 60.0, 62.0], false, 300.0);
    assert!(!s.diagnosis().tell_tale, "{:?}", s.diagnosis().finding);
    // It goes (the load is taken off on the move, say); then a tyre loses air.
    feed(&mut s, [58.0; 4], false, 400.0);
    assert!(!s.diagnosis().tell_tale);
    feed(&mut s, [60.0, 60.0, 60.0, 62.0], false, 120.0);
    let d = s.diagnosis();
    assert!(
        d.tell_tale,
        "a deflation after the period is seen by one detector"
    );
    assert_eq!(
        d.finding.unwrap().wheels,
        itpms_core::WheelSet::single(Wheel::RR)
    );
}

/// A detector that measures when its evidence arose decides a wheel alone while a load change
/// is possible once it reports that no load on board explains that wheel's deflation (a
/// radius that shrank without stepping at the stop), at the whole decision level; a wheel
/// it reports a load could explain stays suspect, as with a detector that cannot tell.
#[test]
fn a_deflation_a_detector_measures_no_load_explains_is_decided_alone() {
    use itpms_core::WheelSet;
    for (explained, lights) in [
        (WheelSet::ALL, false),
        (WheelSet::axle(itpms_core::Axle::Front), true),
    ] {
        let d: Vec<Box<dyn Detector>> = vec![Box::new(
            Scripted::new("radius", 1.0, Hypothesis::Deflation, (5.0, 100.0))
                .with_load_explained(explained),
        )];
        let mut s = Supervisor::new(params(FusionConfig::default()), d).unwrap();
        let (level_at, lit_at) = after_a_door_event(&mut s, 62.0, 3000, itpms_core::DECISION_LEVEL);
        assert!(s.load_change_possible(), "{explained:?}");
        if lights {
            assert!(level_at.is_some());
            // Within a tick of its own evidence reaching the level (the fused belief
            // decides on the same tick).
            assert!(
                lit_at.zip(level_at).is_some_and(|(l, e)| l - e < 0.15),
                "{lit_at:?} vs {level_at:?}"
            );
            assert_eq!(
                s.diagnosis().finding.map(|f| f.wheels),
                Some(WheelSet::single(Wheel::RR))
            );
        } else {
            assert_eq!(lit_at, None, "{explained:?}");
        }
    }
}

/// A wheel-speed sensor that stays invalid while the car drives lights the malfunction
/// indication after `malfunction_after_s` (with the signal-health monitor off: it would
/// light it after `sensor_fault_after_s`), and it goes off a minute after the signal
/// returns; learning or driving outside the zones is no malfunction.
#[test]
fn a_lasting_sensor_failure_lights_the_malfunction_indication() {
    let mut s = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
    let mut t = 0.0;
    let mut feed = |s: &mut Supervisor, fl: Signal<f64>, seconds: f64| {
        let mut lit_at = None;
        let end = t + seconds;
        while t < end {
            t += 0.1;
            let d = s.update(&VehicleSample {
                vehicle_speed_mps: Signal::Valid(20.0),
                ..sample(
                    t,
                    [
                        fl,
                        Signal::Valid(60.0),
                        Signal::Valid(60.0),
                        Signal::Valid(60.0),
                    ],
                )
            });
            if d.malfunction && lit_at.is_none() {
                lit_at = Some(t);
            }
        }
        (lit_at, s.diagnosis().malfunction)
    };
    // The clock starts at 0.
    let (lit, _) = feed(&mut s, Signal::Invalid, 900.0);
    let lit = lit.expect("malfunction lit");
    let after = itpms_supervisor::DecisionParams::default().malfunction_after_s;
    assert!((lit - after).abs() < 1.0, "{lit} vs {after}");
    assert_eq!(
        s.diagnosis().finding.unwrap().kind,
        itpms_core::FaultKind::Malfunction
    );
    let (_, on) = feed(&mut s, Signal::Valid(60.0), 30.0);
    assert!(on, "still on 30 s after the signal returned");
    let (_, on) = feed(&mut s, Signal::Valid(60.0), 60.0);
    assert!(!on, "off a minute after the signal returned");
}

/// One tick of steady driving at 20 m/s with every wheel speed valid, and the GPS speed if
/// `gps`.
fn driving(t: f64, gps: bool) -> VehicleSample<'static> {
    VehicleSample {
        vehicle_speed_mps: Signal::Valid(20.0),
        gps_speed_mps: if gps {
            Signal::Valid(20.0)
        } else {
            Signal::Invalid
        },
        ..sample(t, [Signal::Valid(60.0); 4])
    }
}

/// One tick of a parked car (every wheel speed valid at 0, the GPS speed missing).
fn parked(t: f64) -> VehicleSample<'static> {
    VehicleSample {
        vehicle_speed_mps: Signal::Valid(0.0),
        ..sample(t, [Signal::Valid(0.0); 4])
    }
}

/// Feeds ticks `step_s` apart from `*t` for `seconds`; returns when the malfunction
/// indication first lit (time), and whether it is lit at the end.
fn drive(
    s: &mut Supervisor,
    t: &mut f64,
    seconds: f64,
    step_s: f64,
    mut sample: impl FnMut(f64) -> VehicleSample<'static>,
) -> (Option<f64>, bool) {
    let mut lit_at = None;
    let end = *t + seconds;
    while *t < end - 1e-9 {
        *t += step_s;
        if s.update(&sample(*t)).malfunction && lit_at.is_none() {
            lit_at = Some(*t);
        }
    }
    (lit_at, s.diagnosis().malfunction)
}

/// A signal this car has given (here the GPS speed) that stays missing while driving lights
/// the malfunction indication after `signal_lost_after_s`, named by `lost_signals`, and it
/// goes off a minute after the signal is back; the seen signals are kept in the snapshot,
/// so a signal missing from the start of the next drive is seen too. A car that never gave
/// the signal is not faulty, and a parked car's missing signal does not count.
#[test]
fn a_signal_the_car_gives_that_stays_missing_lights_the_malfunction_indication() {
    let after = itpms_supervisor::DecisionParams::default().signal_lost_after_s;
    let gps = SignalSet::of(&[SignalId::GpsSpeed]);
    let mut s = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
    let mut t = 0.0;
    let (lit, _) = drive(&mut s, &mut t, 900.0, 0.1, |t| driving(t, false));
    assert_eq!(lit, None, "a car without GPS");
    assert!(!s.seen_signals().contains(SignalId::GpsSpeed));

    let mut s = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
    let mut t = 0.0;
    let (lit, _) = drive(&mut s, &mut t, 60.0, 0.1, |t| driving(t, true));
    assert_eq!(lit, None);
    // Parked with the signal gone: nothing counts.
    let (lit, _) = drive(&mut s, &mut t, 900.0, 0.1, parked);
    assert_eq!(lit, None, "parked");
    let start = t;
    let (lit, on) = drive(&mut s, &mut t, after + 60.0, 0.1, |t| driving(t, false));
    let lit = lit.expect("lit while the GPS is missing");
    assert!(
        (lit - start - after).abs() < 1.0,
        "lit {} s in",
        lit - start
    );
    assert!(on);
    assert_eq!(s.lost_signals(), gps);
    let d = s.diagnosis();
    assert_eq!(
        d.finding.map(|f| f.kind),
        Some(itpms_core::FaultKind::Malfunction)
    );
    // Back: off a minute later.
    let (_, on) = drive(&mut s, &mut t, 30.0, 0.1, |t| driving(t, true));
    assert!(on && s.lost_signals().is_empty());
    let (_, on) = drive(&mut s, &mut t, 40.0, 0.1, |t| driving(t, true));
    assert!(!on, "off a minute after the signal is back");

    // Parked, ignition off; next ignition cycle with the GPS gone from the start.
    drive(&mut s, &mut t, 10.0, 0.1, parked);
    let bytes = s.snapshot();
    let mut next = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
    next.restore(&bytes).unwrap();
    assert!(next.seen_signals().contains(SignalId::GpsSpeed));
    let start = t + 3600.0;
    let mut t = start;
    let (lit, on) = drive(&mut next, &mut t, after + 10.0, 0.1, |t| driving(t, false));
    let lit = lit.expect("a signal missing from the start of a drive");
    assert!(
        (lit - start - after).abs() < 1.0,
        "lit {} s in",
        lit - start
    );
    assert!(on && next.lost_signals() == gps);
}

/// A bus clock that jumps ahead, or falls behind, while driving lights the malfunction
/// indication after `sensor_fault_after_s` and keeps it lit until the jump is undone; a
/// gap while parked (an ignition off) is none, and a jump never undone is taken as a gap
/// after `clock_jump_forget_s`.
#[test]
fn a_bus_clock_that_jumps_lights_the_malfunction_indication_until_undone() {
    let p = itpms_supervisor::DecisionParams::default();
    let mut s = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
    let mut t = 0.0;
    let (lit, _) = drive(&mut s, &mut t, 120.0, 0.1, |t| driving(t, true));
    assert_eq!(lit, None);
    // Parked, ignition off for an hour: no fault.
    let (lit, _) = drive(&mut s, &mut t, 10.0, 0.1, parked);
    assert_eq!(lit, None);
    t += 3600.0;
    let (lit, _) = drive(&mut s, &mut t, 120.0, 0.1, |t| driving(t, true));
    assert_eq!(lit, None, "a gap while parked");
    // 10 min ahead while driving, then consistent.
    let true_time = t;
    let mut bus = t + 600.0;
    let (lit, on) = drive(&mut s, &mut bus, 600.0, 0.1, |t| driving(t, true));
    let lit = lit.expect("lit after the jump ahead") - (true_time + 600.0);
    assert!(
        (lit - p.sensor_fault_after_s).abs() < 1.0,
        "lit {lit} s after the jump"
    );
    assert!(on, "lit while the clock is ahead");
    // Back to the true timeline (600 s of driving later): lit until it has caught up (the
    // timestamps do not increase meanwhile), off a minute after.
    let mut t = true_time + 600.0;
    let (_, on) = drive(&mut s, &mut t, 590.0, 0.1, |t| driving(t, true));
    assert!(on, "lit while catching up");
    let (_, on) = drive(&mut s, &mut t, 20.0, 0.1, |t| driving(t, true));
    assert!(
        on,
        "the clock caught up 10 s ago: on until a minute of health"
    );
    let (_, on) = drive(&mut s, &mut t, 55.0, 0.1, |t| driving(t, true));
    assert!(!on, "off a minute after the clock caught up");
    // 1 min behind while driving: lit while it lasts.
    let mut bus = t - 60.0;
    let (lit, on) = drive(&mut s, &mut bus, 600.0, 0.1, |t| driving(t, true));
    assert!(lit.is_some() && on, "lit while the clock is behind");
    // A gap while driving that is never undone: taken as a gap in the end.
    let mut s = Supervisor::new(params(FusionConfig::default()), detectors()).unwrap();
    let mut t = 0.0;
    drive(&mut s, &mut t, 60.0, 0.1, |t| driving(t, true));
    t += 120.0;
    let (lit, on) = drive(&mut s, &mut t, p.clock_jump_forget_s - 10.0, 0.1, |t| {
        driving(t, true)
    });
    assert!(lit.is_some() && on, "lit after a 2 min gap while driving");
    let (_, on) = drive(&mut s, &mut t, 80.0, 0.1, |t| driving(t, true));
    assert!(!on, "forgotten after clock_jump_forget_s");
}
