//! Running detectors over simulated drives, for acceptance tests and evaluations.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use itpms_core::{Detector, RoadClass, VehicleContext, WheelSet};

use crate::SimError;
use crate::cycle::Cycle;
use crate::sim::{SimConfig, Simulator};

/// What one drive gave a detector's own decision.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The first time at or after `from_s` the decision named wheels, and which.
    pub first_alarm: Option<(f64, WheelSet)>,
    /// The wheels named at the end of the drive.
    pub final_alarm: WheelSet,
    /// Driving time of the drive, s.
    pub driving_s: f64,
}

/// Runs `detector` over the drive `cfg`, with an empty context. `alarm` reads the detector's
/// own decision after every tick. The detector is reset whenever the drive's ground truth says
/// the driver pressed reset (re-inflation or tyre change); the detector never sees the truth
/// otherwise.
pub fn run_detector<D: Detector>(
    cfg: SimConfig,
    detector: &mut D,
    alarm: impl Fn(&D) -> WheelSet,
    from_s: f64,
) -> Result<Outcome, SimError> {
    let mut sim = Simulator::new(cfg)?;
    let ctx = VehicleContext::default();
    let mut first_alarm = None;
    let mut driving_s = 0.0;
    while let Some(tick) = sim.next_tick()? {
        if tick.truth.reset {
            detector.reset();
        }
        let _ = detector.update(&tick.sample, &ctx);
        driving_s = tick.truth.driving_time_s;
        if first_alarm.is_none() && tick.sample.time_s >= from_s {
            let set = alarm(detector);
            if !set.is_empty() {
                first_alarm = Some((tick.sample.time_s, set));
            }
        }
    }
    Ok(Outcome {
        first_alarm,
        final_alarm: alarm(detector),
        driving_s,
    })
}

/// Maps `f` over `items` on every core; the results come back in order.
pub fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let next = AtomicUsize::new(0);
    let results: Vec<Mutex<Option<R>>> = items.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    if let Some(slot) = results.get(i)
                        && let Ok(mut guard) = slot.lock()
                    {
                        *guard = Some(r);
                    }
                }
            });
        }
    });
    results
        .into_iter()
        .filter_map(|m| m.into_inner().ok().flatten())
        .collect()
}

/// Scores fault runs: the share detected within `limit_s` after `fault_done_s` (the end of
/// the deflation) whose alarm set at the end of the run (the runs end at the limit) is exactly
/// the deflated set, with no alarm before `fault_start_s`; the sorted detection delays of
/// those; and the number of runs that alarmed before the fault started (false alarms).
pub fn score(
    out: &[Outcome],
    truth: &[WheelSet],
    fault_start_s: f64,
    fault_done_s: f64,
    limit_s: f64,
) -> (f64, Vec<f64>, usize) {
    let mut ok = 0;
    let mut delays = Vec::new();
    let mut early = 0;
    for (o, t) in out.iter().zip(truth) {
        if let Some((at, _)) = o.first_alarm {
            if at < fault_start_s {
                early += 1;
                continue;
            }
            let delay = at - fault_done_s;
            if delay <= limit_s && o.final_alarm == *t {
                ok += 1;
                delays.push(delay.max(0.0));
            }
        }
    }
    delays.sort_by(f64::total_cmp);
    (ok as f64 / out.len().max(1) as f64, delays, early)
}

/// The fault-free suite: 25 drives of 2 h (50 h) over every cycle, with passengers and
/// luggage added and taken out at stops (up to 150 kg on the rear seats), a tyre change on all
/// four followed by a reset, and a 10 min ignition-off.
pub fn fault_free_hours() -> Vec<SimConfig> {
    let cycles = [
        Cycle::Mixed,
        Cycle::Regulation,
        Cycle::Mountain,
        Cycle::Winter,
        Cycle::Urban,
        Cycle::Rural,
        Cycle::Motorway,
    ];
    (0..25)
        .map(|i| {
            let cycle = cycles
                .get(i % cycles.len())
                .copied()
                .unwrap_or(Cycle::Mixed);
            let mut cfg = SimConfig::new(cycle, 7200.0, 5000 + i as u64);
            let events: &[&str] = match i % 5 {
                0 => &[
                    "load:+75kg:rear@1800s",
                    "load:+75kg:front@3600s",
                    "load:-75kg:rear@5400s",
                ],
                1 => &["load:+40kg:trunk@2400s", "load:+75kg:rear@4000s"],
                2 => &["tyre-change:all@3000s"],
                3 => &["load:+150kg:rear@2000s", "load:-150kg:rear@5000s"],
                _ => &["ignition-off@3600s/10min"],
            };
            for e in events {
                if let Ok(f) = e.parse() {
                    cfg.faults.push(f);
                }
            }
            cfg
        })
        .collect()
}

