//! Weights that change with experience (`adapt { }`, issue 13): the weights after N executions
//! computed by hand, the pairs' invariants, the weights traced per step and explained,
//! `--set`/`--vary`, a memory round trip, and every diagnostic.

mod common;

use dps::agent::Agent;
use dps::agent::adapt::AdaptRule;
use dps::body::Body;
use serde_json::Value;

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::dps;

fn tmp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("dps-adapt-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    dir.join(name).to_string_lossy().into_owned()
}

/// The step records of a trace.
fn steps(path: &str) -> Vec<Value> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .filter(|r| r["type"] == "step")
        .collect()
}

fn w(step: &Value, name: &str) -> f64 {
    step["weights"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("no weights.{name} in {step}"))
}

const SHOWN: &str = "scenarios/adaptive-weights.dps";

#[test]
fn the_mock_agent_follows_a_step_rule_to_its_limit() {
    // Experiment 2 on the mock body, ω2 lowered by 0.1 per execution until 0.2: the weights
    // each step was chosen with are 0.5, 0.4, 0.3, 0.2, 0.2.
    let (mut g, mut cfg) = common::exp2();
    cfg.adapt = vec![AdaptRule::parse("novelty", "decay 0.1 until 0.2").unwrap()];
    let mut agent = Agent::new(cfg, g.spec().clone());
    let mut seen = Vec::new();
    for _ in 0..5 {
        let s = agent.step(&mut g).unwrap();
        let ws = s.weights.expect("an adapt rule traces the weights");
        assert!((ws.similarity + ws.novelty - 1.0).abs() < 1e-12);
        assert_eq!((ws.object, ws.schema), (0.6, 0.4), "the other pair stays");
        seen.push((ws.novelty * 1e9).round() / 1e9);
    }
    assert_eq!(seen, [0.5, 0.4, 0.3, 0.2, 0.2]);
    assert!((agent.config().weights.novelty - 0.2).abs() < 1e-12);
    assert!((agent.config().weights.similarity - 0.8).abs() < 1e-12);
    // The memory carries the current weights, so a resumed agent continues from them.
    let saved = serde_json::to_value(agent.memory()).unwrap();
    assert!((saved["weights"]["novelty"].as_f64().unwrap() - 0.2).abs() < 1e-12);
    let (g2, cfg2) = common::exp2();
    let mut cfg2 = cfg2;
    cfg2.adapt = vec![AdaptRule::parse("novelty", "decay 0.1 until 0.2").unwrap()];
    let memory: dps::agent::Memory = serde_json::from_value(saved).unwrap();
    let resumed = Agent::with_memory(cfg2, g2.spec().clone(), memory);
    assert!((resumed.config().weights.novelty - 0.2).abs() < 1e-12);
}

#[test]
fn without_rules_no_step_carries_weights() {
    let (mut g, cfg) = common::exp2();
    let mut agent = Agent::new(cfg, g.spec().clone());
    let s = agent.step(&mut g).unwrap();
    assert_eq!(s.weights, None);
    let saved = serde_json::to_value(agent.memory()).unwrap();
    assert!(saved.get("weights").is_none(), "{saved}");

    let trace = tmp("plain.jsonl");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--trace",
        &trace,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let st = steps(&trace);
    assert!(!st.is_empty());
    assert!(st.iter().all(|s| s.get("weights").is_none()));
    let text = std::fs::read_to_string(&trace).unwrap_or_default();
    assert!(
        !text
            .lines()
            .next()
            .unwrap_or_default()
            .contains("\"adapt\"")
    );
}

