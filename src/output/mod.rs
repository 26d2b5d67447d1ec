//! What a user reads of a run: traces, schema graphs (DOT/JSON), plots (SVG).

/// Schema graphs as DOT and JSON.
pub mod dot;
/// Per-world play and exploit rates of `dps eval` (SVG bar chart).
pub mod eval_plot;
/// What the agent learned as a PDDL domain and problem.
pub mod pddl;
/// Excitation plots (SVG).
pub mod plot;
