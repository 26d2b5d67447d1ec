//! What `run`, `sweep` and `graph` share: loading a scenario, applying the agent options, and
//! reading and writing memories.

use std::path::Path;

use miette::{NamedSource, SourceSpan};

use super::{AgentArgs, Failure};
use crate::agent::Memory;
use crate::agent::config::{AgentConfig, ExcitationModel};
use crate::experiment::weights;
use crate::model::{self, Scenario};

/// A scenario checked and the agent configured from it and the command line.
pub struct Prepared {
    pub scenario: Scenario,
    pub config: AgentConfig,
    pub memory: Option<Memory>,
}

/// Load the scenario (every problem reported, as `dps check` does) and apply `--weights`,
/// `--excitation` and `--memory-in`.
pub fn prepare(file: &Path, args: &AgentArgs) -> Result<Prepared, Failure> {
    let scenario = model::load(file).map_err(|d| Failure::Diagnostics(d.into()))?;
    let config = configure(&scenario, args)?;
    let memory = match &args.memory_in {
        Some(path) => Some(read_memory(
            path,
            &scenario,
            &config,
            args.accept_mismatched_memory,
        )?),
        None => None,
    };
    Ok(Prepared {
        scenario,
        config,
        memory,
    })
}

/// The scenario's agent configuration with `--excitation`, `--set`, `--seed` and `--weights`
/// applied (the Python bindings configure an already loaded scenario with it).
pub fn configure(scenario: &Scenario, args: &AgentArgs) -> Result<AgentConfig, Failure> {
    let mut config = scenario.agent.clone();
    if let Some(name) = &args.excitation {
        config.set_excitation(excitation_model(name)?);
    }
    for spec in &args.set {
        crate::experiment::axes::apply_set(&mut config, spec)
            .map_err(|e| Failure::Usage(format!("--set: {e}")))?;
    }
    config.seed = args.seed;
    if let Some(spec) = &args.weights {
        weights::apply_overrides(&mut config.weights, spec)
            .map_err(|e| Failure::Usage(format!("--weights: {e}")))?;
    }
    // The checker refuses such a rule against the block's weights; `--weights`/`--set` may
    // still make one: say so rather than let it do nothing unseen.
    for r in &config.adapt {
        if let Some(why) = r.inert_from(&config.weights) {
            eprintln!(
                "warning: adapt rule `{}: {}`: {why}",
                r.weight.name(),
                r.text()
            );
        }
    }
    Ok(config)
}

/// `--excitation NAME`: an unknown name is a usage error that lists the models.
pub fn excitation_model(name: &str) -> Result<ExcitationModel, Failure> {
    ExcitationModel::from_name(name).ok_or_else(|| {
        Failure::Usage(format!(
            "--excitation: unknown model `{name}`; the models are {}",
            ExcitationModel::NAMES
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })
}

/// A memory file could not be read or written.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum MemoryError {
    #[error("cannot read the memory file `{path}`: {reason}")]
    #[diagnostic(
        code(dps::run::memory_read),
        help("give a file written by `dps run --memory-out`")
    )]
    Read { path: String, reason: String },
    #[error("the memory file `{path}` is not a dps memory")]
    #[diagnostic(
        code(dps::run::memory_format),
        help(
            "give a file written by `dps run --memory-out`; it is JSON with `schemas` and `chains`"
        )
    )]
    Format {
        path: String,
        #[source_code]
        text: NamedSource<String>,
        #[label("{reason}")]
        at: SourceSpan,
        reason: String,
    },
    #[error("the memory file `{path}` has version {found}; this dps reads version 1")]
    #[diagnostic(
        code(dps::run::memory_version),
        help("it was written by another version of dps (or edited); run it with that version")
    )]
    Version { path: String, found: String },
    #[error("the memory file `{path}` cannot be a memory for this scenario: {reason}")]
    #[diagnostic(
        code(dps::run::memory_invalid),
        help(
            "give a memory saved by `dps run --memory-out` from this scenario; \
             `--accept-mismatched-memory` loads it anyway, with a warning"
        )
    )]
    Invalid { path: String, reason: String },
    #[error(
        "the memory file `{path}` was learned with another body or other bootstrap schemas:{differences}"
    )]
    #[diagnostic(
        code(dps::run::memory_mismatch),
        help(
            "give a memory saved from this scenario, or pass `--accept-mismatched-memory` to \
             use it anyway (its schemas then replace the scenario's bootstrap schemas)"
        )
    )]
    Mismatch { path: String, differences: String },
    #[error("cannot write the memory file `{path}`: {reason}")]
    #[diagnostic(
        code(dps::run::memory_write),
        help("check that the folder exists and is writable; nothing was overwritten")
    )]
    Write { path: String, reason: String },
}

