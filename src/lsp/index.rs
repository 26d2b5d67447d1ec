//! What a document defines and imports, for hover, go to definition and completion: every
//! property, entity, action, sensor, rule and hardware profile of the document and of the
//! modules it imports (transitively), with where it is written and its doc comment.
//!
//! Built from the parsed files (not the checked model), so that it is there while the file
//! does not check yet; the `std::` modules are read from the copies materialised on disk
//! (`stdlib_dir`), so that a definition in the standard library can be opened.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::syntax::{self, FileId, ast};

/// Imports are followed this deep at most (the loader's limit).
const MAX_DEPTH: usize = 64;

/// Files bigger than this are not indexed (the loader's limit).
const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// The kinds of things a name can stand for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum What {
    Entity,
    Action,
    Sensor,
    Property,
    Rule,
    Hardware,
}

impl What {
    fn word(self) -> &'static str {
        match self {
            What::Entity => "entity",
            What::Action => "action",
            What::Sensor => "sensor",
            What::Property => "property",
            What::Rule => "rule",
            What::Hardware => "hardware profile",
        }
    }
}

/// One definition.
#[derive(Clone, Debug)]
pub struct Definition {
    pub name: String,
    pub what: What,
    /// Index into [`Index::files`].
    pub file: usize,
    /// Where its name is written (bytes).
    pub name_span: (usize, usize),
    /// A one-line signature (`action reach(x: column, y: row)`).
    pub signature: String,
    /// Markdown for a hover.
    pub hover: String,
}

/// One file of the index: the document (index 0) or a module it imports.
#[derive(Clone, Debug)]
pub struct IndexedFile {
    /// `std::grid` or the path as imported.
    pub module: String,
    /// Where the file is on disk (for a `std::` module: its materialised copy).
    pub path: Option<PathBuf>,
    pub text: String,
}

/// A `use` of the document and the file it names.
#[derive(Clone, Debug)]
pub struct UseRef {
    pub span: (usize, usize),
    pub file: Option<usize>,
    pub module: String,
}

#[derive(Clone, Debug, Default)]
pub struct Index {
    pub files: Vec<IndexedFile>,
    pub defs: Vec<Definition>,
    pub uses: Vec<UseRef>,
}

/// Where the `std::` modules are materialised for editors to open: a cache folder per dps
/// version (`$XDG_CACHE_HOME/dps/stdlib-VERSION`, else `~/.cache/…`, else the temp folder),
/// each module written only when its text differs.
pub fn materialise_stdlib() -> Option<PathBuf> {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir);
    let dir = base
        .join("dps")
        .join(format!("stdlib-{}", env!("CARGO_PKG_VERSION")));
    std::fs::create_dir_all(&dir).ok()?;
    for (name, text) in crate::model::stdlib::MODULES {
        let path = dir.join(format!("{name}.dps"));
        if std::fs::read_to_string(&path).ok().as_deref() != Some(*text) {
            crate::files::write_atomic(&path, text.as_bytes()).ok()?;
        }
    }
    Some(dir)
}

impl Index {
    /// Index a document (at `path`, if it has one) and what it imports. `None` when the
    /// document does not parse.
    pub fn build(path: Option<&Path>, text: &str, stdlib_dir: Option<&Path>) -> Option<Index> {
        // A leading byte-order mark parses as the 3 spaces of its length, so offsets stay.
        let parsed = match text.strip_prefix(crate::syntax::source::BOM) {
            Some(rest) => syntax::parse_file(FileId(0), &format!("   {rest}")),
            None => syntax::parse_file(FileId(0), text),
        };
        let doc = parsed.ok()?;
        let mut ix = Index::default();
        ix.files.push(IndexedFile {
            module: path
                .map(|p| p.display().to_string())
                .unwrap_or_else(|| "this file".into()),
            path: path.map(Path::to_path_buf),
            text: text.to_string(),
        });
        let dir = path
            .and_then(Path::parent)
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut seen = BTreeMap::new();
        if let Some(p) = path {
            seen.insert(p.canonicalize().unwrap_or_else(|_| p.to_path_buf()), 0);
        }
        ix.add(0, &doc, &dir, stdlib_dir, &mut seen, 0);
        Some(ix)
    }

