//! The C ABI from C: `tests/c/replay.c` linked against the static library (no LTO) replays
//! a simulated R141 puncture drive, with a snapshot and restore half-way, and prints the
//! same diagnosis changes as the same replay in Rust.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    missing_docs
)]

use std::path::{Path, PathBuf};
use std::process::Command;

use itpms_detectors::{Config, Registry};
use itpms_ffi::{ItpmsSample, diagnosis_of, from_vehicle_sample, to_vehicle_sample};
use itpms_sim::{Cycle, Fault, SimConfig, Simulator};

fn drive() -> Vec<ItpmsSample> {
    let mut cfg = SimConfig::new(Cycle::Regulation, 1800.0, 3);
    for f in ["stop@1200s/300s", "puncture:fl:-20%@1260s/120s"] {
        cfg.faults.push(f.parse::<Fault>().unwrap());
    }
    let mut sim = Simulator::new(cfg).unwrap();
    let mut out = Vec::new();
    while let Some(tick) = sim.next_tick().unwrap() {
        out.push(from_vehicle_sample(&tick.sample));
    }
    out
}

/// The same replay in Rust: the lines the C program prints.
fn rust_replay(samples: &[ItpmsSample], snapshot_tick: usize) -> String {
    let config = Config::default_set().unwrap();
    let registry = Registry::builtin();
    let mut s = config.build(&registry).unwrap();
    let mut out = String::new();
    let mut last = None;
    for (tick, sample) in samples.iter().enumerate() {
        // SAFETY: the samples carry no blocks.
        let v = unsafe { to_vehicle_sample(sample) };
        let d = diagnosis_of(s.update(&v));
        let key = (d.tell_tale, d.malfunction, d.kind, d.wheels);
        if last != Some(key) {
            out.push_str(&format!(
                "{:.6} {} {} {} {}\n",
                d.time_s, d.tell_tale, d.malfunction, d.kind, d.wheels
            ));
        }
        last = Some(key);
        if tick == snapshot_tick {
            let bytes = s.snapshot();
            s = config.build(&registry).unwrap();
            s.restore(&bytes).unwrap();
        }
    }
    out
}

fn static_library() -> PathBuf {
    // Built by cargo with the test profile (the one these tests run under), no LTO.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(env!("CARGO"))
        .args(["build", "-p", "itpms-ffi", "--profile", "test", "--lib"])
        .current_dir(manifest)
        .status()
        .unwrap();
    assert!(status.success());
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest.join("../target"));
    let lib = target.join("debug/libitpms_ffi.a");
    assert!(lib.exists(), "{}", lib.display());
    lib
}

#[test]
fn a_c_program_replays_a_drive_as_rust_does() {
    let samples = drive();
    let snapshot_tick = samples.len() / 2;
    let dir = std::env::temp_dir().join(format!("itpms-ffi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin = dir.join("samples.bin");
    // The samples' bytes as the C program reads them (repr(C), no padding concerns: the
    // same compiler layout on both sides).
    let size = std::mem::size_of::<ItpmsSample>();
    // SAFETY: ItpmsSample is repr(C) plain data; the slice covers exactly the samples.
    let bytes =
        unsafe { std::slice::from_raw_parts(samples.as_ptr().cast::<u8>(), samples.len() * size) };
    std::fs::write(&bin, bytes).unwrap();

    let lib = static_library();
    let exe = dir.join("replay");
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cc = Command::new("cc")
        .args(["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(manifest.join("include"))
        .arg(manifest.join("tests/c/replay.c"))
        .arg(&lib)
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&exe)
        .output()
        .unwrap();
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let run = Command::new(&exe)
        .arg(&bin)
        .arg(snapshot_tick.to_string())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let c_out = String::from_utf8(run.stdout).unwrap();
    let rust_out = rust_replay(&samples, snapshot_tick);
    println!(
        "C replay of {} samples ({} bytes each), snapshot at tick {snapshot_tick}:\n{c_out}{}",
        samples.len(),
        size,
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(c_out, rust_out);
    // The lamp lit on the front left (bit 0) for a puncture (kind 1).
    assert!(c_out.lines().any(|l| l.ends_with(" 1 0 1 1")), "{c_out}");
    let _ = std::fs::remove_dir_all(&dir);
}