/// Hours in one soak run.
pub const SOAK_RUN_S: f64 = 7200.0;

/// The soak's event sets on the default car, in kilograms as its tests were written.
const SOAK_EVENTS: [(&str, &[&str]); 8] = [
    ("none", &[]),
    (
        "passengers",
        &[
            "load:+75kg:rear@1800s",
            "load:+75kg:front@3600s",
            "load:-75kg:rear@5400s",
        ],
    ),
    (
        "luggage",
        &["load:+40kg:trunk@1200s", "load:+60kg:trunk@4000s"],
    ),
    ("overload", &["load:+400kg:center@1500s"]),
    (
        "trailer",
        &["trailer:+1200kg@1800s", "trailer:-1200kg@5400s"],
    ),
    ("tyre change", &["tyre-change:all@3000s"]),
    ("reset", &["reset@2400s"]),
    ("ignition-off", &["ignition-off@3600s/10min"]),
];

/// Run `i` of a soak: its cycle, one of `events` and, one run in four, a single road class.
fn soak_run(i: usize, seed: u64, events: &[(String, Vec<String>)]) -> (String, SimConfig) {
    let cycles = Cycle::ALL;
    let classes = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
    ];
    let cycle = cycles
        .get(i % cycles.len())
        .copied()
        .unwrap_or(Cycle::Mixed);
    let (name, specs) = events
        .get((i / cycles.len()) % events.len().max(1))
        .map_or(("none", &[][..]), |(n, s)| (n.as_str(), s.as_slice()));
    let mut cfg = SimConfig::new(cycle, SOAK_RUN_S, seed);
    cfg.faults = specs.iter().filter_map(|e| e.parse().ok()).collect();
    let road = (i % 4 == 3).then(|| classes.get((i / 4) % classes.len()).copied());
    cfg.road_class = road.flatten();
    let label = match cfg.road_class {
        Some(c) => format!("{cycle:?}, {name}, road {c:?}"),
        None => format!("{cycle:?}, {name}"),
    };
    (label.to_lowercase(), cfg)
}

fn owned(events: &[(&str, &[&str])]) -> Vec<(String, Vec<String>)> {
    events
        .iter()
        .map(|(n, s)| (n.to_string(), s.iter().map(|e| e.to_string()).collect()))
        .collect()
}

/// The fault-free soak: `hours` of driving (rounded up to whole 2 h runs) over every drive
/// cycle, under the events a car meets (passengers and luggage added and taken off at stops,
/// an overload, a trailer, a tyre change with reset, a reset, ignition-off), one run in four
/// on a single ISO 8608 road class from A to E instead of the cycle's mix; the off-protocol
/// driving the regulations' tests leave out is in it (winter friction, rough roads, mountain
/// bends and braking, urban speeds below 30 km/h, towing, overload). Each run comes with the
/// name of its cycle and of its events.
pub fn soak_hours(hours: f64) -> Vec<(String, SimConfig)> {
    let events = owned(&SOAK_EVENTS);
    let runs = (hours * 3600.0 / SOAK_RUN_S).ceil().max(0.0) as usize;
    (0..runs)
        .map(|i| soak_run(i, 900_000 + i as u64, &events))
        .collect()
}

/// The soak's event sets scaled to a car of `curb_mass_kg`: passengers of 75 kg and
/// luggage as on every car; an overload of half the curb mass at the centre; a front-heavy
/// payload of a quarter of it on the front axle (the driver's and front passenger's side of
/// a van, a load in the footwells); a heavy boot of a fifth of it behind the rear axle; a
/// braked trailer of 0.75 of it (a car's towing limit is about its own mass), all rounded
/// to 5 kg.
pub fn scaled_soak_events(curb_mass_kg: f64) -> Vec<(String, Vec<String>)> {
    let kg = |share: f64| ((curb_mass_kg * share / 5.0).round() * 5.0) as i64;
    let (half, quarter, fifth, trailer) = (kg(0.5), kg(0.25), kg(0.2), kg(0.75));
    let mut events = owned(&SOAK_EVENTS);
    for (name, specs) in &mut events {
        match name.as_str() {
            "overload" => *specs = vec![format!("load:+{half}kg:center@1500s")],
            "trailer" => {
                *specs = vec![
                    format!("trailer:+{trailer}kg@1800s"),
                    format!("trailer:-{trailer}kg@5400s"),
                ]
            }
            _ => {}
        }
    }
    events.push((
        "front payload".into(),
        vec![
            format!("load:+{quarter}kg:front@1500s"),
            format!("load:-{quarter}kg:front@4800s"),
        ],
    ));
    events.push((
        "heavy boot".into(),
        vec![format!("load:+{fifth}kg:trunk@1200s")],
    ));
    events
}

