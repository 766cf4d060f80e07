//! `itpms regulation --fleet`: the procedures on every variant of the fleet, in parallel,
//! reported per vehicle and per half (tuning: the even variants, on which parameters are
//! chosen; test: the odd ones).

use indicatif::{ProgressBar, ProgressStyle};
use itpms_detectors::{Config, Registry};
use itpms_sim::VehicleDescription;
use itpms_sim::fleet::{Fleet, Half, SensorSet, Variant, parse_range};
use itpms_sim::harness::par_map;
use serde::Serialize;

use crate::regulation_cmd::{RegulationArgs, RegulationReport, TestResult, run_test, tests_of};
use crate::report;

/// One vehicle's results in `itpms regulation --fleet --json`.
#[derive(Debug, Serialize)]
pub struct FleetVehicle {
    /// The vehicle's name.
    pub vehicle: String,
    /// Its number in the fleet.
    pub variant: usize,
    /// Its half.
    pub half: Half,
    /// Its market segment.
    pub segment: &'static str,
    /// The sensors its ECU sees.
    pub sensors: SensorSet,
    /// Whether every test passed.
    pub pass: bool,
    /// The tests, as `itpms regulation --json` reports them.
    pub tests: Vec<TestResult>,
}

/// The JSON document `itpms regulation --fleet --json` writes.
#[derive(Debug, Serialize)]
pub struct FleetReport {
    /// Whether every vehicle passed every test.
    pub pass: bool,
    /// The vehicles, in variant order.
    pub vehicles: Vec<FleetVehicle>,
}

/// The variants `--vehicles` names (all without it).
pub fn variants(range: Option<&str>) -> Result<Vec<Variant>, String> {
    let fleet = Fleet::standard();
    let range = match range {
        Some(text) => parse_range(text, fleet.len()).map_err(|e| format!("--vehicles {e}"))?,
        None => 0..fleet.len(),
    };
    Ok(range.filter_map(|n| fleet.variant(n)).collect())
}

/// `--vehicles` picks variants of the fleet: it needs `--fleet`.
pub fn vehicles_need_fleet(vehicles: Option<&str>, fleet: bool) -> Result<(), String> {
    match vehicles {
        Some(v) if !fleet => Err(format!(
            "--vehicles {v}: picks variants of the fleet, give --fleet with it"
        )),
        _ => Ok(()),
    }
}

/// The configuration for a fleet run: its `[vehicle]` section must be left out (the fleet
/// describes the cars).
pub fn fleet_config(config: &Config) -> Result<(), String> {
    if config.vehicle != VehicleDescription::default() {
        return Err(
            "--fleet: the configuration describes a vehicle; the fleet describes the \
                    cars (leave its [vehicle] section out)"
                .into(),
        );
    }
    Ok(())
}

/// `config` with each variant's vehicle described, every one checked to build before
/// anything is simulated.
pub fn variant_configs(config: &Config, variants: &[Variant]) -> Result<Vec<Config>, String> {
    variants
        .iter()
        .map(|v| {
            let c = config
                .clone()
                .with_vehicle(v.vehicle.clone())
                .map_err(|e| e.to_string())?;
            c.build(&Registry::builtin())
                .map_err(|e| format!("{}: {e}", v.vehicle.name))?;
            Ok(c)
        })
        .collect()
}

/// A progress bar over `n` runs.
pub fn progress(n: usize, what: &str) -> Result<ProgressBar, String> {
    let bar = ProgressBar::new(n as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {what}, eta {{eta}}"
        ))
        .map_err(|e| e.to_string())?,
    );
    Ok(bar)
}

