//! `dps check`: parse and check scenario files, printing every problem found.

use super::{CmdResult, Failure};

/// Check each file; all problems of all files are reported together.
pub fn run(args: &super::CheckArgs, format: super::ErrorFormat) -> CmdResult {
    let mut reports: Vec<miette::Report> = Vec::new();
    for file in &args.files {
        match crate::model::load(file) {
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
