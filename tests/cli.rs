//! `dps` as a user runs it: exit codes, files written, memories resumed.

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::{dps, tmp};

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
    // On a long line (a large memory is one line), the error is shown cut around it.
    let long = tmp("long-memory.json");
    let _ = std::fs::write(
        &long,
        format!(
            "{{\"version\": 1, \"pad\": \"{}\", \"time\": \"soon\"}}",
            "x".repeat(5000)
        ),
    );
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        long.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("dps::run::memory_format") && err.contains("soon"),
        "{err}"
    );
    assert!(err.contains("line 1 column") && err.len() < 2000, "{err}");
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

/// The cells of the table's row for one point (`|` and the spaces are separators; the first
/// choice of a stage may hold spaces, so each row is split at its `|`s).
fn stage_cells(line: &str) -> Vec<Vec<String>> {
    line.split('|')
        .skip(1)
        .map(|g| {
            let words: Vec<&str> = g.split_whitespace().collect();
            // goal may be `at N`: two words.
            let (goal, rest) = if words.first() == Some(&"at") {
                (format!("at {}", words[1]), &words[2..])
            } else {
                (words[0].to_string(), &words[1..])
            };
            let mut cells = vec![goal];
            cells.extend(rest[..3].iter().map(|s| s.to_string()));
            cells.push(rest[3..].join(" "));
            cells
        })
        .collect()
}

#[test]
fn sweep_table_summarises_each_stage_and_json_keeps_the_detail() {
    // Experiment 1B: ten executions, no goal; the play preset alternates after two squishes.
    let (code, out, err) = dps(&[
        "sweep",
        "scenarios/experiment-1b.dps",
        "--vary",
        "schema=0.1:0.3:0.2",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "{out}");
    assert!(lines[0].contains("| play"), "{out}");
    assert!(
        lines[1].contains("goal  runs  switches  chains  first"),
        "{out}"
    );
    // press press squish squish press squish press squish press squish: 7 switches (under
    // `ties: action` the first tie goes to `press`, declared first).
    for l in &lines[2..] {
        assert_eq!(
            stage_cells(l),
            [vec!["-", "10", "7", "0", "press"]],
            "{out}"
        );
        assert!(!l.contains("squish"), "no action list in the table: {l}");
    }
    // Experiment 2: the goal column agrees with the stage ends of `--json`.
    let args = [
        "sweep",
        "scenarios/experiment-2-sim.dps",
        "--vary",
        "ties=age,random",
    ];
    let (code, table, err) = dps(&args);
    assert_eq!(code, 0, "{err}");
    let (code, json, err) = dps(&[&args[..], &["--json"]].concat());
    assert_eq!(code, 0, "{err}");
    let rows: Vec<&str> = table.lines().skip(2).collect();
    let points: Vec<serde_json::Value> = json
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_default())
        .collect();
    assert_eq!(rows.len(), points.len());
    for (row, p) in rows.iter().zip(&points) {
        let ends = p["stage_ends"].as_array().cloned().unwrap_or_default();
        assert_eq!(ends.len(), 2, "{p}");
        let cells = stage_cells(row);
        for (cell, end) in cells.iter().zip(&ends) {
            let stage = end["stage"].as_str().unwrap_or_default();
            let steps: Vec<&serde_json::Value> = p["steps"]
                .as_array()
                .map(|s| s.iter().filter(|s| s["stage"] == stage).collect())
                .unwrap_or_default();
            assert_eq!(end["reason"], "condition", "{p}");
            assert_eq!(cell[0], format!("at {}", end["steps"]), "{row}");
            assert_eq!(cell[1], steps.len().to_string(), "{row}");
            let chains = steps.iter().filter(|s| s["kind"] == "chain").count();
            assert_eq!(cell[3], chains.to_string(), "{row}");
        }
    }
    // A goal never reached: `no`.
    let world = tmp("no-goal.dps");
    std::fs::write(
        &world,
        "dps 1\nuse std::grid\nuse std::senses\nbody hand { at: (0, 0) }\n\
         object cube { colour: red, shape: cube, at: (1, 1) }\nagent { bootstrap grasp }\n\
         experiment { stage play { until gone(cube); at most 3 } }\n",
    )
    .unwrap_or_default();
    let w = world.to_str().unwrap_or_default();
    let (code, out, err) = dps(&["sweep", w, "--vary", "similarity=0.5:0.5:0.1"]);
    assert_eq!(code, 0, "{err}");
    let row = out.lines().nth(2).unwrap_or_default();
    assert_eq!(
        stage_cells(row),
        [vec!["no", "3", "0", "0", "grasp"]],
        "{out}"
    );
}

#[test]
fn sweep_json_prints_weights_as_written() {
    let (code, out, err) = dps(&[
        "sweep",
        "scenarios/experiment-1b.dps",
        "--vary",
        "similarity=0.7:0.7:0.1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    // 1 - 0.7 is 0.30000000000000004 in floating point.
    assert!(out.contains(r#""similarity":0.7,"novelty":0.3,"#), "{out}");
    assert!(!out.contains("0000000"), "float noise in {out}");
}

#[test]
fn a_step_off_the_grid_is_blocked_and_recorded_not_a_failed_run() {
    let world = tmp("edge.dps");
    std::fs::write(
        &world,
        "dps 1\nuse std::entities\nuse std::senses\ngrid 2 x 1\nbody hand { at: (0, 0) }\n\
         action step(dx: int -1..1)\n\
         rule step_moves: on step when body b => set b.at = (b.at.x + dx, b.at.y)\n\
         agent { bootstrap step(d) for d in {-1, 1} }\n\
         experiment { stage play { run 8 } }\n",
    )
    .unwrap_or_default();
    let trace = tmp("edge.jsonl");
    let (code, _, err) = dps(&[
        "run",
        world.to_str().unwrap_or_default(),
        "--trace",
        trace.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    let records: Vec<serde_json::Value> = std::fs::read_to_string(&trace)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_default())
        .filter(|r: &serde_json::Value| r["type"] != "header")
        .collect();
    assert_eq!(records.len(), 9, "8 executions and the stage end");
    assert_eq!(records[8]["type"], "stage_end");
    // Every execution is recorded; one that would leave the 2 x 1 grid leaves the hand where it was.
    let mut x = 0;
    let mut blocked = 0;
    for r in &records[..8] {
        let dx: i64 = match r["actions"][0].as_str() {
            Some("step 1") => 1,
            Some("step -1") => -1,
            other => panic!("unexpected action {other:?}"),
        };
        let now = r["world"]["hand"]["at"][0].as_i64().unwrap_or(-1);
        if (0..2).contains(&(x + dx)) {
            assert_eq!(now, x + dx, "{r}");
        } else {
            assert_eq!(now, x, "a blocked step moves nothing: {r}");
            blocked += 1;
        }
        x = now;
    }
    assert!(
        blocked > 0,
        "the agent never walked into the edge: {records:?}"
    );
}