/// The soak spread over a fleet: `hours` of driving (whole 2 h runs), run `i` on vehicle
/// `(11 i + i / 81) mod n` (every vehicle every `n` runs, shifted each 81 runs so that each
/// meets every cycle and event set), with the event sets scaled to its curb mass
/// ([`scaled_soak_events`]). Each run comes with its label and the index of its vehicle.
pub fn fleet_soak_hours(
    hours: f64,
    vehicles: &[itpms_core::VehicleDescription],
) -> Vec<(String, usize, SimConfig)> {
    let n = vehicles.len();
    if n == 0 {
        return Vec::new();
    }
    let runs = (hours * 3600.0 / SOAK_RUN_S).ceil().max(0.0) as usize;
    (0..runs)
        .filter_map(|i| {
            let v = (11 * i + i / 81) % n;
            let vehicle = vehicles.get(v)?;
            let events = scaled_soak_events(vehicle.curb_mass_kg);
            let (label, mut cfg) = soak_run(i, 1_900_000 + i as u64, &events);
            cfg.vehicle = vehicle.clone();
            Some((label, v, cfg))
        })
        .collect()
}

/// The road-input acceptance suite of the model-based detectors: the default car with its
/// road-preview sensor, a tyre losing 30 % of its vertical stiffness on one corner
/// ([`road_input::TYRE_STIFFNESS_LOSS_AT_S`], over [`road_input::TYRE_STIFFNESS_LOSS_RAMP_S`])
/// on urban, rough, mountain
/// and winter roads (classes B-D), each corner in turn.
pub mod road_input {
    use itpms_core::{Wheel, WheelSet};

    use crate::cycle::Cycle;
    use crate::faults::{Fault, FaultKind};
    use crate::sim::SimConfig;
    use itpms_core::RoadClass;

    /// When the tyre starts losing air, s.
    pub const TYRE_STIFFNESS_LOSS_AT_S: f64 = 1800.0;
    /// Over how long, s.
    pub const TYRE_STIFFNESS_LOSS_RAMP_S: f64 = 60.0;
    /// Detection limit after the loss, s.
    pub const LIMIT_S: f64 = 600.0;

    /// A description off the simulated car's, for describing the car to a model-based
    /// detector wrongly: springs +20 %, dampers -20 %, tyres -10 %, the masses +15 % (a
    /// vehicle line's spread and a description taken from a sister model). Each corner is
    /// then the default corner with those changes.
    pub fn vehicle_off_the_car() -> itpms_core::VehicleDescription {
        let n = itpms_core::VehicleDescription::default();
        let axle = |a: &itpms_core::AxleDescription| itpms_core::AxleDescription {
            unsprung_mass_kg: a.unsprung_mass_kg * 1.15,
            spring_n_per_m: a.spring_n_per_m * 1.2,
            damper_ns_per_m: a.damper_ns_per_m * 0.8,
            ..a.clone()
        };
        itpms_core::VehicleDescription {
            curb_mass_kg: n.curb_mass_kg * 1.15,
            front: axle(&n.front),
            rear: axle(&n.rear),
            tyre: itpms_core::TyreDescription {
                stiffness_at_placard_n_per_m: Some(
                    n.tyre(itpms_core::Axle::Front).reference_stiffness_n_per_m * 0.9,
                ),
                ..n.tyre.clone()
            },
            ..n
        }
    }

    /// `cfg` with the road-preview sensor fitted.
    pub fn with_road_input(mut cfg: SimConfig) -> SimConfig {
        cfg.vehicle.sensors.road_preview = true;
        cfg
    }

