//! The DBC parser, and decoding of every message it defines from bytes of the input.
#![no_main]

use itpms_can::Database;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(db) = Database::parse(text) else {
        return;
    };
    let payload: Vec<u8> = data.iter().rev().take(64).copied().collect();
    for m in db.messages() {
        let _ = m.decode(&payload);
        for s in &m.signals {
            let _ = s.decode(&payload);
        }
    }
});