#[test]
fn the_shown_scenario_traces_weights_computed_by_hand() {
    // novelty: decay 0.005 toward 0.1 → before step k: 0.1 + 0.4 · 0.995^(k − 1).
    // schema: grow 0.05 per success until 0.7 → 0.4 + 0.05 · (successes before k), ≤ 0.7.
    let trace = tmp("shown.jsonl");
    let (code, _, err) = dps(&["run", SHOWN, "--seed", "1", "--trace", &trace, "-q"]);
    assert_eq!(code, 0, "{err}");
    let st = steps(&trace);
    assert!(st.len() >= 5, "{}", st.len());
    let mut successes = 0u32;
    for (k, s) in st.iter().enumerate() {
        let novelty = 0.1 + 0.4 * 0.995f64.powi(k as i32);
        let schema = (0.4 + 0.05 * successes as f64).min(0.7);
        assert!(
            (w(s, "novelty") - novelty).abs() < 1e-9,
            "step {}: {s}",
            k + 1
        );
        assert!(
            (w(s, "schema") - schema).abs() < 1e-9,
            "step {}: {s}",
            k + 1
        );
        assert!((w(s, "similarity") + w(s, "novelty") - 1.0).abs() < 1e-9);
        assert!((w(s, "object") + w(s, "schema") - 1.0).abs() < 1e-9);
        if s["success"] == true {
            successes += 1;
        }
    }
    // The candidates' excitations were computed with the traced weights: a schema's is
    // ω3 (ω1 sim + ω2 (nov − hab)) + ω4 λ.
    let s = &st[st.len() - 1];
    let c = &s["candidates"][0];
    let f = |k: &str| c[k].as_f64().unwrap();
    if c["kind"] == "schema" {
        let e = w(s, "object")
            * (w(s, "similarity") * f("similarity")
                + w(s, "novelty") * (f("novelty") - f("habituation")))
            + w(s, "schema") * f("lambda");
        assert!((e - f("excitation")).abs() < 1e-9, "{e} vs {c}");
    }
    // Same seed, same trace.
    let again = tmp("shown-again.jsonl");
    let (code, _, _) = dps(&["run", SHOWN, "--seed", "1", "--trace", &again, "-q"]);
    assert_eq!(code, 0);
    assert_eq!(
        std::fs::read(&trace).unwrap(),
        std::fs::read(&again).unwrap()
    );
}

