//! `dps report INPUT [--memory M] [-o FILE]`: one self-contained HTML page of a run's trace,
//! or a summary page of `dps eval --json` / `dps sweep --json` output.

use std::io::BufRead;
use std::path::{Path, PathBuf};

use super::{CmdResult, Failure, ReportArgs};
use crate::output::report::{RunReport, SummaryKind, summary_html};

/// The input is none of the things a report is made from.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("`{path}` is not a trace, nor `dps eval --json` or `dps sweep --json` output: {reason}")]
#[diagnostic(
    code(dps::report::input),
    help(
        "give a trace (`dps run … --trace FILE`), or the JSON lines of `dps eval --json` or `dps sweep --json`"
    )
)]
pub struct NotReportable {
    pub path: String,
    pub reason: String,
}

/// Eval and sweep outputs are read whole; longer ones are refused unread.
const MAX_SUMMARY_BYTES: u64 = 256 * 1024 * 1024;

/// What the first record of the input says it is.
enum Input {
    Trace,
    Summary(SummaryKind),
}

fn kind_of(path: &Path) -> Result<Input, Failure> {
    let shown = path.display().to_string();
    let not = |reason: String| NotReportable {
        path: shown.clone(),
        reason,
    };
    // Only regular files (the same check as for traces).
    drop(super::explain::open(path)?);
    let f = std::fs::File::open(path).map_err(|e| not(e.to_string().to_lowercase()))?;
    let first = std::io::Read::take(
        std::io::BufReader::new(f),
        crate::experiment::trace::MAX_LINE_BYTES,
    )
    .split(b'\n')
    .map_while(Result::ok)
    .find(|l| !l.iter().all(u8::is_ascii_whitespace));
    let Some(first) = first else {
        return Err(not("it is empty".into()).into());
    };
    let v: serde_json::Value = serde_json::from_slice(&first)
        .map_err(|e| not(format!("its first line is not JSON ({e})")))?;
    match v["type"].as_str() {
        Some("header" | "step" | "stage_end") => Ok(Input::Trace),
        Some("world" | "run" | "total") => Ok(Input::Summary(SummaryKind::Eval)),
        _ if v.get("point").is_some() => Ok(Input::Summary(SummaryKind::Sweep)),
        _ => Err(not("its first line is no record of either".into()).into()),
    }
}

/// Where the page goes: `-o`, else the input with `.html`.
fn output_of(args: &ReportArgs) -> PathBuf {
    args.output
        .clone()
        .unwrap_or_else(|| args.input.with_extension("html"))
}

pub fn run(args: &ReportArgs) -> CmdResult {
    let out = output_of(args);
    let mut inputs: Vec<&Path> = vec![&args.input];
    inputs.extend(args.memory.as_deref());
    super::prepare::check_outputs(&inputs, &[("-o", &out)])?;
    let title = args
        .input
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    let html = match kind_of(&args.input)? {
        Input::Trace => {
            let memory = args
                .memory
                .as_deref()
                .map(super::explain::read_memory)
                .transpose()?;
            let mut report = RunReport::with_memory(memory.as_ref());
            for item in super::explain::open(&args.input)? {
                report.add(&super::explain::record(&args.input, item)?);
            }
            let graph = memory.as_ref().map(crate::agent::SchemaGraph::of);
            println!(
                "report of {} executions{}",
                report.len(),
                if graph.is_some() {
                    ""
                } else {
                    " (no learned graph: give `--memory` the run's `--memory-out`)"
                }
            );
            report.to_html(&title, graph.as_ref())
        }
        Input::Summary(kind) => {
            let text = match crate::files::read_text_bounded(&args.input, MAX_SUMMARY_BYTES) {
                Ok(Ok(t)) => t,
                Ok(Err(at)) => {
                    return Err(NotReportable {
                        path: args.input.display().to_string(),
                        reason: format!("it is not UTF-8 text (at byte {at})"),
                    }
                    .into());
                }
                Err(e) => {
                    return Err(NotReportable {
                        path: args.input.display().to_string(),
                        reason: e.to_string(),
                    }
                    .into());
                }
            };
            let mut lines = Vec::new();
            for item in text.lines().filter(|l| !l.trim().is_empty()) {
                lines.push(
                    serde_json::from_str::<serde_json::Value>(item).map_err(|e| NotReportable {
                        path: args.input.display().to_string(),
                        reason: format!("line {} is not JSON ({e})", lines.len() + 1),
                    })?,
                );
            }
            summary_html(&title, kind, &lines)
        }
    };
    write_page(&out, &html)?;
    println!("wrote {} ({} KB)", out.display(), html.len().div_ceil(1024));
    Ok(())
}

/// Write a page atomically (a reader never sees half of it).
pub fn write_page(path: &Path, html: &str) -> Result<(), Failure> {
    crate::files::write_atomic(path, html.as_bytes())
        .map_err(|e| super::run::OutputError::new(path, e).into())
}