    /// The air loss that takes `stiffness_loss` of a tyre's vertical stiffness: with
    /// `kt = kt_ref (c + (1 - c) p / p_ref)`, `p` must fall by `stiffness_loss / (1 - c)`.
    pub fn air_loss_for_stiffness_loss(cfg: &SimConfig, stiffness_loss: f64) -> f64 {
        stiffness_loss / (1.0 - cfg.vehicle.tyre(itpms_core::Axle::Front).carcass_fraction)
    }

    /// Run `i` of the tyre-stiffness suite and the wheel that loses stiffness.
    pub fn tyre_stiffness_run(i: usize) -> (SimConfig, WheelSet) {
        let cycles = [Cycle::Urban, Cycle::Rough, Cycle::Mountain, Cycle::Winter];
        let cycle = cycles
            .get(i % cycles.len())
            .copied()
            .unwrap_or(Cycle::Urban);
        let wheel = Wheel::ALL.get(i % 4).copied().unwrap_or(Wheel::FL);
        let cfg = with_road_input(SimConfig::new(
            cycle,
            TYRE_STIFFNESS_LOSS_AT_S + TYRE_STIFFNESS_LOSS_RAMP_S + LIMIT_S,
            700 + i as u64,
        ));
        let fraction = air_loss_for_stiffness_loss(&cfg, 0.30);
        let set = WheelSet::EMPTY.with(wheel);
        let cfg = cfg.with_fault(Fault {
            kind: FaultKind::AirLoss {
                wheels: set,
                fraction,
                diffusion: false,
            },
            at_s: TYRE_STIFFNESS_LOSS_AT_S,
            duration_s: TYRE_STIFFNESS_LOSS_RAMP_S,
        });
        (cfg, set)
    }

    /// The first 20 h of [`super::fault_free_hours`] with the road-preview sensor fitted.
    pub fn fault_free_20_hours() -> Vec<SimConfig> {
        super::fault_free_hours()
            .into_iter()
            .take(10)
            .map(with_road_input)
            .collect()
    }

    /// Run `i` of the held-speed tyre-stiffness suite and the wheel that loses stiffness:
    /// the FMVSS 138 drive (held within 50-100 km/h) on a class B, C or D road throughout,
    /// each corner in turn; chassis accelerometers but no road input.
    pub fn held_speed_run(i: usize) -> (SimConfig, WheelSet) {
        let classes = [RoadClass::B, RoadClass::C, RoadClass::D];
        let (cfg, set) = tyre_stiffness_run(i);
        let mut held = SimConfig::new(Cycle::Fmvss138, cfg.duration_s, 900 + i as u64);
        held.road_class = classes.get(i % classes.len()).copied();
        held.faults = cfg.faults;
        (held, set)
    }

    /// Runs `make`'s detector over the 20 tyre-stiffness runs, prints the figures under
    /// `name`, and returns the share detected and isolated within [`LIMIT_S`] and the number
    /// of alarms before the loss.
    pub fn tyre_stiffness_suite<D: itpms_core::Detector>(
        name: &str,
        make: impl Fn() -> D + Sync,
        alarm: impl Fn(&D) -> WheelSet + Sync + Copy,
    ) -> (f64, usize) {
        let runs: Vec<(SimConfig, WheelSet)> = (0..20).map(tyre_stiffness_run).collect();
        stiffness_suite(
            &format!("{name}, class B-D roads (urban, rough, mountain, winter)"),
            &runs,
            make,
            alarm,
        )
    }

    /// [`tyre_stiffness_suite`] for detectors that need no road input: the same runs without
    /// the road-preview sensor, then the 20 [`held_speed_run`]s; returns the share detected
    /// and isolated within [`LIMIT_S`] over all 40 and the number of alarms before the loss.
    pub fn chassis_tyre_stiffness_suite<D: itpms_core::Detector>(
        name: &str,
        make: impl Fn() -> D + Sync,
        alarm: impl Fn(&D) -> WheelSet + Sync + Copy,
    ) -> (f64, usize) {
        let cycles: Vec<(SimConfig, WheelSet)> = (0..20)
            .map(|i| {
                let (mut cfg, set) = tyre_stiffness_run(i);
                cfg.vehicle.sensors.road_preview = false;
                (cfg, set)
            })
            .collect();
        let held: Vec<(SimConfig, WheelSet)> = (0..20).map(held_speed_run).collect();
        let (a, early_a) = stiffness_suite(
            &format!("{name}, class B-D roads (urban, rough, mountain, winter)"),
            &cycles,
            &make,
            alarm,
        );
        let (b, early_b) = stiffness_suite(
            &format!("{name}, class B, C or D road throughout at 50-100 km/h (FMVSS 138 drive)"),
            &held,
            &make,
            alarm,
        );
        (0.5 * (a + b), early_a + early_b)
    }

