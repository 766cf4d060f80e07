//! `itpms decode`, `itpms replay` and `itpms simulate --format candump` as a user runs them:
//! frames of real DBCs decoded as cantools does, malformed lines reported by number, and a
//! simulated UN R141 puncture drive written as a candump log and replayed.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, missing_docs)]

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};

use common::{itpms, json_lines, temp};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../can")
        .join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The Toyota WHEEL_SPEEDS vectors of cantools, as a candump log and as an ASC log:
/// `itpms decode --json` gives cantools' values.
#[test]
fn decode_gives_cantools_values() {
    let vectors: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(data("tests/data/vectors.json")).unwrap())
            .unwrap();
    let toyota: Vec<&serde_json::Value> = vectors
        .iter()
        .filter(|v| v["message"] == "WHEEL_SPEEDS")
        .collect();
    let candump = temp("toyota.log");
    let asc = temp("toyota.asc");
    let mut c = std::fs::File::create(&candump).unwrap();
    let mut a = std::fs::File::create(&asc).unwrap();
    writeln!(
        a,
        "date Mon Dec 14 10:00:00.000 am 2026\nbase hex  timestamps absolute\nBegin Triggerblock"
    )
    .unwrap();
    for (i, v) in toyota.iter().enumerate() {
        let hex = v["data"].as_str().unwrap();
        writeln!(
            c,
            "({:.6}) can0 0AA#{} R",
            i as f64 * 0.01,
            hex.to_uppercase()
        )
        .unwrap();
        let bytes: Vec<String> = (0..8).map(|k| hex[2 * k..2 * k + 2].to_string()).collect();
        writeln!(
            a,
            "   {:.6} 1  AA              Rx   d 8 {}",
            i as f64 * 0.01,
            bytes.join(" ")
        )
        .unwrap();
    }
    writeln!(a, "End TriggerBlock").unwrap();
    drop((c, a));
    let dbc = data("tests/data/toyota_2017.dbc");
    for log in [&candump, &asc] {
        let lines = json_lines(&["decode", s(log), "--dbc", s(&dbc), "--json"]);
        assert_eq!(lines.len(), toyota.len());
        for (got, want) in lines.iter().zip(&toyota) {
            assert_eq!(got["id"], 170);
            assert_eq!(got["message"], "WHEEL_SPEEDS");
            for (name, value) in want["signals"].as_object().unwrap() {
                let (g, w) = (
                    got["signals"][name].as_f64().unwrap(),
                    value.as_f64().unwrap(),
                );
                assert!(
                    (g - w).abs() <= 1e-9 * w.abs().max(1.0),
                    "{name}: {g} vs {w}"
                );
            }
        }
    }
}

#[test]
fn malformed_lines_are_reported_or_fatal() {
    let log = temp("bad.log");
    std::fs::write(
        &log,
        "(0.00) can0 0AA#0000000000000000\n(0.01) can0 0AA#00zz\n(0.02) can0 7FF#00\n(0.03) can0 0AA#00000000\n",
    )
    .unwrap();
    let dbc = data("tests/data/toyota_2017.dbc");
    let out = itpms(&["decode", s(&log), "--dbc", s(&dbc)]);
    assert!(out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("skipped line 2: data `00zz` is not hex"),
        "{err}"
    );
    // Two decoded, one unknown identifier, two signals short in the 4-byte frame.
    assert!(err.contains("3 frames: 2 decoded, 1 of identifiers the DBC does not know, 2 signals the data were too short for; 1 malformed lines skipped"), "{err}");
    let out = itpms(&["decode", s(&log), "--dbc", s(&dbc), "--strict"]);
    assert!(!out.status.success());
    assert!(String::from_utf8(out.stderr).unwrap().contains("line 2"));
    let out = itpms(&["replay", s(&log)]);
    assert!(!out.status.success());
    assert!(String::from_utf8(out.stderr).unwrap().contains("--dbc"));
}

/// A DBC with a syntax error: one line naming the file, line and column and what was
/// expected (not the parser's debug structure).
#[test]
fn a_dbc_syntax_error_is_one_line_naming_file_line_and_column() {
    let dbc = temp("broken.dbc");
    std::fs::write(
        &dbc,
        "VERSION \"\"\n\nBO_ 170 WHEEL_SPEEDS: 8 XXX\n SG_ WHEEL_SPEED_FR : 7|16@0+ (0.01,-67.67) [0|250] \"kph\" XXX\n SG_ WHEEL_SPEED_FL : 23|16@0+ (0.01,-67.67) [0 250] \"kph\" XXX\n",
    )
    .unwrap();
    let log = temp("broken.log");
    std::fs::write(&log, "(0.00) can0 0AA#0000000000000000\n").unwrap();
    let out = itpms(&["decode", s(&log), "--dbc", s(&dbc)]);
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(
        err.trim_end(),
        format!(
            "error: DBC: {}:5:49: expected the range [minimum|maximum] (\"|\") in a signal (SG_), found \"250] \"kph\" XXX\"",
            s(&dbc)
        )
    );
}

