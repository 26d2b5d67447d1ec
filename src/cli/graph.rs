//! `dps graph`: the learned schema graph, after running the scenario or from a saved memory;
//! with `--format pddl`, what was learned as a PDDL domain and problem.

use std::io::Write;

use super::prepare::{self, Prepared};
use super::{CmdResult, Failure, GraphArgs, GraphFormat};
use crate::agent::Agent;
use crate::experiment::run::RunOptions;
use crate::experiment::sim::simulate;
use crate::output::{dot, pddl};
use crate::world::World;

/// The export could not be made.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum PddlFailure {
    #[error("the PDDL export would have more than {max} facts ({facts} so far)")]
    #[diagnostic(
        code(dps::graph::pddl_too_big),
        help("export a memory of a smaller world; `dps plan` searches it without grounding")
    )]
    TooBig { facts: usize, max: usize },
    #[error("cannot write `{path}`: {reason}")]
    #[diagnostic(
        code(dps::graph::write),
        help("check that the folder exists and is writable")
    )]
    Write { path: String, reason: String },
}

pub fn run(args: &GraphArgs) -> CmdResult {
    if args.format != GraphFormat::Pddl
        && (args.goal.is_some() || args.problem.is_some() || args.domain.is_some())
    {
        return Err(Failure::Usage(
            "--goal, --problem and --domain go with `--format pddl`".into(),
        ));
    }
    if args.format == GraphFormat::Pddl && (args.goal.is_none() || args.problem.is_none()) {
        return Err(Failure::Usage(
            "--format pddl needs --goal CONDITION and --problem FILE (the domain goes to stdout or --domain)".into(),
        ));
    }
    let mut outputs: Vec<(&str, &std::path::Path)> = Vec::new();
    if let Some(p) = &args.problem {
        outputs.push(("--problem", p));
    }
    if let Some(d) = &args.domain {
        outputs.push(("--domain", d));
    }
    let mut inputs = vec![args.file.as_path()];
    if let Some(m) = &args.agent.memory_in {
        inputs.push(m);
    }
    prepare::check_outputs(&inputs, &outputs)?;
    let Prepared {
        mut scenario,
        config,
        memory,
    } = prepare::prepare(&args.file, &args.agent)?;
    let goal = match &args.goal {
        Some(g) => Some(
            crate::model::condition(&mut scenario, "--goal", g)
                .map_err(|d| Failure::Diagnostics(d.into()))?,
        ),
        None => None,
    };
    let agent = match memory {
        // A saved memory is shown as it is: nothing is run.
        Some(m) => {
            let world = World::new(&scenario, args.agent.seed);
            Agent::with_memory(config, crate::body::Body::spec(&world).clone(), m)
        }
        None => {
            simulate(
                &scenario,
                config,
                None,
                args.agent.seed,
                &RunOptions::default(),
            )?
            .0
        }
    };
    if let (Some(goal), Some(problem)) = (&goal, &args.problem) {
        let mut world = World::new(&scenario, args.agent.seed);
        let reader = crate::experiment::goal::GoalReader::new(&world, goal);
        let ws = crate::body::Body::perceive(&mut world)?;
        let spec = crate::body::Body::spec(&world).clone();
        let name = domain_name(&args.file);
        let text = args.goal.as_deref().unwrap_or_default();
        let out = pddl::export(&agent, &spec, &ws, &|s| reader.holds_in(s), &name, text).map_err(
            |e| match e {
                pddl::PddlError::TooBig { facts } => Failure::from(PddlFailure::TooBig {
                    facts,
                    max: pddl::MAX_FACTS,
                }),
            },
        )?;
        write(problem, &out.problem)?;
        match &args.domain {
            Some(d) => write(d, &out.domain)?,
            None => {
                let _ = std::io::stdout().lock().write_all(out.domain.as_bytes());
            }
        }
        eprintln!(
            "PDDL: {} facts, {} actions; problem written to `{}`",
            out.facts,
            out.actions,
            problem.display()
        );
        return Ok(());
    }
    let mut graph = agent.graph();
    if !args.all {
        dot::prune_unused_bootstrap(&mut graph);
    }
    let text = match args.format {
        GraphFormat::Dot => dot::to_dot(&graph),
        GraphFormat::Json | GraphFormat::Pddl => dot::to_json(&graph),
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(())
}

fn write(path: &std::path::Path, text: &str) -> Result<(), Failure> {
    crate::files::write_atomic(path, text.as_bytes()).map_err(|e| {
        Failure::from(PddlFailure::Write {
            path: path.display().to_string(),
            reason: e.to_string(),
        })
    })
}

/// A PDDL name from the scenario's file name (`experiment-2-sim`).
fn domain_name(file: &std::path::Path) -> String {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let w: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if w.starts_with(|c: char| c.is_ascii_alphabetic()) {
        w
    } else {
        format!("dps-{w}")
    }
}
