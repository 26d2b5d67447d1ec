//! What a user reads of a run: traces, schema graphs (DOT/JSON), plots (SVG).

/// Excitation plots (SVG).
pub mod plot;
