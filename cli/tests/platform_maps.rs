//! The ready-made signal maps (`can/maps/`) against real DBCs of the opendbc package: a
//! simulated drive is encoded by an independent encoder (cantools, python-can, opendbc's own
//! checksum function: `can/tests/data/encode_drive.py`) through each platform's DBC and map,
//! into BLF, ASC, candump or MF4; itpms decodes it into the same samples (within the DBC's
//! resolution) and `itpms replay` gives the same diagnosis as the replay of the drive's CSV
//! with the same fields.
//!
//! The Python environment is made by `scripts/references.sh --env` (PyPI: cantools,
//! python-can, opendbc).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    missing_docs
)]

use std::io::BufReader;
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use itpms_can::{Database, FrameReader, SampleBuilder, SignalMap, SimCsvReader, field_signal};
use itpms_core::{Signal, Wheel};
use serde_json::Value;

/// The heavy tests' drive: 40 min rural, a -30 % puncture on the front left at 1500 s.
const PUNCTURE_DRIVE: [&str; 8] = [
    "--cycle",
    "rural",
    "--duration-s",
    "2400",
    "--seed",
    "11",
    "--fault",
    "puncture:fl:-30%@1500s/30s",
];

/// (opendbc DBC, map file, log extension).
const PLATFORMS: [(&str, &str, &str); 4] = [
    ("vw_mqb", "vw_mqb.toml", "blf"),
    ("toyota_nodsu_pt_generated", "toyota_tss2.toml", "asc"),
    ("hyundai_2015_ccan", "hyundai_kia.toml", "log"),
    ("ford_lincoln_base_pt", "ford_cd6.toml", "mf4"),
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn python() -> PathBuf {
    let status = Command::new("bash")
        .arg(root().join("scripts/references.sh"))
        .arg("--env")
        .status()
        .expect("bash");
    assert!(status.success(), "scripts/references.sh --env failed");
    root().join("target/reference-venv/bin/python")
}

/// Runs `itpms` with `args`, which must succeed; its standard output.
fn itpms(args: &[&str]) -> String {
    let out = common::itpms(args);
    assert!(
        out.status.success(),
        "itpms {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// A drive, and each platform's log of it: (platform, log, dbc, mapped csv, resolution).
struct Encoded {
    map: PathBuf,
    log: PathBuf,
    dbc: PathBuf,
    csv: PathBuf,
    resolution: Value,
}

fn encode_all(name: &str, simulate: &[&str]) -> Vec<Encoded> {
    encode(name, simulate, &PLATFORMS)
}

/// A simulated drive encoded for each (DBC, map, log extension).
fn encode(name: &str, simulate: &[&str], platforms: &[(&str, &str, &str)]) -> Vec<Encoded> {
    let dir = root().join("target/platform-maps").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let drive = dir.join("drive.csv");
    let mut args = vec!["simulate", "--out", drive.to_str().unwrap()];
    args.extend_from_slice(simulate);
    itpms(&args);
    let py = python();
    platforms
        .iter()
        .map(|(dbc, map, ext)| {
            let out = dir.join(format!("{dbc}-{ext}"));
            let log = dir.join(format!("{dbc}.{ext}"));
            let map = root().join("can/maps").join(map);
            let status = Command::new(&py)
                .arg(root().join("can/tests/data/encode_drive.py"))
                .args([&drive, Path::new(dbc), &map, &log, &out])
                .status()
                .unwrap();
            assert!(status.success(), "encode_drive.py {dbc}");
            let resolution = serde_json::from_str(
                &std::fs::read_to_string(out.join("resolution.json")).unwrap(),
            )
            .unwrap();
            Encoded {
                map,
                log,
                dbc: out.join(format!("{dbc}.dbc")),
                csv: out.join("mapped.csv"),
                resolution,
            }
        })
        .collect()
}

fn can_say_invalid(f: &itpms_can::FieldSource) -> bool {
    f.invalid_if.is_some() || f.valid_if.is_some() || !f.invalid_raw.is_empty()
}

/// Every sample of the log against the CSV's, field by field; returns the worst difference
/// in DBC steps and the invalid values carried and not carried.
fn compare_samples(e: &Encoded) -> (f64, u64, u64) {
    let db = Database::from_file(&e.dbc).unwrap();
    let map = SignalMap::from_file(&e.map).unwrap();
    let mut builder = SampleBuilder::new(db, &map).unwrap();
    let mut frames = FrameReader::open(&e.log, true).unwrap();
    let mut csv =
        SimCsvReader::new(BufReader::new(std::fs::File::open(&e.csv).unwrap()), true).unwrap();
    let (mut n, mut worst) = (0u64, 0.0f64);
    // Invalid values the map carried (and itpms saw as invalid), and those it cannot carry.
    let (mut said, mut unsaid) = (0u64, 0u64);
    // Each wheel's rotation integrated from the CSV's wheel speeds (trapezoids), now and a
    // tick ago: what a pulse counter counts.
    let mut angle = [0.0f64; 4];
    let mut before;
    let mut last: Option<(f64, [f64; 4])> = None;
    while let Some(frame) = frames.next_frame(|_| {}).unwrap() {
        let Some(got) = builder.push(&frame) else {
            continue;
        };
        let want = csv
            .next_sample(|_| {})
            .unwrap()
            .expect("as many samples as rows");
        let omega = Wheel::ALL.map(|w| want.wheel_speed_radps[w].get().unwrap_or(0.0));
        before = angle;
        if let Some((t, prev)) = last {
            for k in 0..4 {
                angle[k] += 0.5 * (omega[k] + prev[k]) * (want.time_s - t);
            }
        }
        last = Some((want.time_s, omega));
        for name in map.fields.keys() {
            let step = e.resolution[name].as_f64().unwrap();
            if let Some(w) = name.strip_prefix("wheel_pulses_") {
                let k = Wheel::ALL.iter().position(|x| x.to_string() == w).unwrap();
                let got = field_signal(&got, name)
                    .unwrap()
                    .get()
                    .expect("pulses valid");
                // Within a tooth of the rotation now, or a tick ago (its frame was lost).
                let d = (got - angle[k]).abs().min((got - before[k]).abs()) / step;
                worst = worst.max(d);
                assert!(
                    d <= 1.0 + 1e-6,
                    "{name} sample {n}: {got} vs {} (tooth {step})",
                    angle[k]
                );
                continue;
            }
            match (
                field_signal(&got, name).unwrap(),
                field_signal(&want, name).unwrap(),
            ) {
                (Signal::Valid(a), Signal::Valid(b)) => {
                    let d = (a - b).abs() / step;
                    worst = worst.max(d);
                    assert!(
                        d <= 1.0 + 1e-6,
                        "{}: {name} sample {n}: {a} vs {b} (step {step})",
                        e.log.display()
                    );
                }
                // A map field with no qualifier, validity flag or sentinel cannot carry an
                // invalid value: the bus sends a value anyway.
                (_, b) if !b.is_valid() && !can_say_invalid(&map.fields[name]) => unsaid += 1,
                (a, b) => {
                    if !b.is_valid() {
                        said += 1;
                    }
                    assert_eq!(
                        a.is_valid(),
                        b.is_valid(),
                        "{name} sample {n}: {a:?} vs {b:?}"
                    )
                }
            }
        }
        n += 1;
    }
    assert!(
        csv.next_sample(|_| {}).unwrap().is_none(),
        "the log ended early"
    );
    let st = builder.stats();
    assert_eq!(
        (st.checksum_failed, st.counter_stuck, st.ignored),
        (0, 0, 0),
        "{st:?}"
    );
    assert!(n > 1000);
    (worst, said, unsaid)
}

/// The diagnosis changes of `itpms replay --json` (time, lamp, malfunction, wheels, kind).
fn replay(args: &[&str]) -> (Vec<Value>, Value) {
    let mut a = vec!["replay"];
    a.extend_from_slice(args);
    a.push("--json");
    let out = itpms(&a);
    let mut lines: Vec<Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let summary = lines.pop().unwrap()["summary"].clone();
    let changes = lines
        .into_iter()
        .filter(|l| l.get("lamp").is_some())
        .map(|l| {
            serde_json::json!({"lamp": l["lamp"], "malfunction": l["malfunction"],
                "wheels": l["wheels"], "kind": l["kind"], "t": l["t"]})
        })
        .collect();
    (changes, summary)
}

fn same_diagnosis(e: &Encoded, t_tolerance_s: f64) -> (Value, Value) {
    let (can_changes, can) = replay(&[
        e.log.to_str().unwrap(),
        "--dbc",
        e.dbc.to_str().unwrap(),
        "--map",
        e.map.to_str().unwrap(),
    ]);
    let (csv_changes, csv) = replay(&[e.csv.to_str().unwrap()]);
    for key in ["lamp", "wheels", "kind"] {
        assert_eq!(
            can[key],
            csv[key],
            "{}: {key}: {can} vs {csv}",
            e.log.display()
        );
    }
    assert_eq!(
        can_changes.len(),
        csv_changes.len(),
        "{}: {can_changes:?} vs {csv_changes:?}",
        e.log.display()
    );
    for (a, b) in can_changes.iter().zip(&csv_changes) {
        for key in ["lamp", "malfunction", "wheels", "kind"] {
            assert_eq!(a[key], b[key], "{}: {a} vs {b}", e.log.display());
        }
        let dt = (a["t"].as_f64().unwrap() - b["t"].as_f64().unwrap()).abs();
        assert!(dt <= t_tolerance_s, "{}: {a} vs {b}", e.log.display());
    }
    (can, csv)
}

#[test]
fn four_platforms_decode_a_drive_as_cantools_encoded_it() {
    // The yaw rate and the steering angle drop out for a while: VW's qualifier bits and
    // Ford's quality factors say so; Toyota's and Hyundai's maps have nothing to say it with.
    let drive = [
        "--cycle",
        "urban",
        "--duration-s",
        "90",
        "--seed",
        "3",
        "--fault",
        "sensor:yaw_rate:dropout@30s/20s",
        "--fault",
        "sensor:steering:dropout@55s/10s",
    ];
    for e in encode_all("short", &drive) {
        let (worst, said, unsaid) = compare_samples(&e);
        let name = e.log.file_name().unwrap().to_string_lossy().to_string();
        let (can, _) = same_diagnosis(&e, 0.0);
        println!(
            "{name}: samples within {worst:.2} DBC steps; invalid values carried {said}, not expressible {unsaid}; {} frames, lamp {}, counter drops {}, checksum drops {}",
            can["frames"],
            can["lamp"],
            can["counter_dropped_frames"],
            can["checksum_dropped_frames"]
        );
        if name.starts_with("vw") || name.starts_with("ford") {
            assert!(
                said > 1000 && unsaid == 0,
                "{name}: {said} invalid values carried, {unsaid} not"
            );
        }
    }
}

#[test]
#[ignore = "a 40 min drive through four platforms; cargo test --release -p itpms-cli --test platform_maps -- --include-ignored"]
fn four_platforms_find_a_puncture_as_the_csv_replay_does() {
    let drives = encode_all("puncture", &PUNCTURE_DRIVE);
    for e in drives {
        let _ = compare_samples(&e);
        let (can, csv) = same_diagnosis(&e, 30.0);
        println!(
            "{}: lamp {} at {} s naming {} ({}); the CSV replay at {} s",
            e.log.file_name().unwrap().to_string_lossy(),
            can["lamp"],
            can["lamp_first_lit_s"],
            can["wheels"],
            can["kind"],
            csv["lamp_first_lit_s"]
        );
        assert_eq!(can["lamp"], Value::Bool(true));
        assert_eq!(can["wheels"], serde_json::json!(["fl"]));
    }
}

#[test]
#[ignore = "a 40 min drive in four formats and through a second DBC; cargo test --release -p itpms-cli --test platform_maps -- --include-ignored"]
fn a_vw_drive_gives_one_diagnosis_in_four_formats_and_through_a_twos_complement_dbc() {
    let sim = PUNCTURE_DRIVE;
    let vw = ("vw_mqb", "vw_mqb.toml");
    let formats: Vec<(&str, &str, &str)> = ["blf", "asc", "log", "mf4"]
        .iter()
        .map(|ext| (vw.0, vw.1, *ext))
        .collect();
    let logs = encode("formats", &sim, &formats);
    let replays: Vec<(Vec<Value>, Value)> = logs
        .iter()
        .map(|e| {
            replay(&[
                e.log.to_str().unwrap(),
                "--dbc",
                e.dbc.to_str().unwrap(),
                "--map",
                e.map.to_str().unwrap(),
            ])
        })
        .collect();
    let (first, summary) = &replays[0];
    for ((changes, s), e) in replays.iter().zip(&logs) {
        println!(
            "{}: lamp {} at {} s naming {}; {} diagnosis changes",
            e.log.file_name().unwrap().to_string_lossy(),
            s["lamp"],
            s["lamp_first_lit_s"],
            s["wheels"],
            changes.len()
        );
        assert_eq!(changes.len(), first.len(), "{changes:?} vs {first:?}");
        for (a, b) in changes.iter().zip(first) {
            for key in ["lamp", "malfunction", "wheels", "kind"] {
                assert_eq!(a[key], b[key], "{a} vs {b}");
            }
            let dt = (a["t"].as_f64().unwrap() - b["t"].as_f64().unwrap()).abs();
            assert!(dt < 1e-3, "{a} vs {b}");
        }
        assert!(
            changes.iter().all(|c| c["malfunction"] == false),
            "{changes:?}"
        );
    }
    assert_eq!(summary["wheels"], serde_json::json!(["fl"]));
    // The same drive through the simulator's DBC, whose steering angle and yaw rate are
    // two's-complement signals, with the fields the VW map carries.
    let dir = root().join("target/platform-maps/formats");
    let vw_map = SignalMap::from_file(&root().join("can/maps").join(vw.1)).unwrap();
    let text = std::fs::read_to_string(root().join("can/dbc/itpms_sim.toml")).unwrap();
    let (mut map, mut keep) = (String::new(), true);
    for l in text.lines() {
        if let Some(name) = l.strip_prefix("[fields.").and_then(|n| n.strip_suffix(']')) {
            keep = vw_map.fields.contains_key(name);
        }
        if keep {
            map.push_str(l);
            map.push('\n');
        }
    }
    let map_path = dir.join("itpms_sim_vw_fields.toml");
    std::fs::write(&map_path, map).unwrap();
    let dbc = root().join("can/dbc/itpms_sim.dbc");
    let log = dir.join("twos_complement.log");
    let mut args = vec![
        "simulate",
        "--out",
        log.to_str().unwrap(),
        "--format",
        "candump",
        "--dbc",
        dbc.to_str().unwrap(),
        "--map",
        map_path.to_str().unwrap(),
    ];
    args.extend_from_slice(&sim);
    itpms(&args);
    let (twos, t) = replay(&[
        log.to_str().unwrap(),
        "--dbc",
        dbc.to_str().unwrap(),
        "--map",
        map_path.to_str().unwrap(),
    ]);
    println!(
        "two's complement DBC: lamp {} at {} s naming {}; VW sign and magnitude: at {} s",
        t["lamp"], t["lamp_first_lit_s"], t["wheels"], summary["lamp_first_lit_s"]
    );
    for key in ["lamp", "wheels", "kind"] {
        assert_eq!(t[key], summary[key], "{key}: {t} vs {summary}");
    }
    assert!(twos.iter().all(|c| c["malfunction"] == false), "{twos:?}");
    let lit = |s: &Value| s["lamp_first_lit_s"].as_f64().unwrap();
    assert!((lit(&t) - lit(summary)).abs() < 30.0);
}