/// Read a memory saved by `--memory-out` for `scenario`: bounded, version 1, every schema
/// possible for the scenario's body, and (unless `accept_mismatch`) learned with the same body
/// and bootstrap schemas. A memory saved before fingerprints existed loads with a note.
pub fn read_memory(
    path: &Path,
    scenario: &Scenario,
    config: &AgentConfig,
    accept_mismatch: bool,
) -> Result<Memory, Failure> {
    use crate::experiment::memory_file::{self, LoadError};
    let shown = path.display().to_string();
    let text = match crate::files::read_text_bounded(path, memory_file::MAX_MEMORY_BYTES) {
        Ok(Ok(t)) => t,
        Ok(Err(at)) => {
            return Err(MemoryError::Read {
                path: shown,
                reason: format!("it is not UTF-8 text (invalid byte at offset {at})"),
            }
            .into());
        }
        Err(e) => {
            return Err(MemoryError::Read {
                path: shown,
                reason: e.to_string(),
            }
            .into());
        }
    };
    let loaded = memory_file::parse(&text).map_err(|e| match e {
        LoadError::Format {
            reason,
            line,
            column,
        } => {
            let (source, offset) = excerpt(&text, offset_of(&text, line, column));
            Failure::from(MemoryError::Format {
                path: shown.clone(),
                text: NamedSource::new(shown.clone(), source),
                at: SourceSpan::from((offset, 0)),
                reason,
            })
        }
        LoadError::Version { found } => Failure::from(MemoryError::Version {
            path: shown.clone(),
            found,
        }),
    })?;
    // The body the memory is for: the simulator's, or the one of any of the scenario's
    // hardware profiles (their sensor ranges are the profile's).
    let world_spec = crate::body::Body::spec(&crate::world::World::new(scenario, 0)).clone();
    let mut bodies = vec![world_spec.clone()];
    bodies.extend(
        scenario
            .hardware
            .iter()
            .map(|p| crate::hardware::codec::body_spec(p, &world_spec)),
    );
    match &loaded.fingerprint {
        None => eprintln!(
            "note: `{shown}` was saved without a fingerprint (by an older dps), so it cannot be \
             checked against the scenario; it is used as it is"
        ),
        Some(saved) if !accept_mismatch => {
            let ours: Vec<memory_file::Fingerprint> = bodies
                .iter()
                .map(|b| memory_file::Fingerprint::new(b, &config.bootstrap))
                .collect();
            if let Some(simulated) = ours.first()
                && !ours.iter().any(|f| f == saved)
            {
                let differences = saved.differences(simulated);
                return Err(MemoryError::Mismatch {
                    path: shown,
                    differences: differences.iter().map(|d| format!("\n  - {d}")).collect(),
                }
                .into());
            }
        }
        Some(_) => {}
    }
    match memory_file::validate(&loaded.memory, &world_spec) {
        Ok(()) => {}
        Err(reason) if accept_mismatch => eprintln!(
            "warning: `{shown}`: {reason}; used anyway (--accept-mismatched-memory), the run \
             fails if the agent chooses that schema"
        ),
        Err(reason) => {
            return Err(MemoryError::Invalid {
                path: shown,
                reason,
            }
            .into());
        }
    }
    Ok(loaded.memory)
}

/// The source a memory format error is shown in, and the error's offset in it: the text; but
/// a line longer than [`LONG_LINE`] (a large memory is written
/// on one line) is cut to the bytes around the error, between ellipses, so that the diagnostic
/// does not print megabytes (the error's own text gives its line and column).
fn excerpt(text: &str, offset: usize) -> (String, usize) {
    let floor = |mut i: usize| {
        i = i.min(text.len());
        while !text.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    // (A column may point inside a character.)
    let offset = floor(offset);
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    if end - start <= LONG_LINE {
        return (text.to_string(), offset);
    }
    let from = floor(offset.saturating_sub(CONTEXT).max(start));
    let to = floor((offset + CONTEXT).min(end));
    let mut source = text[..start].to_string();
    if from > start {
        source.push('…');
    }
    let at = source.len() + (offset - from);
    source.push_str(&text[from..to]);
    if to < end {
        source.push('…');
    }
    (source, at)
}

/// Lines longer than this are shown cut ([`excerpt`]), this many bytes each side of the error.
const LONG_LINE: usize = 400;
const CONTEXT: usize = 80;

fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
}