    fn stiffness_suite<D: itpms_core::Detector>(
        name: &str,
        runs: &[(SimConfig, WheelSet)],
        make: impl Fn() -> D + Sync,
        alarm: impl Fn(&D) -> WheelSet + Sync + Copy,
    ) -> (f64, usize) {
        let outcomes = super::par_map(runs, |(cfg, _)| {
            let mut d = make();
            super::run_detector(cfg.clone(), &mut d, alarm, 0.0).ok()
        });
        let outcomes: Vec<super::Outcome> = outcomes.into_iter().flatten().collect();
        let truth: Vec<WheelSet> = runs.iter().map(|r| r.1).collect();
        let (share, delays, early) = super::score(
            &outcomes,
            &truth,
            TYRE_STIFFNESS_LOSS_AT_S,
            TYRE_STIFFNESS_LOSS_AT_S + TYRE_STIFFNESS_LOSS_RAMP_S,
            LIMIT_S,
        );
        let mut onset: Vec<f64> = outcomes
            .iter()
            .filter_map(|o| o.first_alarm.map(|(t, _)| t - TYRE_STIFFNESS_LOSS_AT_S))
            .collect();
        onset.sort_by(f64::total_cmp);
        println!(
            "{name}, kt -30 % on one corner ({TYRE_STIFFNESS_LOSS_RAMP_S} s loss), {} runs: {:.0} % detected and isolated within {LIMIT_S} s of the loss (median {:.0} s after it ended; {:.0} s median, {:.0} s worst after it began), {early} alarms before it",
            outcomes.len(),
            share * 100.0,
            delays.get(delays.len() / 2).copied().unwrap_or(f64::NAN),
            onset.get(onset.len() / 2).copied().unwrap_or(f64::NAN),
            onset.last().copied().unwrap_or(f64::NAN),
        );
        (share, early)
    }

    /// Runs `make`'s detector over [`fault_free_20_hours`]; `alarm` reads its fault
    /// decisions and `describe` what it has to say at the end of each drive. Prints a line
    /// per drive and the count under `name`, and returns the number of drives with a false
    /// fault decision.
    pub fn fault_free_suite<D: itpms_core::Detector>(
        name: &str,
        make: impl Fn() -> D + Sync,
        alarm: impl Fn(&D) -> WheelSet + Sync + Copy,
        describe: impl Fn(&D) -> String + Sync,
    ) -> usize {
        free_suite(name, fault_free_20_hours(), make, alarm, describe)
    }

    /// [`fault_free_suite`] without the road-preview sensor, for detectors that need no
    /// road input.
    pub fn chassis_fault_free_suite<D: itpms_core::Detector>(
        name: &str,
        make: impl Fn() -> D + Sync,
        alarm: impl Fn(&D) -> WheelSet + Sync + Copy,
        describe: impl Fn(&D) -> String + Sync,
    ) -> usize {
        let runs = super::fault_free_hours().into_iter().take(10).collect();
        free_suite(name, runs, make, alarm, describe)
    }

    fn free_suite<D: itpms_core::Detector>(
        name: &str,
        runs: Vec<SimConfig>,
        make: impl Fn() -> D + Sync,
        alarm: impl Fn(&D) -> WheelSet + Sync + Copy,
        describe: impl Fn(&D) -> String + Sync,
    ) -> usize {
        let hours: f64 = runs.iter().map(|c| c.duration_s).sum::<f64>() / 3600.0;
        let outcomes = super::par_map(&runs, |cfg| {
            let mut d = make();
            let out = super::run_detector(cfg.clone(), &mut d, alarm, 0.0).ok();
            (out, describe(&d))
        });
        let mut false_alarms = 0;
        for (cfg, (o, what)) in runs.iter().zip(&outcomes) {
            let first = o.as_ref().and_then(|o| o.first_alarm);
            false_alarms += usize::from(first.is_some() || o.is_none());
            println!(
                "  {:?} seed {}: fault alarm {first:?}; {what}",
                cfg.cycle, cfg.seed
            );
        }
        println!(
            "{name}: {false_alarms} fault-free drives of {} ({hours:.0} h) with a false fault detection",
            runs.len()
        );
        false_alarms
    }

