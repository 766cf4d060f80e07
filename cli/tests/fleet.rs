//! `itpms regulation --fleet` and `itpms evaluate --fleet` as a user runs them: on one or two
//! variants in the default run; over the whole fleet in the ignored acceptance runs
//! (`cargo test --release -p itpms-cli --test fleet -- --ignored --nocapture`), which print
//! their tables and hold the fleet's acceptance figures in each half.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

mod common;

use common::{itpms, temp};
use serde_json::Value;

fn read_json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Runs `args`, prints what it printed, and returns its exit status and JSON document.
fn run_json(args: &[&str], name: &str) -> (bool, Value) {
    let json = temp(name);
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--json", json.to_str().unwrap()]);
    let o = itpms(&all);
    println!("{}", String::from_utf8_lossy(&o.stdout));
    eprintln!("{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        json.exists(),
        "no JSON: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.success(), read_json(&json))
}

#[test]
fn regulation_on_a_variant_reports_it_with_its_half() {
    let (ok, doc) = run_json(&["regulation", "--fleet", "--vehicles", "1"], "reg.json");
    let vehicles = doc["vehicles"].as_array().unwrap();
    assert_eq!(vehicles.len(), 1);
    let v = &vehicles[0];
    assert_eq!(v["variant"], 1);
    assert_eq!(v["half"], "test");
    assert_eq!(v["sensors"], "esc");
    assert_eq!(v["tests"].as_array().unwrap().len(), 11);
    assert_eq!(doc["pass"], ok);
    assert_eq!(v["pass"], ok);
}

#[test]
fn the_full_matrix_runs_every_pattern_at_every_level_on_a_variant() {
    let (ok, doc) = run_json(
        &[
            "evaluate",
            "--fleet",
            "--suite",
            "full",
            "--vehicles",
            "1",
            "--seeds",
            "1",
        ],
        "full.json",
    );
    assert!(ok);
    assert_eq!(doc["suite"], "full");
    let halves = doc["halves"].as_array().unwrap();
    assert_eq!(halves.len(), 1);
    let h = &halves[0];
    assert_eq!(h["half"], "test");
    assert_eq!(h["variants"], serde_json::json!([1]));
    // 15 patterns at three levels, one run each, in six classes per level.
    let patterns = h["patterns"].as_array().unwrap();
    assert_eq!(patterns.len(), 45);
    assert!(patterns.iter().all(|p| p["runs"] == 1));
    let classes = h["by_class"].as_array().unwrap();
    assert_eq!(classes.len(), 18);
    let runs: u64 = classes.iter().map(|c| c["runs"].as_u64().unwrap()).sum();
    assert_eq!(runs, 45);
    for m in h["magnitude"].as_array().unwrap() {
        assert_eq!(m["runs"], 15, "{m}");
    }
}

#[test]
fn evaluate_runs_the_multi_tyre_patterns_on_a_variant() {
    let (ok, doc) = run_json(
        &["evaluate", "--fleet", "--vehicles", "0", "--seeds", "1"],
        "eval.json",
    );
    let runs = doc["runs"].as_array().unwrap();
    // Two axles, two sides, two diagonals, four threes.
    assert_eq!(runs.len(), 10);
    for p in ["axle", "side", "diagonal", "three"] {
        assert!(runs.iter().any(|r| r["pattern"] == p), "no {p}");
    }
    assert!(
        runs.iter()
            .all(|r| r["half"] == "tuning" && r["variant"] == 0)
    );
    assert_eq!(doc["limit_s"], 1200.0);
    let isolated = runs.iter().filter(|r| r["isolated"] == true).count();
    let rate = doc["halves"][0]["isolated_rate"].as_f64().unwrap();
    assert!((rate - isolated as f64 / 10.0).abs() < 1e-12);
    assert_eq!(doc["pass"], ok);
    assert_eq!(ok, rate >= 0.95);
}

#[test]
fn the_soak_over_the_fleet_drives_each_vehicle_with_its_own_loads() {
    let (ok, doc) = run_json(
        &[
            "evaluate",
            "--fleet",
            "--suite",
            "soak",
            "--hours",
            "4",
            "--vehicles",
            "2..4",
        ],
        "soak.json",
    );
    let runs = doc["runs_detail"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let names: Vec<&str> = runs
        .iter()
        .map(|r| r["vehicle"].as_str().unwrap())
        .collect();
    assert_ne!(names[0], names[1]);
    let halves: Vec<&str> = runs.iter().map(|r| r["half"].as_str().unwrap()).collect();
    assert!(halves.contains(&"tuning") && halves.contains(&"test"));
    assert_eq!(ok, doc["false_deflation_alarms"] == 0);
}

#[test]
fn a_bad_fleet_request_is_one_line() {
    for (args, says) in [
        (
            &["evaluate", "--fleet", "--vehicles", "60"][..],
            "--vehicles",
        ),
        (
            &["regulation", "--fleet", "--vehicles", "9..3"][..],
            "--vehicles",
        ),
        (&["evaluate", "--vehicles", "3"][..], "--fleet"),
        (&["regulation", "--vehicles", "3"][..], "--fleet"),
    ] {
        let o = itpms(args);
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
}

/// Punctures and FMVSS 138 single tyres on every vehicle; the diffusion and the four tyres at
/// once on every vehicle that sees all four (GPS or the high-rate wheel speed).
#[test]
#[ignore = "the regulation on all 48 variants: about 17 min on two cores"]
fn fleet_regulation_acceptance() {
    let (_, doc) = run_json(&["regulation", "--fleet"], "fleet-reg.json");
    let mut missed = Vec::new();
    for v in doc["vehicles"].as_array().unwrap() {
        let sees_all_four = v["sensors"] != "can";
        for t in v["tests"].as_array().unwrap() {
            let name = t["name"].as_str().unwrap();
            let all_four = name.contains("diffusion") || name.contains("fl+fr+rl+rr");
            if t["pass"] != true && (sees_all_four || !all_four) {
                missed.push(format!("{} {name}", v["vehicle"]));
            }
        }
    }
    assert!(missed.is_empty(), "{} missed: {missed:#?}", missed.len());
}

/// The 2- and 3-tyre patterns at -20 %, 2 seeds each: >= 95 % detected and isolated within
/// 20 min in each half.
#[test]
#[ignore = "960 runs: about 25 min on two cores"]
fn fleet_multi_tyre_acceptance() {
    let (ok, doc) = run_json(&["evaluate", "--fleet", "--seeds", "2"], "fleet-eval.json");
    for h in doc["halves"].as_array().unwrap() {
        assert!(h["isolated_rate"].as_f64().unwrap() >= 0.95, "{h}");
    }
    assert!(ok);
}

/// 2000 fault-free hours over the fleet: no false deflation alarm, the malfunction indication
/// lit for less than 0.1 % of the driving.
#[test]
#[ignore = "2000 h of driving: about an hour on two cores"]
fn fleet_soak_acceptance() {
    let (ok, doc) = run_json(
        &["evaluate", "--fleet", "--suite", "soak", "--hours", "2000"],
        "fleet-soak.json",
    );
    assert_eq!(doc["false_deflation_alarms"], 0);
    let share = doc["malfunction_hours"].as_f64().unwrap() / doc["driving_hours"].as_f64().unwrap();
    assert!(
        share < 0.001,
        "malfunction lit {:.3} % of the driving",
        share * 100.0
    );
    assert!(ok);
}
