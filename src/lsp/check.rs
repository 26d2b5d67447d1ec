//! The checker's problems as LSP diagnostics: the same loading as `dps check` (imports
//! relative to the document's folder), spans mapped to lines and UTF-16 columns.

use std::path::Path;

use lsp_types::{
    Diagnostic, DiagnosticRelatedInformation, DiagnosticSeverity, Location, NumberOrString,
};

use super::text::{LineIndex, path_to_uri};
use crate::syntax::{FileId, Problem, Sources, Span, ast};

/// Check the document's text (at `path`, if it has one) and say what is wrong with it.
/// A problem in an imported file is shown on the `use` that imports it.
pub fn diagnostics(path: Option<&Path>, text: &str) -> Vec<Diagnostic> {
    let checked = match path {
        Some(p) => crate::model::load_text_at(p, text),
        None => crate::model::load_text_at(Path::new("untitled.dps"), text),
    };
    let Err((problems, sources)) = checked else {
        return Vec::new();
    };
    // Spans are into the text as the loader stored it: without a leading BOM.
    let shift = if text.starts_with(crate::syntax::source::BOM) {
        crate::syntax::source::BOM.len_utf8()
    } else {
        0
    };
    let ix = LineIndex::new(text);
    let uses = crate::syntax::parse_file(FileId(0), text.get(shift..).unwrap_or(""))
        .map(|f| f.items)
        .unwrap_or_default();
    problems
        .iter()
        .map(|p| diagnostic(p, &sources, &ix, shift, &uses))
        .collect()
}

fn diagnostic(
    p: &Problem,
    sources: &Sources,
    ix: &LineIndex,
    shift: usize,
    items: &[ast::Item],
) -> Diagnostic {
    let here = |s: Span| ix.range(s.start + shift, s.end + shift);
    let mut message = p.message.clone();
    let range = match p.span() {
        Some(s) if s.file == FileId(0) => here(s),
        Some(s) => {
            let name = sources
                .get(s.file)
                .map(|f| f.name.clone())
                .unwrap_or_default();
            message = format!("in `{name}`: {message}");
            // The module's own `use`, else (imported through another module) the first one.
            match use_of(items, &name).or_else(|| first_use(items)) {
                Some(u) => here(u),
                None => ix.range(0, 0),
            }
        }
        None => ix.range(0, 0),
    };
    if let Some(h) = &p.help {
        message.push_str("\nhelp: ");
        message.push_str(h);
    }
    let mut related = Vec::new();
    for (s, label) in p.labels.iter().skip(1) {
        if s.file == FileId(0)
            && let Some(uri) = path_uri(sources)
        {
            related.push(DiagnosticRelatedInformation {
                location: Location::new(uri, here(*s)),
                message: label.clone(),
            });
        }
    }
    for r in &p.related {
        if let Some(s) = r.span()
            && s.file == FileId(0)
            && let Some(uri) = path_uri(sources)
        {
            related.push(DiagnosticRelatedInformation {
                location: Location::new(uri, here(s)),
                message: r.message.clone(),
            });
        }
    }
    Diagnostic {
        range,
        severity: Some(DiagnosticSeverity::ERROR),
        code: Some(NumberOrString::String(p.code.to_string())),
        source: Some("dps".into()),
        message,
        related_information: if related.is_empty() {
            None
        } else {
            Some(related)
        },
        ..Diagnostic::default()
    }
}

fn path_uri(sources: &Sources) -> Option<lsp_types::Uri> {
    sources
        .get(FileId(0))
        .and_then(|f| path_to_uri(Path::new(&f.name)))
}

/// The `use` of the document that imports the module the loader named `name`.
fn use_of(items: &[ast::Item], name: &str) -> Option<Span> {
    items.iter().find_map(|i| match i {
        ast::Item::Use(u) => {
            let hit = match &u.target {
                ast::UseTarget::Std(n) => name == format!("std::{n}"),
                ast::UseTarget::Path(p) => name.ends_with(p.trim_start_matches("./")),
            };
            hit.then_some(u.span)
        }
        _ => None,
    })
}

fn first_use(items: &[ast::Item]) -> Option<Span> {
    items.iter().find_map(|i| match i {
        ast::Item::Use(u) => Some(u.span),
        _ => None,
    })
}
