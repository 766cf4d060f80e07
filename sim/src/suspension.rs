//! The suspension detectors' acceptance runs, shared by every detector of spring and damper
//! faults: the settings (urban and rural drives, rough roads of classes B to D), the fault
//! suite on every corner, the load events that must not read as a suspension fault, and the
//! first decision of a drive.

use itpms_core::{Detector, Hypothesis, RoadClass, VehicleContext, Wheel};

use crate::SimError;
use crate::cycle::Cycle;
use crate::harness::par_map;
use crate::sim::{SimConfig, Simulator};

/// When the suite's faults start, s: after a detector has learned on every setting.
pub const ONSET_S: f64 = 1500.0;
/// The suite's faults' ramp, s.
pub const RAMP_S: f64 = 60.0;
/// Driving time after the fault's ramp within which it must be found, s.
pub const LIMIT_S: f64 = 600.0;

/// The setting `i` (of five) of a scenario, driven with `seed` for `duration_s`: an urban
/// drive, a rural drive, and the mixed drive on a single road class B, C or D.
pub fn setting(i: usize, seed: u64, duration_s: f64) -> (&'static str, SimConfig) {
    let (name, cycle, class) = match i % 5 {
        0 => ("urban", Cycle::Urban, None),
        1 => ("rural", Cycle::Rural, None),
        2 => ("road B", Cycle::Mixed, Some(RoadClass::B)),
        3 => ("road C", Cycle::Mixed, Some(RoadClass::C)),
        _ => ("road D", Cycle::Mixed, Some(RoadClass::D)),
    };
    let mut cfg = SimConfig::new(cycle, duration_s, seed);
    cfg.road_class = class;
    (name, cfg)
}

/// A detector's first own spring, damper (or load) decision over a drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstAlarm {
    /// Simulated time, s.
    pub time_s: f64,
    /// Driving time, s.
    pub driving_s: f64,
    /// What it decided.
    pub hypothesis: Hypothesis,
    /// On which corner.
    pub wheel: Wheel,
}

/// One drive through a fresh detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveOutcome {
    /// The first decision of one of the hypotheses looked for.
    pub first: Option<FirstAlarm>,
    /// The driving time at the mark (the fault's onset), s.
    pub mark_driving_s: f64,
    /// Whether the detector had learned by the mark.
    pub learned_at_mark: bool,
}

/// Drives `cfg` through `detector` (reset when the drive's truth says the driver pressed
/// reset): the first decision of one of `kinds` that `alarm` reads from it, and the driving
/// time at `mark_s`. `learned` says whether the detector has learned.
pub fn drive<D: Detector>(
    cfg: SimConfig,
    mut detector: D,
    mark_s: f64,
    kinds: &[Hypothesis],
    alarm: impl Fn(&D, Hypothesis, Wheel) -> bool,
    learned: impl Fn(&D) -> bool,
) -> Result<DriveOutcome, SimError> {
    let mut sim = Simulator::new(cfg)?;
    let ctx = VehicleContext::default();
    let mut out = DriveOutcome {
        first: None,
        mark_driving_s: f64::NAN,
        learned_at_mark: false,
    };
    while let Some(tick) = sim.next_tick()? {
        if tick.truth.reset {
            detector.reset();
        }
        let _ = detector.update(&tick.sample, &ctx);
        let t = tick.sample.time_s;
        if out.mark_driving_s.is_nan() && t >= mark_s {
            out.mark_driving_s = tick.truth.driving_time_s;
            out.learned_at_mark = learned(&detector);
        }
        if out.first.is_none() {
            out.first = kinds.iter().find_map(|&h| {
                Wheel::ALL
                    .into_iter()
                    .find(|&w| alarm(&detector, h, w))
                    .map(|wheel| FirstAlarm {
                        time_s: t,
                        driving_s: tick.truth.driving_time_s,
                        hypothesis: h,
                        wheel,
                    })
            });
        }
    }
    Ok(out)
}

/// The fault suite's result.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteResult {
    /// Runs driven.
    pub runs: usize,
    /// Runs whose fault was found on the right corner as the right kind within `LIMIT_S` of
    /// driving after its ramp.
    pub found: usize,
    /// The found runs' delays (driving time from the fault's start), sorted, s.
    pub delays_s: Vec<f64>,
    /// Each miss, described.
    pub misses: Vec<String>,
}

