//! Snapshot loading into a supervisor with the default set: the bytes as they are (first
//! input byte even), or resealed with a valid header and checksum (odd), so that the fuzzer
//! also reaches what lies behind the checksum.
#![no_main]

use crc::{CRC_32_ISO_HDLC, Crc};
use itpms_supervisor::{FORMAT_VERSION, MAGIC};
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, body)) = data.split_first() else {
        return;
    };
    let mut supervisor = common::supervisor();
    let before = supervisor.snapshot();
    let bytes = if mode % 2 == 0 {
        body.to_vec()
    } else {
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        b.extend_from_slice(body);
        let crc = Crc::<u32>::new(&CRC_32_ISO_HDLC).checksum(&b);
        b.extend_from_slice(&crc.to_le_bytes());
        b
    };
    if supervisor.restore(&bytes).is_err() {
        // On any error nothing changes.
        assert_eq!(
            supervisor.snapshot(),
            before,
            "a failed restore changed the supervisor"
        );
    }
});
