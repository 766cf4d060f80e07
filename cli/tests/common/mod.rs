//! Helpers shared by the command-line tests.
#![allow(dead_code, clippy::unwrap_used)]

use std::process::Command;

/// Runs the `itpms` binary with `args`.
pub fn itpms(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_itpms"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs `itpms` with `args`, which must succeed, and parses each line it prints as JSON.
pub fn json_lines(args: &[&str]) -> Vec<serde_json::Value> {
    let out = itpms(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A path `name` in a temporary folder of this test process; the file (or folder) is
/// removed when the value is dropped, so test runs leave no drives behind (some written here
/// are a hundred megabytes; the empty folder stays, as other tests may be writing into it).
pub fn temp(name: &str) -> TempPath {
    let dir = std::env::temp_dir().join(format!("itpms-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    TempPath(dir.join(name))
}

/// A temporary path, removed on drop (see [`temp`]).
pub struct TempPath(std::path::PathBuf);

impl std::ops::Deref for TempPath {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::path::Path> for TempPath {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TempPath {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The numbers of a JSON array.
pub fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
