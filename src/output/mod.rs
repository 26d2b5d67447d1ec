//! What a user reads of a run: traces, schema graphs (DOT/JSON), plots (SVG).

/// Schema graphs as DOT and JSON.
pub mod dot;
/// Per-world play and exploit rates of `dps eval` (SVG bar chart).
pub mod eval_plot;
/// Why each choice: every candidate's terms and the winner's reasons (`dps explain`, reports).
pub mod explain;
/// What the agent learned as a PDDL domain and problem.
pub mod pddl;
/// Excitation plots (SVG).
pub mod plot;
/// Self-contained HTML reports of a run, and summary pages of `dps eval`/`dps sweep`.
pub mod report;
