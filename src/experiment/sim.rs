//! The rules world as an experiment environment: it can do everything a stage asks.

use std::collections::BTreeMap;

use super::run::Environment;
use crate::body::{Body, BodyError};
use crate::model::{Condition, StageOp};
use crate::world::World;

impl Environment for World {
    fn body(&mut self) -> &mut dyn Body {
        self
    }

    fn apply(&mut self, op: &StageOp) -> Result<(), BodyError> {
        World::apply(self, op).map_err(|p| BodyError::from_diagnostic(p.to_string(), *p))
    }

    fn holds(&mut self, condition: &Condition) -> Result<bool, BodyError> {
        Ok(World::holds(self, condition))
    }

    fn state(&self) -> BTreeMap<String, BTreeMap<String, serde_json::Value>> {
        World::state(self)
    }

    fn goal_reader(&self, goal: &Condition) -> Option<super::goal::GoalReader> {
        Some(super::goal::GoalReader::new(self, goal))
    }
}

/// Run a scenario's stages in the simulator with a given agent configuration: what `dps run`,
/// `dps sweep`, `dps graph` and the experiment tests all do. `seed` drives the sensor noise and
/// the agent's random tie-breaking alike.
pub fn simulate(
    scenario: &crate::model::Scenario,
    mut config: crate::agent::config::AgentConfig,
    memory: Option<crate::agent::Memory>,
    seed: u64,
    options: &super::run::RunOptions,
) -> Result<(crate::agent::Agent, Vec<super::trace::Record>), super::run::RunError> {
    config.seed = seed;
    let mut world = World::new(scenario, seed);
    let spec = Body::spec(&world).clone();
    let mut agent = match memory {
        Some(m) => crate::agent::Agent::with_memory(config, spec, m),
        None => crate::agent::Agent::new(config, spec),
    };
    let mut records = Vec::new();
    super::run::run_stages(
        &scenario.stages,
        &mut agent,
        &mut world,
        options,
        &mut |r| records.push(r.clone()),
    )?;
    Ok((agent, records))
}
