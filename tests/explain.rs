//! `dps explain TRACE --step N`: every candidate's terms and, in words, why the winner won;
//! the trace header it reads (format version 2, docs/trace.md) and its diagnostics.

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::{dps, tmp};

/// Experiment 2 under the paper preset, seed 1, traced (and its memory saved).
fn exp2_trace(name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let trace = tmp(&format!("{name}.jsonl"));
    let memory = tmp(&format!("{name}.json"));
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--excitation",
        "paper",
        "--seed",
        "1",
        "-q",
        "--trace",
        trace.to_str().unwrap_or_default(),
        "--memory-out",
        memory.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    (trace, memory)
}

fn records(path: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

#[test]
fn the_trace_starts_with_a_header_of_the_run() {
    let (trace, _) = exp2_trace("header");
    let r = records(&trace);
    let h = &r[0];
    assert_eq!(h["type"], "header");
    assert_eq!(h["format"], "dps-trace");
    assert_eq!(h["version"], 2);
    assert_eq!(h["scenario"], "scenarios/experiment-2-sim.dps");
    assert_eq!(h["preset"], "paper");
    assert_eq!(h["seed"], 1);
    assert_eq!(h["readings"]["chain"], "diff");
    assert_eq!(h["switched"], serde_json::json!({}));
    assert_eq!(
        h["weights"],
        serde_json::json!({"similarity": 0.5, "novelty": 0.5, "object": 0.6, "schema": 0.4})
    );
    let stages = h["stages"].as_array().cloned().unwrap_or_default();
    assert_eq!(stages.len(), 2);
    assert_eq!(stages[0]["name"], "play");
    assert_eq!(stages[0]["until"], "gone(cube)");
    assert_eq!(stages[0]["limit"], 100);
    assert_eq!(stages[1]["on_start"], serde_json::json!(["reset"]));
    // Every step has the world before it; a chain has its members and each one's outcome.
    let steps: Vec<&serde_json::Value> = r.iter().filter(|x| x["type"] == "step").collect();
    assert_eq!(steps[0]["before"]["hand"]["at"], serde_json::json!([0, 0]));
    assert_eq!(steps[0]["world"]["hand"]["at"], serde_json::json!([1, 3]));
    // The world before a step is the world after the one before (no stage op in between).
    assert_eq!(steps[3]["before"], steps[2]["world"]);
    let chain = steps
        .iter()
        .find(|s| s["kind"] == "chain")
        .unwrap_or_else(|| panic!("no chain executed"));
    let members = chain["members"].as_array().cloned().unwrap_or_default();
    assert_eq!(
        members.len(),
        chain["actions"].as_array().map_or(0, |a| a.len())
    );
    assert!(
        members
            .iter()
            .all(|m| m["ran"] == true && m["success"] == true)
    );
    // A motor program does not look at its inner members.
    let motor = steps
        .iter()
        .find(|s| s["mode"] == "motor")
        .unwrap_or_else(|| panic!("no motor program ran"));
    assert_eq!(motor["members"][0]["success"], serde_json::Value::Null);
    assert_eq!(motor["members"][1]["success"], true);
    // --set shows as a switched reading.
    let t2 = tmp("switched.jsonl");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--excitation",
        "paper",
        "--set",
        "ties=random",
        "-q",
        "--trace",
        t2.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        records(&t2)[0]["switched"],
        serde_json::json!({"ties": "random"})
    );
}

