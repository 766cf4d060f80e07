//! Supervisor configuration (TOML): parsed, built with the built-in registry, run a few ticks.
#![no_main]

use itpms_core::{PerWheel, Signal, VehicleSample};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(config) = itpms_detectors::Config::from_toml(text) else {
        return;
    };
    let Ok(mut supervisor) = config.build(&itpms_detectors::Registry::builtin()) else {
        return;
    };
    for k in 0..20 {
        let sample = VehicleSample {
            time_s: f64::from(k) * 0.01,
            wheel_speed_radps: PerWheel::splat(Signal::Valid(70.0)),
            ..VehicleSample::default()
        };
        supervisor.update(&sample);
    }
    let snapshot = supervisor.snapshot();
    supervisor
        .restore(&snapshot)
        .expect("a supervisor restores its own snapshot");
});
