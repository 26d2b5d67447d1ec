//! `dps explain TRACE --step N`: every candidate of an execution with its terms, and in words
//! why the winner won (`output::explain` does the reading; this is the command around it).

use std::io::Write;
use std::path::Path;

use miette::{NamedSource, SourceSpan};

use super::{CmdResult, ExplainArgs, Failure};
use crate::experiment::trace::{self, Header, Record, TRACE_FORMAT, TRACE_VERSION};
use crate::output::explain::{self, Context, History};

/// `N` or `A..B` (both included): the executions to explain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepRange {
    pub first: u32,
    pub last: u32,
}

/// `--step`'s parser (a malformed range is a usage error, exit 2).
pub fn parse_steps(spec: &str) -> Result<StepRange, String> {
    let bad = || format!("`{spec}` is not `N` or `A..B` (e.g. `--step 5` or `--step 3..7`)");
    let number = |s: &str| s.trim().parse::<u32>().map_err(|_| bad());
    let r = match spec.split_once("..") {
        Some((a, b)) => StepRange {
            first: number(a)?,
            last: number(b.strip_prefix('=').unwrap_or(b))?,
        },
        None => {
            let n = number(spec)?;
            StepRange { first: n, last: n }
        }
    };
    if r.last < r.first {
        return Err(format!(
            "`{spec}` is empty: the last step must be at least the first"
        ));
    }
    Ok(r)
}

/// A trace that cannot be read as one.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum TraceError {
    #[error("cannot read the trace `{path}`: {reason}")]
    #[diagnostic(
        code(dps::trace::read),
        help("give a file written by `dps run --trace`")
    )]
    Read { path: String, reason: String },
    #[error("line {line} of `{path}` is not a trace record")]
    #[diagnostic(
        code(dps::trace::format),
        help(
            "a trace is JSON lines written by `dps run --trace`: a `header`, then `step` and `stage_end` records (docs/trace.md)"
        )
    )]
    Format {
        path: String,
        line: usize,
        #[source_code]
        text: NamedSource<String>,
        #[label("{reason}")]
        at: SourceSpan,
        reason: String,
    },
    #[error(
        "`{path}` is trace format version {found}; this dps reads versions 1 to {TRACE_VERSION}"
    )]
    #[diagnostic(
        code(dps::trace::version),
        help("it was written by a newer dps; read it with that version")
    )]
    Version { path: String, found: u32 },
}

/// The steps asked for are not in the trace.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("`{path}` has no step {asked}")]
#[diagnostic(code(dps::explain::step), help("{help}"))]
pub struct NoSuchStep {
    pub path: String,
    pub asked: String,
    pub help: String,
}

/// Open a trace as a stream of records (regular files only).
pub fn open(path: &Path) -> Result<trace::Reader<std::io::BufReader<std::fs::File>>, Failure> {
    let shown = path.display().to_string();
    let read = |reason: String| TraceError::Read {
        path: shown.clone(),
        reason,
    };
    let meta = std::fs::metadata(path).map_err(|e| read(e.to_string().to_lowercase()))?;
    if !meta.is_file() {
        return Err(read("it is not a regular file".into()).into());
    }
    let f = std::fs::File::open(path).map_err(|e| read(e.to_string().to_lowercase()))?;
    Ok(trace::Reader::new(std::io::BufReader::new(f)))
}

/// One record of a trace, or the diagnostic for its line (the line itself is re-read only
/// to show it).
pub fn record(path: &Path, item: Result<Record, trace::LineError>) -> Result<Record, Failure> {
    let shown = path.display().to_string();
    match item {
        Ok(Record::Header(h)) if h.format != TRACE_FORMAT || h.version > TRACE_VERSION => {
            Err(TraceError::Version {
                path: shown,
                found: h.version,
            }
            .into())
        }
        Ok(r) => Ok(r),
        Err(e) => {
            let text = line_text(path, e.line);
            let column = column_of(&e.message).unwrap_or(1);
            let at = text
                .char_indices()
                .nth(column.saturating_sub(1))
                .map_or(text.len(), |(i, _)| i);
            Err(TraceError::Format {
                path: shown.clone(),
                line: e.line,
                text: NamedSource::new(format!("{shown} line {}", e.line), text),
                at: SourceSpan::from((at, 0)),
                reason: e.message,
            }
            .into())
        }
    }
}

