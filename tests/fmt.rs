//! `dps fmt`: idempotent, meaning-preserving (the checked model of the formatted text equals
//! the original's, spans aside), comments kept; over every shipped file and a proptest corpus
//! of shipped files with their whitespace and comments shuffled; and the command line.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use proptest::prelude::*;

fn shipped() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in ["scenarios", "scenarios/suite", "stdlib"] {
        let mut files: Vec<PathBuf> =
            std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(dir))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|x| x == "dps"))
                .collect();
        files.sort();
        out.extend(files);
    }
    assert!(
        out.len() >= 25,
        "expected the shipped files, found {}",
        out.len()
    );
    out
}

fn fmt(text: &str) -> String {
    match dps::fmt::format("t.dps", text) {
        Ok(s) => s,
        Err(d) => panic!("fmt refused:\n{d}\n---\n{text}"),
    }
}

/// `text` with every `Span { … }` removed: positions change when whitespace does.
fn without_spans(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("Span {") {
        out.push_str(&rest[..at]);
        let after = &rest[at..];
        let end = after.find('}').map(|e| e + 1).unwrap_or(after.len());
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// The checked model of a text, as Debug without spans (imports are `std::` modules only).
fn model(text: &str) -> String {
    match dps::model::load_str("t.dps", text) {
        Ok(s) => without_spans(&format!(
            "{:?}\n{:?}\n{:?}\n{:?}\n{:?}",
            s.world, s.agent, s.stages, s.hardware, s.version
        )),
        Err(d) => panic!("does not check:\n{d}\n---\n{text}"),
    }
}

/// The comments of a text, in order (strings skipped).
fn comments(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else if text.get(i..).is_some_and(|r| r.starts_with("//")) {
            let end = text[i..].find('\n').map(|e| i + e).unwrap_or(text.len());
            out.push(text[i..end].trim_end().to_string());
            i = end;
        } else if text.get(i..).is_some_and(|r| r.starts_with("/*")) {
            let end = text[i + 2..]
                .find("*/")
                .map(|e| i + e + 4)
                .unwrap_or(text.len());
            out.push(text[i..end].to_string());
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn shipped_files_format_idempotently_to_the_same_model_with_their_comments() {
    for path in shipped() {
        let text = std::fs::read_to_string(&path).unwrap();
        let once = fmt(&text);
        let twice = fmt(&once);
        assert_eq!(
            once,
            twice,
            "{} is not formatted idempotently",
            path.display()
        );
        assert_eq!(
            model(&text),
            model(&once),
            "{}: the model changed",
            path.display()
        );
        assert_eq!(
            comments(&text),
            comments(&once),
            "{}: comments changed",
            path.display()
        );
        assert!(
            once.lines().all(|l| l == l.trim_end()),
            "{}: trailing whitespace",
            path.display()
        );
        assert!(once.ends_with('\n') && !once.ends_with("\n\n"));
    }
}

#[test]
fn the_layout_is_the_documented_one() {
    let messy = "dps 1\n\n\n// a world\nuse std::grid use std::senses\ngrid 5 x 5\n\
        body hand{at:(0,0)}\nobject cube { colour: red,\n   at: (1, 3) }\n\
        rule r : on grasp when body b , top object o at b.at\n=> set o.held=true // held\n\
        agent { weights { similarity: 0.5, novelty: 0.5 }  bootstrap reach(x,y) for cell (x , y)\n\
        bootstrap grasp }\nexperiment { stage play { until gone( cube ) ; at most 100 }\n\n\n}\n\n\n";
    let want = "dps 1\n\n// a world\nuse std::grid\nuse std::senses\ngrid 5 x 5\n\
        body hand { at: (0, 0) }\nobject cube {\n  colour: red,\n  at: (1, 3)\n}\n\
        rule r: on grasp when body b, top object o at b.at\n  => set o.held = true // held\n\
        agent {\n  weights { similarity: 0.5, novelty: 0.5 }\n  bootstrap reach(x, y) for cell(x, y)\n\
        \x20 bootstrap grasp\n}\nexperiment {\n  stage play { until gone(cube); at most 100 }\n}\n";
    assert_eq!(fmt(messy), want);
    assert_eq!(fmt(want), want);
}

#[test]
fn comments_stay_where_they_were() {
    let src = "// top\nsensor s for body b { // after the brace\n  // own line\n  x: b.at.x /* inline */,\n  y: b.at.y // trailing\n  // last\n}\n/* block\n   over lines */\ngrid 5 x 5\n";
    let out = fmt(src);
    assert_eq!(out, src, "already canonical, so unchanged");
    let moved = "// top\nsensor s for body b { // after the brace\n// own line\n        x: b.at.x /* inline */,\n  y: b.at.y   // trailing\n      // last\n   }\n/* block\n   over lines */ grid 5 x 5";
    assert_eq!(fmt(moved), src);
}

#[test]
fn grammar_the_formatter_does_not_name_keeps_its_text() {
    // Hardware profiles, readings, motor programs: laid out by tokens only.
    let src = "hardware sim-bot { port commands \"/a b:o\"\n timeout 120s; action grasp sends \"grip {x * 25}\"\n\
        observe colour as colour { hue: hue from 0..360, area: area } }\n\
        agent { model { keys: pair } motor program after 3 successes at 80 % tolerance 10% chain limit 4 }";
    let want = "hardware sim-bot {\n  port commands \"/a b:o\"\n  timeout 120s;\n  action grasp sends \"grip {x * 25}\"\n\
        \x20 observe colour as colour { hue: hue from 0..360, area: area }\n}\n\
        agent {\n  model { keys: pair }\n  motor program after 3 successes at 80%\n  tolerance 10%\n  chain limit 4\n}\n";
    assert_eq!(fmt(src), want);
}

/// Places in a formatted file where whitespace may change: each run of whitespace between
/// tokens, and the insides of `(`/`{`/`,` (never inside a string or a comment); and whether
/// the run ends a line comment (its line break must stay).
fn mutable_points(text: &str) -> Vec<(usize, usize, bool)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut after_line_comment = false;
    while i < b.len() {
        let was_comment = std::mem::take(&mut after_line_comment);
        match b[i] {
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                after_line_comment = true;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i = text[i + 2..]
                    .find("*/")
                    .map(|e| i + e + 4)
                    .unwrap_or(b.len());
            }
            c if c.is_ascii_whitespace() => {
                let s = i;
                while i < b.len() && b[i].is_ascii_whitespace() {
                    i += 1;
                }
                out.push((s, i, was_comment));
            }
            b'(' | b'{' | b',' => {
                i += 1;
                if !b.get(i).is_some_and(|c| c.is_ascii_whitespace()) {
                    out.push((i, i, false));
                }
            }
            _ => i += 1,
        }
    }
    out
}

/// What a mutation puts at a point.
const FILLERS: &[&str] = &[
    " ",
    "   ",
    "\t",
    "\n",
    "\n\n\n",
    " \r\n  ",
    " /* c */ ",
    " // c\n",
    "\n  // c\n\n",
];

/// `text` with the chosen points filled; with `keep_lines`, runs holding a line break stay.
fn mutate(text: &str, choices: &[(usize, usize)], keep_lines: bool) -> String {
    let points = mutable_points(text);
    let mut chosen: std::collections::BTreeMap<usize, usize> = Default::default();
    for &(p, f) in choices {
        if !points.is_empty() {
            chosen.insert(p % points.len(), f % FILLERS.len());
        }
    }
    let mut out = String::new();
    let mut at = 0;
    for (k, (s, e, ends_comment)) in points.iter().enumerate() {
        out.push_str(&text[at..*s]);
        match chosen.get(&k) {
            Some(&f) if !(keep_lines && text[*s..*e].contains('\n')) => {
                out.push_str(FILLERS[f]);
                if *ends_comment && !FILLERS[f].contains('\n') {
                    out.push('\n');
                }
            }
            _ => out.push_str(&text[*s..*e]),
        }
        at = *e;
    }
    out.push_str(&text[at..]);
    out
}

fn corpus() -> Vec<(String, String)> {
    shipped()
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let m = model(&text);
            (text, m)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn shuffled_whitespace_and_comments_format_idempotently_to_the_same_model(
        file in 0usize..64,
        choices in proptest::collection::vec((0usize..10_000, 0usize..64), 1..40),
    ) {
        thread_local!(static CORPUS: Vec<(String, String)> = corpus());
        let (text, want) = CORPUS.with(|c| c[file % c.len()].clone());
        let mutated = mutate(&text, &choices, false);
        let once = fmt(&mutated);
        prop_assert_eq!(&fmt(&once), &once, "not idempotent on:\n{}", mutated);
        prop_assert_eq!(model(&once), want, "the model changed for:\n{}", mutated);
        prop_assert_eq!(comments(&once), comments(&mutated));
        // Spaces and tabs alone (no new line breaks, no comments) change nothing.
        let flat: Vec<(usize, usize)> = choices.iter().map(|&(p, f)| (p, f % 3)).collect();
        let spaced = mutate(&text, &flat, true);
        prop_assert_eq!(fmt(&spaced), fmt(&text), "layout depends on spaces in:\n{}", spaced);
    }
}

fn dps() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dps"))
}

#[test]
fn check_lists_what_would_change_and_fmt_writes_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.dps");
    let bad = dir.path().join("bad.dps");
    std::fs::write(&good, "grid 5 x 5\n").unwrap();
    std::fs::write(&bad, "grid   5 x 5\nbody hand{at:(0,0)}").unwrap();

    let out = dps()
        .arg("fmt")
        .arg("--check")
        .arg(&good)
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert_eq!(stdout.trim(), bad.display().to_string());
    assert!(String::from_utf8_lossy(&out.stderr).contains("dps::fmt::unformatted"));
    assert_eq!(
        std::fs::read_to_string(&bad).unwrap(),
        "grid   5 x 5\nbody hand{at:(0,0)}"
    );

    let out = dps().arg("fmt").arg(&good).arg(&bad).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&bad).unwrap(),
        "grid 5 x 5\nbody hand { at: (0, 0) }\n"
    );
    let out = dps()
        .arg("fmt")
        .arg("--check")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "a folder: its .dps files");
    assert!(out.stdout.is_empty());
}

