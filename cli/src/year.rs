//! `itpms evaluate --suite year`: each fleet vehicle lives a simulated year of drives
//! (`itpms_sim::life`), with the supervisor stored in snapshot slots at every ignition off
//! and restored at the next start, as in a car.

use std::collections::BTreeMap;
use std::path::Path;

use itpms_core::{PerWheel, Wheel};
use itpms_detectors::{Config, Registry};
use itpms_replay::Ecu;
use itpms_sim::Stream;
use itpms_sim::fleet::Variant;
use itpms_sim::life::{Climate, Leak, Life, LifeParams, PlannedDrive};
use serde::Serialize;

use crate::fleet_cmd::progress;
use itpms_sim::harness::par_map;

/// The driving time within which the tell-tale must light after a tyre passes 20 % (UN R141
/// diffusion test: 60 min of driving), s.
const LIMIT_AFTER_20_S: f64 = 3600.0;

/// A lamp event: when, what was named, and the true losses then.
#[derive(Clone, Debug, Serialize)]
pub struct LampEvent {
    /// Days since the life began.
    pub t_days: f64,
    /// The wheels the finding named.
    pub wheels: Vec<String>,
    /// The finding's kind.
    pub kind: String,
    /// Each tyre's loss against its cold pressure at the last reset, %.
    pub true_loss_pct: BTreeMap<String, f64>,
    /// The finding's estimated loss and its 90 % interval (low, high), % (a loss is
    /// positive; null without an estimate).
    pub estimated_loss_pct: Option<[f64; 3]>,
    /// Whether every tyre was within 10 % of its reset pressure (a false alarm).
    pub false_alarm: bool,
    /// The detectors whose evidence was for the finding.
    pub contributors: Vec<String>,
    /// Each contributor's accumulated evidence for the finding (decided at
    /// `itpms_core::DECISION_LEVEL`, 12).
    pub evidence: BTreeMap<String, f64>,
    /// Driving hours since the last reset.
    pub since_reset_h: f64,
}

/// One vehicle's year.
#[derive(Clone, Debug, Serialize)]
pub struct YearVehicle {
    /// The fleet variant.
    pub variant: String,
    /// Drives.
    pub drives: u64,
    /// Driving hours.
    pub driving_h: f64,
    /// Simulated hours (the drives; the parking is a jump).
    pub simulated_h: f64,
    /// The lamp events.
    pub lamp_events: Vec<LampEvent>,
    /// Lamp events while every tyre was within 10 % of its reset pressure.
    pub false_alarms: usize,
    /// Losses missed: a tyre 25 % below its reset pressure with the lamp off, or 20 %
    /// below for more than the regulation's driving time.
    pub missed_losses: usize,
    /// Driving hours with the malfunction indication lit.
    pub malfunction_h: f64,
    /// Restores of the stored state that failed.
    pub restore_failures: usize,
    /// The largest loss of any tyre, against its reset pressure, with the lamp off, %.
    pub worst_unwarned_loss_pct: f64,
    /// The services done, by kind.
    pub services: BTreeMap<String, usize>,
}

/// The year of fleet variant `v`: its climate and leak drawn from `seed`.
pub fn life_params(v: &Variant, seed: u64, days: f64) -> LifeParams {
    let mut rng = Stream::new(seed, 77);
    let climate = [Climate::TEMPERATE, Climate::COLD, Climate::WARM]
        .get(v.number % 3)
        .copied()
        .unwrap_or(Climate::TEMPERATE);
    let winter_tyres =
        climate == Climate::COLD || (climate == Climate::TEMPERATE && v.number.is_multiple_of(2));
    let wheel = Wheel::ALL
        .get((rng.uniform(0.0, 4.0) as usize).min(3))
        .copied()
        .unwrap_or(Wheel::FL);
    LifeParams {
        vehicle: v.vehicle.clone(),
        seed,
        days,
        start_day_of_year: rng.uniform(0.0, 365.0).floor(),
        climate,
        diffusion_per_month: (0.01, 0.03),
        leak: Some(Leak {
            wheel,
            per_week: rng.uniform(0.03, 0.10),
            from_day: rng.uniform(0.2, 0.7) * days,
        }),
        winter_tyres,
        km_per_mm_driven: rng.uniform(8_000.0, 15_000.0) / 1.75,
    }
}