    #[cfg(test)]
    mod tests {
        #![allow(clippy::unwrap_used)]
        use super::*;
        use crate::sim::Simulator;

        /// The air loss really takes 30 % of the stiffness: the ground truth of one run.
        #[test]
        fn the_fault_takes_30_percent_of_the_stiffness() {
            let (cfg, set) = tyre_stiffness_run(0);
            let w = set.iter().next().unwrap();
            let other = Wheel::ALL.into_iter().find(|&o| o != w).unwrap();
            let mut sim = Simulator::new(cfg).unwrap();
            let (mut before, mut after) = (f64::NAN, f64::NAN);
            while let Some(tick) = sim.next_tick().unwrap() {
                let t = tick.sample.time_s;
                let kt = tick.truth.tyre_stiffness_n_per_m;
                if t < TYRE_STIFFNESS_LOSS_AT_S {
                    before = kt[w] / kt[other];
                } else if t > TYRE_STIFFNESS_LOSS_AT_S + TYRE_STIFFNESS_LOSS_RAMP_S + 1.0 {
                    after = kt[w] / kt[other];
                    break;
                }
            }
            let drop = 1.0 - after / before;
            assert!((drop - 0.30).abs() < 0.01, "{drop}");
        }
    }
}

#[cfg(test)]
mod soak_tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::faults::FaultKind;
    use crate::fleet::Fleet;

    /// The default car's soak is the one its figures were measured on.
    #[test]
    fn the_default_soak_keeps_its_runs() {
        let runs = soak_hours(20.0);
        assert_eq!(runs.len(), 10);
        assert_eq!(runs[0].1.seed, 900_000);
        assert_eq!(runs[3].0, "mountain, none, road a");
        let overload = soak_hours(60.0)
            .into_iter()
            .find(|(l, _)| l.contains("overload"))
            .unwrap();
        assert!(matches!(
            overload.1.faults[0].kind,
            FaultKind::Load(mass_kg, _) if mass_kg == 400.0
        ));
    }

    /// Over the fleet, every vehicle drives, meets most cycles and event sets, and its loads
    /// are its own: half its curb mass at most, a quarter on the front axle, a trailer of
    /// three quarters of it.
    #[test]
    fn the_fleet_soak_reaches_every_vehicle_with_its_own_loads() {
        let vehicles: Vec<_> = Fleet::standard()
            .variants()
            .into_iter()
            .map(|v| v.vehicle)
            .collect();
        let runs = fleet_soak_hours(2000.0, &vehicles);
        assert_eq!(runs.len(), 1000);
        for v in 0..vehicles.len() {
            let mine: Vec<_> = runs.iter().filter(|(_, i, _)| *i == v).collect();
            assert!(mine.len() >= 20, "vehicle {v}: {} runs", mine.len());
            let mut cycles: Vec<_> = mine.iter().map(|(_, _, c)| c.cycle).collect();
            cycles.dedup();
            cycles.sort_by_key(|c| format!("{c:?}"));
            cycles.dedup();
            assert!(cycles.len() >= 6, "vehicle {v}: cycles {cycles:?}");
            let mut events: Vec<&str> = mine
                .iter()
                .filter_map(|(l, _, _)| l.split(", ").nth(1))
                .collect();
            events.sort();
            events.dedup();
            assert!(events.len() >= 7, "vehicle {v}: events {events:?}");
        }
        for (label, i, cfg) in &runs {
            let curb = vehicles[*i].curb_mass_kg;
            assert_eq!(cfg.vehicle, vehicles[*i]);
            for f in &cfg.faults {
                match f.kind {
                    FaultKind::Load(mass_kg, _) => {
                        assert!(mass_kg.abs() <= 0.5 * curb + 2.5, "{label}: {mass_kg} kg")
                    }
                    FaultKind::Trailer(mass_kg) => {
                        assert!((mass_kg.abs() - 0.75 * curb).abs() <= 2.5, "{label}")
                    }
                    _ => {}
                }
            }
        }
        let front = runs
            .iter()
            .find(|(l, _, _)| l.contains("front payload"))
            .unwrap();
        let curb = vehicles[front.1].curb_mass_kg;
        assert!(front.2.faults.iter().any(|f| matches!(
            f.kind,
            FaultKind::Load(mass_kg, _) if (mass_kg - 0.25 * curb).abs() <= 2.5
        )));
    }
}
