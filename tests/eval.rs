//! `dps eval` as a user runs it: one JSON line per world with consistent counts, folders and
//! files as arguments, usage errors for bad options.

use serde_json::Value;

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::dps;

fn lines(out: &str) -> Vec<Value> {
    out.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn of_type<'a>(lines: &'a [Value], kind: &str) -> Vec<&'a Value> {
    lines.iter().filter(|l| l["type"] == kind).collect()
}

fn count(v: &Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("`{key}` is not a count in {v}"))
}

fn suite_files() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir("scenarios/suite")
        .unwrap_or_else(|e| panic!("{e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "dps"))
        .map(|p| p.display().to_string())
        .collect();
    v.sort();
    v
}

#[test]
fn the_suite_gives_one_consistent_world_line_per_file() {
    let (code, out, err) = dps(&["eval", "scenarios/suite", "--seeds", "1..2", "--json"]);
    assert_eq!(code, 0, "{err}");
    let all = lines(&out);
    let worlds = of_type(&all, "world");
    let files: Vec<&str> = worlds.iter().filter_map(|w| w["file"].as_str()).collect();
    assert_eq!(
        files,
        suite_files(),
        "one world line per suite file, in order"
    );
    for w in &worlds {
        for key in [
            "file",
            "runs",
            "play_reached",
            "exploit_reached",
            "play_executions",
            "exploit_within_fewest_plus_2",
            "fewest_actions",
            "first_exploit_chain",
            "schemas",
            "chains",
            "motor_programs",
            "seconds",
        ] {
            assert!(w.get(key).is_some(), "no `{key}` in {w}");
        }
        let runs = count(w, "runs");
        let play = count(w, "play_reached");
        assert_eq!(runs, 2, "{w}");
        assert!(play <= runs, "{w}");
        assert!(count(w, "exploit_reached") <= runs, "{w}");
        assert!(count(w, "exploit_within_fewest_plus_2") <= play, "{w}");
        assert!(count(w, "first_exploit_chain") <= runs, "{w}");
        let spread = &w["play_executions"];
        assert_eq!(spread["median"].is_null(), play == 0, "{w}");
        if let (Some(m), Some(p)) = (spread["median"].as_f64(), spread["p90"].as_f64()) {
            assert!(m <= p, "{w}");
        }
        // Every suite world states its fewest actions, and the search finds a path that short.
        let file = w["file"].as_str().unwrap_or_default();
        let text = std::fs::read_to_string(file).unwrap_or_default();
        let stated = text
            .lines()
            .find_map(|l| l.strip_prefix("// Fewest actions: "))
            .and_then(|l| l.split_whitespace().next())
            .and_then(|n| n.parse::<u64>().ok());
        assert_eq!(w["fewest_actions"].as_u64(), stated, "{file}");
    }
    // The run lines add up to the world lines.
    let runs = of_type(&all, "run");
    assert_eq!(runs.len(), 2 * worlds.len());
    for w in &worlds {
        let mine: Vec<_> = runs.iter().filter(|r| r["file"] == w["file"]).collect();
        let seeds: Vec<u64> = mine.iter().map(|r| count(r, "seed")).collect();
        assert_eq!(seeds, [1, 2], "{w}");
        let reached = mine.iter().filter(|r| r["play_reached"] == true).count() as u64;
        assert_eq!(reached, count(w, "play_reached"), "{w}");
    }
    let total = of_type(&all, "total");
    assert_eq!(total.len(), 1);
    assert_eq!(all.last().map(|l| &l["type"]), Some(&Value::from("total")));
    let sum = |key: &str| worlds.iter().map(|w| count(w, key)).sum::<u64>();
    assert_eq!(count(total[0], "runs"), sum("runs"));
    assert_eq!(count(total[0], "play_reached"), sum("play_reached"));
    assert_eq!(count(total[0], "worlds"), worlds.len() as u64);
    let play_rate = total[0]["play_rate"].as_f64().unwrap_or(-1.0);
    assert!((play_rate - sum("play_reached") as f64 / sum("runs") as f64).abs() < 1e-12);
}

#[test]
fn experiment_2_in_the_simulator_reaches_its_goal_and_replays_the_chain() {
    // docs/experiments.md: with the `paper` preset the cube is dropped in play (28
    // executions) and the first exploit execution is the 4-schema chain, for every seed.
    let (code, out, err) = dps(&[
        "eval",
        "scenarios/experiment-2-sim.dps",
        "--seeds",
        "3",
        "--excitation",
        "paper",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let all = lines(&out);
    let w = of_type(&all, "world")[0];
    assert_eq!(w["file"], "scenarios/experiment-2-sim.dps");
    assert_eq!(count(w, "runs"), 1);
    assert_eq!(count(w, "play_reached"), 1, "{w}");
    assert_eq!(w["play_executions"]["median"], 28.0, "{w}");
    assert_eq!(w["fewest_actions"], 4);
    let run = of_type(&all, "run")[0];
    assert_eq!(run["seed"], 3);
    assert_eq!(run["first_exploit_chain"], true, "{run}");
    assert_eq!(run["exploit_actions"], 4, "{run}");
    assert_eq!(run["exploit_within_fewest_plus_2"], true, "{run}");
}

#[test]
fn files_and_folders_can_be_mixed_and_the_table_names_each_world() {
    let (code, out, err) = dps(&[
        "eval",
        "scenarios/experiment-1b.dps",
        "scenarios/suite/two-holes.dps",
        "--seeds",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("experiment-1b.dps") && out.contains("two-holes.dps"),
        "{out}"
    );
    assert!(out.contains("total: 2 worlds, 2 runs"), "{out}");
    // Experiment 1B's `play` stage has no goal and it has no `exploit` stage: said, not hidden.
    assert!(
        out.contains(
            "note: experiment-1b.dps: stage `play` has no `until` goal; no stage `exploit`"
        ),
        "{out}"
    );
}

#[test]
fn vary_gives_one_world_line_per_point() {
    let (code, out, err) = dps(&[
        "eval",
        "scenarios/suite/two-holes.dps",
        "--seeds",
        "1",
        "--vary",
        "similarity=0.4:0.6:0.2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let all = lines(&out);
    let varies: Vec<&str> = of_type(&all, "world")
        .iter()
        .filter_map(|w| w["vary"].as_str())
        .collect();
    assert_eq!(varies, ["similarity=0.4", "similarity=0.6"]);
    assert_eq!(of_type(&all, "run").len(), 2);
}

#[test]
fn readings_can_be_set_and_varied() {
    let (code, out, err) = dps(&[
        "eval",
        "scenarios/suite/two-holes.dps",
        "--seeds",
        "1",
        "--set",
        "ties=random",
        "--vary",
        "ties=age,random",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let all = lines(&out);
    let varies: Vec<&str> = of_type(&all, "world")
        .iter()
        .filter_map(|w| w["vary"].as_str())
        .collect();
    assert_eq!(varies, ["ties=age", "ties=random"]);
    let (code, _, err) = dps(&["eval", "scenarios/suite", "--set", "tie=random"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--set"), "{err}");
}

#[test]
fn the_plot_is_an_svg_naming_each_world() {
    let path = std::env::temp_dir().join(format!("dps-eval-{}.svg", std::process::id()));
    let (code, _, err) = dps(&[
        "eval",
        "scenarios/suite/two-holes.dps",
        "--seeds",
        "1",
        "--plot",
        path.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        svg.starts_with("<svg") && svg.contains("two-holes.dps"),
        "{svg}"
    );
    let _ = std::fs::remove_file(path);
}

#[test]
fn bad_options_are_usage_errors() {
    for seeds in ["3..1", "x", "1..", "-2", "1..2..3"] {
        let (code, _, err) = dps(&["eval", "scenarios/suite", &format!("--seeds={seeds}")]);
        assert_eq!(code, 2, "--seeds {seeds}: {err}");
        assert!(err.contains("--seeds"), "{err}");
    }
    let (code, _, err) = dps(&["eval", "scenarios/suite", "--vary", "speed=1:2:1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--vary"), "{err}");
    let (code, _, err) = dps(&["eval", "scenarios/suite", "--jobs", "0"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = dps(&["eval", "scenarios/suite", "--excitation", "mine"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_world_that_does_not_check_is_a_diagnostic() {
    let (code, _, err) = dps(&["eval", "no/such/world.dps", "--seeds", "1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::load::unreadable"), "{err}");
}
