//! `dps run`: the agent plays a scenario's experiment.

use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use super::prepare::{self, Prepared};
use super::{CmdResult, Failure, RunArgs};
use crate::agent::Agent;
use crate::experiment::run::{Environment, RunOptions, run_stages};
use crate::experiment::trace::{self, EndReason, Record, StageEnd};
use crate::output::plot;
use crate::output::report::RunReport;
use crate::world::World;

/// A file the run writes could not be written.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("cannot write `{path}`: {reason}")]
#[diagnostic(
    code(dps::run::output),
    help("check that the folder exists and is writable")
)]
pub struct OutputError {
    pub path: String,
    pub reason: String,
}

impl OutputError {
    pub fn new(path: &Path, reason: impl std::fmt::Display) -> Self {
        OutputError {
            path: path.display().to_string(),
            reason: reason.to_string(),
        }
    }
}

/// A world without stages: `dps run` would do nothing and say nothing.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("`{file}` has no experiment stages, so there is nothing to run")]
#[diagnostic(
    code(dps::run::no_stages),
    help(
        "add `experiment {{ stage play {{ at most 50 }} }}` (docs/language.md), or try the rules by hand with `dps simulate`"
    )
)]
pub struct NoStages {
    pub file: String,
}

pub fn run(args: &RunArgs) -> CmdResult {
    check_paths(args)?;
    let Prepared {
        scenario,
        config,
        memory,
    } = prepare::prepare(&args.file, &args.agent)?;
    if scenario.stages.is_empty() {
        return Err(NoStages {
            file: args.file.display().to_string(),
        }
        .into());
    }
    let mut scenario = scenario;
    scenario.stages = selected_stages(&scenario.stages, &args.stages)?;
    if let Some(name) = &args.hardware {
        return super::serve::run_on_hardware(&scenario, config, memory, name, args);
    }
    let mut world = World::new(&scenario, args.agent.seed);
    let spec = crate::body::Body::spec(&world).clone();
    let mut agent = match memory {
        Some(m) => Agent::with_memory(config, spec, m),
        None => Agent::new(config, spec),
    };
    let result = play(&scenario, &mut agent, &mut world, args);
    // `dps` exits next, and everything is written: the memory is left to the operating system
    // to free at once (freeing 10^5 schemas one allocation at a time takes a quarter second).
    std::mem::forget(agent);
    result
}

/// An output naming an input (or another output) is refused before anything is read or written.
fn check_paths(args: &RunArgs) -> Result<(), Failure> {
    let mut inputs: Vec<&Path> = vec![&args.file];
    inputs.extend(args.agent.memory_in.as_deref());
    let outputs: Vec<(&str, &Path)> = [
        ("--trace", args.trace.as_deref()),
        ("--memory-out", args.memory_out.as_deref()),
        ("--plot", args.plot.as_deref()),
        ("--report", args.report.as_deref()),
    ]
    .into_iter()
    .filter_map(|(f, p)| p.map(|p| (f, p)))
    .collect();
    prepare::check_outputs(&inputs, &outputs)
}

/// `--stage NAME...`: the named stages in scenario order; an unknown name is a usage error.
pub fn selected_stages(
    all: &[crate::model::Stage],
    names: &[String],
) -> Result<Vec<crate::model::Stage>, Failure> {
    if names.is_empty() {
        return Ok(all.to_vec());
    }
    for n in names {
        if !all.iter().any(|s| &s.name == n) {
            let known: Vec<String> = all.iter().map(|s| format!("`{}`", s.name)).collect();
            return Err(Failure::Usage(format!(
                "--stage: the scenario has no stage `{n}`; its stages are {}",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            )));
        }
    }
    Ok(all
        .iter()
        .filter(|s| names.contains(&s.name))
        .cloned()
        .collect())
}

