//! What users see of a run: the learned schema graph of every shipped scenario (insta YAML
//! snapshots, so any change in what the agent learns shows up in review), its DOT, and a plot.

use dps::experiment::run::RunOptions;
use dps::experiment::sim::simulate;
use dps::model;

fn run(name: &str) -> (dps::agent::Agent, Vec<dps::experiment::trace::Record>) {
    let path = format!("{}/scenarios/{name}.dps", env!("CARGO_MANIFEST_DIR"));
    let s = model::load(std::path::Path::new(&path)).unwrap_or_else(|d| panic!("{d}"));
    let options = RunOptions {
        candidates: true,
        stop: None,
    };
    // The snapshots document the paper's experiments under the `paper` preset
    // (docs/experiments.md); the default preset is measured by `dps eval`.
    let mut config = s.agent.clone();
    config.set_excitation(dps::agent::config::ExcitationModel::Paper);
    simulate(&s, config, None, 0, &options).unwrap_or_else(|e| panic!("{e}"))
}

/// The learned graph without the untouched bootstrap schemas, as `dps graph` shows it.
fn learned_graph(agent: &dps::agent::Agent) -> dps::agent::graph::SchemaGraph {
    let mut g = agent.graph();
    dps::output::dot::prune_unused_bootstrap(&mut g);
    g
}

#[test]
fn learned_graphs_of_every_scenario() {
    let dir = format!("{}/scenarios", env!("CARGO_MANIFEST_DIR"));
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".dps"))
        .map(|n| n.trim_end_matches(".dps").to_string())
        .collect();
    names.sort();
    assert!(names.len() >= 7, "{names:?}");
    for name in names {
        let (agent, _) = run(&name);
        insta::assert_yaml_snapshot!(format!("graph-{name}"), learned_graph(&agent));
    }
}

#[test]
fn experiment_2_dot() {
    let (agent, _) = run("experiment-2-sim");
    let dot = dps::output::dot::to_dot(&learned_graph(&agent));
    assert!(dot.starts_with("digraph {"), "{dot}");
    insta::assert_snapshot!("dot-experiment-2-sim", dot);
}

#[test]
fn dot_is_accepted_by_graphviz_when_installed() {
    let Ok(status) = std::process::Command::new("dot").arg("-V").output() else {
        eprintln!("skipped: Graphviz `dot` is not installed");
        return;
    };
    assert!(status.status.success());
    let (agent, _) = run("experiment-2-sim");
    for dot in [
        dps::output::dot::to_dot(&agent.graph()),
        dps::output::dot::to_dot(&learned_graph(&agent)),
    ] {
        use std::io::Write;
        let mut child = std::process::Command::new("dot")
            .arg("-Tsvg")
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("{e}"));
        child
            .stdin
            .take()
            .map(|mut i| i.write_all(dot.as_bytes()))
            .transpose()
            .unwrap_or_else(|e| panic!("{e}"));
        let out = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "dot refused the graph: {stderr}");
        assert!(stderr.trim().is_empty(), "dot warned: {stderr}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("<svg"));
    }
}

#[test]
fn experiment_2_plot_svg() {
    let (_, records) = run("experiment-2-sim");
    let chart = dps::output::plot::run_chart(&records, "experiment-2-sim");
    // Every execution's winner is marked, and chains are drawn dotted.
    let steps = records
        .iter()
        .filter(|r| matches!(r, dps::experiment::trace::Record::Step(_)))
        .count();
    assert_eq!(chart.marks.len(), steps);
    assert!(chart.series.iter().any(|s| s.dotted && s.highlighted));
    let svg = dps::output::plot::render_svg(&chart).unwrap_or_else(|e| panic!("{e}"));
    insta::assert_snapshot!("plot-experiment-2-sim", svg);
}
