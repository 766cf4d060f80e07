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
