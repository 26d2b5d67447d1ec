//! Hostile input (issue 10): nothing is read that should not be, nothing hangs reading, no
//! diagnostic echoes what it should not.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn dps_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run dps: {e}"));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn dps(args: &[&str]) -> (i32, String, String) {
    dps_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dps-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir
}

/// A small scenario: reach over a `size` × `size` grid, one stage of `steps` executions.
fn scenario(size: u32, steps: u32) -> String {
    format!(
        "dps 1\nuse std::grid\nuse std::senses\ngrid {size} x {size}\nbody hand {{ at: (0, 0) }}\n\
         object cube {{ colour: red, shape: cube, feel: hard, at: (1, 1) }}\n\
         agent {{\n  weights {{ similarity: 0.5, novelty: 0.5, object: 0.6, schema: 0.4 }}\n\
         bootstrap reach(x, y) for cell(x, y) expect proprioception {{ x: x, y: y }}\n  bootstrap grasp\n}}\n\
         experiment {{\n  stage play {{ run {steps} }}\n}}\n"
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap_or_default()
}

// ---- item 2: imports read only `.dps` files ----

#[test]
fn an_import_of_a_file_that_is_not_a_dps_module_is_refused_unread() {
    let dir = folder("import");
    let secret = dir.join("secret.txt");
    std::fs::write(&secret, "root:SECRET-LINE:0:0\n").unwrap();
    let f = dir.join("a.dps");
    for target in ["secret.txt", "/etc/passwd", "../../../../../../etc/passwd"] {
        std::fs::write(&f, format!("dps 1\nuse \"{target}\"\n")).unwrap();
        for format in ["human", "json"] {
            let (code, out, err) = dps(&["--error-format", format, "check", s(&f)]);
            assert_eq!(code, 1, "{target}: {out}{err}");
            assert!(err.contains("not_a_module"), "{target}: {err}");
            assert!(!err.contains("SECRET") && !err.contains("root:"), "{err}");
        }
    }
    // a `.dps` name that is a link to another file is judged by what it links to
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&secret, dir.join("link.dps")).unwrap();
        std::fs::write(&f, "dps 1\nuse \"link.dps\"\n").unwrap();
        let (code, _, err) = dps(&["check", s(&f)]);
        assert_eq!(code, 1, "{err}");
        assert!(
            err.contains("not_a_module") && !err.contains("SECRET"),
            "{err}"
        );
    }
}

// ---- item 4: bounded reads, regular files only ----

#[test]
fn devices_and_fifos_are_refused_without_reading_them() {
    let dir = folder("devices");
    let start = Instant::now();
    let (code, _, err) = dps(&["check", "/dev/zero"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("a device"), "{err}");
    let f = dir.join("a.dps");
    std::fs::write(&f, "dps 1\nuse \"/dev/zero.dps\"\n").unwrap();
    assert_eq!(dps(&["check", s(&f)]).0, 1);
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("/dev/zero", dir.join("zero.dps")).unwrap();
        std::fs::write(&f, "dps 1\nuse \"zero.dps\"\n").unwrap();
        let (code, _, err) = dps(&["check", s(&f)]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("links to `/dev/zero`"), "{err}");
        let (code, _, err) = dps(&["check", s(&dir.join("zero.dps"))]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("a device"), "{err}");
        let fifo = dir.join("fifo.dps");
        let made = Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let (code, _, err) = dps(&["check", s(&fifo)]);
            assert_eq!(code, 1, "{err}");
            assert!(err.contains("a FIFO"), "{err}");
            let sc = dir.join("s.dps");
            std::fs::write(&sc, scenario(3, 1)).unwrap();
            let (code, _, err) = dps(&["run", s(&sc), "--memory-in", s(&fifo)]);
            assert_eq!(code, 1, "{err}");
            assert!(err.contains("dps::run::memory_read"), "{err}");
        }
    }
    let sc = dir.join("s.dps");
    std::fs::write(&sc, scenario(3, 1)).unwrap();
    let (code, _, err) = dps(&["run", s(&sc), "--memory-in", "/dev/zero"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("a device"), "{err}");
    // none of them was read (reading /dev/zero to the limit would take seconds)
    assert!(start.elapsed() < Duration::from_secs(20));
}

// ---- item 12: byte-order marks and bidirectional controls ----

#[test]
fn a_byte_order_mark_is_skipped() {
    let dir = folder("bom");
    let f = dir.join("a.dps");
    std::fs::write(&f, format!("\u{feff}{}", scenario(3, 1))).unwrap();
    let (code, out, err) = dps(&["check", s(&f)]);
    assert_eq!(code, 0, "{out}{err}");
}

#[test]
fn bidirectional_controls_are_refused_and_never_echoed_raw() {
    let dir = folder("bidi");
    let f = dir.join("a.dps");
    let text = scenario(3, 1).replace(
        "grid 3 x 3",
        "// \u{202e}evil\u{2066} comment\ngrid 3 x 3\nsensor \u{202e}x { }",
    );
    std::fs::write(&f, text).unwrap();
    for format in ["human", "json"] {
        let (code, out, err) = dps(&["--error-format", format, "check", s(&f)]);
        assert_eq!(code, 1, "{out}{err}");
        assert!(err.contains("dps::parse::bidi"), "{err}");
        assert!(err.contains("U+202E") && err.contains("U+2066"), "{err}");
        for c in ['\u{202a}', '\u{202b}', '\u{202c}', '\u{202d}', '\u{202e}'] {
            assert!(!err.contains(c) && !out.contains(c), "{err}");
        }
        for c in ['\u{2066}', '\u{2067}', '\u{2068}', '\u{2069}'] {
            assert!(!err.contains(c) && !out.contains(c), "{err}");
        }
    }
}

// ---- item 9: many diagnostics ----

#[test]
fn ten_thousand_problems_print_the_first_fifty_and_say_how_many_more() {
    let dir = folder("many");
    let f = dir.join("a.dps");
    let mut text = String::from("dps 1\ngrid 3 x 3\n");
    for i in 0..10_000 {
        text.push_str(&format!("object o{i} {{ colour: red, at: (1, 1) }}\n"));
    }
    std::fs::write(&f, &text).unwrap();
    let (code, _, err) = dps(&["--error-format", "plain", "check", s(&f)]);
    assert_eq!(code, 1);
    assert_eq!(
        err.matches("dps::check::unknown_property").count(),
        50,
        "{err}"
    );
    assert!(
        err.contains("and 9950 more problems (10000 in all"),
        "{err}"
    );
    // the last one shown points at its own line, found without rescanning the file
    assert!(err.contains("a.dps:52:"), "{err}");
    let (_, _, json) = dps(&["--error-format", "json", "check", s(&f)]);
    let lines: Vec<serde_json::Value> = json
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(lines.len(), 51);
    assert_eq!(lines[50]["code"], "dps::more");
    assert_eq!(lines[50]["more"], 9950);
    let (_, _, all) = dps(&[
        "--max-diagnostics",
        "0",
        "--error-format",
        "json",
        "check",
        s(&f),
    ]);
    assert_eq!(all.lines().count(), 10_000);
}
