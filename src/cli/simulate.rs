//! `dps simulate`: run actions on a scenario's world by hand, with no agent, printing the world
//! and the observations after each action.

use super::{CmdResult, Failure};
use crate::body::Body;
use crate::world::{Outcome, World, parse_action};

pub fn run(args: &super::SimulateArgs) -> CmdResult {
    let scenario = crate::model::load(&args.file).map_err(|d| Failure::Diagnostics(d.into()))?;
    let mut world = World::new(&scenario, args.seed);
    // Check every action before running any, so that a typo in the last one costs nothing.
    let mut calls = Vec::new();
    let mut bad = Vec::new();
    for a in &args.actions {
        match parse_action(world.spec(), a) {
            Ok(c) => calls.push(c),
            Err(p) => bad.push(miette::Report::new(p)),
        }
    }
    if !bad.is_empty() {
        return Err(Failure::Diagnostics(bad));
    }
    println!("initially");
    print_state(&mut world)?;
    for c in &calls {
        let outcome = world
            .perform(c)
            .map_err(|p| Failure::Diagnostics(vec![miette::Report::new(*p)]))?;
        match outcome {
            Outcome::Done => println!("\nafter {c}"),
            Outcome::Blocked(p) => {
                println!("\nafter {c}: blocked, nothing changed ({})", p.message)
            }
        }
        print_state(&mut world)?;
    }
    Ok(())
}

fn print_state(world: &mut World) -> Result<(), Failure> {
    print!("{}", world.render());
    for o in world.perceive()? {
        let body = if o.body { " (body)" } else { "" };
        println!("  {o}{body}");
    }
    Ok(())
}
