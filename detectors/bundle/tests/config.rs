//! Configuration files: the default set builds, bad files name what is wrong.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use itpms_detectors::{Config, ConfigError, DetectorParams, Registry};

fn build_err(text: &str) -> String {
    match Config::from_toml(text) {
        Ok(c) => c.build(&Registry::builtin()).unwrap_err().to_string(),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_default_set_builds() {
    let s = Config::default_set()
        .unwrap()
        .build(&Registry::builtin())
        .unwrap();
    assert_eq!(
        s.detector_names(),
        [
            "radius-deviation",
            "load-sensitivity",
            "wheel-spectrum",
            "force-balance"
        ]
    );
    assert_eq!(s.fusion().name(), "weighted-sum");
}

#[test]
fn json_and_toml_say_the_same() {
    let toml = Config::from_toml(
        "[supervisor.fusion]\nrule = \"majority-vote\"\nk = 2\n[[detector]]\ntype = \"beta-comparator\"\n[[detector]]\ntype = \"radius-deviation\"\n[detector.limits]\nmin_speed_mps = 10.0\n",
    )
    .unwrap();
    let json = Config::from_json(
        r#"{"supervisor": {"fusion": {"rule": "majority-vote", "k": 2}},
            "detector": [{"type": "beta-comparator"},
                         {"type": "radius-deviation", "limits": {"min_speed_mps": 10.0}}]}"#,
    )
    .unwrap();
    assert_eq!(toml.supervisor, json.supervisor);
    assert_eq!(toml.detector, json.detector);
    let s = json.build(&Registry::builtin()).unwrap();
    assert_eq!(s.detector_names(), ["beta-comparator", "radius-deviation"]);
    assert_eq!(s.fusion().name(), "majority-vote");
}

#[test]
fn bad_files_name_the_detector_and_the_field() {
    let e = build_err("[[detector]]\ntype = \"radius-deviaton\"");
    assert!(
        e.contains("detector 1") && e.contains("radius-deviaton") && e.contains("radius-deviation"),
        "{e}"
    );
    let e = build_err(
        "[[detector]]\ntype = \"wheel-spectrum\"\n[[detector]]\ntype = \"wheel-spectrum\"",
    );
    assert!(e.contains("detector 2") && e.contains("twice"), "{e}");
    let e = build_err("[[detector]]\ntolerance = 1");
    assert!(e.contains("detector 1") && e.contains("type"), "{e}");
    let e =
        build_err("[[detector]]\ntype = \"radius-deviation\"\n[detector.limits]\nmin_sped_mps = 3");
    assert!(e.contains("limits") && e.contains("min_sped_mps"), "{e}");
    let e = build_err("[[detector]]\ntype = \"radius-deviation\"\ntolerance = \"small\"");
    assert!(e.contains("tolerance"), "{e}");
    let e = build_err(
        "[[detector]]\ntype = \"load-sensitivity\"\n[detector.limits]\nmin_speed_mps = -1",
    );
    assert!(
        e.contains("load-sensitivity") && e.contains("limits.min_speed_mps"),
        "{e}"
    );
    let e = build_err("[supervisor.decision]\nmalfunction_after_s = 0");
    assert!(e.contains("decision.malfunction_after_s"), "{e}");
    let e = build_err("[supervisor.fusion]\nrule = \"vote\"");
    assert!(e.contains("vote"), "{e}");
    let e = build_err("[supervisor]\nfusoin = 1");
    assert!(e.contains("fusoin"), "{e}");
    let e = build_err("detectors = []");
    assert!(e.contains("detectors"), "{e}");
    let e = build_err("[[detector]\n");
    assert!(e.starts_with("configuration:"), "{e}");
}

/// A detector from outside the bundle registers by its parameter type; a tag registered
/// twice is refused.
#[test]
fn own_detectors_register_and_duplicates_are_refused() {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Mine {
        #[serde(default)]
        tolerance: f64,
    }
    impl DetectorParams for Mine {
        const TAG: &'static str = "radius-deviation";
        fn build_detector(
            self,
            _vehicle: &itpms_core::VehicleDescription,
        ) -> Result<Box<dyn itpms_core::Detector>, itpms_core::Error> {
            let _ = self.tolerance;
            Ok(Box::new(itpms_wheel_speed::RadiusDeviation::new()?))
        }
    }
    let mut r = Registry::builtin();
    assert!(
        matches!(r.register::<Mine>(), Err(ConfigError::DuplicateTag(t)) if t == "radius-deviation")
    );
    let mut own = Registry::new();
    own.register::<Mine>().unwrap();
    let s = Config::from_toml("[[detector]]\ntype = \"radius-deviation\"\ntolerance = 2")
        .unwrap()
        .build(&own)
        .unwrap();
    assert_eq!(s.detector_names(), ["radius-deviation"]);
}

#[cfg(feature = "typetag")]
#[test]
fn typetag_tags_match_the_registry() {
    use itpms_detectors::DetectorConfig;
    let configs: Vec<Box<dyn DetectorConfig>> = serde_json::from_str(
        r#"[{"type": "radius-deviation", "tolerance_share": 0.3}, {"type": "wheel-spectrum"}]"#,
    )
    .unwrap();
    let names: Vec<String> = configs
        .iter()
        .map(|c| {
            c.build(&itpms_core::VehicleDescription::default())
                .unwrap()
                .name()
                .to_string()
        })
        .collect();
    assert_eq!(names, ["radius-deviation", "wheel-spectrum"]);
    let e =
        serde_json::from_str::<Vec<Box<dyn DetectorConfig>>>(r#"[{"type": "nope"}]"#).unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
}

/// The model-based detectors build from a file with nested settings, and a bad one names
/// the field.
#[test]
fn model_based_detectors_configure_from_a_file() {
    let s = Config::from_toml(
        r#"
        [[detector]]
        type = "ct-rls"
        lambda = 25.0
        method = { instrumental_variable = { refresh_updates = 50 } }
        [detector.monitor]
        learn_blocks = 20
        [[detector]]
        type = "dt-rls"
        decimation = 10
        [[detector]]
        type = "cls"
        [detector.cautious]
        region = [0.2, 0.2, 0.2, 0.2, 0.2, 0.2]
        [[detector]]
        type = "chassis-spectrum"
        shift = 0.08
        [detector.feed]
        block_s = 20.0
        [[detector]]
        type = "uio"
        portrait = [0.02, 0.06]
        [detector.observer]
        drift_pole_radps = 0.3
        [[detector]]
        type = "kalman-input"
        [detector.filter]
        road_pole_radps = 5.0
        [[detector]]
        type = "force-balance"
        filter_hz = 6.0
        [[detector]]
        type = "body-mode"
        block_s = 30.0
        "#,
    )
    .unwrap()
    .build(&Registry::builtin())
    .unwrap();
    assert_eq!(
        s.detector_names(),
        [
            "ct-rls",
            "dt-rls",
            "cls",
            "chassis-spectrum",
            "uio",
            "kalman-input",
            "force-balance",
            "body-mode"
        ]
    );
    let e = build_err("[[detector]]\ntype = \"force-balance\"\nspring_shift = 0.01\n");
    assert!(
        e.contains("force-balance") && e.contains("spring_shift"),
        "{e}"
    );
    let e = build_err("[[detector]]\ntype = \"body-mode\"\nband_high_hz = 30.0\n");
    assert!(e.contains("body-mode") && e.contains("band_high_hz"), "{e}");
    let e = build_err("[[detector]]\ntype = \"chassis-spectrum\"\nshift = 0.01\n");
    assert!(e.contains("chassis-spectrum") && e.contains("shift"), "{e}");
    let e = build_err("[[detector]]\ntype = \"ct-rls\"\nlambda = -1.0\n");
    assert!(e.contains("ct-rls") && e.contains("lambda"), "{e}");
    let e = build_err("[[detector]]\ntype = \"cls\"\n[detector.feed]\nblock_sz = 3\n");
    assert!(e.contains("cls") && e.contains("block_sz"), "{e}");
}
