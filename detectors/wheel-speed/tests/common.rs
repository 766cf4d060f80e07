//! Shared harness: runs a detector over a simulated drive.
#![allow(
    dead_code,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing
)]

use itpms_core::{Detector, VehicleContext, WheelSet};
use itpms_sim::{SimConfig, Simulator};

/// What a run gave.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// First time the detector's own alarm was raised after `from_s`, with the set.
    pub first_alarm: Option<(f64, WheelSet)>,
    /// Alarm set at the end.
    pub final_alarm: WheelSet,
    /// Driving time of the run, s.
    pub driving_s: f64,
}

/// Runs `detector` over the drive; `alarm` reads the detector's own decision. The detector is
/// reset whenever the drive's ground truth says the driver pressed reset.
pub fn run<D: Detector>(
    cfg: SimConfig,
    detector: &mut D,
    alarm: impl Fn(&D) -> WheelSet,
    from_s: f64,
) -> Outcome {
    let mut sim = Simulator::new(cfg).unwrap();
    let ctx = VehicleContext::default();
    let mut first_alarm = None;
    let mut driving_s = 0.0;
    while let Some(tick) = sim.next_tick().unwrap() {
        if tick.truth.reset {
            detector.reset();
        }
        let _ = detector.update(&tick.sample, &ctx);
        driving_s = tick.truth.driving_time_s;
        if first_alarm.is_none() && tick.sample.time_s >= from_s {
            let a = alarm(detector);
            if !a.is_empty() {
                first_alarm = Some((tick.sample.time_s, a));
            }
        }
    }
    Outcome {
        first_alarm,
        final_alarm: alarm(detector),
        driving_s,
    }
}

/// Maps `f` over `items` on all cores (the results in order).
pub fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .max(1);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<R>>> =
        items.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    *results[i].lock().unwrap() = Some(r);
                }
            });
        }
    });
    results
        .into_iter()
        .map(|m| m.into_inner().unwrap().unwrap())
        .collect()
}
