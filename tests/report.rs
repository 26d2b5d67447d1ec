//! `dps report` and `dps run --report`: one self-contained HTML page, checked as a user sees
//! it, in headless Chromium (Debian's `chromium`): the page builds its table and graph with no
//! script error, a 10,000-execution run stays a page of a few MB that loads quickly, and the
//! summary pages of `dps eval --json` / `dps sweep --json` build their grids.
//!
//! Without Chromium the browser checks are skipped with a note, unless `DPS_REQUIRE_CHROMIUM`
//! is set (`.ci/run` sets it after installing Chromium): then its absence fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::{dps, tmp};

fn s(p: &Path) -> &str {
    p.to_str().unwrap_or_default()
}

/// The Chromium binary, or `None` (with a note) when it is not installed and not required.
fn chromium() -> Option<&'static str> {
    for name in ["chromium", "chromium-browser"] {
        if Command::new(name)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
        {
            return Some(name);
        }
    }
    assert!(
        std::env::var_os("DPS_REQUIRE_CHROMIUM").is_none(),
        "DPS_REQUIRE_CHROMIUM is set but chromium is not installed"
    );
    eprintln!(
        "skipped: chromium is not installed (`apt-get install chromium`); .ci/run installs it"
    );
    None
}

/// Run headless Chromium on a page with extra flags; its stdout and how long it took. Killed
/// after two minutes.
fn browse(browser: &str, page: &Path, flags: &[&str]) -> (String, Duration) {
    let profile = tmp(&format!(
        "profile-{}",
        page.file_name().unwrap_or_default().to_string_lossy()
    ));
    let url = format!("file://{}", s(page));
    let start = Instant::now();
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            "--no-first-run",
            "--virtual-time-budget=10000",
            &format!("--user-data-dir={}", s(&profile)),
        ])
        .args(flags)
        .arg(&url)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run {browser}: {e}"));
    let mut out = String::new();
    if let Some(mut o) = child.stdout.take() {
        use std::io::Read;
        let reader = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = o.read_to_string(&mut s);
            s
        });
        loop {
            if child.try_wait().ok().flatten().is_some() {
                break;
            }
            if start.elapsed() > Duration::from_secs(120) {
                let _ = child.kill();
                panic!("{browser} did not finish {url} in two minutes");
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        out = reader.join().unwrap_or_default();
    }
    let _ = child.wait();
    (out, start.elapsed())
}

/// The attribute `name` of the page's `#ready` marker (written when the page is built).
fn ready(dom: &str, name: &str) -> Option<String> {
    let at = dom.find("id=\"ready\"")?;
    let tag = &dom[at..at + dom[at..].find('>')?];
    let key = format!("{name}=\"");
    let v = &tag[tag.find(&key)? + key.len()..];
    Some(v[..v.find('"')?].to_string())
}

/// The page as built, without its scripts (whose text names the classes it creates).
fn built(dom: &str) -> String {
    let mut out = String::new();
    let mut rest = dom;
    while let Some(a) = rest.find("<script") {
        out.push_str(&rest[..a]);
        rest = rest[a..]
            .find("</script>")
            .map_or("", |b| &rest[a + b + 9..]);
    }
    out.push_str(rest);
    out
}

/// No script error: the page's `window.onerror` puts a `#script-error` first in the body.
fn assert_built(dom: &str) {
    assert!(
        !dom.contains("<pre id=\"script-error\""),
        "the page had a script error: {}",
        &dom[dom.find("script-error").unwrap_or(0)..][..300.min(dom.len())]
    );
    assert!(dom.contains("data-ready=\"1\""), "the page was not built");
}

/// Nothing is fetched at view time: no external script, style, image or request.
fn assert_self_contained(html: &str) {
    for bad in [
        "<link",
        " src=",
        "@import",
        "fetch(",
        "XMLHttpRequest",
        "https://",
        "url(http",
    ] {
        assert!(!html.contains(bad), "the page refers to `{bad}`");
    }
    // The only address is the SVG namespace, which is a name, never fetched.
    let addresses = html.matches("http://").count();
    let svg = html.matches("http://www.w3.org/2000/svg").count();
    assert_eq!(
        addresses, svg,
        "the page names an address besides the SVG namespace"
    );
}

