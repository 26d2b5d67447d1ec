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
}
