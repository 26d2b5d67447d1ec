//! Runs a scenario's experiment stages: agent + body + stage control, producing trace records.

/// Trace records (JSON lines).
pub mod trace;
/// Weight overrides and sweep axes.
pub mod weights;
