//! `dps graph`: the learned schema graph, after running the scenario or from a saved memory.

use std::io::Write;

use super::prepare::{self, Prepared};
use super::{CmdResult, GraphArgs, GraphFormat};
use crate::agent::Agent;
use crate::experiment::run::RunOptions;
use crate::experiment::sim::simulate;
use crate::output::dot;
use crate::world::World;

pub fn run(args: &GraphArgs) -> CmdResult {
    let Prepared {
        scenario,
        config,
        memory,
    } = prepare::prepare(&args.file, &args.agent)?;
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
    let mut graph = agent.graph();
    if !args.all {
        dot::prune_unused_bootstrap(&mut graph);
    }
    let text = match args.format {
        GraphFormat::Dot => dot::to_dot(&graph),
        GraphFormat::Json => dot::to_json(&graph),
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(())
}