/// What a memory learned by `agent` on `body` depends on, to be saved with it.
pub fn fingerprint(
    body: &crate::body::BodySpec,
    agent: &crate::agent::Agent,
) -> crate::experiment::memory_file::Fingerprint {
    crate::experiment::memory_file::Fingerprint::new(body, &agent.config().bootstrap)
}

/// Write the memory atomically (see [`crate::files::write_atomic`]): an interrupted write never
/// leaves a half-written memory, never destroys the previous one and never follows a symlink
/// planted beside it.
pub fn write_memory(
    path: &Path,
    memory: &Memory,
    fingerprint: &crate::experiment::memory_file::Fingerprint,
) -> Result<(), Box<MemoryError>> {
    let shown = path.display().to_string();
    let fail = |e: &dyn std::fmt::Display| {
        Box::new(MemoryError::Write {
            path: shown.clone(),
            reason: e.to_string(),
        })
    };
    let json =
        crate::experiment::memory_file::to_json(memory, fingerprint).map_err(|e| fail(&e))?;
    crate::files::write_atomic(path, json.as_bytes()).map_err(|e| fail(&e))
}

/// Save a memory that could not be written where asked to a new file with an unpredictable
/// name in the temporary folder; its path.
pub fn write_memory_fallback(
    memory: &Memory,
    fingerprint: &crate::experiment::memory_file::Fingerprint,
) -> std::io::Result<std::path::PathBuf> {
    let json = crate::experiment::memory_file::to_json(memory, fingerprint)
        .map_err(std::io::Error::other)?;
    crate::files::write_new_temp("dps-memory-", ".json", json.as_bytes())
}

/// Refuse (a usage error, before anything is written) output files that name an input file or
/// each other: `--trace` over the scenario would destroy it. Paths are compared canonicalised,
/// and existing files also by device and inode (hard links, bind mounts).
pub fn check_outputs(inputs: &[&Path], outputs: &[(&str, &Path)]) -> Result<(), Failure> {
    fn identity(p: &Path) -> Option<(Option<(u64, u64)>, std::path::PathBuf)> {
        let canonical = match p.canonicalize() {
            Ok(c) => c,
            // not there yet: its folder's canonical path and its name
            Err(_) => {
                let parent = match p.parent() {
                    Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                    _ => std::path::PathBuf::from("."),
                };
                parent.canonicalize().ok()?.join(p.file_name()?)
            }
        };
        #[cfg(unix)]
        let inode = {
            use std::os::unix::fs::MetadataExt;
            std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()))
        };
        #[cfg(not(unix))]
        let inode = None;
        Some((inode, canonical))
    }
    let same = |a: &Path, b: &Path| match (identity(a), identity(b)) {
        (Some((ia, ca)), Some((ib, cb))) => ca == cb || (ia.is_some() && ia == ib),
        _ => false,
    };
    for (i, (flag, out)) in outputs.iter().enumerate() {
        for input in inputs {
            if same(out, input) {
                return Err(Failure::Usage(format!(
                    "{flag} `{}` is the input file `{}`; writing it would destroy it (nothing was written)",
                    out.display(),
                    input.display()
                )));
            }
        }
        for (other_flag, other) in &outputs[..i] {
            if same(out, other) {
                return Err(Failure::Usage(format!(
                    "{flag} and {other_flag} name the same file `{}`; give each its own (nothing was written)",
                    out.display()
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A memory format error on a short line is shown in the whole text; on a line longer than
    /// `LONG_LINE` (a large memory is one line) in the bytes around it, the offset moved with it.
    #[test]
    fn a_long_line_is_shown_cut_around_the_error() {
        let text = "{\n\"a\": 1}\n";
        assert_eq!(excerpt(text, 3), (text.to_string(), 3));
        let long = format!("{{\"x\": [{}é], \"bad\": true}}", "1,".repeat(500));
        let at = long.find("\"bad\"").unwrap();
        let (source, offset) = excerpt(&long, at);
        assert!(source.len() < 2 * CONTEXT + 8, "{}", source.len());
        assert!(
            source.starts_with('…') && !source.ends_with('…'),
            "{source}"
        );
        assert!(source[offset..].starts_with("\"bad\": true}"), "{source}");
        let (head, offset) = excerpt(&long, 2);
        assert!(!head.starts_with('…') && head.ends_with('…'));
        assert_eq!(&head[offset..offset + 3], "x\":");
        // An offset inside a character, or past the end, is taken back to one before it.
        let e = long.find('é').unwrap();
        let (_, offset) = excerpt(&long, e + 1);
        assert!(offset <= CONTEXT + 3);
        assert_eq!(excerpt(text, 99).1, text.len());
    }
}