    fn add(
        &mut self,
        file: usize,
        ast: &ast::File,
        dir: &Path,
        stdlib_dir: Option<&Path>,
        seen: &mut BTreeMap<PathBuf, usize>,
        depth: usize,
    ) {
        for item in &ast.items {
            if let ast::Item::Use(u) = item {
                let target = self.import(u, dir, stdlib_dir, seen, depth);
                if file == 0 {
                    let module = match &u.target {
                        ast::UseTarget::Std(n) => format!("std::{n}"),
                        ast::UseTarget::Path(p) => p.clone(),
                    };
                    self.uses.push(UseRef {
                        span: (u.span.start, u.span.end),
                        file: target,
                        module,
                    });
                }
            } else {
                self.define(file, item);
            }
        }
    }

    /// Read and index an imported module; its index in `files`.
    fn import(
        &mut self,
        u: &ast::Use,
        dir: &Path,
        stdlib_dir: Option<&Path>,
        seen: &mut BTreeMap<PathBuf, usize>,
        depth: usize,
    ) -> Option<usize> {
        if depth >= MAX_DEPTH {
            return None;
        }
        let (module, path, text, module_dir) = match &u.target {
            ast::UseTarget::Std(n) => {
                let text = crate::model::stdlib::module(n)?;
                let path = stdlib_dir.map(|d| d.join(format!("{n}.dps")));
                (format!("std::{n}"), path, text.to_string(), PathBuf::new())
            }
            ast::UseTarget::Path(p) => {
                let full = dir.join(p);
                if full.extension().is_none_or(|e| e != "dps") {
                    return None;
                }
                let text = crate::files::read_text_bounded(&full, MAX_FILE_BYTES)
                    .ok()?
                    .ok()?;
                let parent = full.parent().map(Path::to_path_buf).unwrap_or_default();
                (p.clone(), Some(full), text, parent)
            }
        };
        let key = match &u.target {
            ast::UseTarget::Std(n) => PathBuf::from(format!("std::{n}")),
            ast::UseTarget::Path(_) => path
                .as_ref()
                .map(|p| p.canonicalize().unwrap_or_else(|_| p.clone()))
                .unwrap_or_default(),
        };
        if let Some(&k) = seen.get(&key) {
            return Some(k);
        }
        let id = self.files.len();
        seen.insert(key, id);
        let parsed = syntax::parse_file(FileId(id), &text).ok();
        self.files.push(IndexedFile { module, path, text });
        if let Some(ast) = parsed {
            self.add(id, &ast, &module_dir, stdlib_dir, seen, depth + 1);
        }
        Some(id)
    }

