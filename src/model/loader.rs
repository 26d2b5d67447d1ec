//! Reading a scenario and its imports, in order, with import cycles reported step by step.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::syntax::{self, Diagnostics, FileId, Problem, Sources, Span, ast};

use super::Scenario;

pub enum Root<'a> {
    Path(&'a Path),
    Text(&'a str, &'a str),
    /// An editor's unsaved text of the file at this path (imports relative to its folder).
    TextAt(&'a Path, &'a str),
}

/// Where a module comes from: a standard module or a file.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    Std(String),
    File(PathBuf),
    Root,
}

/// Imports nested deeper than this are refused (each level is a recursive call).
const MAX_IMPORT_DEPTH: usize = 64;

/// At most this many bidirectional controls are pointed at one by one, per file.
const MAX_BIDI_REPORTS: usize = 10;

/// Files bigger than this are refused unread (a scenario is a few kilobytes).
const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

struct Loader {
    sources: Sources,
    problems: Vec<Problem>,
    /// Parsed modules in the order their items are checked: imports before importers.
    ordered: Vec<(FileId, ast::File)>,
    done: BTreeMap<Key, FileId>,
    /// The chain of imports being loaded: (module, the `use` that led to it).
    stack: Vec<(Key, Option<Span>, String)>,
}

pub fn load(root: Root) -> Result<Scenario, Diagnostics> {
    load_unresolved(root).map_err(|(problems, sources)| finish(problems, &sources))
}

/// [`load`], but the problems keep their spans as found (for an editor, which maps them to
/// its own positions), with the sources they point into.
pub fn load_unresolved(root: Root) -> Result<Scenario, (Vec<Problem>, Sources)> {
    let mut l = Loader {
        sources: Sources::default(),
        problems: Vec::new(),
        ordered: Vec::new(),
        done: BTreeMap::new(),
        stack: Vec::new(),
    };
    let path = match root {
        Root::Path(p) => {
            match read(p) {
                Ok(text) => {
                    let key = Key::File(p.canonicalize().unwrap_or_else(|_| p.to_path_buf()));
                    let id = l.sources.add(p.display().to_string(), text);
                    l.module(
                        key,
                        id,
                        p.parent().map(Path::to_path_buf).unwrap_or_default(),
                        None,
                    );
                }
                Err(p) => l.problems.push(p),
            }
            p.to_path_buf()
        }
        Root::Text(name, text) => {
            let id = l.sources.add(name, text);
            l.module(Key::Root, id, PathBuf::from("."), None);
            PathBuf::from(name)
        }
        Root::TextAt(p, text) => {
            let key = Key::File(p.canonicalize().unwrap_or_else(|_| p.to_path_buf()));
            let id = l.sources.add(p.display().to_string(), text);
            let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
            l.module(key, id, dir, None);
            p.to_path_buf()
        }
    };
    let mut problems = std::mem::take(&mut l.problems);
    let version = l
        .ordered
        .last()
        .and_then(|(_, f)| f.version.as_ref().map(|(v, _)| v.clone()));
    let result = if problems.is_empty() {
        super::check::check(&l.ordered, &l.sources)
    } else {
        Err(Vec::new())
    };
    match result {
        Ok((world, agent, stages, hardware)) if problems.is_empty() => Ok(Scenario {
            path,
            sources: l.sources,
            world,
            agent,
            stages,
            hardware,
            version,
        }),
        Ok(_) => Err((problems, l.sources)),
        Err(more) => {
            problems.extend(more);
            Err((problems, l.sources))
        }
    }
}

fn finish(problems: Vec<Problem>, sources: &Sources) -> Diagnostics {
    Diagnostics {
        problems: problems.into_iter().map(|p| p.resolve(sources)).collect(),
    }
}