/// Acceptance: the simulated UN R141 puncture drive (20 % on the front left in the stop after
/// the 20 min warm soak) written as a candump log through the simulator's DBC and map, and
/// replayed: the lamp lights on the front left within the limit (10 min of driving after the
/// deflation); the fault-free hour stays dark. The same drive's CSV replays alike.
#[test]
fn a_puncture_drive_replayed_from_candump_lights_the_lamp() {
    let (dbc, map) = (data("dbc/itpms_sim.dbc"), data("dbc/itpms_sim.toml"));
    let common = [
        "--cycle",
        "regulation",
        "--format",
        "candump",
        "--dbc",
        s(&dbc),
        "--map",
        s(&map),
    ];
    let puncture = temp("r141-fl.log");
    let mut args = vec![
        "simulate",
        "--duration-s",
        "2400",
        "--seed",
        "1",
        "--fault",
        "stop@1200s/300s",
        "--fault",
        "puncture:fl:-20%@1260s/120s",
        "--out",
        s(&puncture),
    ];
    args.extend(common);
    let out = itpms(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let free = temp("r141-free.log");
    let mut args = vec![
        "simulate",
        "--duration-s",
        "3600",
        "--seed",
        "21",
        "--out",
        s(&free),
    ];
    args.extend(common);
    assert!(itpms(&args).status.success());
    let summary = |log: &Path, extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["replay", s(log), "--json"];
        args.extend(extra);
        let out = itpms(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let last = text.lines().last().unwrap();
        serde_json::from_str::<serde_json::Value>(last).unwrap()["summary"].clone()
    };
    let can = ["--dbc", s(&dbc), "--map", s(&map)];
    let p = summary(&puncture, &can);
    let f = summary(&free, &can);
    // Deflated by 1380 s; driving again from 1500 s: the limit is 600 s of driving after.
    let lit = p["lamp_first_lit_s"].as_f64().unwrap();
    println!(
        "R141 puncture FL from candump ({} frames): lamp at {lit:.1} s ({:.0} s of driving after the stop; limit 600 s) on {:?}; fault-free hour: lamp {}, {} frames, {} out-of-range signals (GPS outages sent as all ones)",
        p["frames"],
        lit - 1500.0,
        p["wheels"],
        f["lamp"],
        f["frames"],
        f["out_of_range_signals"]
    );
    assert_eq!(p["wheels"], serde_json::json!(["fl"]));
    assert!(lit > 1380.0 && lit < 2100.0, "{lit}");
    assert_eq!(f["lamp"], false);
    assert_eq!(p["malformed_lines"], 0);
    // The CSV of the same drive.
    let csv = temp("r141-fl.csv");
    let out = itpms(&[
        "simulate",
        "--cycle",
        "regulation",
        "--duration-s",
        "2400",
        "--seed",
        "1",
        "--fault",
        "stop@1200s/300s",
        "--fault",
        "puncture:fl:-20%@1260s/120s",
        "--out",
        s(&csv),
    ]);
    assert!(out.status.success());
    let c = summary(&csv, &[]);
    println!(
        "the same drive from its CSV: lamp at {} s on {:?}",
        c["lamp_first_lit_s"], c["wheels"]
    );
    assert_eq!(c["wheels"], serde_json::json!(["fl"]));
}

/// A replayed drive whose GPS fails for 15 min: the malfunction indication lights 5 min
/// into the outage and the replay names the signal lost; it goes off once the fix is back.
#[test]
fn a_replay_names_the_signal_lost() {
    let drive = temp("gps-outage.csv");
    let out = itpms(&[
        "simulate",
        "--cycle",
        "motorway",
        "--duration-s",
        "1500",
        "--seed",
        "3",
        "--fault",
        "sensor:gps:dropout@300s/900s",
        "--out",
        s(&drive),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = json_lines(&["replay", s(&drive), "--json"]);
    let lit = lines
        .iter()
        .find(|l| l["malfunction"] == true)
        .expect("the malfunction indication lit");
    let t = lit["t"].as_f64().unwrap();
    println!(
        "GPS lost from 300 s: malfunction at {t:.1} s, {}",
        lit["lost_signals"]
    );
    assert_eq!(lit["lost_signals"], serde_json::json!(["gps_speed"]));
    assert!((590.0..700.0).contains(&t), "{t}");
    let last = lines
        .iter()
        .rev()
        .find(|l| l.get("lamp").is_some())
        .unwrap();
    assert_eq!(last["malfunction"], false, "off after the outage: {last}");
    assert_eq!(last["lost_signals"], serde_json::json!([]));
}
