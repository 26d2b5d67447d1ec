//! `dps check`: parse and check scenario files, printing every problem found.

use std::path::PathBuf;

use super::{CmdResult, Failure};

/// The files to check: each file as given, and the `.dps` files of each folder (sorted).
/// Shared by `dps check` and `dps eval`.
pub(crate) fn expand(files: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for f in files {
        if f.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(f)
                .into_iter()
                .flatten()
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "dps"))
                .collect();
            found.sort();
            if found.is_empty() {
                // Reported by the loader as "a folder, not a file".
                out.push(f.clone());
            }
            out.extend(found);
        } else {
            out.push(f.clone());
        }
    }
    out
}

/// Check each file; all problems of all files are reported together.
pub fn run(args: &super::CheckArgs, format: super::ErrorFormat) -> CmdResult {
    let mut reports: Vec<miette::Report> = Vec::new();
    for file in expand(&args.files) {
        match crate::model::load(&file) {
            Ok(_) => {
                if format != super::ErrorFormat::Json {
                    println!("{}: ok", file.display());
                }
            }
            Err(d) => reports.extend(Vec::<miette::Report>::from(d)),
        }
    }
    if reports.is_empty() {
        Ok(())
    } else {
        Err(Failure::Diagnostics(reports))
    }
}
