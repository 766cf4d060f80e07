//! The dependency rules of `docs/architecture.md`, checked on the workspace's manifests
//! (`cargo metadata`): the core depends on no other itpms crate; a detector, the
//! supervisor, the simulator and the CAN crate depend on the core only; the bundle on the
//! detectors and the supervisor; the replay on the CAN crate, the supervisor, the bundle and
//! the simulator;
//! nothing on the front ends (the command line, the Python package).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    missing_docs
)]

use std::collections::BTreeMap;
use std::process::Command;

/// Each workspace crate's folder (relative to the workspace) and its itpms dependencies
/// (normal, not dev or build).
fn crates() -> BTreeMap<String, (String, Vec<String>)> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let root = std::path::Path::new(root).canonicalize().unwrap();
    meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let manifest = std::path::Path::new(p["manifest_path"].as_str().unwrap());
            let folder = manifest
                .parent()
                .unwrap()
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let deps = p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().unwrap().to_string())
                .filter(|n| n.starts_with("itpms-"))
                .collect();
            (p["name"].as_str().unwrap().to_string(), (folder, deps))
        })
        .collect()
}

#[test]
fn crates_depend_one_way() {
    let crates = crates();
    let core_only = |name: &str, deps: &[String]| {
        assert!(
            deps.iter().all(|d| d == "itpms-core"),
            "{name} may depend on itpms-core only, not {deps:?}"
        );
    };
    let (_, core) = &crates["itpms-core"];
    assert!(core.is_empty(), "itpms-core depends on {core:?}");
    let mut detectors = Vec::new();
    for (name, (folder, deps)) in &crates {
        if folder.starts_with("detectors/") && folder != "detectors/bundle" {
            core_only(name, deps);
            assert_eq!(
                name,
                &format!("itpms-{}", folder.trim_start_matches("detectors/")),
                "a detector crate is named for its folder"
            );
            if folder != "detectors/conformance" {
                detectors.push(name.clone());
            }
        }
    }
    assert!(detectors.len() >= 9, "{detectors:?}");
    for name in ["itpms-supervisor", "itpms-sim", "itpms-can"] {
        core_only(name, &crates[name].1);
    }
    let (_, bundle) = &crates["itpms-detectors"];
    for d in bundle {
        assert!(
            d == "itpms-core" || d == "itpms-supervisor" || detectors.contains(d),
            "the bundle depends on {d}"
        );
    }
    for d in &detectors {
        assert!(bundle.contains(d), "the bundle's registry lacks {d}");
    }
    // The replay is built on the CAN crate, the supervisor, the bundle and the simulator
    // (for simulated drives); the front ends (the command line, the Python package) are
    // built on it, and nothing on them.
    for d in &crates["itpms-replay"].1 {
        assert!(
            [
                "itpms-core",
                "itpms-can",
                "itpms-supervisor",
                "itpms-detectors",
                "itpms-sim",
            ]
            .contains(&d.as_str()),
            "itpms-replay depends on {d}"
        );
    }
    for (name, (_, deps)) in &crates {
        for front in ["itpms-cli", "itpms-py"] {
            assert!(
                !deps.iter().any(|d| d == front),
                "{name} depends on {front}"
            );
        }
    }
}
