//! `dps sweep`: one run per point of a weight grid, in parallel, to simulate different infants.

use std::io::{IsTerminal, Write};

use rayon::prelude::*;
use serde::Serialize;

use super::prepare::{self, Prepared};
use super::run::OutputError;
use super::{CmdResult, Failure, SweepArgs};
use crate::agent::config::{AgentConfig, Readings, Weights};
use crate::experiment::axes::{self, Axis};
use crate::experiment::run::RunOptions;
use crate::experiment::shard::Header;
use crate::experiment::sim::simulate;
use crate::experiment::trace::{EndReason, Record, StageEnd, StepRecord};
use crate::model::{EntityKind, Scenario};
use crate::output::plot::{self, Chart, Series};

/// One point of the sweep and what the agent did there.
#[derive(Debug, Serialize)]
pub struct PointResult {
    /// The swept values (`similarity=0.6 ties=random`).
    pub point: String,
    pub weights: Weights,
    /// The preset and every reading the point ran with.
    pub excitation: String,
    pub readings: Readings,
    pub steps: Vec<StepRecord>,
    /// How each stage ended (its condition held, or its limit was reached) and after how many
    /// executions: what the table's `goal` column reads.
    pub stage_ends: Vec<StageEnd>,
    #[serde(skip)]
    config: AgentConfig,
}

pub fn run(args: &SweepArgs) -> CmdResult {
    let (scenario, axes, mut results) = points(args)?;
    if let Some(path) = &args.plot {
        let chart = sweep_chart(&scenario, &axes, &results, &args.file);
        let svg = plot::render_svg(&chart)?;
        std::fs::write(path, svg).map_err(|e| OutputError::new(path, e))?;
    }
    let mut out = std::io::stdout().lock();
    if args.json || args.shard.is_some() {
        let _ = write!(
            out,
            "{}",
            json_output(args, &scenario, &axes, &mut results)?
        );
    } else {
        let _ = write!(out, "{}", table(&scenario, &axes, &results));
    }
    Ok(())
}

/// The `--json` lines (candidates only with `--candidates`), after a shard header with
/// `--shard` (what `dps merge` reads); the Python bindings print nothing and call it too.
pub fn json_output(
    args: &SweepArgs,
    scenario: &Scenario,
    axes: &[Axis],
    results: &mut [PointResult],
) -> Result<String, Failure> {
    let mut out = String::new();
    if let Some(shard) = args.shard {
        let config = prepare::configure(scenario, &args.agent)?;
        let all = axes::grid(&config, axes).map_err(|e| Failure::Usage(format!("--vary: {e}")))?;
        let run = format!(
            "sweep {} --vary {:?} --seed {} --weights {:?} --excitation {:?} --set {:?} --memory-in {:?} --candidates {}",
            args.file.display(),
            args.vary,
            args.agent.seed,
            args.agent.weights,
            args.agent.excitation,
            args.agent.set,
            args.agent.memory_in,
            args.candidates
        );
        let header = Header::new("sweep", shard, run, all.len(), results.len());
        out.push_str(&header.to_line());
        out.push('\n');
    }
    for r in results {
        if !args.candidates {
            r.steps.iter_mut().for_each(|s| s.candidates.clear());
        }
        out.push_str(&serde_json::to_string(r).unwrap_or_default());
        out.push('\n');
    }
    Ok(out)
}

/// Run every point of the grid (of `--shard`'s part), printing nothing but a progress bar on a
/// terminal.
pub fn points(args: &SweepArgs) -> Result<(Scenario, Vec<Axis>, Vec<PointResult>), Failure> {
    let Prepared {
        scenario,
        config,
        memory,
    } = prepare::prepare(&args.file, &args.agent)?;
    let mut axes = Vec::new();
    for v in &args.vary {
        axes.push(axes::parse_axis(v).map_err(|e| Failure::Usage(format!("--vary: {e}")))?);
    }
    let points = axes::grid(&config, &axes).map_err(|e| Failure::Usage(format!("--vary: {e}")))?;
    let points = match args.shard {
        Some(shard) => shard.select(&points),
        None => points,
    };
    let bar = if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(points.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} points {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(bar)
    } else {
        None
    };
    let results: Vec<Result<PointResult, Failure>> = points
        .par_iter()
        .map(|point| {
            let r = run_point(&scenario, point, &axes, memory.clone(), args);
            if let Some(b) = &bar {
                b.inc(1);
            }
            r
        })
        .collect();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let results: Vec<PointResult> = results.into_iter().collect::<Result<_, _>>()?;
    Ok((scenario, axes, results))
}

