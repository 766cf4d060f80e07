//! The signal map (TOML), checked against the simulator's DBC, then a frame of each message.
#![no_main]

use itpms_can::{Database, Frame, SampleBuilder, SignalMap};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(map) = SignalMap::parse(text) else {
        return;
    };
    let db = Database::parse(include_str!("../../can/dbc/itpms_sim.dbc")).expect("shipped DBC");
    let messages: Vec<(u32, bool)> = db.messages().iter().map(|m| (m.id, m.extended)).collect();
    let Ok(mut builder) = SampleBuilder::new(db, &map) else {
        return;
    };
    for (k, (id, extended)) in messages.into_iter().enumerate() {
        let mut frame = Frame {
            time_s: k as f64 * 0.01,
            id,
            extended,
            ..Frame::default()
        };
        for (i, b) in frame.data.iter_mut().enumerate() {
            *b = data.get(i + k).copied().unwrap_or(0);
        }
        frame.len = 8;
        let _ = builder.push(&frame);
    }
});