#[test]
fn dash_formats_stdin_to_stdout_and_errors_are_diagnostics() {
    use std::io::Write;
    let mut child = dps()
        .args(["fmt", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(b"action  grasp")
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(String::from_utf8(out.stdout).unwrap(), "action grasp\n");

    let dir = tempfile::tempdir().unwrap();
    let broken = dir.path().join("broken.dps");
    std::fs::write(&broken, "grid 5 x\n").unwrap();
    let out = dps().arg("fmt").arg(&broken).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dps::parse::syntax"));
    assert_eq!(
        std::fs::read_to_string(&broken).unwrap(),
        "grid 5 x\n",
        "left untouched"
    );

    let out = dps().args(["fmt", "/no/such/file.dps"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dps::fmt::unreadable"));

    let out = dps().args(["fmt"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "no files is a usage error");
}

/// Every `.dps` file below `dir`, recursively, sorted.
fn dps_files_below(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            dps_files_below(&p, out);
        } else if p.extension().is_some_and(|x| x == "dps") {
            out.push(p);
        }
    }
}

#[test]
fn the_test_corpora_that_parse_format_idempotently_and_keep_every_token() {
    // tests/ui and tests/fuzz hold odd corners of the language (one input per diagnostic,
    // fuzz finds); those that parse must format, keep their text and be a fixed point.
    let mut files = Vec::new();
    dps_files_below(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("tests"),
        &mut files,
    );
    let mut formatted = 0;
    for path in &files {
        let Ok(bytes) = std::fs::read(path) else {
            continue;
        };
        let Ok(text) = String::from_utf8(bytes) else {
            continue;
        };
        let Ok(once) = dps::fmt::format("t.dps", &text) else {
            continue;
        };
        formatted += 1;
        assert_eq!(
            fmt(&once),
            once,
            "{} is not formatted idempotently",
            path.display()
        );
        let ink = |s: &str| -> String {
            s.trim_start_matches('\u{feff}')
                .chars()
                .filter(|c| !c.is_whitespace())
                .collect()
        };
        assert_eq!(
            ink(&text),
            ink(&once),
            "{}: more than whitespace changed",
            path.display()
        );
        assert_eq!(
            comments(&text),
            comments(&once),
            "{}: comments changed",
            path.display()
        );
    }
    assert!(
        formatted >= 50,
        "only {formatted} of {} corpus files parse",
        files.len()
    );
}