#[test]
fn explain_says_why_in_words() {
    let (trace, memory) = exp2_trace("words");
    let t = trace.to_str().unwrap_or_default();
    // Step 1: the two reaches toward the objects are equal (0.6 · (0.5 · 1) + 0.4 · 1 = 0.7);
    // the older wins.
    let (code, out, err) = dps(&["explain", t, "--step", "1"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("preset paper"), "{out}");
    assert!(out.contains("▶ s8 "), "{out}");
    assert!(out.contains("tie: s8 (reach 1 3) and s16 (reach 3 1) are equal at 0.7000"));
    assert!(out.contains("ties: age"), "{out}");
    assert!(out.contains("world before:"), "{out}");
    assert!(out.contains("hand: at [0,0]"), "{out}");
    assert!(out.contains("changed: hand.at: [0,0] → [1,3]"), "{out}");
    // Step 12: the new chain release → reach 1 3 scores min(Diff / (2 · 2), 1) · 1 · 1 = 0.75:
    // Diff 3 of 4.
    let (_, out, _) = dps(&["explain", t, "--step", "12"]);
    assert!(out.contains("▶ c2 "), "{out}");
    assert!(out.contains("new chain of 2: Diff 3 of 4 changes"), "{out}");
    assert!(out.contains("s29 release ✓, s27 reach 1 3 ✓"), "{out}");
    // The memory gives the same Diff exactly.
    let m = memory.to_str().unwrap_or_default();
    let (_, with_memory, _) = dps(&["explain", t, "--step", "12", "--memory", m]);
    assert!(with_memory.contains("Diff 3 of 4 changes"), "{with_memory}");
    // Step 13: grasp and release differ only in λ: grasp last ran at 5, release at 6
    // (e^(−1.1 · 5/13) = 0.6550 vs e^(−1.1 · 6/13) = 0.6019).
    let (_, out, _) = dps(&["explain", t, "--step", "13"]);
    assert!(((-1.1f64 * 5.0 / 13.0).exp() - 0.6550).abs() < 5e-5);
    assert!(out.contains("λ 0.6550 vs 0.6019"), "{out}");
    assert!(
        out.contains("(eq. 7 at T_c 13: s25 last ran at 5, 1/1 ok; s26 at 6, 1/1 ok)"),
        "{out}"
    );
    // A range explains each step once.
    let (_, out, _) = dps(&["explain", t, "--step", "3..5"]);
    assert_eq!(out.matches("\nstep ").count(), 3, "{out}");
}

#[test]
fn explain_json_lists_every_candidate_and_one_winner() {
    let (trace, _) = exp2_trace("json");
    let t = trace.to_str().unwrap_or_default();
    let (code, out, err) = dps(&["explain", t, "--json"]);
    assert_eq!(code, 0, "{err}");
    let steps: Vec<serde_json::Value> = records(&trace)
        .into_iter()
        .filter(|r| r["type"] == "step")
        .collect();
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(lines.len(), steps.len());
    for (e, s) in lines.iter().zip(&steps) {
        let rows = e["rows"].as_array().cloned().unwrap_or_default();
        assert_eq!(
            rows.len(),
            s["candidates"].as_array().map_or(0, |c| c.len())
        );
        let winners: Vec<&serde_json::Value> =
            rows.iter().filter(|r| r["winner"] == true).collect();
        assert_eq!(winners.len(), 1, "{e}");
        assert_eq!(winners[0]["id"], s["id"]);
        assert!(!e["why"].as_array().is_none_or(|w| w.is_empty()), "{e}");
        // A schema's parts add up to its excitation (eq. 8 with the mean object term).
        for r in rows.iter().filter(|r| r["kind"] == "schema") {
            let p = &r["parts"];
            let sum: f64 = ["similarity", "novelty", "habituation", "lambda", "rest"]
                .iter()
                .map(|k| p[k].as_f64().unwrap_or(f64::NAN))
                .sum();
            let ex = r["excitation"].as_f64().unwrap_or(f64::NAN);
            assert!((sum - ex).abs() < 1e-9, "{r}");
            assert_eq!(p["rest"], 0.0, "{r}");
        }
    }
}

/// A trace written by hand: the header's weights and two steps whose terms are hand-chosen.
fn hand_trace() -> std::path::PathBuf {
    let header = r#"{"type":"header","format":"dps-trace","version":2,"dps":"0","scenario":"w.dps","body":"simulator","preset":"paper","readings":{"chain":"diff","failure":"chain","sit_out":"1","ties":"age"},"switched":{},"weights":{"similarity":0.5,"novelty":0.5,"object":0.6,"schema":0.4},"seed":0,"chain_limit":5,"motor_program":[4,0.8],"start":0,"stages":[{"name":"play","limit":10}]}"#;
    // Step 3: a chain reflex fails at its second member; the third never runs.
    let failed = r#"{"type":"step","stage":"play","step":3,"kind":"chain","id":"c1","actions":["reach 1 1","grasp"],"mode":"reflex","excitation":0.5,"success":false,"learned":["s9"],"members":[{"id":"s4","ran":true,"success":true},{"id":"s5","ran":true,"success":false},{"id":"s6","ran":false,"success":null}],"candidates":[{"id":"c1","kind":"chain","actions":["reach 1 1","grasp","release"],"excitation":0.5,"similarity":0,"novelty":0,"habituation":0,"lambda":1}]}"#;
    // Step 4: s2: 0.6 (0.5 · 0.5 + 0.5 (1 − 0.2)) + 0.4 · 0.5 = 0.59;
    // s3: 0.6 (0.5 · 0.5 + 0.5 (1 − 0.8)) + 0.4 · 0.5 = 0.41: s3 is habituated,
    // τ2 = −ln(1 − 0.8) / 5 = 0.3219.
    let step = r#"{"type":"step","stage":"play","step":4,"kind":"schema","id":"s2","actions":["grasp"],"mode":"single","excitation":0.59,"success":true,"learned":[],"candidates":[{"id":"s2","kind":"schema","actions":["grasp"],"excitation":0.59,"similarity":0.5,"novelty":1.0,"habituation":0.2,"lambda":0.5},{"id":"s3","kind":"schema","actions":["release"],"excitation":0.41,"similarity":0.5,"novelty":1.0,"habituation":0.8,"lambda":0.5}]}"#;
    let p = tmp("hand.jsonl");
    std::fs::write(&p, format!("{header}\n{failed}\n{step}\n")).unwrap_or_else(|e| panic!("{e}"));
    p
}

#[test]
fn habituation_sit_out_and_member_outcomes_by_hand() {
    let p = hand_trace();
    let t = p.to_str().unwrap_or_default();
    let (code, out, err) = dps(&["explain", t, "--step", "4"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("s2 (grasp) won with 0.5900, 0.1800 above s3 (release) at 0.4100"),
        "{out}"
    );
    // 0.6 · 0.5 · (0.8 − 0.2) = 0.18: all of the margin.
    assert!(
        out.contains("habituated: s3 has habituation 0.8000 (τ2 ≈ 0.32) vs 0.2000 (+0.1800)"),
        "{out}"
    );
    assert!(
        out.contains(
            "sit-out after failure: chain c1 (reach 1 1 → grasp → release) failed at step 3, so it is not a candidate this step"
        ),
        "{out}"
    );
    let (_, out, _) = dps(&["explain", t, "--step", "3"]);
    assert!(
        out.contains("failed: a chain reflex of 3 members: s4 reach 1 1 ✓, s5 grasp ✗, s6 not run"),
        "{out}"
    );
    assert!(
        out.contains("c1 (reach 1 1 → grasp → release) was the only candidate"),
        "{out}"
    );
}

#[test]
fn explain_diagnostics() {
    let p = hand_trace();
    let t = p.to_str().unwrap_or_default();
    // A step the trace does not have: a diagnostic saying which it has.
    let (code, _, err) = dps(&["explain", t, "--step", "99"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::explain::step"), "{err}");
    assert!(err.contains("steps 3..4"), "{err}");
    // A malformed range: a usage error.
    let (code, _, err) = dps(&["explain", t, "--step", "5..2"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, _) = dps(&["explain", t, "--step", "x"]);
    assert_eq!(code, 2);
    // A line that is not a record: its line number and where.
    let bad = tmp("bad.jsonl");
    let text = std::fs::read_to_string(&p).unwrap_or_default();
    std::fs::write(&bad, format!("{text}{{\"type\":\"step\",\"stage\":3}}\n"))
        .unwrap_or_else(|e| panic!("{e}"));
    let (code, _, err) = dps(&["explain", bad.to_str().unwrap_or_default()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::trace::format"), "{err}");
    assert!(err.contains("line 4"), "{err}");
    // A newer format version is refused, not misread.
    let newer = tmp("newer.jsonl");
    std::fs::write(&newer, text.replacen("\"version\":2", "\"version\":99", 1))
        .unwrap_or_else(|e| panic!("{e}"));
    let (code, _, err) = dps(&["explain", newer.to_str().unwrap_or_default()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::trace::version"), "{err}");
    // A folder is not a trace.
    let dir = std::env::temp_dir();
    let (code, _, err) = dps(&["explain", dir.to_str().unwrap_or_default()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::trace::read"), "{err}");
    // A version 1 trace (no header) is still explained, saying what it cannot tell.
    let old = tmp("v1.jsonl");
    let v1: String = text.lines().skip(1).map(|l| format!("{l}\n")).collect();
    std::fs::write(&old, v1).unwrap_or_else(|e| panic!("{e}"));
    let (code, out, err) = dps(&["explain", old.to_str().unwrap_or_default(), "--step", "4"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("no header (format version 1)"), "{out}");
}
