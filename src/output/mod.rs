//! What a user reads of a run: traces, schema graphs (DOT/JSON), plots (SVG).