/// Read a file as UTF-8 text, as a problem if it cannot be: only a regular file, never more
/// than [`MAX_FILE_BYTES`] (read through a bounded reader, whatever the file says its size is).
fn read(path: &Path) -> Result<String, Problem> {
    use crate::files::ReadError;
    let shown = path.display().to_string();
    match crate::files::read_text_bounded(path, MAX_FILE_BYTES) {
        Ok(Ok(text)) => Ok(text),
        Ok(Err(at)) => Err(Problem::new(
            "dps::parse::not_utf8",
            format!("`{shown}` is not UTF-8 text (invalid byte at offset {at})"),
        )
        .help("scenario files must be UTF-8 text; is this the right file?")),
        Err(ReadError::TooBig { limit }) => Err(Problem::new(
            "dps::load::too_big",
            format!("`{shown}` is longer than a scenario can be"),
        )
        .help(format!("scenario files are limited to {limit} bytes"))),
        Err(ReadError::NotRegular { what: "a folder" }) => Err(Problem::new(
            "dps::load::unreadable",
            format!("`{shown}` is a folder, not a file"),
        )
        .help("name a `.dps` file (`dps check` also takes a folder that has some)")),
        Err(e @ ReadError::NotRegular { .. }) => Err(Problem::new(
            "dps::load::unreadable",
            format!("cannot read `{shown}`: {e}"),
        )
        .help("a scenario is a regular `.dps` file; devices, FIFOs and sockets are not read")),
        Err(e) => Err(Problem::new(
            "dps::load::unreadable",
            format!("cannot read `{shown}`: {e}"),
        )
        .help("check the path; relative paths are resolved from the current folder")),
    }
}

impl Loader {
    /// Parse a module, load its imports (depth first, in order), then queue it.
    fn module(&mut self, key: Key, id: FileId, dir: PathBuf, via: Option<Span>) {
        let text = match self.sources.get(id) {
            Some(f) => {
                for &(at, c) in f.bidi.iter().take(MAX_BIDI_REPORTS) {
                    self.problems.push(
                        Problem::at(
                            "dps::parse::bidi",
                            format!(
                                "a bidirectional control character (U+{:04X}) is in the text",
                                c as u32
                            ),
                            Span::new(id, at, at + c.len_utf8()),
                            "shown here as �",
                        )
                        .help(
                            "remove it: it can make the text display differently from what it is",
                        ),
                    );
                }
                if f.bidi.len() > MAX_BIDI_REPORTS {
                    self.problems.push(Problem::new(
                        "dps::parse::bidi",
                        format!(
                            "and {} more bidirectional control characters in `{}`",
                            f.bidi.len() - MAX_BIDI_REPORTS,
                            f.name
                        ),
                    ));
                }
                f.text.clone()
            }
            None => return,
        };
        let file = match syntax::parse_file(id, &text) {
            Ok(f) => f,
            Err(ps) => {
                self.problems.extend(ps);
                self.done.insert(key, id);
                return;
            }
        };
        if let Some((v, span)) = &file.version
            && v != super::LANGUAGE_VERSION
        {
            self.problems.push(
                Problem::at(
                    "dps::parse::version",
                    format!(
                        "this is language version `{v}`, but dps understands version `{}`",
                        super::LANGUAGE_VERSION
                    ),
                    *span,
                    "unknown version",
                )
                .help(format!(
                    "write `dps {}` or remove the header",
                    super::LANGUAGE_VERSION
                )),
            );
        }
        let shown = self
            .sources
            .get(id)
            .map(|f| f.name.clone())
            .unwrap_or_default();
        self.stack.push((key.clone(), via, shown));
        for item in &file.items {
            let ast::Item::Use(u) = item else { continue };
            self.import(u, &dir);
        }
        self.stack.pop();
        self.done.insert(key, id);
        self.ordered.push((id, file));
    }

