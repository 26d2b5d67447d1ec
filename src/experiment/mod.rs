//! Runs a scenario's experiment stages: agent + body + stage control, producing trace records.

/// The memory file: a memory with the fingerprint of what it depends on.
pub mod memory_file;
/// Running stages on an environment.
pub mod run;
/// The rules world as an environment.
pub mod sim;
/// Trace records (JSON lines).
pub mod trace;
/// Weight overrides and sweep axes.
pub mod weights;
