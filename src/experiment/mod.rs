//! Runs a scenario's experiment stages: agent + body + stage control, producing trace records.

/// Sweep and eval dimensions (weights and readings) and `--set`.
pub mod axes;
/// Evaluating an agent on a suite of worlds over many seeds.
pub mod eval;
/// A stage goal read in the agent's predicted perceptions.
pub mod goal;
/// The memory file: a memory with the fingerprint of what it depends on.
pub mod memory_file;
/// Running stages on an environment.
pub mod run;
/// Cutting sweeps and evaluations into shards for batch schedulers, and merging them.
pub mod shard;
/// The rules world as an environment.
pub mod sim;
/// Trace records (JSON lines).
pub mod trace;
/// Weight overrides and sweep axes.
pub mod weights;
