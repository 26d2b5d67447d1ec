//! Source files and spans into them.

use std::sync::Arc;

/// Which loaded file a span points into (an index into [`Sources`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct FileId(pub usize);

/// A byte range in one source file; every AST node carries one so that diagnostics can point
/// at what the user wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Span {
    pub file: FileId,
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(file: FileId, start: usize, end: usize) -> Self {
        Span { file, start, end }
    }
    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            file: self.file,
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
    pub fn len(&self) -> usize {
        self.end.saturating_sub(self.start)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One loaded file: the name shown in diagnostics and its text.
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub name: String,
    /// The text as parsed: a leading UTF-8 byte-order mark removed, and every bidirectional
    /// control character replaced by U+FFFD (the same length, so spans stay exact), so that no
    /// diagnostic ever echoes one raw.
    pub text: Arc<String>,
    /// Where bidirectional control characters were (byte offset, the character), to be
    /// reported: they can make a line display differently from what it is ("Trojan Source").
    pub bidi: Vec<(usize, char)>,
    /// The byte offset where each line starts, so that a diagnostic finds its line without
    /// scanning the file from the start (thousands of diagnostics would be quadratic).
    pub line_starts: Arc<Vec<usize>>,
}

/// The byte-order mark some editors put at the start of a UTF-8 file.
pub const BOM: char = '\u{feff}';

/// Bidirectional embedding, override and isolate controls (U+202A–U+202E, U+2066–U+2069).
pub fn is_bidi_control(c: char) -> bool {
    matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `text` with every bidirectional control replaced by U+FFFD (both are 3 bytes in UTF-8).
pub fn defuse_bidi(text: &str) -> std::borrow::Cow<'_, str> {
    if text.chars().any(is_bidi_control) {
        text.chars()
            .map(|c| if is_bidi_control(c) { '\u{fffd}' } else { c })
            .collect::<String>()
            .into()
    } else {
        text.into()
    }
}

/// Every file loaded for one scenario (the root and its imports), so that a diagnostic in an
/// imported file shows that file's name and text.
#[derive(Clone, Debug, Default)]
pub struct Sources {
    pub files: Vec<SourceFile>,
}

impl Sources {
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<String>) -> FileId {
        let mut text: String = text.into();
        if text.starts_with(BOM) {
            text.drain(..BOM.len_utf8());
        }
        let bidi: Vec<(usize, char)> = text
            .char_indices()
            .filter(|(_, c)| is_bidi_control(*c))
            .collect();
        if !bidi.is_empty() {
            text = defuse_bidi(&text).into_owned();
        }
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        self.files.push(SourceFile {
            name: defuse_bidi(&name.into()).into_owned(),
            text: Arc::new(text),
            bidi,
            line_starts: Arc::new(line_starts),
        });
        FileId(self.files.len() - 1)
    }

    pub fn get(&self, id: FileId) -> Option<&SourceFile> {
        self.files.get(id.0)
    }

    /// The text a span covers, or "" for a span that is out of range.
    pub fn text(&self, span: Span) -> &str {
        self.get(span.file)
            .and_then(|f| f.text.get(span.start..span.end))
            .unwrap_or("")
    }
}
