//! `dps lsp`: a language server over stdio, for editors.
//!
//! Built on `lsp-server` (the synchronous message loop rust-analyzer uses) and `lsp-types`:
//! no async runtime, one thread, each message handled to the end before the next, which is
//! all a checker that answers in milliseconds needs.
//!
//! - diagnostics: the document is checked as `dps check` checks the file (imports relative to
//!   its folder) on open, on every change and on save;
//! - hover: a property's type and default, an action's parameters, an entity's properties, a
//!   sensor's fields, a module's header comment, and the doc comment (the `//` lines right
//!   above) of each;
//! - go to definition: entities, actions, properties, sensors, rules, hardware profiles and
//!   imported modules; the `std::` modules are materialised as files in a cache folder
//!   (`index::materialise_stdlib`) so that a definition in them opens like any other;
//! - completion: the names in scope (the document's and its imports'), properties after `.`,
//!   modules after `std::`, and the keywords;
//! - formatting: `dps fmt`'s layout (nothing when the document does not parse).

mod check;
mod index;
mod text;

use std::collections::HashMap;
use std::path::PathBuf;

use lsp_server::{Connection, ErrorCode, Message, Notification, Request, Response};
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use lsp_types::{
    CompletionItem, CompletionItemKind, CompletionOptions, CompletionResponse,
    GotoDefinitionResponse, Hover, HoverContents, HoverProviderCapability, Location, MarkupContent,
    MarkupKind, OneOf, Position, PublishDiagnosticsParams, Range, ServerCapabilities,
    TextDocumentSyncCapability, TextDocumentSyncKind, TextEdit, Uri,
};

use index::{Index, Lookup, What};
use text::{LineIndex, path_to_uri, uri_to_path};

/// Serve LSP on stdin/stdout until the client says `exit`.
pub fn serve_stdio() -> Result<(), String> {
    let (conn, io) = Connection::stdio();
    serve(&conn)?;
    drop(conn);
    io.join().map_err(|e| e.to_string())
}

/// Serve one client on a connection: the handshake, then every message until `shutdown`.
pub fn serve(conn: &Connection) -> Result<(), String> {
    let caps = ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Kind(TextDocumentSyncKind::FULL)),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![".".into(), ":".into()]),
            ..CompletionOptions::default()
        }),
        document_formatting_provider: Some(OneOf::Left(true)),
        ..ServerCapabilities::default()
    };
    let caps = serde_json::to_value(caps).map_err(|e| e.to_string())?;
    conn.initialize(caps).map_err(|e| e.to_string())?;
    let mut server = Server {
        docs: HashMap::new(),
        stdlib: index::materialise_stdlib(),
    };
    for msg in &conn.receiver {
        match msg {
            Message::Request(req) => {
                if conn.handle_shutdown(&req).map_err(|e| e.to_string())? {
                    return Ok(());
                }
                let id = req.id.clone();
                let resp =
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| server.request(req)))
                        .unwrap_or_else(|_| {
                            Response::new_err(
                                id,
                                ErrorCode::InternalError as i32,
                                "internal error in dps lsp (a bug; please report it)".into(),
                            )
                        });
                conn.sender.send(resp.into()).map_err(|e| e.to_string())?;
            }
            Message::Notification(n) => {
                let out =
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| server.notify(n)))
                        .unwrap_or_default();
                for m in out {
                    conn.sender.send(m.into()).map_err(|e| e.to_string())?;
                }
            }
            Message::Response(_) => {}
        }
    }
    Ok(())
}

/// An open document.
struct Doc {
    text: String,
    path: Option<PathBuf>,
    /// The index of the last text that parsed (kept while the user is mid-edit).
    index: Option<Index>,
}

struct Server {
    docs: HashMap<Uri, Doc>,
    stdlib: Option<PathBuf>,
}

