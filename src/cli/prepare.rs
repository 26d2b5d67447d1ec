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
    let mut config = scenario.agent.clone();
    if let Some(name) = &args.excitation {
        config.set_excitation(excitation_model(name)?);
    }
    for spec in &args.set {
        crate::experiment::axes::apply_set(&mut config.readings, spec)
            .map_err(|e| Failure::Usage(format!("--set: {e}")))?;
    }
    config.seed = args.seed;
    if let Some(spec) = &args.weights {
        weights::apply_overrides(&mut config.weights, spec)
            .map_err(|e| Failure::Usage(format!("--weights: {e}")))?;
    }
    let memory = match &args.memory_in {
        Some(path) => Some(read_memory(path)?),
        None => None,
    };
    Ok(Prepared {
        scenario,
        config,
        memory,
    })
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
    #[error("cannot write the memory file `{path}`: {reason}")]
    #[diagnostic(
        code(dps::run::memory_write),
        help("check that the folder exists and is writable; nothing was overwritten")
    )]
    Write { path: String, reason: String },
}

/// Read a memory saved by `--memory-out`.
pub fn read_memory(path: &Path) -> Result<Memory, Failure> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| MemoryError::Read {
        path: shown.clone(),
        reason: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| {
        let offset = offset_of(&text, e.line(), e.column());
        Failure::from(MemoryError::Format {
            path: shown.clone(),
            text: NamedSource::new(shown, text.clone()),
            at: SourceSpan::from((offset, 0)),
            reason: e.to_string(),
        })
    })
}

fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
}

/// Write the memory atomically: to a temporary file beside it, then renamed, so an interrupted
/// write never leaves a half-written memory (and never destroys the previous one).
pub fn write_memory(path: &Path, memory: &Memory) -> Result<(), Box<MemoryError>> {
    let shown = path.display().to_string();
    let fail = |e: &dyn std::fmt::Display| {
        Box::new(MemoryError::Write {
            path: shown.clone(),
            reason: e.to_string(),
        })
    };
    let json = serde_json::to_string_pretty(memory).map_err(|e| fail(&e))?;
    let tmp = path.with_extension("dps-tmp");
    std::fs::write(&tmp, json + "\n").map_err(|e| fail(&e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(&e)
    })
}