/// Runs `itpms regulation --fleet`.
pub fn regulation(args: &RegulationArgs, config: Config) -> Result<(), String> {
    fleet_config(&config)?;
    let variants = variants(args.vehicles.as_deref())?;
    let configs = variant_configs(&config, &variants)?;
    let mut jobs = Vec::new();
    for (i, (v, c)) in variants.iter().zip(&configs).enumerate() {
        for t in tests_of(&v.vehicle, args.seed) {
            jobs.push((i, c.clone(), t));
        }
    }
    let bar = progress(jobs.len(), "tests")?;
    let results = par_map(&jobs, |(i, c, t)| {
        let r = run_test(t, c).map(|r| (*i, r));
        bar.inc(1);
        r
    });
    bar.finish_and_clear();
    let mut vehicles: Vec<FleetVehicle> = variants
        .iter()
        .map(|v| FleetVehicle {
            vehicle: v.vehicle.name.clone(),
            variant: v.number,
            half: v.half,
            segment: v.segment,
            sensors: v.sensors,
            pass: true,
            tests: Vec::new(),
        })
        .collect();
    for r in results {
        let (i, r) = r?;
        if let Some(v) = vehicles.get_mut(i) {
            v.pass &= r.pass;
            v.tests.push(r);
        }
    }
    print_table(&vehicles);
    let doc = FleetReport {
        pass: vehicles.iter().all(|v| v.pass),
        vehicles,
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
        std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if let Some(dir) = &args.report {
        write_report(dir, &doc)?;
        println!("report: {}", dir.join("index.html").display());
    }
    let failed = doc.vehicles.iter().filter(|v| !v.pass).count();
    if failed == 0 {
        Ok(())
    } else {
        Err(format!(
            "{failed} of {} vehicles failed a regulation test",
            doc.vehicles.len()
        ))
    }
}

/// A test's cell: its detection time, `-` for a passed fault-free test, or why it failed.
fn cell(r: &TestResult) -> String {
    if r.pass {
        return r.detected_s.map_or("-".into(), |s| format!("{s:.0}"));
    }
    let why = if r.false_alarm {
        "false"
    } else if r.detected_s.is_none() {
        "missed"
    } else if !r.isolated {
        "isol"
    } else if !r.latched {
        "latch"
    } else {
        "late"
    };
    match r.detected_s {
        Some(s) if why != "false" => format!("{why}:{s:.0}"),
        _ => why.into(),
    }
}

/// The short test names of the table's columns.
fn short(name: &str) -> String {
    name.replace("r141-puncture-", "R-")
        .replace("r141-diffusion-all", "R-all")
        .replace("r141-fault-free", "R-none")
        .replace("fmvss138-fl+fr+rl+rr", "F-all")
        .replace("fmvss138-", "F-")
}

fn print_table(vehicles: &[FleetVehicle]) {
    let Some(first) = vehicles.first() else {
        return;
    };
    let mut header = format!(
        "{:<4} {:<6} {:<20} {:<10}",
        "var", "half", "segment", "sensors"
    );
    for t in &first.tests {
        header.push_str(&format!(" {:>9}", short(&t.name)));
    }
    println!("{header}  pass");
    for v in vehicles {
        let mut line = format!(
            "{:<4} {:<6} {:<20} {:<10}",
            v.variant,
            format!("{:?}", v.half).to_lowercase(),
            v.segment,
            format!("{:?}", v.sensors)
        );
        for t in &v.tests {
            line.push_str(&format!(" {:>9}", cell(t)));
        }
        println!("{line}  {}", if v.pass { "PASS" } else { "FAIL" });
    }
    for half in [Half::Tuning, Half::Test] {
        let in_half: Vec<&FleetVehicle> = vehicles.iter().filter(|v| v.half == half).collect();
        if in_half.is_empty() {
            continue;
        }
        let passed = in_half.iter().filter(|v| v.pass).count();
        let mut line = format!(
            "{:?} half: {passed} of {} vehicles pass every test;",
            half,
            in_half.len()
        );
        for (i, t) in first.tests.iter().enumerate() {
            let ok = in_half
                .iter()
                .filter(|v| v.tests.get(i).is_some_and(|r| r.pass))
                .count();
            line.push_str(&format!(" {} {ok}/{}", short(&t.name), in_half.len()));
        }
        println!("{line}");
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// `dir/index.html`: the table of vehicles x tests, each vehicle linked to its own report
/// (`dir/variant-NN/index.html`, with a plot per test).
fn write_report(dir: &std::path::Path, doc: &FleetReport) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut html = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>itpms regulation, fleet</title>\
         <style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}\
         td,th{border:1px solid #999;padding:3px 6px;text-align:right}.pass{background:#dfd}\
         .fail{background:#fdd}td.l{text-align:left}</style></head><body>\
         <h1>itpms regulation on the fleet</h1><p>Cells: driving seconds from the deflation to \
         the tell-tale; on a failed test why (missed, isol: not isolated, late, false: false \
         alarm, latch).</p><table><tr><th>variant</th><th>half</th><th>vehicle</th>",
    );
    if let Some(first) = doc.vehicles.first() {
        for t in &first.tests {
            html.push_str(&format!("<th>{}</th>", escape(&short(&t.name))));
        }
    }
    html.push_str("<th>result</th></tr>");
    for v in &doc.vehicles {
        let sub = format!("variant-{:02}", v.variant);
        report::write_regulation(
            &dir.join(&sub),
            &RegulationReport {
                vehicle: v.vehicle.clone(),
                pass: v.pass,
                tests: v.tests.clone(),
            },
        )?;
        html.push_str(&format!(
            "<tr><td>{}</td><td class=\"l\">{:?}</td><td class=\"l\"><a href=\"{sub}/index.html\">{}</a></td>",
            v.variant,
            v.half,
            escape(&v.vehicle)
        ));
        for t in &v.tests {
            html.push_str(&format!(
                "<td class=\"{}\">{}</td>",
                if t.pass { "pass" } else { "fail" },
                escape(&cell(t))
            ));
        }
        html.push_str(&format!(
            "<td class=\"{c}\">{}</td></tr>",
            if v.pass { "PASS" } else { "FAIL" },
            c = if v.pass { "pass" } else { "fail" }
        ));
    }
    html.push_str("</table></body></html>\n");
    let index = dir.join("index.html");
    std::fs::write(&index, html).map_err(|e| format!("{}: {e}", index.display()))
}
