//! `itpms replay` as a validation engineer uses it: it says why (a detector's missing
//! signal named, the detectors behind a malfunction indication, each detector's share of
//! time), takes one drive split into several files as one, and with `--state` carries the
//! supervisor over ignition cycles as the car does, refusing a state of another detector set.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

mod common;

use std::path::Path;

use common::{itpms, json_lines as run, temp};
use serde_json::Value;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn simulate(path: &Path, args: &[&str]) {
    let mut a = vec!["simulate", "--out", s(path)];
    a.extend_from_slice(args);
    let out = itpms(&a);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The CSV with the columns whose names start with one of `drop` left out (a car without
/// them).
fn without(src: &Path, dst: &Path, drop: &[&str]) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<bool> = header
        .iter()
        .map(|h| !drop.iter().any(|d| h.starts_with(d)))
        .collect();
    let pick = |l: &str| -> String {
        l.split(',')
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(c, _)| c)
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut out = pick(&header.join(","));
    out.push('\n');
    for l in lines {
        out.push_str(&pick(l));
        out.push('\n');
    }
    std::fs::write(dst, out).unwrap();
}

#[test]
fn a_replay_without_yaw_rate_and_steering_names_them_and_the_detectors_behind_the_malfunction() {
    let full = temp("why-full.csv");
    simulate(
        &full,
        &["--cycle", "motorway", "--duration-s", "900", "--seed", "4"],
    );
    let noyaw = temp("why-noyaw.csv");
    // No yaw rate and no steering angle (a map that cannot express VW's sign bits): no
    // detector of the default set can work.
    without(&full, &noyaw, &["yaw_rate", "steering_wheel_angle"]);
    let lines = run(&["replay", s(&noyaw), "--json"]);
    let status: Vec<&Value> = lines
        .iter()
        .filter(|l| l.get("detector").is_some())
        .collect();
    let names_yaw = status
        .iter()
        .filter(|l| {
            l["status"] == "missing_signal" && l["reason"].as_str().unwrap().contains("yaw_rate")
        })
        .count();
    println!("status lines: {status:?}");
    assert!(
        names_yaw >= 2,
        "radius deviation and load sensitivity name the yaw rate"
    );
    let summary = &lines.last().unwrap()["summary"];
    for d in summary["detectors"].as_array().unwrap() {
        let total: f64 = [
            "available",
            "learning",
            "outside_zone",
            "missing_signal",
            "data_gap",
        ]
        .iter()
        .map(|k| d[*k].as_f64().unwrap())
        .sum();
        assert!((total - 1.0).abs() < 1e-6, "{d}");
        println!("{d}");
    }
    let radius = summary["detectors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["detector"] == "radius-deviation")
        .unwrap();
    assert!(
        radius["missing"]["yaw_rate"].as_f64().unwrap() > 0.9,
        "{radius}"
    );
    let lit = lines
        .iter()
        .find(|l| l["malfunction"] == true)
        .expect("the malfunction indication lights with no detector working");
    let why = lit["why"].as_array().unwrap();
    println!("malfunction at {} s: {why:?}", lit["t"]);
    assert!(why.iter().any(|w| w["detector"] == "radius-deviation"
        && w["reason"].as_str().unwrap().contains("yaw_rate")));
    // The text output says it too.
    let out = itpms(&["replay", s(&noyaw)]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("radius-deviation: signal yaw_rate is not available"),
        "{text}"
    );
    assert!(text.contains("-- why: "), "{text}");
    assert!(text.contains("detector availability over"), "{text}");
}

fn changes(lines: &[Value]) -> Vec<Value> {
    lines
        .iter()
        .filter(|l| l.get("lamp").is_some())
        .map(|l| serde_json::json!([l["t"], l["lamp"], l["malfunction"], l["wheels"], l["kind"]]))
        .collect()
}

#[test]
fn a_drive_split_into_three_files_replays_as_one() {
    let drive = temp("split-whole.log");
    let dbc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../can/dbc/itpms_sim.dbc");
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("../can/dbc/itpms_sim.toml");
    simulate(
        &drive,
        &[
            "--cycle",
            "rural",
            "--duration-s",
            "1500",
            "--seed",
            "9",
            "--format",
            "candump",
            "--dbc",
            s(&dbc),
            "--map",
            s(&map),
            "--fault",
            "puncture:rr:-40%@700s/20s",
        ],
    );
    // Three files, cut where a logger cuts by size: anywhere in the stream.
    let text = std::fs::read_to_string(&drive).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let n = lines.len();
    let parts = [
        &lines[..n / 3],
        &lines[n / 3..n * 4 / 5],
        &lines[n * 4 / 5..],
    ];
    let paths = [
        temp("split-1.log"),
        temp("split-2.log"),
        temp("split-3.log"),
    ];
    for (p, part) in paths.iter().zip(parts) {
        std::fs::write(p, part.join("\n") + "\n").unwrap();
    }
    let can = ["--dbc", s(&dbc), "--map", s(&map), "--json"];
    let whole = run(&[&["replay", s(&drive)][..], &can].concat());
    let split = run(&[
        &["replay", s(&paths[0]), s(&paths[1]), s(&paths[2])][..],
        &can,
    ]
    .concat());
    let (w, p) = (
        &whole.last().unwrap()["summary"],
        &split.last().unwrap()["summary"],
    );
    println!("whole: {w}\nsplit: {p}");
    assert_eq!(changes(&whole), changes(&split));
    assert_eq!(w["samples"], p["samples"]);
    assert_eq!(p["logs"], 3);
    assert_eq!(w["lamp"], true);
}

/// Splits a simulated CSV at `at_s` into two drives (each with the header).
fn split_csv(src: &Path, at_s: f64, a: &Path, b: &Path) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let (mut one, mut two) = (format!("{header}\n"), format!("{header}\n"));
    for l in lines {
        let t: f64 = l.split(',').next().unwrap().parse().unwrap();
        let out = if t < at_s { &mut one } else { &mut two };
        out.push_str(l);
        out.push('\n');
    }
    std::fs::write(a, one).unwrap();
    std::fs::write(b, two).unwrap();
}

#[test]
fn the_state_carries_the_supervisor_over_ignition_cycles_and_refuses_another_set() {
    // One car: its first 1500 s are one drive, the rest (a puncture at 1800 s) the next; the
    // car stands still from 1440 s to 1560 s, and the ignition is off in the middle.
    let whole = temp("state-whole.csv");
    simulate(
        &whole,
        &[
            "--cycle",
            "rural",
            "--duration-s",
            "2400",
            "--seed",
            "12",
            "--fault",
            "stop@1440s/120s",
            "--fault",
            "puncture:fl:-40%@1800s/20s",
        ],
    );
    let (one, two) = (temp("state-1.csv"), temp("state-2.csv"));
    split_csv(&whole, 1500.0, &one, &two);
    let state = temp("state");
    // The first drive learns; the second starts learned and finds the puncture.
    run(&["replay", s(&one), "--state", s(&state), "--json"]);
    let resumed = run(&["replay", s(&two), "--state", s(&state), "--json"]);
    let fresh = run(&["replay", s(&two), "--json"]);
    let (r, f) = (
        &resumed.last().unwrap()["summary"],
        &fresh.last().unwrap()["summary"],
    );
    let from = r["resumed_from_s"].as_f64().unwrap();
    // The second drive's timeline: its CSV times after the stored drive's end and a minute
    // parked.
    let puncture_s = 1800.0 + from + 60.0;
    let lit = r["lamp_first_lit_s"].as_f64().unwrap();
    println!(
        "resumed from {from:.1} s: lamp at {:.1} s after the puncture naming {}; fresh replay of the second drive: lamp {} at {}",
        lit - puncture_s,
        r["wheels"],
        f["lamp"],
        f["lamp_first_lit_s"]
    );
    let learning = |s: &Value| -> f64 {
        s["detectors"]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d["learning"].as_f64().unwrap())
            .sum()
    };
    assert!(
        learning(r) < learning(f),
        "restored detectors do not learn again: {} vs {}",
        learning(r),
        learning(f)
    );
    assert!(from > 1490.0, "{from}");
    assert_eq!(r["lamp"], true, "{r}");
    assert_eq!(r["wheels"], serde_json::json!(["fl"]));
    assert!(
        lit > puncture_s && lit < puncture_s + 600.0,
        "{lit} vs the puncture at {puncture_s}"
    );
    // One replay over both drives, a minute parked between them (the timeline the state
    // replay gives the second drive): the same diagnosis.
    let both = temp("state-both.csv");
    let text = std::fs::read_to_string(&two).unwrap();
    let mut joined = std::fs::read_to_string(&one).unwrap();
    for l in text.lines().skip(1) {
        let (t, rest) = l.split_once(',').unwrap();
        let t: f64 = t.parse().unwrap();
        joined.push_str(&format!("{},{rest}\n", t + from + 60.0));
    }
    std::fs::write(&both, joined).unwrap();
    let over_both = run(&["replay", s(&both), "--json"]);
    let o = &over_both.last().unwrap()["summary"];
    println!(
        "one replay over both: lamp at {} s naming {}; with --state at {lit:.3} s",
        o["lamp_first_lit_s"], o["wheels"]
    );
    assert_eq!(o["wheels"], r["wheels"]);
    assert_eq!(o["kind"], r["kind"]);
    let second: Vec<Value> = changes(&resumed);
    let reference: Vec<Value> = changes(&over_both)
        .into_iter()
        .filter(|c| c[0].as_f64().unwrap() >= from + 60.0)
        .collect();
    println!("changes with --state: {second:?}\nover both: {reference:?}");
    assert_eq!(second.len(), reference.len());
    assert!(
        second.iter().all(|c| c[2] == false),
        "no malfunction after an ignition off at a standstill: {second:?}"
    );
    for (a, b) in second.iter().zip(&reference) {
        let tail = |v: &Value| v.as_array().unwrap()[1..].to_vec();
        assert_eq!(tail(a), tail(b), "{a} vs {b}");
        assert!(
            (a[0].as_f64().unwrap() - b[0].as_f64().unwrap()).abs() < 1.0,
            "{a} vs {b}"
        );
    }
    // The lamp is latched over the next ignition cycle (until a reset).
    let after = run(&["replay", s(&one), "--state", s(&state), "--json"]);
    assert_eq!(changes(&after)[0][1], true, "{:?}", changes(&after)[0]);
    // A state of a detector set with none of these detectors is refused, naming why.
    let cfg = temp("state-config.toml");
    std::fs::write(&cfg, "[[detector]]\ntype = \"beta-comparator\"\n").unwrap();
    let out = itpms(&["replay", s(&one), "--state", s(&state), "--config", s(&cfg)]);
    let err = String::from_utf8_lossy(&out.stderr);
    println!("another set: {err}");
    assert!(!out.status.success());
    assert!(err.contains("--state") && err.contains("refused"), "{err}");
}

