//! dps — Dev-PSchema, a schema-based play generator (Kumar, Shaw et al. 2018).
//!
//! The modules follow the pipeline; `docs/architecture.md` is the map.

/// Every dps program (the command line, the benches, the tests, the Python module) allocates
/// through mimalloc: a memory of 10^5 schemas is millions of small allocations made on every
/// core, and glibc's per-thread arenas grow a page at a time, a system call each (issue 9;
/// docs/performance.md, "Session 12").
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

// The Dev-PSchema agent.
pub mod agent;
// The contract between the agent and its body (simulator or robot).
pub mod body;
/// Small sorted maps of property names to values (perceptions and patterns).
pub mod props;
// The `dps` command line.
pub mod cli;
// Experiment stages: agent + body, producing step records.
pub mod experiment;
// `dps fmt`: the canonical layout of `.dps` files.
pub mod fmt;
// Reading and writing files safely: bounded reads, exclusive temporary files.
pub mod files;
// Robot bodies over YARP.
pub mod hardware;
// AST → checked model (imports, names, types, ranges).
pub mod model;
// `dps lsp`: the language server (diagnostics, hover, definitions, completion, formatting).
pub mod lsp;
// Traces, graphs and plots.
pub mod output;
// Source text → AST with spans.
pub mod syntax;
// The checked model simulated as a rules world.
pub mod world;
// The YARP wire protocol.
pub mod yarp;
