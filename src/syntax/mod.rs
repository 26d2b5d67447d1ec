//! Syntax: `.dps` source text → AST with spans (pest, `grammar/dps.pest`).
//!
//! The parser never stops at the first problem it can report: brackets nested too deep,
//! invalid UTF-8 and syntax errors are all [`Problem`]s, and a file that fails to parse gives
//! its problems back instead of an AST.

// Problems carry their source text so that they render on their own; they are built rarely.
#![allow(clippy::result_large_err)]

pub mod ast;
mod parse;
pub mod problem;
pub mod source;

pub use parse::{KEYWORDS, MAX_NESTING, parse_condition, parse_expr, parse_file};
pub use problem::{Diagnostics, Problem};
pub use source::{FileId, SourceFile, Sources, Span};