/// Run the scenario's stages (those `--stage` kept) on an environment and write everything
/// the user asked for. Shared by the simulator and the hardware bodies.
pub fn play(
    scenario: &crate::model::Scenario,
    agent: &mut Agent,
    env: &mut dyn Environment,
    args: &RunArgs,
) -> CmdResult {
    let stages = &scenario.stages;
    let body = match (&args.hardware, args.dry_run) {
        (Some(name), true) => format!("dry run {name}"),
        (Some(name), false) => format!("hardware {name}"),
        (None, _) => "simulator".to_string(),
    };
    let header = trace::header(
        scenario,
        agent.config(),
        &body,
        args.agent.memory_in.as_deref(),
        agent.memory().time,
    );
    let mut trace = match &args.trace {
        Some(path) => {
            let mut w = std::io::BufWriter::new(
                std::fs::File::create(path).map_err(|e| OutputError::new(path, e))?,
            );
            let line = serde_json::to_string(&Record::Header(header.clone())).unwrap_or_default();
            writeln!(w, "{line}")
                .and_then(|_| w.flush())
                .map_err(|e| OutputError::new(path, e))?;
            Some((path, w))
        }
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // Ctrl-C and SIGTERM (`kill`, `timeout`, a service stopping) both stop the run between
    // executions, and end any wait for a robot at once, so that the memory is saved.
    // A second handler cannot be installed (e.g. in tests running several runs); the run then
    // simply cannot be interrupted between executions, which changes nothing else.
    let _ = ctrlc::set_handler(move || {
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
        crate::yarp::interrupt();
    });
    // Candidates' scores are only recorded for what shows them: the trace and the plot.
    let options = RunOptions {
        candidates: args.trace.is_some() || args.plot.is_some() || args.report.is_some(),
        stop: Some(stop),
    };
    // Records stream to the trace, the screen and these small accumulators; none is kept.
    let mut ends: Vec<StageEnd> = Vec::new();
    let mut chart = args.plot.as_ref().map(|_| plot::RunPlot::default());
    // The report keeps a compact form of each record (bounded per execution).
    let mut report = args.report.as_ref().map(|_| {
        let mut r = RunReport::default();
        r.add(&Record::Header(header.clone()));
        r
    });
    let mut trace_error = None;
    let mut out = std::io::stdout().lock();
    if !args.quiet {
        let _ = writeln!(
            out,
            "{:>5}  {:<12} {:<6} {:<5} {:<6} {:>10}  {:<3} {:<40} learned",
            "step", "stage", "kind", "id", "mode", "excitation", "ok", "actions"
        );
    }
    let result = run_stages(stages, agent, env, &options, &mut |r| {
        if let Some((path, w)) = trace.as_mut()
            && trace_error.is_none()
        {
            let line = serde_json::to_string(r).unwrap_or_default();
            if let Err(e) = writeln!(w, "{line}").and_then(|_| w.flush()) {
                trace_error = Some(OutputError::new(path, e));
            }
        }
        if !args.quiet {
            let _ = writeln!(out, "{}", human_line(r));
        }
        match r {
            Record::StageEnd(e) => ends.push(e.clone()),
            Record::Step(_) | Record::Header(_) => {}
        }
        if let Some(c) = chart.as_mut() {
            c.add(r);
        }
        if let Some(rep) = report.as_mut() {
            rep.add(r);
        }
    });
    drop(out);
    // Whatever happened, what was learned is saved first.
    let mut failures: Vec<miette::Report> = Vec::new();
    if let Some(path) = &args.memory_out {
        let fingerprint = prepare::fingerprint(env.body().spec(), agent);
        if let Err(e) = prepare::write_memory(path, agent.memory(), &fingerprint) {
            // What was learned is not lost: it goes to a new file of its own that can be written.
            if let Ok(fallback) = prepare::write_memory_fallback(agent.memory(), &fingerprint) {
                eprintln!(
                    "note: the memory was saved to `{}` instead",
                    fallback.display()
                );
            }
            failures.push(miette::Report::new(*e));
        }
    }
    if let Some(e) = trace_error {
        failures.push(e.into());
    }
    if let (Some(path), Some(chart)) = (&args.plot, &chart) {
        let title = format!(
            "{} — excitation per execution",
            args.file.file_name().unwrap_or_default().to_string_lossy()
        );
        match plot::render_svg(&chart.chart(&title)) {
            Ok(svg) => {
                if let Err(e) = std::fs::write(path, svg) {
                    failures.push(OutputError::new(path, e).into());
                }
            }
            Err(e) => failures.push(e.into()),
        }
    }
    if let (Some(path), Some(rep)) = (&args.report, report.as_mut()) {
        let title = args
            .file
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let html = rep.to_html(&title, Some(&agent.graph()));
        if let Err(Failure::Diagnostics(d)) = super::report::write_page(path, &html) {
            failures.extend(d);
        }
    }
    println!("{}", summary(agent, &ends));
    if let Err(e) = result {
        failures.insert(0, e.into());
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Failure::Diagnostics(failures))
    }
}

fn human_line(r: &Record) -> String {
    match r {
        Record::Step(s) => format!(
            "{:>5}  {:<12} {:<6} {:<5} {:<6} {:>10.4}  {:<3} {:<40} {}",
            s.step,
            s.stage,
            s.kind,
            s.id,
            s.mode,
            s.excitation,
            if s.success { "yes" } else { "no" },
            s.actions.join(" → "),
            s.learned.join(",")
        ),
        Record::StageEnd(e) => format!(
            "       stage `{}` ended after {} executions: {}",
            e.stage,
            e.steps,
            match e.reason {
                EndReason::Condition => "its condition holds",
                EndReason::Limit => "its limit was reached",
            }
        ),
        Record::Header(h) => format!("       {} {} of `{}`", h.format, h.version, h.scenario),
    }
}

/// What was learned and how each stage ended. Read off the memory itself: the schema graph
/// (`Agent::graph`) writes out every condition and edge, a second for 10^5 schemas (issue 9).
pub fn summary(agent: &Agent, ends: &[StageEnd]) -> String {
    let m = agent.memory();
    let schemas = m.schemas();
    let learned = schemas.iter().filter(|s| !s.bootstrap).count();
    let generalised = schemas.iter().filter(|s| s.generalised).count();
    let motor = m.chains().iter().filter(|c| c.motor).count();
    let mut s = format!(
        "summary: {} schemas ({} bootstrap, {} learned, {} generalised), {} chains ({} motor programs)\n",
        schemas.len(),
        schemas.len() - learned,
        learned,
        generalised,
        m.chains().len(),
        motor
    );
    for e in ends {
        s.push_str(&format!(
            "  stage `{}`: {} executions, {}\n",
            e.stage,
            e.steps,
            match e.reason {
                EndReason::Condition => "condition reached",
                EndReason::Limit => "limit reached",
            }
        ));
    }
    for c in m.chains().iter().filter(|c| c.activations > 0) {
        let actions: Vec<String> = c
            .members
            .iter()
            .filter_map(|id| schemas.get(id.0 as usize))
            .map(|s| s.action.to_string())
            .collect();
        s.push_str(&format!(
            "  chain {} ({}): {}, {}/{} successes\n",
            c.id,
            if c.motor { "motor program" } else { "reflex" },
            actions.join(" → "),
            c.successes,
            c.activations
        ));
    }
    s.trim_end().to_string()
}
