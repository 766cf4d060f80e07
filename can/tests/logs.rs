//! The binary log readers against what independent tools wrote and read back: python-can's
//! BLFWriter and MF4Writer, a BLF written object by object (header version 2,
//! CAN_MESSAGE2, CAN_FD_MESSAGE_64, a marker, compressed and uncompressed containers) and
//! unsorted MDF4 files written block by block (read back by asammdf);
//! the expected frames are python-can's readers' output (tests/data/make_logs.py).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    missing_docs
)]

use std::path::PathBuf;

use itpms_can::{CanError, Frame, FrameReader, LogFormat};
use serde_json::Value;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/logs")
}

fn read_all(name: &str) -> Result<(Vec<Frame>, Option<LogFormat>), CanError> {
    let mut reader = FrameReader::open(&data_dir().join(name), true)?;
    let mut out = Vec::new();
    while let Some(f) = reader.next_frame(|_| {})? {
        out.push(f);
    }
    Ok((out, reader.format()))
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

fn check(name: &str, format: LogFormat) {
    let expected: Value =
        serde_json::from_str(&std::fs::read_to_string(data_dir().join("expected.json")).unwrap())
            .unwrap();
    let want = expected[name].as_array().unwrap();
    let (got, seen) = read_all(name).unwrap();
    assert_eq!(seen, Some(format), "{name}: format");
    assert_eq!(got.len(), want.len(), "{name}: frame count");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let t = w["t"].as_f64().unwrap();
        assert!(
            (g.time_s - t).abs() < 2e-6,
            "{name} frame {k}: t {} vs {t}",
            g.time_s
        );
        assert_eq!(
            u64::from(g.id),
            w["id"].as_u64().unwrap(),
            "{name} frame {k}: id"
        );
        assert_eq!(
            g.extended,
            w["extended"].as_bool().unwrap(),
            "{name} frame {k}: ext"
        );
        assert_eq!(
            g.remote,
            w["remote"].as_bool().unwrap(),
            "{name} frame {k}: remote"
        );
        assert_eq!(g.fd, w["fd"].as_bool().unwrap(), "{name} frame {k}: fd");
        // ASAM MDF counts bus channels from 1; python-can's MF4Writer writes its channel
        // number (from 0) as it is.
        let channel = w["channel"].as_u64().unwrap();
        let channel = if format == LogFormat::Mf4 {
            channel.saturating_sub(1)
        } else {
            channel
        };
        assert_eq!(u64::from(g.channel), channel, "{name} frame {k}: channel");
        if !g.remote {
            assert_eq!(
                hex(g.payload()),
                w["data"].as_str().unwrap(),
                "{name} frame {k}"
            );
        }
    }
}

#[test]
fn blf_of_python_can_reads_as_python_can_reads_it() {
    check("python_can.blf", LogFormat::Blf);
}

#[test]
fn blf_with_version_2_headers_can_message2_and_fd64_objects() {
    check("objects_v2.blf", LogFormat::Blf);
}

#[test]
fn mf4_of_python_can_reads_as_python_can_reads_it() {
    // Transposed and deflated DZ blocks (python-can's default), plain DT, deflated DZ.
    for name in [
        "python_can.mf4",
        "python_can_plain.mf4",
        "python_can_deflate.mf4",
    ] {
        check(name, LogFormat::Mf4);
    }
}

#[test]
fn unsorted_mf4_data_groups_read_as_asammdf_reads_them() {
    // Data and remote frames as two channel groups in one record stream, DT and DZ.
    for name in ["unsorted.mf4", "unsorted_dz.mf4"] {
        check(name, LogFormat::Mf4);
    }
}

#[test]
fn an_mf4_stream_is_refused_naming_why_and_a_corrupt_mf4_is_an_error() {
    let bytes = std::fs::read(data_dir().join("python_can.mf4")).unwrap();
    let mut reader = FrameReader::new(&bytes[..], None, false);
    let e = reader.next_frame(|_| {}).unwrap_err();
    assert!(e.to_string().contains("MF4"), "{e}");
    let cut = std::env::temp_dir().join(format!("itpms-cut-{}.mf4", std::process::id()));
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let result = FrameReader::open(&cut, false).and_then(|mut r| {
        while r.next_frame(|_| {})?.is_some() {}
        Ok(())
    });
    let _ = std::fs::remove_file(&cut);
    let e = result.expect_err("a cut MF4 is an error");
    println!("{e}");
    assert!(e.to_string().contains("MF4"), "{e}");
}

#[test]
fn truncated_and_corrupt_blf_is_an_error_naming_the_offset() {
    let bytes = std::fs::read(data_dir().join("python_can.blf")).unwrap();
    for cut in [10, 150, 400, bytes.len() - 8] {
        let mut reader = FrameReader::new(&bytes[..cut], None, false);
        let mut result = Ok(Some(Frame::default()));
        while let Ok(Some(_)) = result {
            result = reader.next_frame(|_| {});
        }
        let e = result.expect_err("a cut file is an error");
        assert!(e.to_string().contains("BLF at byte"), "{e}");
    }
    let mut bad = bytes.clone();
    bad[144..148].copy_from_slice(b"XXXX");
    let mut reader = FrameReader::new(&bad[..], None, false);
    let e = reader.next_frame(|_| {}).unwrap_err();
    assert!(e.to_string().contains("LOBJ"), "{e}");
}

