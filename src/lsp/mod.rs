//! `dps lsp`: a language server over stdio.

/// Serve LSP on stdin/stdout until the client says `exit`.
pub fn serve_stdio() -> Result<(), String> {
    Err("not built yet".into())
}
