//! `dps merge`: the shards of a sweep or an evaluation (`--shard K/N`, e.g. the tasks of a
//! Slurm array job) merged into what one unsharded run prints.

use std::io::Write;

use super::{CmdResult, MergeArgs};
use crate::experiment::shard::{self, Merged};

/// A shard file could not be read.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("cannot read the shard file `{path}`: {reason}")]
#[diagnostic(
    code(dps::merge::read),
    help("give the files that the `--shard K/N` runs printed")
)]
pub struct ReadError {
    pub path: String,
    pub reason: String,
}

fn unreadable(file: &std::path::Path, reason: impl std::fmt::Display) -> ReadError {
    ReadError {
        path: file.display().to_string(),
        reason: reason.to_string(),
    }
}

/// The largest shard file read (a shard of a sweep with candidates can be large).
const MAX_SHARD_BYTES: u64 = 1024 * 1024 * 1024;

pub fn run(args: &MergeArgs) -> CmdResult {
    let mut shards = Vec::new();
    for file in &args.files {
        let text = match crate::files::read_text_bounded(file, MAX_SHARD_BYTES) {
            Ok(Ok(text)) => text,
            Ok(Err(at)) => {
                return Err(unreadable(
                    file,
                    format!("it is not UTF-8 text (invalid byte at offset {at})"),
                )
                .into());
            }
            Err(e) => return Err(unreadable(file, e).into()),
        };
        shards.push(shard::read(&file.display().to_string(), &text)?);
    }
    let text = match shard::merge(shards)? {
        Merged::Sweep(lines) => lines.iter().map(|l| format!("{l}\n")).collect(),
        Merged::Eval(e) if args.json => super::eval::json_lines(&e),
        Merged::Eval(e) => super::eval::table(&e.worlds, &e.total),
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(())
}
