//! `dps lsp`: the language server over stdio (the server itself is `crate::lsp`).

use super::{CmdResult, Failure};

pub fn run() -> CmdResult {
    crate::lsp::serve_stdio().map_err(|e| {
        Failure::Diagnostics(vec![miette::Report::new(
            crate::syntax::Problem::new(
                "dps::lsp::io",
                format!("the language server stopped: {e}"),
            )
            .help("`dps lsp` is started by an editor and speaks LSP on stdin and stdout"),
        )])
    })
}
