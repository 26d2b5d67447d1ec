//! `dps fmt`: format `.dps` files in place, check that they are formatted (`--check`, for
//! CI), or format standard input to standard output (`-`).

// Problems carry their source text so that they render on their own; they are built rarely.
#![allow(clippy::result_large_err)]

use std::io::{Read, Write};
use std::path::Path;

use super::{CmdResult, Failure};
use crate::syntax::Problem;

/// The largest file formatted (the loader's limit for a scenario).
const MAX_BYTES: u64 = 16 * 1024 * 1024;

/// Format each file; all problems of all files are reported together. With `check`, nothing
/// is written: the files that would change are listed on stdout and the exit code is 1.
pub fn run(args: &super::FmtArgs) -> CmdResult {
    let mut reports: Vec<miette::Report> = Vec::new();
    let mut unformatted: Vec<String> = Vec::new();
    if args.files.iter().filter(|f| f.as_os_str() == "-").count() > 1 {
        return Err(Failure::Usage(
            "`-` (standard input) can be given once".into(),
        ));
    }
    for file in super::check::expand(&args.files) {
        let stdin = file.as_os_str() == "-";
        let (name, text) = match if stdin { read_stdin() } else { read(&file) } {
            Ok(t) => t,
            Err(p) => {
                reports.push(miette::Report::new(p));
                continue;
            }
        };
        let formatted = match crate::fmt::format(&name, &text) {
            Ok(f) => f,
            Err(d) => {
                reports.extend(Vec::<miette::Report>::from(d));
                continue;
            }
        };
        if args.check {
            if formatted != text {
                unformatted.push(name);
            }
        } else if stdin {
            let mut out = std::io::stdout().lock();
            if let Err(e) = out
                .write_all(formatted.as_bytes())
                .and_then(|_| out.flush())
            {
                reports.push(miette::Report::new(
                    Problem::new("dps::fmt::write", format!("cannot write the output: {e}"))
                        .help("is standard output closed?"),
                ));
            }
        } else if formatted != text {
            // Write through a link to the file it names, never replacing the link.
            let target = std::fs::canonicalize(&file).unwrap_or_else(|_| file.clone());
            if let Err(e) = crate::files::write_atomic(&target, formatted.as_bytes()) {
                reports.push(miette::Report::new(
                    Problem::new("dps::fmt::write", format!("cannot write `{name}`: {e}"))
                        .help("check that the file's folder is writable; the file is unchanged"),
                ));
            }
        }
    }
    for name in &unformatted {
        println!("{name}");
    }
    if !unformatted.is_empty() {
        reports.push(miette::Report::new(
            Problem::new(
                "dps::fmt::unformatted",
                format!(
                    "{} file{} not formatted",
                    unformatted.len(),
                    if unformatted.len() == 1 {
                        " is"
                    } else {
                        "s are"
                    }
                ),
            )
            .help("run `dps fmt` on them (without `--check`) to format them in place"),
        ));
    }
    if reports.is_empty() {
        Ok(())
    } else {
        Err(Failure::Diagnostics(reports))
    }
}

fn read(path: &Path) -> Result<(String, String), Problem> {
    let name = path.display().to_string();
    match crate::files::read_text_bounded(path, MAX_BYTES) {
        Ok(Ok(text)) => Ok((name, text)),
        Ok(Err(at)) => Err(Problem::new(
            "dps::fmt::not_utf8",
            format!("`{name}` is not UTF-8 text (invalid byte at offset {at})"),
        )
        .help("scenario files are UTF-8 text; is this the right file?")),
        Err(e) => Err(
            Problem::new("dps::fmt::unreadable", format!("cannot read `{name}`: {e}"))
                .help("name `.dps` files (or folders of them), or `-` for standard input"),
        ),
    }
}

fn read_stdin() -> Result<(String, String), Problem> {
    let mut bytes = Vec::new();
    let got = std::io::stdin()
        .lock()
        .take(MAX_BYTES + 1)
        .read_to_end(&mut bytes);
    let unreadable = |why: String| {
        Problem::new("dps::fmt::unreadable", why)
            .help("pipe a `.dps` file of at most 16 MiB into `dps fmt -`")
    };
    match got {
        Err(e) => Err(unreadable(format!("cannot read standard input: {e}"))),
        Ok(n) if n as u64 > MAX_BYTES => Err(unreadable(
            "standard input is longer than a scenario can be".into(),
        )),
        Ok(_) => String::from_utf8(bytes)
            .map(|t| ("<stdin>".to_string(), t))
            .map_err(|e| {
                Problem::new(
                    "dps::fmt::not_utf8",
                    format!(
                        "standard input is not UTF-8 text (invalid byte at offset {})",
                        e.utf8_error().valid_up_to()
                    ),
                )
                .help("scenario files are UTF-8 text")
            }),
    }
}
