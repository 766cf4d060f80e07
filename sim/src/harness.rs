//! Running detectors over simulated drives, for acceptance tests and evaluations.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use itpms_core::{Detector, VehicleContext, WheelSet};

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