#[test]
fn experiment_2_report_builds_its_table_and_graph_in_chromium() {
    let trace = tmp("exp2.jsonl");
    let memory = tmp("exp2-memory.json");
    let page = tmp("exp2.html");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--excitation",
        "paper",
        "--seed",
        "1",
        "-q",
        "--trace",
        s(&trace),
        "--memory-out",
        s(&memory),
        "--report",
        s(&page),
    ]);
    assert_eq!(code, 0, "{err}");
    // `dps report` of the trace and memory gives the same page as `dps run --report`.
    let again = tmp("exp2-again.html");
    let (code, out, err) = dps(&["report", s(&trace), "--memory", s(&memory), "-o", s(&again)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("report of 29 executions"), "{out}");
    let html = std::fs::read_to_string(&page).unwrap_or_default();
    // Both show the same learned graph (the memory also gives `dps report` each chain's
    // exact Diff, so the reasons may say more).
    let graph = |h: &str| -> String {
        let from = h.find("\"graph\":").unwrap_or(0);
        let to = h.find(",\"header\":").unwrap_or(from);
        h[from..to].to_string()
    };
    let other = std::fs::read_to_string(&again).unwrap_or_default();
    assert!(graph(&html).len() > 100);
    assert!(
        graph(&html) == graph(&other),
        "dps run --report and dps report show different graphs"
    );
    assert_self_contained(&html);
    // What the page must show, counted from the trace and the memory.
    let steps = std::fs::read_to_string(&trace)
        .unwrap_or_default()
        .lines()
        .filter(|l| l.contains(r#""type":"step""#))
        .count();
    assert_eq!(steps, 29);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&memory).unwrap_or_default())
            .unwrap_or_default();
    let used = m["schemas"].as_array().map_or(0, |a| {
        a.iter()
            .filter(|s| !(s["bootstrap"] == true && s["activations"] == 0))
            .count()
    });
    let ran = m["chains"]
        .as_array()
        .map_or(0, |a| a.iter().filter(|c| c["activations"] != 0).count());
    assert!(used > 5 && ran >= 3, "{used} schemas, {ran} chains");
    let Some(browser) = chromium() else { return };
    let (dom, took) = browse(browser, &page, &["--dump-dom"]);
    assert_built(&dom);
    let dom = built(&dom);
    assert_eq!(dom.matches("<tr class=\"exec").count(), steps);
    assert_eq!(
        dom.matches("<g class=\"node").count(),
        used + ran,
        "graph nodes: {used} schemas and {ran} chains"
    );
    assert_eq!(dom.matches("<g class=\"node chain").count(), ran);
    // The first execution is open: its reasons and both tied candidates.
    assert!(
        dom.contains("equals go to the older, lower id"),
        "no reasons shown"
    );
    assert_eq!(dom.matches("<tr class=\"cand").count(), 2);
    eprintln!(
        "experiment 2 report: {} KB, built in {} ms ({} ms with Chromium's start)",
        html.len() / 1024,
        ready(&dom, "data-ms").unwrap_or_default(),
        took.as_millis()
    );
    // A link opens one execution: the first chain, with its reasons.
    let (dom, _) = browse(
        browser,
        &PathBuf::from(format!("{}#step=12", s(&page))),
        &["--dump-dom"],
    );
    assert_built(&dom);
    assert!(
        dom.contains("new chain of 2: Diff 3 of 4 changes"),
        "step 12 not opened"
    );
    // And filters: the chain executions only (counted from the trace: steps 12, 15, 17, 19,
    // 21, 23, 25 and 29).
    let chains = std::fs::read_to_string(&trace)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|r| r["type"] == "step" && r["kind"] == "chain")
        .count();
    assert_eq!(chains, 8);
    let (dom, _) = browse(
        browser,
        &PathBuf::from(format!("{}#kind=chain", s(&page))),
        &["--dump-dom"],
    );
    assert_built(&dom);
    assert_eq!(built(&dom).matches("<tr class=\"exec").count(), chains);
    let shot = tmp("exp2.png");
    browse(
        browser,
        &page,
        &[
            "--window-size=1400,1800",
            &format!("--screenshot={}", s(&shot)),
        ],
    );
    let png = std::fs::read(&shot).unwrap_or_default();
    assert!(png.starts_with(b"\x89PNG"), "no screenshot");
    assert!(
        png.len() > 20_000,
        "the screenshot is blank ({} bytes)",
        png.len()
    );
}

#[test]
fn a_script_error_is_seen() {
    // The check above could fail: a page whose script throws shows the marker.
    let Some(browser) = chromium() else { return };
    let page = tmp("broken.html");
    let trace = tmp("broken.jsonl");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-1b.dps",
        "-q",
        "--trace",
        s(&trace),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = dps(&["report", s(&trace), "-o", s(&page)]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&page).unwrap_or_default();
    let broken = html.replacen("'use strict';", "'use strict'; noSuchFunction();", 1);
    assert_ne!(broken, html);
    std::fs::write(&page, broken).unwrap_or_else(|e| panic!("{e}"));
    let (dom, _) = browse(browser, &page, &["--dump-dom"]);
    assert!(
        dom.contains("<pre id=\"script-error\""),
        "the error marker is missing"
    );
}