    fn define(&mut self, file: usize, item: &ast::Item) {
        let text = &self.files[file].text;
        let module = &self.files[file].module;
        let src = |s: crate::syntax::Span| text.get(s.start..s.end).unwrap_or("").to_string();
        let head = |s: crate::syntax::Span| first_line(text.get(s.start..s.end).unwrap_or(""));
        let mut out: Vec<Entry> = Vec::new();
        match item {
            ast::Item::Property(p) => {
                let ty = src(p.ty_span);
                let default = p.default.as_ref().map(|d| src(d.span));
                let sig = head(p.span);
                let body = match &default {
                    Some(d) => format!("Type `{ty}`, default `{d}`."),
                    None => format!("Type `{ty}`, no default (each entity that has it says)."),
                };
                out.push((
                    p.name.name.clone(),
                    What::Property,
                    span(&p.name),
                    sig,
                    body,
                ));
            }
            ast::Item::Entity(e) => {
                let sig = head(e.span);
                let props: Vec<String> = e
                    .props
                    .iter()
                    .map(|p| format!("`{}`", p.name.name))
                    .collect();
                let body = if props.is_empty() {
                    "No properties of its own.".to_string()
                } else {
                    format!("Properties: {}.", props.join(", "))
                };
                out.push((e.name.name.clone(), What::Entity, span(&e.name), sig, body));
            }
            ast::Item::Action(a) => {
                let params: Vec<String> = a
                    .params
                    .iter()
                    .map(|p| format!("`{}: {}`", p.name.name, src(p.ty_span)))
                    .collect();
                let body = if params.is_empty() {
                    "No parameters.".to_string()
                } else {
                    format!("Parameters: {}.", params.join(", "))
                };
                out.push((
                    a.name.name.clone(),
                    What::Action,
                    span(&a.name),
                    head(a.span),
                    body,
                ));
            }
            ast::Item::Sensor(s) => {
                let fields: Vec<String> = s
                    .fields
                    .iter()
                    .map(|f| format!("`{}`", f.name.name))
                    .collect();
                let sig = text
                    .get(s.span.start..s.span.end)
                    .and_then(|t| t.split('{').next())
                    .unwrap_or("")
                    .trim()
                    .to_string();
                out.push((
                    s.name.name.clone(),
                    What::Sensor,
                    span(&s.name),
                    sig,
                    format!("Fields: {}.", fields.join(", ")),
                ));
            }
            ast::Item::Rule(r) => {
                out.push((
                    r.name.name.clone(),
                    What::Rule,
                    span(&r.name),
                    head(r.span),
                    format!("Fires on `{}`.", r.action.name),
                ));
            }
            ast::Item::Hardware(h) => {
                out.push((
                    h.name.name.clone(),
                    What::Hardware,
                    span(&h.name),
                    format!("hardware {}", h.name.name),
                    "A robot profile: `dps run --hardware NAME`.".into(),
                ));
            }
            _ => {}
        }
        for (name, what, name_span, signature, body) in out {
            let doc = doc_above(text, item_start(item).unwrap_or(name_span.0));
            let mut hover = format!("```dps\n{signature}\n```\n\n{body}");
            if !doc.is_empty() {
                hover.push_str("\n\n");
                hover.push_str(&doc);
            }
            hover.push_str(&format!("\n\n*{} in `{module}`*", what.word()));
            self.defs.push(Definition {
                name,
                what,
                file,
                name_span,
                signature,
                hover,
            });
        }
    }

    /// The definitions a name at `offset` of the document may stand for, the likeliest first.
    pub fn lookup(&self, offset: usize) -> Lookup<'_> {
        let text = &self.files[0].text;
        if let Some(u) = self
            .uses
            .iter()
            .find(|u| u.span.0 <= offset && offset <= u.span.1)
        {
            return Lookup::Module(u);
        }
        let Some((s, e)) = word_at(text, offset) else {
            return Lookup::Nothing;
        };
        let name = &text[s..e];
        let before = text[..s].trim_end().chars().last();
        let after = text[e..].trim_start().chars().next();
        let mut found: Vec<&Definition> = self.defs.iter().filter(|d| d.name == name).collect();
        // After `.`, or before `:` (a property's value), a name is a property first.
        let property_first = before == Some('.') || after == Some(':');
        found.sort_by_key(|d| {
            let own = d.file == 0 && d.name_span == (s, e);
            (
                !own,
                !(property_first && d.what == What::Property),
                property_first != (d.what == What::Property) && before == Some('.'),
                d.what,
            )
        });
        if before == Some('.') {
            found.retain(|d| d.what == What::Property);
        }
        if found.is_empty() {
            Lookup::Nothing
        } else {
            Lookup::Names((s, e), found)
        }
    }

    /// The module hover: its name and the comment at its top.
    pub fn module_hover(&self, u: &UseRef) -> String {
        let mut out = format!("```dps\nuse {}\n```", u.module);
        if let Some(f) = u.file.and_then(|k| self.files.get(k)) {
            let doc = leading_comment(&f.text);
            if !doc.is_empty() {
                out.push_str("\n\n");
                out.push_str(&doc);
            }
        } else {
            out.push_str("\n\n(not found)");
        }
        out
    }
}

/// A definition found in an item: name, kind, name span, signature, hover body.
type Entry = (String, What, (usize, usize), String, String);

