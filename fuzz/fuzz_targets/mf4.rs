//! The ASAM MDF4 reader (falcon_mdf, on its reading thread), its frames decoded through the
//! simulator's DBC and signal map.
#![no_main]

use itpms_can::Mf4Reader;
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(mut reader) = Mf4Reader::from_bytes(data.to_vec()) else {
        return;
    };
    let mut builder = common::builder();
    let mut supervisor = common::supervisor();
    while let Ok(Some(frame)) = reader.next_frame() {
        if let Some(sample) = builder.push(&frame) {
            supervisor.update(&sample);
        }
    }
});