/// The text of one line (at most 2,000 characters of it), for a diagnostic.
fn line_text(path: &Path, line: usize) -> String {
    use std::io::BufRead;
    std::fs::File::open(path)
        .ok()
        .and_then(|f| {
            std::io::BufReader::new(f)
                .split(b'\n')
                .nth(line.saturating_sub(1))
                .and_then(Result::ok)
        })
        .map(|b| String::from_utf8_lossy(&b).chars().take(2000).collect())
        .unwrap_or_default()
}

/// serde_json's "… at line 1 column 17".
fn column_of(message: &str) -> Option<usize> {
    message.rsplit_once("column ")?.1.trim().parse().ok()
}

/// A memory file read without a scenario (for its chains' members), as `--memory` gives it.
pub fn read_memory(path: &Path) -> Result<crate::agent::Memory, Failure> {
    use super::prepare::MemoryError;
    use crate::experiment::memory_file::{self, LoadError};
    let shown = path.display().to_string();
    let read = |reason: String| MemoryError::Read {
        path: shown.clone(),
        reason,
    };
    let text = match crate::files::read_text_bounded(path, memory_file::MAX_MEMORY_BYTES) {
        Ok(Ok(t)) => t,
        Ok(Err(at)) => return Err(read(format!("it is not UTF-8 text (at byte {at})")).into()),
        Err(e) => return Err(read(e.to_string()).into()),
    };
    match memory_file::parse(&text) {
        Ok(l) => Ok(l.memory),
        Err(LoadError::Version { found }) => {
            Err(MemoryError::Version { path: shown, found }.into())
        }
        Err(LoadError::Format { reason, .. }) => Err(read(reason).into()),
    }
}

pub fn run(args: &ExplainArgs) -> CmdResult {
    let memory = args.memory.as_deref().map(read_memory).transpose()?;
    let diffs = memory.as_ref().map(explain::chain_diffs);
    let mut header: Option<Header> = None;
    let mut history = History::default();
    let mut shown = 0usize;
    let (mut lowest, mut highest) = (u32::MAX, 0u32);
    let mut out = std::io::stdout().lock();
    for item in open(&args.trace)? {
        let step = match record(&args.trace, item)? {
            Record::Header(h) => {
                if !args.json {
                    let _ = writeln!(out, "{}\n", explain::header_text(&h));
                }
                header = Some(h);
                continue;
            }
            Record::StageEnd(_) => continue,
            Record::Step(s) => s,
        };
        lowest = lowest.min(step.step);
        highest = highest.max(step.step);
        let wanted = args
            .step
            .is_none_or(|r| r.first <= step.step && step.step <= r.last);
        if wanted {
            let ctx = Context {
                header: header.as_ref(),
                diffs: diffs.as_ref(),
            };
            let e = explain::explain(&ctx, &step, &history);
            let text = if args.json {
                serde_json::to_string(&e).unwrap_or_default() + "\n"
            } else {
                explain::to_text(&e, &step.before) + "\n"
            };
            let _ = out.write_all(text.as_bytes());
            shown += 1;
        }
        history.add(&step);
        if shown > 0 && args.step.is_some_and(|r| step.step >= r.last) {
            break;
        }
    }
    if shown == 0 {
        let asked = match args.step {
            Some(r) if r.first == r.last => r.first.to_string(),
            Some(r) => format!("in {}..{}", r.first, r.last),
            None => "at all".to_string(),
        };
        let help = if highest == 0 {
            "it holds no executions: write one with `dps run … --trace FILE`".to_string()
        } else {
            format!("its executions are steps {lowest}..{highest}")
        };
        return Err(NoSuchStep {
            path: args.trace.display().to_string(),
            asked,
            help,
        }
        .into());
    }
    Ok(())
}