#[test]
fn markup_in_a_trace_stays_text() {
    // A hand-edited trace whose names hold markup: the page shows them, runs nothing of them.
    let trace = tmp("markup.jsonl");
    let evil = r#"</script><script>document.title='owned'</script><b>x</b>"#;
    let step = serde_json::json!({
        "type": "step", "stage": evil, "step": 1, "kind": "schema", "id": "s1",
        "actions": [evil], "mode": "single", "excitation": 0.5, "success": true,
        "learned": [], "candidates": [{"id": "s1", "kind": "schema", "actions": [evil],
        "excitation": 0.5, "similarity": 0.0, "novelty": 1.0, "habituation": 0.0, "lambda": 0.5}]
    });
    std::fs::write(&trace, format!("{step}\n")).unwrap_or_else(|e| panic!("{e}"));
    let page = tmp("markup.html");
    let (code, _, err) = dps(&["report", s(&trace), "-o", s(&page)]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&page).unwrap_or_default();
    assert_eq!(
        html.matches("</script>").count(),
        3,
        "a name closed a script block"
    );
    let Some(browser) = chromium() else { return };
    let (dom, _) = browse(browser, &page, &["--dump-dom"]);
    assert_built(&dom);
    assert!(
        !dom.contains("<title>owned</title>"),
        "the trace's markup ran"
    );
    assert!(
        built(&dom).contains("&lt;b&gt;x&lt;/b&gt;"),
        "the name is not shown as text"
    );
}

#[test]
fn a_report_of_10000_executions_is_small_and_loads_quickly() {
    let page = tmp("long.html");
    let (code, _, err) = dps(&["run", "tests/report/long.dps", "-q", "--report", s(&page)]);
    assert_eq!(code, 0, "{err}");
    let size = std::fs::metadata(&page).map_or(0, |m| m.len());
    assert!(
        size < 5 * 1024 * 1024,
        "a 10,000-execution report is {size} bytes"
    );
    assert_self_contained(&std::fs::read_to_string(&page).unwrap_or_default());
    let Some(browser) = chromium() else { return };
    let (dom, took) = browse(browser, &page, &["--dump-dom"]);
    assert_built(&dom);
    let dom = built(&dom);
    assert_eq!(ready(&dom, "data-executions").as_deref(), Some("10000"));
    // Rows are listed 500 at a time.
    assert_eq!(dom.matches("<tr class=\"exec").count(), 500);
    eprintln!(
        "10,000-execution report: {:.1} MB, built in {} ms ({} ms with Chromium's start and the DOM dump); marks {}",
        size as f64 / 1048576.0,
        ready(&dom, "data-ms").unwrap_or_default(),
        took.as_millis(),
        ready(&dom, "data-marks").unwrap_or_default()
    );
}

#[test]
fn summary_pages_of_eval_and_sweep() {
    let evals = tmp("eval.jsonl");
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args([
            "eval",
            "scenarios/suite/exp2-one-toy.dps",
            "scenarios/suite/light-switch.dps",
            "--seeds",
            "1..2",
            "--vary",
            "ties=age,random",
            "--json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(out.status.success());
    std::fs::write(&evals, &out.stdout).unwrap_or_else(|e| panic!("{e}"));
    let page = tmp("eval.html");
    let (code, _, err) = dps(&["report", s(&evals), "-o", s(&page)]);
    assert_eq!(code, 0, "{err}");
    let sweeps = tmp("sweep.jsonl");
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args([
            "sweep",
            "scenarios/experiment-2-sim.dps",
            "--vary",
            "similarity=0.5:0.7:0.1",
            "--json",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(out.status.success());
    std::fs::write(&sweeps, &out.stdout).unwrap_or_else(|e| panic!("{e}"));
    let spage = tmp("sweep.html");
    let (code, _, err) = dps(&["report", s(&sweeps), "-o", s(&spage)]);
    assert_eq!(code, 0, "{err}");
    for p in [&page, &spage] {
        assert_self_contained(&std::fs::read_to_string(p).unwrap_or_default());
    }
    let Some(browser) = chromium() else { return };
    // Two worlds × two settings; three sweep points.
    let (dom, _) = browse(browser, &page, &["--dump-dom"]);
    assert_built(&dom);
    assert_eq!(ready(&dom, "data-cells").as_deref(), Some("4"));
    assert!(dom.contains("ties=random"), "no setting column");
    let (dom, _) = browse(browser, &spage, &["--dump-dom"]);
    assert_built(&dom);
    assert_eq!(ready(&dom, "data-cells").as_deref(), Some("3"));
    assert!(dom.contains("similarity=0.6"), "no sweep point");
}

#[test]
fn report_diagnostics() {
    // Not a trace, nor eval or sweep output.
    let other = tmp("other.jsonl");
    std::fs::write(&other, "{\"hello\": 1}\n").unwrap_or_else(|e| panic!("{e}"));
    let (code, _, err) = dps(&["report", s(&other)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::report::input"), "{err}");
    let empty = tmp("empty.jsonl");
    std::fs::write(&empty, "").unwrap_or_else(|e| panic!("{e}"));
    let (code, _, err) = dps(&["report", s(&empty)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("it is empty"), "{err}");
    // The page never overwrites its input.
    let (code, _, err) = dps(&["report", s(&other), "-o", s(&other)]);
    assert_ne!(code, 0, "{err}");
    assert_ne!(code, 101, "{err}");
    assert_eq!(
        std::fs::read_to_string(&other).unwrap_or_default(),
        "{\"hello\": 1}\n"
    );
    // A missing trace.
    let (code, _, err) = dps(&["report", "no-such-trace.jsonl"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::trace::read"), "{err}");
}