/// What the tyres are like at the start of `drive`, and whether the compact spare's corner
/// is the only one named (allowed: the spare is not the tyre reset).
fn judge(drive: &PlannedDrive, wheels: &[Wheel]) -> (PerWheel<f64>, bool) {
    let loss = drive.loss();
    let within = Wheel::ALL.into_iter().all(|w| loss[w] < 0.10);
    let only_spare = drive.spare.is_some() && wheels.iter().all(|w| Some(*w) == drive.spare);
    (loss, within && !only_spare)
}

/// Lives one vehicle's year, `config` describing the vehicle.
pub fn live(v: &Variant, config: &Config, params: LifeParams) -> Result<YearVehicle, String> {
    let mut ecu = Ecu::new(config.clone());
    let mut life = Life::new(params);
    let mut out = YearVehicle {
        variant: format!("{} ({})", v.number, v.segment),
        drives: 0,
        driving_h: 0.0,
        simulated_h: 0.0,
        lamp_events: Vec::new(),
        false_alarms: 0,
        missed_losses: 0,
        malfunction_h: 0.0,
        restore_failures: 0,
        worst_unwarned_loss_pct: 0.0,
        services: BTreeMap::new(),
    };
    // Driving time with a tyre past 20 % and the lamp off, s; whether this loss was counted.
    let mut past_20_s = 0.0;
    let mut since_reset_s = 0.0;
    let names = config
        .build(&Registry::builtin())
        .map_err(|e| e.to_string())?
        .detector_names();
    let mut missed_counted = false;
    let mut lit = false;
    while let Some(drive) = life.next_drive() {
        out.drives += 1;
        for s in &drive.service {
            *out.services.entry(s.name().to_string()).or_default() += 1;
        }
        let reset = drive.service.iter().any(|s| s.resets());
        if reset {
            past_20_s = 0.0;
            since_reset_s = 0.0;
            missed_counted = false;
        }
        let (loss, _) = judge(&drive, &[]);
        let worst = Wheel::ALL
            .into_iter()
            .map(|w| loss[w])
            .fold(0.0_f64, f64::max);
        // The lamp as it was at the last ignition off (a reset puts it out).
        let mut lamp_seen = lit && !reset;
        let mut last_driving = 0.0;
        let end = ecu
            .drive(drive.config.clone(), reset, |tick, supervisor| {
                let dt = tick.truth.driving_time_s - last_driving;
                last_driving = tick.truth.driving_time_s;
                let d = supervisor.diagnosis();
                if d.malfunction {
                    out.malfunction_h += dt / 3600.0;
                }
                if d.tell_tale && !lamp_seen {
                    lamp_seen = true;
                    let wheels: Vec<Wheel> = d
                        .finding
                        .map(|f| f.wheels.iter().collect())
                        .unwrap_or_default();
                    let (loss, false_alarm) = judge(&drive, &wheels);
                    out.false_alarms += usize::from(false_alarm);
                    out.lamp_events.push(LampEvent {
                        t_days: (drive.start_s + tick.truth.time_s) / 86_400.0,
                        wheels: itpms_replay::wheels_of(d),
                        kind: d.finding.map_or("none".into(), |f| f.kind.to_string()),
                        true_loss_pct: Wheel::ALL
                            .into_iter()
                            .map(|w| (w.to_string(), (100.0 * loss[w] * 10.0).round() / 10.0))
                            .collect(),
                        estimated_loss_pct: d.finding.and_then(|f| {
                            let pct = |x: f64| (-1000.0 * x).round() / 10.0;
                            let v = [
                                pct(f.magnitude),
                                pct(f.magnitude_high),
                                pct(f.magnitude_low),
                            ];
                            v.iter().all(|x| x.is_finite()).then_some(v)
                        }),
                        false_alarm,
                        contributors: itpms_replay::contributors(d, &names),
                        evidence: d
                            .contributions
                            .iter()
                            .filter(|c| c.evidence > 0.0)
                            .filter_map(|c| {
                                let e = (c.evidence * 100.0).round() / 100.0;
                                names.get(c.detector).map(|n| (n.clone(), e))
                            })
                            .collect(),
                        since_reset_h: (since_reset_s + tick.truth.driving_time_s) / 3600.0,
                    });
                }
                if !lamp_seen && worst >= 0.20 {
                    past_20_s += dt;
                }
            })
            .map_err(|e| e.to_string())?;
        if !lamp_seen {
            out.worst_unwarned_loss_pct = out.worst_unwarned_loss_pct.max(100.0 * worst);
            if !missed_counted && (worst >= 0.25 || past_20_s > LIMIT_AFTER_20_S) {
                out.missed_losses += 1;
                missed_counted = true;
            }
        }
        out.driving_h += end.driving_s / 3600.0;
        since_reset_s += end.driving_s;
        out.simulated_h += drive.config.duration_s / 3600.0;
        lit = end.supervisor.diagnosis().tell_tale;
        life.finish_drive(&drive, end.distance_m, end.temperature_rise_k, lit);
    }
    out.restore_failures = ecu.restore_failures();
    Ok(out)
}

