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
use crate::experiment::sim::simulate;
use crate::experiment::trace::{Record, StepRecord};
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
    #[serde(skip)]
    config: AgentConfig,
}

pub fn run(args: &SweepArgs) -> CmdResult {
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
    let mut results: Vec<PointResult> = results.into_iter().collect::<Result<_, _>>()?;
    if let Some(path) = &args.plot {
        let chart = sweep_chart(&scenario, &axes, &results, &args.file);
        let svg = plot::render_svg(&chart)?;
        std::fs::write(path, svg).map_err(|e| OutputError::new(path, e))?;
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        for r in &mut results {
            if !args.candidates {
                r.steps.iter_mut().for_each(|s| s.candidates.clear());
            }
            let _ = writeln!(out, "{}", serde_json::to_string(r).unwrap_or_default());
        }
    } else {
        let _ = write!(out, "{}", table(&scenario, &axes, &results));
    }
    Ok(())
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
    let steps = records
        .into_iter()
        .filter_map(|r| match r {
            Record::Step(s) => Some(s),
            Record::StageEnd(_) | Record::Header(_) => None,
        })
        .collect();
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

fn table(scenario: &Scenario, axes: &[Axis], results: &[PointResult]) -> String {
    let mut stages: Vec<String> = Vec::new();
    for r in results {
        for s in &r.steps {
            if !stages.contains(&s.stage) {
                stages.push(s.stage.clone());
            }
        }
    }
    let mut out = String::new();
    for a in axes {
        out.push_str(&format!("{:>10}  ", a.name()));
    }
    for s in &stages {
        out.push_str(&format!("| {s} "));
    }
    out.push('\n');
    for r in results {
        for a in axes {
            match a {
                Axis::Weight { name, .. } => {
                    out.push_str(&format!("{:>10.2}  ", axes::weight(&r.config, name)))
                }
                Axis::Reading { .. } => {
                    out.push_str(&format!("{:>10}  ", axes::value(&r.config, a)))
                }
            }
        }
        for st in &stages {
            let chosen: Vec<String> = r
                .steps
                .iter()
                .filter(|s| &s.stage == st)
                .map(|s| describe(scenario, s))
                .collect();
            out.push_str(&format!("| {} ", chosen.join(", ")));
        }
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
        Axis::Reading { .. } => None,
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
