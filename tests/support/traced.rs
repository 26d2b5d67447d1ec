//! `dps run` with a trace and a saved memory, read back: shared by the tests that look at what
//! one run did and what it kept.

use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::Value;

/// Run `dps` with `args` (a `run` command) plus `--trace` and `--memory-out` into temporary
/// files named after `name`; returns the step records and the saved memory.
///
/// Each call has its own files (a per-process counter in the name): two tests of one binary
/// run in parallel threads and may ask for the same run, and sharing a trace file interleaved
/// their lines.
pub fn traced_run(args: &[&str], name: &str) -> (Vec<Value>, Value) {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("dps-traced-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let trace = dir.join(format!("{name}-{call}.jsonl"));
    let memory = dir.join(format!("{name}-{call}.memory.json"));
    let (t, m) = (trace.to_string_lossy(), memory.to_string_lossy());
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args(args)
        .args(["--trace", t.as_ref(), "--memory-out", m.as_ref()])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run dps: {e}"));
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&trace).unwrap_or_else(|e| panic!("{e}"));
    let steps = text
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .filter(|r| r["type"] == "step")
        .collect();
    let mem = std::fs::read_to_string(&memory).unwrap_or_else(|e| panic!("{e}"));
    (
        steps,
        serde_json::from_str(&mem).unwrap_or_else(|e| panic!("{e}")),
    )
}
