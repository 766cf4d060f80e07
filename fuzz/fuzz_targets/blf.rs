//! The Vector BLF reader, its frames decoded through the simulator's DBC and signal map.
#![no_main]

use itpms_can::LogFormat;
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| common::read_log(data, LogFormat::Blf));