impl SuiteResult {
    /// The share found.
    pub fn rate(&self) -> f64 {
        self.found as f64 / self.runs.max(1) as f64
    }

    /// One line: the share, the median and longest delay.
    pub fn summary(&self) -> String {
        let median = self
            .delays_s
            .get(self.delays_s.len() / 2)
            .copied()
            .unwrap_or(f64::NAN);
        let max = self.delays_s.last().copied().unwrap_or(f64::NAN);
        format!(
            "{:.1} % found and isolated within 10 min ({} of {} runs); median {median:.0} s, max {max:.0} s of driving after the fault began ({RAMP_S:.0} s ramp)",
            100.0 * self.rate(),
            self.found,
            self.runs
        )
    }
}

/// Spring `-spring_pct` and damper `-damper_pct` on each of `corners`, five settings each
/// (one seed per setting), each car from `prepare` (which sets its sensors) and each run
/// through `run` (a fresh detector's [`drive`] with its fault's onset as the mark).
pub fn fault_suite(
    corners: &[Wheel],
    spring_pct: f64,
    damper_pct: f64,
    prepare: impl Fn(&mut SimConfig),
    run: impl Fn(SimConfig) -> DriveOutcome + Sync,
) -> SuiteResult {
    let mut runs = Vec::new();
    for &w in corners {
        let c = Wheel::ALL.iter().position(|&x| x == w).unwrap_or(0);
        for (h, kind, pct) in [
            (Hypothesis::Spring, "spring", spring_pct),
            (Hypothesis::Damper, "damper", damper_pct),
        ] {
            for i in 0..5 {
                let seed =
                    7000 + 100 * c as u64 + 10 * u64::from(h == Hypothesis::Damper) + i as u64;
                let (name, mut cfg) = setting(i, seed, ONSET_S + RAMP_S + 2.0 * LIMIT_S + 600.0);
                prepare(&mut cfg);
                let spec = format!("{kind}:{w}:-{pct}%@{ONSET_S}s/{RAMP_S}s");
                match spec.parse() {
                    Ok(fault) => cfg.faults.push(fault),
                    Err(_) => continue,
                }
                runs.push((format!("{spec} {name} seed {seed}"), cfg, h, w));
            }
        }
    }
    let out = par_map(&runs, |(_, cfg, _, _)| run(cfg.clone()));
    let mut result = SuiteResult {
        runs: runs.len(),
        found: 0,
        delays_s: Vec::new(),
        misses: Vec::new(),
    };
    for ((label, _, h, w), o) in runs.iter().zip(&out) {
        let found = o.first.filter(|f| {
            f.time_s >= ONSET_S
                && f.hypothesis == *h
                && f.wheel == *w
                && f.driving_s - o.mark_driving_s <= RAMP_S + LIMIT_S
        });
        match found {
            Some(f) => {
                result.found += 1;
                result.delays_s.push(f.driving_s - o.mark_driving_s);
            }
            None => result.misses.push(format!(
                "{label}: {:?} (learned by the fault: {})",
                o.first, o.learned_at_mark
            )),
        }
    }
    result.delays_s.sort_by(f64::total_cmp);
    result
}

/// The load events: +300 kg in the trunk, passengers getting in and out, a trailer on and
/// off (each from 1500 s of a 4500 s drive).
pub const LOAD_EVENTS: [(&str, &[&str]); 3] = [
    ("+300 kg in the trunk", &["load:+300kg:trunk@1500s"]),
    (
        "passengers on and off",
        &[
            "load:+75kg:rear@1500s",
            "load:+75kg:front@2400s",
            "load:-75kg:rear@3300s",
        ],
    ),
    (
        "a trailer",
        &["trailer:+1200kg@1500s", "trailer:-1200kg@3600s"],
    ),
];

/// The load runs: each of [`LOAD_EVENTS`] on the five settings, 4500 s each, as
/// `(label, car)`.
pub fn load_runs() -> Vec<(String, SimConfig)> {
    let mut runs = Vec::new();
    for (e, (name, specs)) in LOAD_EVENTS.iter().enumerate() {
        for i in 0..5 {
            let (setting_name, mut cfg) = setting(i, 8000 + 10 * e as u64 + i as u64, 4500.0);
            cfg.faults = specs.iter().filter_map(|s| s.parse().ok()).collect();
            runs.push((format!("{name}, {setting_name}"), cfg));
        }
    }
    runs
}
