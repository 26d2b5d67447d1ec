//! dps — Dev-PSchema, a schema-based play generator (Kumar, Shaw et al. 2018).
//!
//! The modules follow the pipeline; `docs/architecture.md` is the map.

/// Source text → AST with spans.
pub mod syntax;
/// AST → checked model (imports, names, types, ranges).
pub mod model;
/// The checked model simulated as a rules world.
pub mod world;
/// The contract between the agent and its body (simulator or robot).
pub mod body;
/// The Dev-PSchema agent.
pub mod agent;
/// Experiment stages: agent + body, producing step records.
pub mod experiment;
/// Traces, graphs and plots.
pub mod output;
/// The YARP wire protocol.
pub mod yarp;
/// Robot bodies over YARP.
pub mod hardware;
/// The `dps` command line.
pub mod cli;