/// Runs the year suite over `variants` (each with its configuration in `configs`), prints
/// the figures per vehicle and writes the JSON.
pub fn run(
    variants: &[Variant],
    configs: &[Config],
    days: f64,
    json: Option<&Path>,
) -> Result<(), String> {
    if !(days.is_finite() && days > 0.0) {
        return Err(format!("--days {days}: a number of days above 0"));
    }
    let bar = progress(variants.len(), "vehicle-years")?;
    let started = std::time::Instant::now();
    let jobs: Vec<(&Variant, &Config)> = variants.iter().zip(configs).collect();
    let results = par_map(&jobs, |&(v, config)| {
        let r = live(v, config, life_params(v, 90_000 + v.number as u64, days));
        bar.inc(1);
        r
    });
    bar.finish_and_clear();
    let vehicles: Vec<YearVehicle> = results.into_iter().collect::<Result<_, _>>()?;
    println!(
        "itpms evaluate --suite year: {} vehicles, {days:.0} days each, {:.0} s",
        vehicles.len(),
        started.elapsed().as_secs_f64()
    );
    println!(
        "  {:<22} {:>6} {:>9} {:>6} {:>6} {:>6} {:>8} {:>8}",
        "variant", "drives", "driving h", "lamps", "false", "missed", "worst %", "malf. h"
    );
    for v in &vehicles {
        println!(
            "  {:<22} {:>6} {:>9.1} {:>6} {:>6} {:>6} {:>8.1} {:>8.3}",
            v.variant,
            v.drives,
            v.driving_h,
            v.lamp_events.len(),
            v.false_alarms,
            v.missed_losses,
            v.worst_unwarned_loss_pct,
            v.malfunction_h
        );
        for e in &v.lamp_events {
            let losses: Vec<String> = e
                .true_loss_pct
                .iter()
                .map(|(w, l)| format!("{w} {l:.1}"))
                .collect();
            let estimate = e
                .estimated_loss_pct
                .map_or("no estimate".into(), |[v, lo, hi]| {
                    format!("estimated {v:.1} % ({lo:.1} to {hi:.1})")
                });
            println!(
                "      day {:6.1} ({:.1} h after the reset): {} {} by {}, {estimate} (true loss %: {}){}",
                e.t_days,
                e.since_reset_h,
                e.kind,
                e.wheels.join("+"),
                e.evidence
                    .iter()
                    .map(|(d, x)| format!("{d} {x:.2}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                losses.join(", "),
                if e.false_alarm { "  FALSE ALARM" } else { "" }
            );
        }
    }
    if let Some(path) = json {
        let report = serde_json::json!({"suite": "year", "vehicles": vehicles});
        let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}
