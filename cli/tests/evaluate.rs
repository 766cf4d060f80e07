//! `itpms evaluate` as a user runs it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

mod common;

use common::{itpms, temp};

#[test]
fn the_quick_suite_reports_fused_and_per_detector_figures() {
    let json = temp("evaluate.json");
    let o = itpms(&[
        "evaluate",
        "--suite",
        "quick",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    println!("{stdout}");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["suite"], "quick");
    let groups = doc["groups"].as_array().unwrap();
    let names: Vec<&str> = groups.iter().map(|g| g["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "fused",
            "radius-deviation",
            "load-sensitivity",
            "wheel-spectrum",
            "force-balance"
        ]
    );
    for g in groups {
        for key in [
            "detection_rate",
            "isolation_rate",
            "median_detect_s",
            "p95_detect_s",
            "false_alarms_per_1000h",
            "fault_free_hours",
        ] {
            assert!(g.get(key).is_some(), "{key} missing in {g}");
        }
        assert!(g["fault_free_hours"].as_f64().unwrap() > 10.0);
    }
    // Every party's figures per class, the same classes for each.
    let by_class = doc["by_class"].as_object().unwrap();
    assert_eq!(by_class.len(), names.len());
    let classes = |party: &str| -> Vec<String> {
        by_class[party]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                for key in [
                    "runs",
                    "detection_rate",
                    "isolation_rate",
                    "median_detect_s",
                    "p95_detect_s",
                ] {
                    assert!(c.get(key).is_some(), "{key} missing in {c}");
                }
                c["name"].as_str().unwrap().to_string()
            })
            .collect()
    };
    let fused = classes("fused");
    assert!(
        fused.contains(&"tyres -20 % single".to_string()),
        "{fused:?}"
    );
    for party in &names {
        assert_eq!(classes(party), fused, "{party}");
    }
    // The calibration of each detector's deflation evidence: on wheels without a fault
    // it drifts against a deflation.
    let calibration = doc["calibration"].as_array().unwrap();
    assert_eq!(calibration.len(), names.len() - 1);
    for c in calibration {
        if c["name"] == "force-balance" {
            // Springs and dampers only: no deflation evidence to calibrate.
            assert_eq!(c["h0_increments_per_wheel_hour"].as_f64(), Some(0.0), "{c}");
            assert!(c["adjustment"].is_null(), "{c}");
            continue;
        }
        assert!(
            c["h0_increments_per_wheel_hour"].as_f64().unwrap() > 0.0,
            "{c}"
        );
        assert!(c["h0_llr_per_wheel_hour"].as_f64().unwrap() <= 0.0, "{c}");
        // Its scale promises no more than it keeps: the adjustment coefficient is at least
        // 1 (a log-likelihood ratio's), so the false crossings its increments imply are at
        // most the ones the decision level promises.
        if let Some(adjustment) = c["adjustment"].as_f64() {
            assert!(adjustment >= 1.0, "over-confident evidence: {c}");
            assert!(
                c["implied_crossings_per_1000h"].as_f64().unwrap()
                    <= c["promised_crossings_per_1000h"].as_f64().unwrap(),
                "{c}"
            );
        }
        assert_eq!(c["adjustment_by_road"].as_array().unwrap().len(), 3, "{c}");
    }
    // Decided vs true per wheel: the fused diagnosis decides no wheel without a fault.
    let reliability = doc["reliability"].as_array().unwrap();
    assert_eq!(reliability.len(), names.len());
    assert_eq!(reliability[0]["party"], "fused");
    assert_eq!(reliability[0]["decided_healthy"], 0, "{}", reliability[0]);
    assert!(reliability[0]["decided_deflated"].as_u64().unwrap() > 0);
    // The estimated loss at -20 %: within 4 points on average, and the stated 90 %
    // interval holds the truth in at least 90 % of the runs.
    let fused_loss = doc["magnitude"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["party"] == "fused" && m["level_pct"] == 20)
        .unwrap();
    assert_eq!(fused_loss["estimated"], 15, "{fused_loss}");
    assert!(
        fused_loss["mae_pts"].as_f64().unwrap() <= 4.0,
        "{fused_loss}"
    );
    assert!(
        fused_loss["coverage"].as_f64().unwrap() >= 0.9,
        "{fused_loss}"
    );
    // The quick suite's tyre runs are the 15 patterns at -20 %, the R141 deflation: the fused
    // diagnosis names every one of them within the hour.
    let tyres: Vec<&serde_json::Value> = doc["runs_detail"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["class"].as_str().unwrap().starts_with("tyres"))
        .collect();
    assert_eq!(tyres.len(), 15);
    let isolated = tyres
        .iter()
        .filter(|r| !r["detect_s"].is_null() && r["named"] == r["faulty"])
        .count();
    assert_eq!(isolated, 15, "{isolated} of 15 isolated");
}

#[test]
fn an_unknown_detector_is_named() {
    let o = itpms(&["evaluate", "--detectors", "radius-deviation,nope"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("nope") && err.contains("radius-deviation"),
        "{err}"
    );
}

#[test]
fn the_year_suite_lives_days_of_drives_and_writes_its_json() {
    let json = temp("year.json");
    let o = itpms(&[
        "evaluate",
        "--suite",
        "year",
        "--vehicles",
        "0",
        "--days",
        "3",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    println!("{stdout}");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["suite"], "year");
    let v = &doc["vehicles"][0];
    for key in [
        "variant",
        "drives",
        "driving_h",
        "lamp_events",
        "false_alarms",
        "missed_losses",
        "malfunction_h",
        "restore_failures",
        "worst_unwarned_loss_pct",
    ] {
        assert!(!v[key].is_null(), "{key} in {v}");
    }
    // Three days are a handful of drives, each restored from the last one's snapshot.
    assert!(v["drives"].as_u64().unwrap() >= 2, "{v}");
    assert_eq!(v["restore_failures"], 0);
    assert!(v["driving_h"].as_f64().unwrap() > 0.3, "{v}");
    let bad = itpms(&["evaluate", "--suite", "year", "--days", "0"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--days"));
}
