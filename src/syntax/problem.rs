//! Problems found in what the user wrote, as miette diagnostics.
//!
//! Every problem has a code (`dps::parse::…`, `dps::check::…`), a message in cedar's style
//! (lowercase, no final period, user text in backticks), labelled spans and help.

use std::fmt;
use std::sync::Arc;

use miette::{LabeledSpan, SourceSpan};

use super::source::{Sources, Span};

/// One problem with a scenario.
#[derive(Debug, Clone)]
pub struct Problem {
    pub code: &'static str,
    pub message: String,
    pub help: Option<String>,
    /// Labelled spans; the first is the primary one.
    pub labels: Vec<(Span, String)>,
    /// Further problems that explain this one (e.g. the other rule of a conflict when it is in
    /// another file, or each step of an import cycle).
    pub related: Vec<Problem>,
    source: Option<IndexedSource>,
}

/// A file's text with its line index, as miette reads it: only the lines around a span are
/// looked at (miette's own `str` source scans from the start of the file for each span).
#[derive(Debug, Clone)]
struct IndexedSource {
    name: String,
    text: Arc<String>,
    line_starts: Arc<Vec<usize>>,
}

impl IndexedSource {
    /// The line (0-based) that holds byte `at`.
    fn line_of(&self, at: usize) -> usize {
        self.line_starts
            .partition_point(|&s| s <= at)
            .saturating_sub(1)
    }
}

impl miette::SourceCode for IndexedSource {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'a> + 'a>, miette::MietteError> {
        let end = span.offset() + span.len();
        if end > self.text.len() {
            return Err(miette::MietteError::OutOfBounds);
        }
        let first = self.line_of(span.offset()).saturating_sub(before);
        let last = self.line_of(end.saturating_sub(1).max(span.offset())) + after + 1;
        let from = self.line_starts.get(first).copied().unwrap_or(0);
        let to = self
            .line_starts
            .get(last + 1)
            .copied()
            .unwrap_or(self.text.len());
        let window = self.text.get(from..to).unwrap_or("");
        let inner = SourceSpan::from((span.offset() - from, span.len()));
        let got = <str as miette::SourceCode>::read_span(window, &inner, before, after)?;
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.name.clone(),
            got.data(),
            SourceSpan::from((got.span().offset() + from, got.span().len())),
            got.line() + first,
            got.column(),
            got.line_count() + first,
        )))
    }
}

impl Problem {
    pub fn new(code: &'static str, message: impl Into<String>) -> Self {
        Problem {
            code,
            message: message.into(),
            help: None,
            labels: Vec::new(),
            related: Vec::new(),
            source: None,
        }
    }

    /// A problem pointing at one span.
    pub fn at(
        code: &'static str,
        message: impl Into<String>,
        span: Span,
        label: impl Into<String>,
    ) -> Self {
        Problem::new(code, message).label(span, label)
    }

    pub fn label(mut self, span: Span, label: impl Into<String>) -> Self {
        self.labels.push((span, label.into()));
        self
    }

    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    pub fn with_related(mut self, related: Problem) -> Self {
        self.related.push(related);
        self
    }

    /// The primary span, if the problem has one.
    pub fn span(&self) -> Option<Span> {
        self.labels.first().map(|(s, _)| *s)
    }

    /// Attach the text of the file the spans point into, so the diagnostic renders on its own.
    /// Labels in another file than the primary one become related notes.
    pub fn resolve(mut self, sources: &Sources) -> Self {
        if let Some(primary) = self.span() {
            if let Some(file) = sources.get(primary.file) {
                self.source = Some(match excerpt(&file.text, primary) {
                    // A very long line would be printed whole: show a window of it instead.
                    Some((line, start, text)) => {
                        for (sp, _) in self.labels.iter_mut() {
                            if sp.file == primary.file {
                                sp.start = sp.start.saturating_sub(start);
                                sp.end = sp.end.saturating_sub(start).min(text.len());
                            }
                        }
                        IndexedSource {
                            name: format!("{} (line {line}, excerpt)", file.name),
                            line_starts: Arc::new(
                                std::iter::once(0)
                                    .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                                    .collect(),
                            ),
                            text: Arc::new(text),
                        }
                    }
                    None => IndexedSource {
                        name: file.name.clone(),
                        text: file.text.clone(),
                        line_starts: file.line_starts.clone(),
                    },
                });
            }
            let (same, other): (Vec<_>, Vec<_>) = self
                .labels
                .drain(..)
                .partition(|(s, _)| s.file == primary.file);
            self.labels = same;
            for (span, label) in other {
                self.related
                    .push(Problem::at(self.code, label.clone(), span, label));
            }
        }
        self.related = self.related.drain(..).map(|r| r.resolve(sources)).collect();
        self
    }
}

/// Lines longer than this are shown as an excerpt around the span.
const LONG_LINE: usize = 300;

/// For a span on a very long line: (line number, byte offset of the excerpt, excerpt text).
fn excerpt(text: &str, span: Span) -> Option<(usize, usize, String)> {
    let at = span.start.min(text.len());
    let line_start = text[..floor(text, at)]
        .rfind('\n')
        .map(|i| i + 1)
        .unwrap_or(0);
    let line_end = text[floor(text, at)..]
        .find('\n')
        .map(|i| at + i)
        .unwrap_or(text.len());
    if line_end - line_start <= LONG_LINE {
        return None;
    }
    let start = floor(text, at.saturating_sub(60).max(line_start));
    let end = floor(text, (span.end.max(at) + 60).min(line_end).min(at + 200));
    let line = text[..line_start].matches('\n').count() + 1;
    Some((line, start, text[start..end].to_string()))
}

/// The nearest char boundary at or before `i`.
fn floor(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Problem {}

impl miette::Diagnostic for Problem {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.as_ref().map(|s| s as &dyn miette::SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        self.source.as_ref()?;
        let len = self.source.as_ref().map(|s| s.text.len()).unwrap_or(0);
        Some(Box::new(self.labels.iter().map(move |(span, label)| {
            let start = span.start.min(len);
            let end = span.end.clamp(start, len);
            LabeledSpan::new_with_span(
                if label.is_empty() {
                    None
                } else {
                    Some(label.clone())
                },
                SourceSpan::from(start..end),
            )
        })))
    }
    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        if self.related.is_empty() {
            None
        } else {
            Some(Box::new(
                self.related.iter().map(|r| r as &dyn miette::Diagnostic),
            ))
        }
    }
}

/// All the problems found in one scenario (never only the first).
#[derive(Debug, Clone, Default)]
pub struct Diagnostics {
    pub problems: Vec<Problem>,
}

impl Diagnostics {
    pub fn is_empty(&self) -> bool {
        self.problems.is_empty()
    }
    pub fn len(&self) -> usize {
        self.problems.len()
    }
    /// The codes of all problems, in order (for tests).
    pub fn codes(&self) -> Vec<&'static str> {
        self.problems.iter().map(|p| p.code).collect()
    }
}

impl From<Diagnostics> for Vec<miette::Report> {
    fn from(d: Diagnostics) -> Self {
        d.problems.into_iter().map(miette::Report::new).collect()
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for p in &self.problems {
            writeln!(f, "{}: {}", p.code, p.message)?;
        }
        Ok(())
    }
}