impl Server {
    fn notify(&mut self, n: Notification) -> Vec<Notification> {
        use lsp_types::notification::{
            DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument, DidSaveTextDocument,
        };
        let uri = match n.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let Ok(p) =
                    n.extract::<lsp_types::DidOpenTextDocumentParams>(DidOpenTextDocument::METHOD)
                else {
                    return Vec::new();
                };
                let uri = p.text_document.uri;
                self.docs.insert(
                    uri.clone(),
                    Doc {
                        path: uri_to_path(&uri),
                        text: p.text_document.text,
                        index: None,
                    },
                );
                uri
            }
            DidChangeTextDocument::METHOD => {
                let Ok(p) = n.extract::<lsp_types::DidChangeTextDocumentParams>(
                    DidChangeTextDocument::METHOD,
                ) else {
                    return Vec::new();
                };
                let uri = p.text_document.uri;
                let Some(doc) = self.docs.get_mut(&uri) else {
                    return Vec::new();
                };
                for change in p.content_changes {
                    match change.range {
                        // Full sync is what the server asks for; a ranged change is applied too.
                        Some(r) => {
                            let ix = LineIndex::new(&doc.text);
                            let (s, e) = (ix.offset(r.start), ix.offset(r.end));
                            doc.text.replace_range(s..e.max(s), &change.text);
                        }
                        None => doc.text = change.text,
                    }
                }
                uri
            }
            DidSaveTextDocument::METHOD => {
                let Ok(p) =
                    n.extract::<lsp_types::DidSaveTextDocumentParams>(DidSaveTextDocument::METHOD)
                else {
                    return Vec::new();
                };
                p.text_document.uri
            }
            DidCloseTextDocument::METHOD => {
                let Ok(p) = n
                    .extract::<lsp_types::DidCloseTextDocumentParams>(DidCloseTextDocument::METHOD)
                else {
                    return Vec::new();
                };
                self.docs.remove(&p.text_document.uri);
                return vec![publish(p.text_document.uri, Vec::new())];
            }
            _ => return Vec::new(),
        };
        let Some(doc) = self.docs.get_mut(&uri) else {
            return Vec::new();
        };
        if let Some(ix) = Index::build(doc.path.as_deref(), &doc.text, self.stdlib.as_deref()) {
            doc.index = Some(ix);
        }
        let diags = check::diagnostics(doc.path.as_deref(), &doc.text);
        vec![publish(uri, diags)]
    }

    fn request(&mut self, req: Request) -> Response {
        use lsp_types::request::{Completion, Formatting, GotoDefinition, HoverRequest};
        let id = req.id.clone();
        let method = req.method.clone();
        let result = match method.as_str() {
            HoverRequest::METHOD => answer(req, |p: lsp_types::HoverParams| {
                let at = p.text_document_position_params;
                self.hover(&at.text_document.uri, at.position)
            }),
            GotoDefinition::METHOD => answer(req, |p: lsp_types::GotoDefinitionParams| {
                let at = p.text_document_position_params;
                self.definition(&at.text_document.uri, at.position)
            }),
            Completion::METHOD => answer(req, |p: lsp_types::CompletionParams| {
                let at = p.text_document_position;
                self.completion(&at.text_document.uri, at.position)
            }),
            Formatting::METHOD => answer(req, |p: lsp_types::DocumentFormattingParams| {
                self.format(&p.text_document.uri)
            }),
            other => {
                return Response::new_err(
                    id,
                    ErrorCode::MethodNotFound as i32,
                    format!("dps lsp does not handle `{other}`"),
                );
            }
        };
        match result {
            Ok(Ok(v)) => Response::new_ok(id, v),
            Ok(Err(e)) => Response::new_err(id, ErrorCode::InternalError as i32, e.to_string()),
            Err(e) => Response::new_err(id, ErrorCode::InvalidParams as i32, e),
        }
    }

    /// The document, its index and the byte offset of a position in it.
    fn at(&self, uri: &Uri, pos: Position) -> Option<(&Doc, &Index, usize)> {
        let doc = self.docs.get(uri)?;
        let ix = doc.index.as_ref()?;
        Some((doc, ix, LineIndex::new(&doc.text).offset(pos)))
    }

    fn hover(&self, uri: &Uri, pos: Position) -> Option<Hover> {
        let (doc, ix, at) = self.at(uri, pos)?;
        let lines = LineIndex::new(&doc.text);
        let (value, range) = match ix.lookup(at) {
            Lookup::Nothing => return None,
            Lookup::Module(u) => (ix.module_hover(u), lines.range(u.span.0, u.span.1)),
            Lookup::Names((s, e), defs) => {
                let text = defs
                    .iter()
                    .map(|d| d.hover.as_str())
                    .collect::<Vec<_>>()
                    .join("\n\n---\n\n");
                (text, lines.range(s, e))
            }
        };
        Some(Hover {
            contents: HoverContents::Markup(MarkupContent {
                kind: MarkupKind::Markdown,
                value,
            }),
            range: Some(range),
        })
    }

    fn location(
        &self,
        uri: &Uri,
        ix: &Index,
        file: usize,
        span: (usize, usize),
    ) -> Option<Location> {
        let f = ix.files.get(file)?;
        let target = if file == 0 {
            uri.clone()
        } else {
            path_to_uri(f.path.as_ref()?)?
        };
        let lines = LineIndex::new(&f.text);
        Some(Location::new(target, lines.range(span.0, span.1)))
    }

    fn definition(&self, uri: &Uri, pos: Position) -> Option<GotoDefinitionResponse> {
        let (_, ix, at) = self.at(uri, pos)?;
        let loc = match ix.lookup(at) {
            Lookup::Nothing => None,
            Lookup::Module(u) => u.file.and_then(|k| self.location(uri, ix, k, (0, 0))),
            Lookup::Names(_, defs) => defs
                .first()
                .and_then(|d| self.location(uri, ix, d.file, d.name_span)),
        }?;
        Some(GotoDefinitionResponse::Scalar(loc))
    }

    fn completion(&self, uri: &Uri, pos: Position) -> Option<CompletionResponse> {
        let (doc, ix, at) = self.at(uri, pos)?;
        let before = &doc.text[..at];
        let word_start = before
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
            .map(|i| i + 1)
            .unwrap_or(0);
        let head = &before[..word_start];
        let mut items: Vec<CompletionItem> = Vec::new();
        if head.ends_with("std::") {
            for (name, _) in crate::model::stdlib::MODULES {
                items.push(item(
                    name,
                    CompletionItemKind::MODULE,
                    format!("std::{name}"),
                ));
            }
            return Some(CompletionResponse::Array(items));
        }
        let after_dot = head.ends_with('.');
        let mut seen = std::collections::BTreeSet::new();
        for d in &ix.defs {
            if (after_dot && d.what != What::Property) || !seen.insert((d.name.clone(), d.what)) {
                continue;
            }
            let kind = match d.what {
                What::Entity => CompletionItemKind::VARIABLE,
                What::Action => CompletionItemKind::FUNCTION,
                What::Sensor => CompletionItemKind::EVENT,
                What::Property => CompletionItemKind::FIELD,
                What::Rule => CompletionItemKind::METHOD,
                What::Hardware => CompletionItemKind::MODULE,
            };
            items.push(item(&d.name, kind, d.signature.clone()));
        }
        if !after_dot {
            for k in crate::syntax::KEYWORDS.iter().chain(BLOCK_WORDS) {
                items.push(item(k, CompletionItemKind::KEYWORD, "keyword".into()));
            }
        }
        Some(CompletionResponse::Array(items))
    }

    fn format(&self, uri: &Uri) -> Option<Vec<TextEdit>> {
        let doc = self.docs.get(uri)?;
        let formatted = crate::fmt::format("document", &doc.text).ok()?;
        if formatted == doc.text {
            return Some(Vec::new());
        }
        let all: Range = LineIndex::new(&doc.text).all();
        Some(vec![TextEdit::new(all, formatted)])
    }
}

