//! What a user reads of a run: traces, schema graphs (DOT/JSON), plots (SVG).

/// Schema graphs as DOT and JSON.
pub mod dot;
/// Excitation plots (SVG).
pub mod plot;
