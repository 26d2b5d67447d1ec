//! The Dev-PSchema agent (the paper, sections 2–2.2): schemas, excitation, chains, learning.
//!
//! Architecture invariant: nothing here depends on `crate::world`, `crate::model` or
//! `crate::hardware`; the agent knows its body only through `crate::body::Body`.

pub mod config;