/// What is at a position of the document.
pub enum Lookup<'a> {
    Nothing,
    /// A `use` item.
    Module(&'a UseRef),
    /// A name (its span) and what it may stand for.
    Names((usize, usize), Vec<&'a Definition>),
}

fn span(id: &ast::Ident) -> (usize, usize) {
    (id.span.start, id.span.end)
}

fn item_start(item: &ast::Item) -> Option<usize> {
    Some(match item {
        ast::Item::Property(p) => p.span.start,
        ast::Item::Entity(e) => e.span.start,
        ast::Item::Action(a) => a.span.start,
        ast::Item::Sensor(s) => s.span.start,
        ast::Item::Rule(r) => r.span.start,
        ast::Item::Hardware(h) => h.span.start,
        _ => return None,
    })
}

fn first_line(text: &str) -> String {
    text.lines().next().unwrap_or("").trim_end().to_string()
}

/// The identifier around byte `at` (`-` included, for module and profile names).
pub fn word_at(text: &str, at: usize) -> Option<(usize, usize)> {
    let at = at.min(text.len());
    let b = text.as_bytes();
    let is = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut s = at;
    while s > 0 && is(b[s - 1]) {
        s -= 1;
    }
    let mut e = at;
    while e < b.len() && is(b[e]) {
        e += 1;
    }
    if s == e || b[s].is_ascii_digit() {
        None
    } else {
        Some((s, e))
    }
}

/// The `//` comment lines directly above byte `at`'s line, without the slashes.
fn doc_above(text: &str, at: usize) -> String {
    let line_start = text[..at.min(text.len())]
        .rfind('\n')
        .map(|i| i + 1)
        .unwrap_or(0);
    let mut lines = Vec::new();
    let mut end = line_start;
    while end > 0 {
        let prev_start = text[..end - 1].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let line = text[prev_start..end - 1].trim();
        match line.strip_prefix("//") {
            Some(c) => lines.push(c.strip_prefix(' ').unwrap_or(c).to_string()),
            None => break,
        }
        end = prev_start;
    }
    lines.reverse();
    lines.join("\n")
}

/// The comment at the top of a module (after the `dps N` header).
fn leading_comment(text: &str) -> String {
    let mut lines = Vec::new();
    for line in text.lines() {
        let l = line.trim();
        if lines.is_empty() && l.starts_with("dps ") {
            continue;
        }
        match l.strip_prefix("//") {
            Some(c) => lines.push(c.strip_prefix(' ').unwrap_or(c).to_string()),
            None => break,
        }
    }
    lines.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn doc_comments_are_the_lines_right_above() {
        let text = "// not this\n\n// one\n// two\nproperty p: bool\n";
        assert_eq!(doc_above(text, text.find("property").unwrap()), "one\ntwo");
        assert_eq!(leading_comment("dps 1\n// a\n//b\nuse std::grid\n"), "a\nb");
    }

    #[test]
    fn the_index_holds_the_document_and_the_stdlib_it_imports() {
        let text = "use std::grid\nproperty lid: bool = false\naction open\n";
        let ix = Index::build(None, text, None).unwrap();
        let names: Vec<(&str, What, usize)> = ix
            .defs
            .iter()
            .map(|d| (d.name.as_str(), d.what, d.file))
            .collect();
        assert!(names.contains(&("lid", What::Property, 0)));
        assert!(names.contains(&("open", What::Action, 0)));
        // std::grid imports std::entities: its properties are there too, with their docs.
        let grip = ix.defs.iter().find(|d| d.name == "grip").unwrap();
        assert_eq!(ix.files[grip.file].module, "std::entities");
        assert!(
            grip.hover.contains("Type `float 0..1`, default `0.0`"),
            "{}",
            grip.hover
        );
        assert!(
            grip.hover
                .contains("The hand's grip: 0 open, 1 fully closed.")
        );
        let reach = ix.defs.iter().find(|d| d.name == "reach").unwrap();
        assert!(
            reach.hover.contains("Parameters: `x: column`, `y: row`."),
            "{}",
            reach.hover
        );
    }

    #[test]
    fn a_byte_order_mark_keeps_offsets() {
        let text = "\u{feff}action open\n";
        let ix = Index::build(None, text, None).unwrap();
        let open = ix.defs.iter().find(|d| d.name == "open").unwrap();
        assert_eq!(&text[open.name_span.0..open.name_span.1], "open");
    }
}