fn run_point(
    scenario: &Scenario,
    config: &AgentConfig,
    axes: &[Axis],
    memory: Option<crate::agent::Memory>,
    args: &SweepArgs,
) -> Result<PointResult, Failure> {
    let mut config = config.clone();
    let w = config.weights;
    let options = RunOptions {
        candidates: args.candidates || args.plot.is_some(),
        stop: None,
    };
    let (_, records) = simulate(scenario, config.clone(), memory, args.agent.seed, &options)?;
    let mut steps = Vec::new();
    let mut stage_ends = Vec::new();
    for r in records {
        match r {
            Record::Step(s) => steps.push(s),
            Record::StageEnd(e) => stage_ends.push(e),
            Record::Header(_) => {}
        }
    }
    config.weights = w;
    Ok(PointResult {
        point: axes::label(&config, axes),
        weights: Weights {
            similarity: axes::round9(w.similarity),
            novelty: axes::round9(w.novelty),
            object: axes::round9(w.object),
            schema: axes::round9(w.schema),
        },
        excitation: config.excitation.name().to_string(),
        readings: config.readings,
        steps,
        stage_ends,
        config,
    })
}

/// `reach 3 1` → `reach 3 1 (novel)`: the object found at the action's target cell, so a
/// table says which object was chosen. Uses only the grid positions the language knows.
fn annotate(scenario: &Scenario, step: &StepRecord, action: &str) -> String {
    let args: Vec<i64> = action
        .split_whitespace()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    if args.len() != 2 {
        return action.to_string();
    }
    let bodies: Vec<&str> = scenario
        .world
        .entities
        .iter()
        .filter(|e| matches!(e.kind, EntityKind::Body))
        .map(|e| e.name.as_str())
        .collect();
    let here: Vec<&str> = step
        .world
        .iter()
        .filter(|(name, props)| {
            !bodies.contains(&name.as_str())
                && props.get("at").and_then(|v| v.as_array()).is_some_and(|a| {
                    a.len() == 2 && a[0].as_i64() == Some(args[0]) && a[1].as_i64() == Some(args[1])
                })
        })
        .map(|(name, _)| name.as_str())
        .collect();
    if here.is_empty() {
        action.to_string()
    } else {
        format!("{action} ({})", here.join(", "))
    }
}

fn describe(scenario: &Scenario, step: &StepRecord) -> String {
    step.actions
        .iter()
        .map(|a| annotate(scenario, step, a))
        .collect::<Vec<_>>()
        .join(" → ")
}

/// One stage of one point, summarised for the table.
struct StageSummary {
    /// `at N` (the stage's condition held after N executions), `no` (its limit came first),
    /// `-` (a stage without a condition).
    goal: String,
    runs: usize,
    /// Executions whose actions differ from the execution before (Figure 8's switches).
    switches: usize,
    /// Executions of a chain.
    chains: usize,
    /// The first choice of the stage, with the object it aimed at (Table 2 reads this).
    first: String,
}

fn summarise(scenario: &Scenario, r: &PointResult, stage: &str, has_goal: bool) -> StageSummary {
    let steps: Vec<&StepRecord> = r.steps.iter().filter(|s| s.stage == stage).collect();
    let end = r.stage_ends.iter().find(|e| e.stage == stage);
    let goal = match end {
        Some(e) if has_goal && e.reason == EndReason::Condition => format!("at {}", e.steps),
        Some(_) if has_goal => "no".into(),
        _ => "-".into(),
    };
    StageSummary {
        goal,
        runs: steps.len(),
        switches: steps
            .windows(2)
            .filter(|w| w[0].actions != w[1].actions)
            .count(),
        chains: steps.iter().filter(|s| s.kind == "chain").count(),
        first: steps
            .first()
            .map(|s| describe(scenario, s))
            .unwrap_or_else(|| "-".into()),
    }
}

