//! What the log targets share: the simulator's DBC and signal map, and a default supervisor.
#![allow(dead_code)]

use itpms_can::{Database, FrameReader, LogFormat, SampleBuilder, SignalMap};
use itpms_supervisor::Supervisor;

/// The sample builder of the simulated car's bus.
pub fn builder() -> SampleBuilder {
    let db = Database::parse(include_str!("../../can/dbc/itpms_sim.dbc")).expect("shipped DBC");
    let map = SignalMap::parse(include_str!("../../can/dbc/itpms_sim.toml")).expect("shipped map");
    SampleBuilder::new(db, &map).expect("the shipped map fits the shipped DBC")
}

/// A supervisor with the default detector set.
pub fn supervisor() -> Supervisor {
    let registry = itpms_detectors::Registry::builtin();
    itpms_detectors::Config::default_set()
        .and_then(|c| c.build(&registry))
        .expect("the default set builds")
}

/// Reads every frame of `data` in `format`, decodes it into samples and runs them through
/// a supervisor.
pub fn read_log(data: &[u8], format: LogFormat) {
    let mut reader = FrameReader::new(data, Some(format), false);
    let mut builder = builder();
    let mut supervisor = supervisor();
    while let Ok(Some(frame)) = reader.next_frame(|_| {}) {
        if let Some(sample) = builder.push(&frame) {
            supervisor.update(&sample);
        }
    }
}
