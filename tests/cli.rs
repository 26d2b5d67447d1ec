//! `dps` as a user runs it: exit codes, files written, memories resumed.

use std::process::Command;

fn dps(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run dps: {e}"));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dps-cli-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    dir.join(name)
}

#[test]
fn run_writes_a_trace_that_pandas_can_read() {
    let trace = tmp("exp2.jsonl");
    let (code, out, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--trace",
        trace.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("summary:"), "{out}");
    let text = std::fs::read_to_string(&trace).unwrap_or_default();
    let records: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(records[0]["type"], "header", "{}", records[0]);
    let step = &records[1];
    for key in [
        "type",
        "stage",
        "step",
        "kind",
        "id",
        "actions",
        "mode",
        "excitation",
        "success",
        "learned",
        "world",
        "candidates",
    ] {
        assert!(step.get(key).is_some(), "step record lacks `{key}`: {step}");
    }
    assert_eq!(step["type"], "step");
    assert_eq!(
        step["world"]["hand"]["at"].as_array().map(|a| a.len()),
        Some(2)
    );
    let c = &step["candidates"][0];
    for key in [
        "id",
        "kind",
        "actions",
        "excitation",
        "similarity",
        "novelty",
        "habituation",
        "lambda",
    ] {
        assert!(c.get(key).is_some(), "candidate lacks `{key}`: {c}");
    }
    let ends: Vec<&serde_json::Value> = records
        .iter()
        .filter(|r| r["type"] == "stage_end")
        .collect();
    assert_eq!(ends.len(), 2);
    assert_eq!(ends[0]["stage"], "play");
    assert_eq!(ends[0]["reason"], "condition");
}

#[test]
fn same_seed_same_trace_bytes() {
    let a = tmp("a.jsonl");
    let b = tmp("b.jsonl");
    for t in [&a, &b] {
        let (code, _, err) = dps(&[
            "run",
            "scenarios/experiment-2-icub.dps",
            "--seed",
            "5",
            "-q",
            "--trace",
            t.to_str().unwrap_or_default(),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    assert_eq!(std::fs::read(&a).ok(), std::fs::read(&b).ok());
}

#[test]
fn a_saved_memory_runs_the_second_stage_in_a_second_invocation() {
    let memory = tmp("play.json");
    let m = memory.to_str().unwrap_or_default();
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--excitation",
        "paper",
        "--stage",
        "play",
        "--memory-out",
        m,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let trace = tmp("exploit.jsonl");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--excitation",
        "paper",
        "--stage",
        "exploit",
        "--memory-in",
        m,
        "--trace",
        trace.to_str().unwrap_or_default(),
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let first: serde_json::Value = std::fs::read_to_string(&trace)
        .ok()
        .and_then(|t| t.lines().nth(1).map(str::to_string))
        .and_then(|l| serde_json::from_str(&l).ok())
        .unwrap_or_default();
    assert_eq!(first["stage"], "exploit");
    assert_eq!(first["kind"], "chain");
    assert_eq!(first["actions"].as_array().map(|a| a.len()), Some(4));
    // Time goes on from the saved memory: the first exploit execution is not step 1.
    assert!(first["step"].as_u64().unwrap_or(0) > 1, "{first}");
}

#[test]
fn exit_codes() {
    // Usage errors: 2.
    assert_eq!(dps(&["run"]).0, 2);
    assert_eq!(
        dps(&[
            "run",
            "scenarios/experiment-2-sim.dps",
            "--excitation",
            "nope"
        ])
        .0,
        2
    );
    assert_eq!(
        dps(&[
            "run",
            "scenarios/experiment-2-sim.dps",
            "--weights",
            "similarity=2"
        ])
        .0,
        2
    );
    assert_eq!(
        dps(&[
            "sweep",
            "scenarios/experiment-1b.dps",
            "--vary",
            "schema=0.9:0.1:0.1"
        ])
        .0,
        2
    );
    assert_eq!(
        dps(&["run", "scenarios/experiment-2-sim.dps", "--yarp", "/sim"]).0,
        2
    );
    assert_eq!(
        dps(&["run", "scenarios/experiment-2-sim.dps", "--stage", "nope"]).0,
        2
    );
    // Diagnostics: 1.
    let (code, _, err) = dps(&["run", "does/not/exist.dps"]);
    assert_eq!(code, 1, "{err}");
    let bad = tmp("bad-memory.json");
    let _ = std::fs::write(&bad, "{\"schemas\": [1, 2,");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        bad.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::run::memory_format"), "{err}");
    // Success: 0.
    assert_eq!(dps(&["--help"]).0, 0);
}

#[test]
fn sweep_json_has_one_line_per_point_with_all_four_weights() {
    let (code, out, err) = dps(&[
        "sweep",
        "scenarios/experiment-1b.dps",
        "--vary",
        "schema=0.1:0.9:0.2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_default())
        .collect();
    assert_eq!(lines.len(), 5);
    for (l, w4) in lines.iter().zip([0.1, 0.3, 0.5, 0.7, 0.9]) {
        let w = &l["weights"];
        assert!(
            (w["schema"].as_f64().unwrap_or(-1.0) - w4).abs() < 1e-9,
            "{l}"
        );
        assert!(
            (w["object"].as_f64().unwrap_or(-1.0) - (1.0 - w4)).abs() < 1e-9,
            "{l}"
        );
        assert_eq!(w["similarity"], 0.5);
        assert_eq!(l["steps"].as_array().map(|s| s.len()), Some(10));
        assert!(
            l["steps"][0].get("candidates").is_none(),
            "candidates are optional: {l}"
        );
    }
}

#[test]
fn graph_prints_dot_and_json() {
    let (code, out, err) = dps(&["graph", "scenarios/experiment-2-sim.dps"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("digraph {"), "{out}");
    let (code, out, err) = dps(&[
        "graph",
        "scenarios/experiment-2-sim.dps",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap_or_default();
    assert!(v["nodes"].as_array().is_some_and(|n| !n.is_empty()));
    assert!(v["chains"].as_array().is_some_and(|c| !c.is_empty()));
}

#[test]
fn a_world_without_stages_is_a_diagnostic_not_a_silent_success() {
    let world = tmp("no-stages.dps");
    std::fs::write(
        &world,
        "dps 1\nuse std::grid\nuse std::senses\ngrid 3 x 3\nbody hand { at: (0, 0) }\n\
         agent { bootstrap grasp }\n",
    )
    .unwrap_or_default();
    let (code, _, err) = dps(&["run", world.to_str().unwrap_or_default()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::run::no_stages"), "{err}");
    assert!(err.contains("nothing to run"), "{err}");
}