#[test]
fn explain_shows_the_weights_a_step_was_chosen_with() {
    let trace = tmp("explain.jsonl");
    let (code, _, err) = dps(&["run", SHOWN, "--seed", "1", "--trace", &trace, "-q"]);
    assert_eq!(code, 0, "{err}");
    // The header names the rules; the step its weights.
    let header: Value = serde_json::from_str(
        std::fs::read_to_string(&trace)
            .unwrap_or_default()
            .lines()
            .next()
            .unwrap_or_default(),
    )
    .unwrap();
    assert_eq!(
        header["adapt"],
        serde_json::json!([
            "novelty: decay 0.005 toward 0.1",
            "schema: grow 0.05 per success until 0.7"
        ])
    );
    // Before step 3: novelty 0.1 + 0.4 · 0.995² = 0.49601.
    let (code, out, err) = dps(&["explain", &trace, "--step", "3"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains(
            "(adapting: novelty: decay 0.005 toward 0.1; schema: grow 0.05 per success until 0.7)"
        ),
        "{out}"
    );
    assert!(
        out.contains("weights (adapted): similarity 0.5040 novelty 0.4960"),
        "{out}"
    );
    let (code, out, _) = dps(&["explain", &trace, "--step", "3", "--json"]);
    assert_eq!(code, 0);
    let e: Value = serde_json::from_str(out.trim()).unwrap();
    assert!((e["weights"]["novelty"].as_f64().unwrap() - 0.49601).abs() < 1e-9);
}

#[test]
fn set_adds_or_changes_a_rule_from_the_command_line() {
    let trace = tmp("set.jsonl");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--set",
        "adapt.novelty=decay 0.1 until 0.2",
        "--trace",
        &trace,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let got: Vec<f64> = steps(&trace)
        .iter()
        .take(5)
        .map(|s| w(s, "novelty"))
        .collect();
    assert_eq!(got, [0.5, 0.4, 0.3, 0.2, 0.2]);

    // 0.5 + 0.2 (0.1 − 0.5) = 0.42 before the second step.
    let (code, _, err) = dps(&[
        "run",
        SHOWN,
        "--set",
        "adapt.novelty.rate=0.2",
        "--trace",
        &trace,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!((w(&steps(&trace)[1], "novelty") - 0.42).abs() < 1e-12);

    for (bad, says) in [
        ("adapt.novelty.rate=0", "above 0 and at most 1"),
        ("adapt.novelty.limit=2", "weights go from 0 to 1"),
        ("adapt.novelty.speed=0.1", "has `rate` and `limit`"),
        ("adapt.novelty=shrink 0.1 until 0.2", "`decay` or `grow`"),
        ("adapt.novelty=decay 0.1", "is not a rule"),
    ] {
        let (code, _, err) = dps(&["run", SHOWN, "--set", bad, "-q"]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains(says), "{bad}: {err}");
    }
    // `--weights` may leave a rule nothing to do: a warning, and the weight stays.
    let (code, _, err) = dps(&[
        "run",
        SHOWN,
        "--weights",
        "novelty=0.05",
        "--trace",
        &trace,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: adapt rule `novelty: decay 0.005 toward 0.1`"),
        "{err}"
    );
    assert!(steps(&trace).iter().all(|s| w(s, "novelty") == 0.05));
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--set",
        "adapt.schema.rate=0.1",
        "-q",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no adapt rule for `schema`"), "{err}");
}

#[test]
fn sweep_and_eval_vary_a_rules_parameters() {
    let (code, out, err) = dps(&[
        "sweep",
        SHOWN,
        "--vary",
        "adapt.schema.rate=0.01:0.05:0.04",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let points: Vec<Value> = out
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter(|v| v.get("point").is_some())
        .collect();
    let labels: Vec<&str> = points.iter().filter_map(|p| p["point"].as_str()).collect();
    assert_eq!(labels, ["adapt.schema.rate=0.01", "adapt.schema.rate=0.05"]);
    // The second step of each point follows its own rate (the first step succeeds).
    let second: Vec<f64> = points
        .iter()
        .map(|p| {
            assert_eq!(p["steps"][0]["success"], true, "{}", p["steps"][0]);
            w(&p["steps"][1], "schema")
        })
        .collect();
    assert!(
        (second[0] - 0.41).abs() < 1e-9 && (second[1] - 0.45).abs() < 1e-9,
        "{second:?}"
    );

    let (code, out, err) = dps(&[
        "eval",
        SHOWN,
        "--seeds",
        "1..2",
        "--vary",
        "adapt.novelty.limit=0.1,0.3",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("[adapt.novelty.limit=0.1]"), "{out}");
    assert!(out.contains("[adapt.novelty.limit=0.3]"), "{out}");

    let (code, _, err) = dps(&["sweep", SHOWN, "--vary", "adapt.novelty.rate=0:2:1"]);
    assert_eq!(code, 2, "{err}");
    // A scenario without the rule cannot vary it.
    let (code, _, err) = dps(&[
        "sweep",
        "scenarios/experiment-2-sim.dps",
        "--vary",
        "adapt.novelty.rate=0.1,0.2",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no adapt rule for `novelty`"), "{err}");
}

#[test]
fn a_resumed_run_continues_from_the_saved_weights() {
    let memory = tmp("play.json");
    let first = tmp("play.jsonl");
    let (code, _, err) = dps(&[
        "run",
        SHOWN,
        "--seed",
        "1",
        "--stage",
        "play",
        "--trace",
        &first,
        "--memory-out",
        &memory,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let saved: Value = serde_json::from_str(&std::fs::read_to_string(&memory).unwrap()).unwrap();
    let sw = &saved["weights"];
    let played = steps(&first);
    // The saved weights are the last step's after one more update.
    let last = played.last().unwrap();
    let n = played.len() as i32;
    let novelty = 0.1 + 0.4 * 0.995f64.powi(n);
    assert!(
        (sw["novelty"].as_f64().unwrap() - novelty).abs() < 1e-9,
        "{sw}"
    );
    let grown = if last["success"] == true { 0.05 } else { 0.0 };
    let schema = (w(last, "schema") + grown).min(0.7);
    assert!(
        (sw["schema"].as_f64().unwrap() - schema).abs() < 1e-9,
        "{sw}"
    );

    let second = tmp("exploit.jsonl");
    let (code, _, err) = dps(&[
        "run",
        SHOWN,
        "--seed",
        "1",
        "--stage",
        "exploit",
        "--memory-in",
        &memory,
        "--trace",
        &second,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let resumed = &steps(&second)[0];
    for k in ["similarity", "novelty", "object", "schema"] {
        assert!(
            (w(resumed, k) - sw[k].as_f64().unwrap()).abs() < 1e-9,
            "{k}: {resumed} vs {sw}"
        );
    }

    // A memory saved before weights were saved (or without rules) still loads: the scenario's
    // weights are the start.
    let mut old = saved.clone();
    old.as_object_mut().unwrap().remove("weights");
    let old_path = tmp("old.json");
    std::fs::write(&old_path, serde_json::to_string(&old).unwrap()).unwrap();
    let (code, _, err) = dps(&[
        "run",
        SHOWN,
        "--seed",
        "1",
        "--stage",
        "exploit",
        "--memory-in",
        &old_path,
        "--trace",
        &second,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    let fresh = &steps(&second)[0];
    assert_eq!((w(fresh, "novelty"), w(fresh, "schema")), (0.5, 0.4));
}

fn codes(src: &str) -> Vec<String> {
    match dps::model::load_str("adapt.dps", src) {
        Ok(_) => Vec::new(),
        Err(d) => d.codes().into_iter().map(str::to_string).collect(),
    }
}

fn agent_with(adapt: &str) -> String {
    format!(
        "use std::grid\nuse std::senses\nbody hand {{ at: (0, 0) }}\n\
         agent {{\n  weights {{ novelty: 0.5, schema: 0.4 }}\n  bootstrap grasp\n  adapt {{ {adapt} }}\n}}\n"
    )
}

#[test]
fn every_bad_rule_is_a_diagnostic() {
    for (rule, code) in [
        ("novelty: shrink 0.01 toward 0.2", "dps::check::adapt_verb"),
        (
            "novelty: decay 0.01 per hour toward 0.2",
            "dps::check::adapt_event",
        ),
        ("novelty: decay 0.01 towards 0.2", "dps::check::adapt_bound"),
        ("novelty: decay 0 toward 0.2", "dps::check::adapt_value"),
        ("novelty: decay 1.01 toward 0.2", "dps::check::adapt_value"),
        ("novelty: decay 0.01 toward 1.5", "dps::check::adapt_value"),
        (
            "novelty: decay 0.01 toward 0.6",
            "dps::check::adapt_direction",
        ),
        ("schema: grow 0.01 until 0.4", "dps::check::adapt_direction"),
        ("speed: decay 0.01 toward 0.2", "dps::check::unknown_weight"),
        (
            "novelty: decay 0.01 toward 0.2, similarity: grow 0.1 until 0.9",
            "dps::check::adapt_pair",
        ),
        (
            "schema: grow 0.01 until 0.9; schema: grow 0.02 until 0.8",
            "dps::check::adapt_pair",
        ),
        ("novelty: decay toward 0.2", "dps::parse::syntax"),
    ] {
        assert_eq!(codes(&agent_with(rule)), [code], "{rule}");
    }
    // Good rules check, in either separator, with or without `per`.
    for rule in [
        "novelty: decay 0.01 toward 0.2; schema: grow 0.02 per success until 0.7",
        "similarity: grow 0.1 per failure until 1, object: decay 1 toward 0",
        "",
    ] {
        assert_eq!(codes(&agent_with(rule)), Vec::<String>::new(), "{rule}");
    }
    // The rule is read against the block's weights wherever they are written.
    let after = "use std::grid\nbody hand { at: (0, 0) }\nagent {\n  bootstrap grasp\n  adapt { novelty: decay 0.01 toward 0.3 }\n  weights { novelty: 0.2 }\n}\n";
    assert_eq!(codes(after), ["dps::check::adapt_direction"]);
}

#[test]
fn the_checked_rules_are_in_the_configuration() {
    let s = dps::model::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/adaptive-weights.dps"
    )))
    .unwrap_or_else(|_| panic!("the shown scenario checks"));
    let texts: Vec<String> = s.agent.adapt.iter().map(|r| r.text()).collect();
    assert_eq!(
        texts,
        ["decay 0.005 toward 0.1", "grow 0.05 per success until 0.7"]
    );
}
