//! `dps graph`: the learned schema graph, after running the scenario or from a saved memory.

use std::io::Write;

use super::prepare::{self, Prepared};
use super::{CmdResult, GraphArgs, GraphFormat};
use crate::agent::Agent;
use crate::experiment::run::{RunOptions, run_stages};
use crate::output::dot;
use crate::world::World;

pub fn run(args: &GraphArgs) -> CmdResult {
    let Prepared {
        scenario,
        config,
        memory,
    } = prepare::prepare(&args.file, &args.agent)?;
    let mut world = World::new(&scenario, args.agent.seed);
    let spec = crate::body::Body::spec(&world).clone();
    let agent = match memory {
        // A saved memory is shown as it is: nothing is run.
        Some(m) => Agent::with_memory(config, spec, m),
        None => {
            let mut agent = Agent::new(config, spec);
            run_stages(
                &scenario.stages,
                &mut agent,
                &mut world,
                &RunOptions::default(),
                &mut |_| {},
            )?;
            agent
        }
    };
    let graph = agent.graph();
    let text = match args.format {
        GraphFormat::Dot => dot::to_dot(&graph),
        GraphFormat::Json => dot::to_json(&graph),
    };
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(())
}