#[test]
fn map_check_reports_each_field_and_what_the_detectors_miss() {
    let dbc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../can/dbc/itpms_sim.dbc");
    let full_map = Path::new(env!("CARGO_MANIFEST_DIR")).join("../can/dbc/itpms_sim.toml");
    let log = temp("check.log");
    simulate(
        &log,
        &[
            "--cycle",
            "urban",
            "--duration-s",
            "120",
            "--seed",
            "2",
            "--format",
            "candump",
            "--dbc",
            s(&dbc),
            "--map",
            s(&full_map),
        ],
    );
    // The map without the yaw rate and the steering angle, and a field whose message never
    // comes (the drive has no road-input sensor).
    let text = std::fs::read_to_string(&full_map).unwrap();
    let mut map = String::new();
    let mut skip = false;
    for l in text.lines() {
        if l.starts_with("[fields.") {
            skip = l.contains("yaw_rate") || l.contains("steering_wheel_angle");
        }
        if !skip {
            map.push_str(l);
            map.push('\n');
        }
    }
    let map_path = temp("check.toml");
    std::fs::write(&map_path, map).unwrap();
    let lines = run(&[
        "map",
        "check",
        s(&log),
        "--dbc",
        s(&dbc),
        "--map",
        s(&map_path),
        "--json",
    ]);
    let report = &lines[0];
    let fields = report["fields"].as_array().unwrap();
    assert!(fields.iter().all(|f| f["field"] != "yaw_rate"));
    let fl = fields
        .iter()
        .find(|f| f["field"] == "wheel_speed_fl")
        .unwrap();
    println!("{fl}");
    assert_eq!(fl["seen"], true);
    assert!(fl["rate_hz"].as_f64().unwrap() > 50.0, "{fl}");
    assert!(fl["max"].as_f64().unwrap() > 10.0, "{fl}");
    assert!(fl["stale_or_invalid"].as_f64().unwrap() < 0.01, "{fl}");
    let radius = report["detectors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["detector"] == "radius-deviation")
        .unwrap();
    println!("{radius}");
    assert!(
        radius["not_given"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s == "yaw_rate"),
        "{radius}"
    );
    let text = String::from_utf8(
        itpms(&[
            "map",
            "check",
            s(&log),
            "--dbc",
            s(&dbc),
            "--map",
            s(&map_path),
        ])
        .stdout,
    )
    .unwrap();
    assert!(
        text.contains("radius-deviation         not given by the map: yaw_rate"),
        "{text}"
    );
}