    fn import(&mut self, u: &ast::Use, dir: &Path) {
        let key = match &u.target {
            ast::UseTarget::Std(n) => Key::Std(n.clone()),
            ast::UseTarget::Path(p) => {
                let full = dir.join(p);
                Key::File(full.canonicalize().unwrap_or(full))
            }
        };
        if let Some(pos) = self.stack.iter().position(|(k, _, _)| *k == key) {
            // A cycle: name every module on it, and point at each `use` in order.
            let names: Vec<String> = self.stack[pos..]
                .iter()
                .map(|(_, _, n)| format!("`{n}`"))
                .collect();
            let first = names.first().cloned().unwrap_or_default();
            let mut p = Problem::at(
                "dps::load::import_cycle",
                format!("import cycle: {} → {first}", names.join(" → ")),
                u.span,
                format!("imports {first} again"),
            )
            .help(
                "move what the modules on the cycle share into a module that imports none of them",
            );
            for (step, (_, via, n)) in self.stack[pos + 1..].iter().enumerate() {
                if let Some(s) = via {
                    p = p.with_related(Problem::at(
                        "dps::load::import_cycle",
                        format!("step {} of the cycle: `{n}` is imported here", step + 1),
                        *s,
                        "step of the cycle",
                    ));
                }
            }
            self.problems.push(p);
            return;
        }
        if self.done.contains_key(&key) {
            return;
        }
        if self.stack.len() >= MAX_IMPORT_DEPTH {
            self.problems.push(
                Problem::at(
                    "dps::load::import_depth",
                    format!("imports are nested more than {MAX_IMPORT_DEPTH} deep"),
                    u.span,
                    "one import too many",
                )
                .help("import the modules from fewer levels; a scenario needs a handful"),
            );
            return;
        }
        match &key {
            Key::Std(n) => match super::stdlib::module(n) {
                Some(text) => {
                    let id = self.sources.add(format!("std::{n}"), text);
                    self.module(key, id, PathBuf::from("."), Some(u.span));
                }
                None => {
                    let names: Vec<&str> = super::stdlib::MODULES.iter().map(|(n, _)| *n).collect();
                    let mut p = Problem::at(
                        "dps::load::unknown_module",
                        format!("there is no standard module `std::{n}`"),
                        u.span,
                        "unknown module",
                    );
                    p = match super::check::closest(n, names.iter().copied()) {
                        Some(s) => p.help(format!("did you mean `std::{s}`?")),
                        None => p.help(format!(
                            "the standard modules are {}",
                            names
                                .iter()
                                .map(|n| format!("`std::{n}`"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )),
                    };
                    self.problems.push(p);
                }
            },
            Key::File(path) => {
                let shown = match &u.target {
                    ast::UseTarget::Path(p) => dir.join(p),
                    _ => path.clone(),
                };
                // Only scenario modules are read: a `use` can never make dps read (and echo
                // in a syntax diagnostic) some other file, whatever the path says.
                let is_dps = |p: &Path| p.extension().is_some_and(|e| e == "dps");
                if !is_dps(&shown) || !is_dps(path) {
                    let what = if is_dps(&shown) {
                        format!(
                            "`{}` links to `{}`, which is not a `.dps` file",
                            shown.display(),
                            path.display()
                        )
                    } else {
                        format!("`{}` is not a `.dps` file", shown.display())
                    };
                    self.problems.push(
                        Problem::at(
                            "dps::load::not_a_module",
                            what,
                            u.span,
                            "not a scenario module",
                        )
                        .help("only `.dps` files (and the `std::` modules) can be imported; the file was not read"),
                    );
                    return;
                }
                match read(&shown) {
                    Ok(text) => {
                        let id = self.sources.add(shown.display().to_string(), text);
                        let sub = shown.parent().map(Path::to_path_buf).unwrap_or_default();
                        self.module(key, id, sub, Some(u.span));
                    }
                    Err(mut p) => {
                        p = p.label(u.span, "imported here");
                        p.help = Some(
                            "an import is resolved from the folder of the file that imports it"
                                .into(),
                        );
                        self.problems.push(p);
                    }
                }
            }
            Key::Root => {}
        }
    }
}
