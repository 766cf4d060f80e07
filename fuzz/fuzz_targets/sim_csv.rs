//! The simulator CSV reader, its samples run through a supervisor with the default set.
#![no_main]

use itpms_can::SimCsvReader;
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(mut reader) = SimCsvReader::new(data, false) else {
        return;
    };
    let mut supervisor = common::supervisor();
    while let Ok(Some(sample)) = reader.next_sample(|_| {}) {
        supervisor.update(&sample);
    }
});