/// A request's parameters handed to `f`, and its answer as JSON (the outer error: the
/// parameters did not fit the method).
fn answer<P: serde::de::DeserializeOwned, R: serde::Serialize>(
    req: Request,
    f: impl FnOnce(P) -> R,
) -> Result<Result<serde_json::Value, serde_json::Error>, String> {
    let method = req.method.clone();
    req.extract::<P>(&method)
        .map_err(|e| format!("{e:?}"))
        .map(|(_, p)| serde_json::to_value(f(p)))
}

fn item(label: &str, kind: CompletionItemKind, detail: String) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail: Some(detail),
        ..CompletionItem::default()
    }
}

fn publish(uri: Uri, diagnostics: Vec<lsp_types::Diagnostic>) -> Notification {
    use lsp_types::notification::PublishDiagnostics;
    Notification::new(
        PublishDiagnostics::METHOD.to_string(),
        PublishDiagnosticsParams {
            uri,
            diagnostics,
            version: None,
        },
    )
}

/// The words of the language that are not reserved (the literal words of types and blocks);
/// completion offers them with the grammar's reserved words (`syntax::KEYWORDS`).
const BLOCK_WORDS: &[&str] = &[
    "symbol",
    "bool",
    "position",
    "int",
    "float",
    "column",
    "row",
    "weights",
    "excitation",
    "model",
    "adapt",
    "per",
    "decay",
    "grow",
    "toward",
    "chain",
    "limit",
    "motor",
    "program",
    "successes",
    "tolerance",
    "port",
    "timeout",
    "home",
    "perceive",
];