/// Reads `bytes` (a BLF) to the end or the first error.
fn read_blf(bytes: &[u8]) -> (Result<u64, CanError>, itpms_can::ReadStats) {
    let mut reader = FrameReader::new(bytes, None, false);
    let mut n = 0;
    loop {
        match reader.next_frame(|_| {}) {
            Ok(Some(_)) => n += 1,
            Ok(None) => return (Ok(n), reader.stats()),
            Err(e) => return (Err(e), reader.stats()),
        }
    }
}

#[test]
fn a_corrupt_zlib_block_is_an_error_and_an_unknown_object_a_counted_skip() {
    let bytes = std::fs::read(data_dir().join("python_can.blf")).unwrap();
    // The first container's compressed data start after its two 16-byte headers.
    let mut bad = bytes.clone();
    for b in &mut bad[144 + 32 + 2..144 + 32 + 40] {
        *b ^= 0x5A;
    }
    let (result, _) = read_blf(&bad);
    let e = result.expect_err("a corrupt zlib block is an error");
    println!("{e}");
    assert!(e.to_string().contains("zlib"), "{e}");
    // The version-2 file holds a global marker (object type 96) and error frames are left
    // out: counted, skipped.
    let v2 = std::fs::read(data_dir().join("objects_v2.blf")).unwrap();
    let (n, stats) = read_blf(&v2);
    assert_eq!(n.unwrap(), 285);
    assert_eq!(stats.skipped, 1, "{stats:?}");
    // An object type no reader knows, then a CAN message, in an uncompressed container:
    // the first skipped and counted, the second read.
    let object = |kind: u32, body: &[u8]| -> Vec<u8> {
        let size = 32 + body.len() as u32;
        let mut o = b"LOBJ".to_vec();
        o.extend_from_slice(&32u16.to_le_bytes());
        o.extend_from_slice(&1u16.to_le_bytes());
        o.extend_from_slice(&size.to_le_bytes());
        o.extend_from_slice(&kind.to_le_bytes());
        o.extend_from_slice(&1u32.to_le_bytes()); // 10 us stamps
        o.extend_from_slice(&[0; 4]);
        o.extend_from_slice(&500u64.to_le_bytes()); // 5 ms
        o.extend_from_slice(body);
        o
    };
    let mut inner = object(9999, &[7; 20]);
    let mut can = vec![1, 0, 0, 3];
    can.extend_from_slice(&0x123u32.to_le_bytes());
    can.extend_from_slice(&[0xAA, 0xBB, 0xCC, 0, 0, 0, 0, 0]);
    inner.extend(object(1, &can));
    let mut file = v2[..144].to_vec();
    let size = 32 + inner.len() as u32;
    file.extend_from_slice(b"LOBJ");
    file.extend_from_slice(&16u16.to_le_bytes());
    file.extend_from_slice(&1u16.to_le_bytes());
    file.extend_from_slice(&size.to_le_bytes());
    file.extend_from_slice(&10u32.to_le_bytes());
    file.extend_from_slice(&0u16.to_le_bytes());
    file.extend_from_slice(&[0; 6]);
    file.extend_from_slice(&(inner.len() as u32).to_le_bytes());
    file.extend_from_slice(&[0; 4]);
    file.extend(inner);
    let mut reader = FrameReader::new(&file[..], None, true);
    let f = reader.next_frame(|_| {}).unwrap().expect("the CAN message");
    assert_eq!((f.id, f.payload()), (0x123, &[0xAA, 0xBB, 0xCC][..]));
    assert!(reader.next_frame(|_| {}).unwrap().is_none());
    assert_eq!(reader.stats().skipped, 1);
}

#[test]
fn a_bad_mdf_block_link_is_an_error_not_a_panic() {
    let bytes = std::fs::read(data_dir().join("unsorted.mf4")).unwrap();
    let dir = std::env::temp_dir().join(format!("itpms-mf4-links-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The header block's first link (the first data group) pointing past the end, at the
    // identification block, and into the middle of a block.
    for (k, link) in [u64::MAX / 2, bytes.len() as u64 + 64, 0u64, 70]
        .into_iter()
        .enumerate()
    {
        let mut bad = bytes.clone();
        bad[64 + 24..64 + 32].copy_from_slice(&link.to_le_bytes());
        let path = dir.join(format!("bad{k}.mf4"));
        std::fs::write(&path, &bad).unwrap();
        let result = FrameReader::open(&path, false).and_then(|mut r| {
            let mut n = 0u64;
            while r.next_frame(|_| {})?.is_some() {
                n += 1;
            }
            Ok(n)
        });
        println!("link {link}: {result:?}");
        match result {
            Err(e) => assert!(e.to_string().contains("MF4"), "{e}"),
            // A link of 0 is "no data group": an empty file, read as such.
            Ok(n) => assert_eq!((link, n), (0, 0)),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
