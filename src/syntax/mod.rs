//! Syntax: `.dps` source text → AST with spans (pest, `grammar/dps.pest`).