/// One line per point: the swept values, then per stage whether its goal was reached (and
/// after how many executions), how many executions, switches and chains, and its first choice.
/// The actions themselves are in `--json`.
fn table(scenario: &Scenario, axes: &[Axis], results: &[PointResult]) -> String {
    let mut stages: Vec<String> = Vec::new();
    for r in results {
        for name in r
            .stage_ends
            .iter()
            .map(|e| &e.stage)
            .chain(r.steps.iter().map(|s| &s.stage))
        {
            if !stages.contains(name) {
                stages.push(name.clone());
            }
        }
    }
    let has_goal = |name: &str| {
        scenario
            .stages
            .iter()
            .find(|s| s.name == name)
            .is_some_and(|s| s.until.is_some())
    };
    const COLUMNS: [&str; 5] = ["goal", "runs", "switches", "chains", "first"];
    // Rows of cells (the column names first); a `None` cell is the `|` before a stage.
    let mut rows: Vec<Vec<Option<String>>> = Vec::new();
    let mut names: Vec<Option<String>> = axes.iter().map(|a| Some(a.name().to_string())).collect();
    for _ in &stages {
        names.push(None);
        names.extend(COLUMNS.iter().map(|c| Some(c.to_string())));
    }
    rows.push(names);
    for r in results {
        let mut row: Vec<Option<String>> = axes
            .iter()
            .map(|a| {
                Some(match a {
                    Axis::Weight { name, .. } => {
                        format!("{:.2}", axes::weight(&r.config, name))
                    }
                    Axis::Reading { .. } | Axis::Adapt { .. } => {
                        axes::value(&r.config, a).to_string()
                    }
                })
            })
            .collect();
        for st in &stages {
            let sm = summarise(scenario, r, st, has_goal(st));
            row.push(None);
            row.extend([
                Some(sm.goal),
                Some(sm.runs.to_string()),
                Some(sm.switches.to_string()),
                Some(sm.chains.to_string()),
                Some(sm.first),
            ]);
        }
        rows.push(row);
    }
    let width = |i: usize| {
        rows.iter()
            .filter_map(|r| r.get(i).cloned().flatten())
            .map(|c| c.chars().count())
            .max()
            .unwrap_or(0)
    };
    let widths: Vec<usize> = (0..rows[0].len()).map(width).collect();
    // The stage names above their columns.
    let mut out = String::new();
    let mut head = String::new();
    let mut i = 0;
    for (j, w) in widths.iter().enumerate() {
        if rows[0][j].is_none() {
            let group: usize = widths[j + 1..j + 1 + COLUMNS.len()]
                .iter()
                .map(|w| w + 2)
                .sum();
            head.push_str(&format!("| {:<group$}", stages[i]));
            i += 1;
        } else if j < axes.len() {
            head.push_str(&" ".repeat(w + 2));
        }
    }
    out.push_str(head.trim_end());
    out.push('\n');
    for row in &rows {
        let mut line = String::new();
        for (j, cell) in row.iter().enumerate() {
            let w = widths[j];
            match cell {
                None => line.push_str("| "),
                // The first choice is text, left-aligned; the rest right-aligned.
                Some(c) if j >= axes.len() && (j - axes.len()) % (COLUMNS.len() + 1) == 5 => {
                    line.push_str(&format!("{c:<w$}  "))
                }
                Some(c) => line.push_str(&format!("{c:>w$}  ")),
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The excitation of every candidate at the first execution of the last stage, across the
/// first swept weight (Figures 5–7: familiar against novel).
fn sweep_chart(
    scenario: &Scenario,
    axes: &[Axis],
    results: &[PointResult],
    file: &std::path::Path,
) -> Chart {
    let weight_axis = axes.iter().find_map(|a| match a {
        Axis::Weight { name, values } => Some((name.as_str(), values)),
        Axis::Reading { .. } | Axis::Adapt { .. } => None,
    });
    let axis = weight_axis.map(|a| a.0).unwrap_or("similarity");
    let mut series: std::collections::BTreeMap<String, Series> = Default::default();
    let mut marks = Vec::new();
    let last_stage = results
        .first()
        .and_then(|r| r.steps.last())
        .map(|s| s.stage.clone());
    for r in results {
        let x = axes::weight(&r.config, axis);
        let Some(step) = r
            .steps
            .iter()
            .find(|s| Some(&s.stage) == last_stage.as_ref())
        else {
            continue;
        };
        for c in &step.candidates {
            let label = c
                .actions
                .iter()
                .map(|a| annotate(scenario, step, a))
                .collect::<Vec<_>>()
                .join(" → ");
            let s = series.entry(label.clone()).or_insert_with(|| Series {
                name: label,
                dotted: c.kind == "chain",
                highlighted: false,
                points: Vec::new(),
            });
            s.points.push((x, c.excitation));
            if c.id == step.id {
                s.highlighted = true;
            }
        }
        marks.push((x, step.excitation));
    }
    let step_size = weight_axis
        .and_then(|a| (a.1.len() > 1).then(|| a.1[1] - a.1[0]))
        .unwrap_or(1.0);
    Chart {
        title: format!(
            "{} — first execution of stage `{}` across {axis}",
            file.file_name().unwrap_or_default().to_string_lossy(),
            last_stage.unwrap_or_default()
        ),
        x_label: axis.to_string(),
        y_label: "excitation".into(),
        series: series.into_values().collect(),
        marks,
        gap: step_size * 1.5,
    }
}
