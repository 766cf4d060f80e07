//! `itpms identify` on the CSV `itpms simulate` writes: a 10-minute class C drive of a car on
//! a rig-grade road input (no measurement noise on the input), the front-left corner
//! identified from its road input and chassis acceleration.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

mod common;

use common::{itpms, numbers, temp};
use itpms_core::RoadClass;
use itpms_core::model::{COEFFICIENT_NAMES, Coefficients};
use itpms_sim::{Cycle, SimConfig, Simulator, VehicleDescription};

const SEED: u64 = 4;
const DURATION_S: f64 = 600.0;

/// The front-left corner's true coefficients, averaged over the drive (the tyre warms up).
fn true_coefficients(vehicle: VehicleDescription) -> [f64; 6] {
    let mut cfg = SimConfig::new(Cycle::Rural, DURATION_S, SEED);
    cfg.vehicle = vehicle;
    cfg.vehicle.sensors.road_preview = true;
    cfg.road_class = Some(RoadClass::C);
    let mut sim = Simulator::new(cfg).unwrap();
    let (mut sum, mut n) = ([0.0; 6], 0.0);
    while let Some(tick) = sim.next_tick().unwrap() {
        let c = Coefficients::of(&tick.truth.corner.fl).unwrap();
        for (s, x) in sum.iter_mut().zip(c.0) {
            *s += x;
        }
        n += 1.0;
    }
    sum.map(|s| s / n)
}

#[test]
fn identifies_a_simulated_class_c_drive_within_2_percent() {
    let vehicle_file = temp("rig.toml");
    std::fs::write(&vehicle_file, "[sensors]\nroad_preview_noise_m = 0.0\n").unwrap();
    let (ticks, high) = (temp("drive.csv"), temp("drive-500hz.csv"));
    let o = itpms(&[
        "simulate",
        "--cycle",
        "rural",
        "--road-class",
        "C",
        "--duration-s",
        "600",
        "--seed",
        "4",
        "--vehicle",
        vehicle_file.to_str().unwrap(),
        "--road-input",
        "--high-rate",
        high.to_str().unwrap(),
        "--out",
        ticks.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let vehicle = itpms_sim::vehicle::from_file(&vehicle_file).unwrap();
    let truth = true_coefficients(vehicle);
    let mut rt2 = Vec::new();
    for method in ["ls", "iv"] {
        let o = itpms(&[
            "identify",
            high.to_str().unwrap(),
            "--input",
            "road_input_fl_m",
            "--output",
            "chassis_accel_fl_mps2",
            "--method",
            method,
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let got = numbers(&doc["coefficients"]);
        println!(
            "itpms identify --method {method}: R_T^2 {:.4}",
            doc["r_t_squared"]
        );
        for ((name, g), t) in COEFFICIENT_NAMES.iter().zip(&got).zip(truth) {
            println!(
                "  {name}: {g:.1} (true {t:.1}, {:+.2} %)",
                100.0 * (g / t - 1.0)
            );
            assert!((g / t - 1.0).abs() < 0.02, "{method} {name}: {g} vs {t}");
        }
        let p = &doc["physical"];
        println!("  implied corner: {p}");
        assert!(p["kt_n_per_m"].as_f64().unwrap() > 0.0);
        rt2.push(doc["r_t_squared"].as_f64().unwrap());
    }
    assert!(rt2.iter().all(|&r| r > 0.95), "{rt2:?}");
    // The text form names the same fit.
    let o = itpms(&[
        "identify",
        high.to_str().unwrap(),
        "--input",
        "road_input_fl_m",
        "--output",
        "chassis_accel_fl_mps2",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("R_T^2") && text.contains("a4 ="), "{text}");
}

#[test]
fn bad_input_names_the_problem() {
    let file = temp("small.csv");
    std::fs::write(&file, "time_s,u,y\n0,0,0\n0.1,1,x\n").unwrap();
    let o = itpms(&[
        "identify",
        file.to_str().unwrap(),
        "--input",
        "road",
        "--output",
        "y",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no column `road`") && err.contains("time_s, u, y"),
        "{err}"
    );
    let o = itpms(&[
        "identify",
        file.to_str().unwrap(),
        "--input",
        "u",
        "--output",
        "y",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("line 3") && err.contains("`x`"), "{err}");
    let o = itpms(&["identify", "/no/such.csv", "--input", "u", "--output", "y"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read /no/such.csv"));
    let o = itpms(&[
        "identify",
        file.to_str().unwrap(),
        "--input",
        "u",
        "--output",
        "y",
        "--lambda",
        "-3",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--lambda"));
}
