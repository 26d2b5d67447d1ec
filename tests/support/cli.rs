//! Running the `dps` binary from an integration test: shared by the tests that drive the
//! command line (`#[path = "support/cli.rs"] mod cli;`).
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// Run `dps` with `args` from the crate's root: its exit code (-1 if killed), stdout, stderr.
pub fn dps(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run dps: {e}"));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A path in this test binary's own temporary folder (one per test binary and process).
pub fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "dps-{}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::create_dir_all(&dir);
    dir.join(name)
}
