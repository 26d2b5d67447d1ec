//! `dps run --hardware NAME --dry-run`: the simulated world plays the robot, and every Bottle
//! the real robot would have been sent is recorded, step by step.

use std::sync::{Arc, Mutex};

use crate::body::{ActionCall, Body, BodyError, BodySpec, Observation, Performed};
use crate::model::{HardwareProfile, PerceptionSource, Scenario};
use crate::world::World;
use crate::yarp::{Bottle, Value};

use super::body::{
    HardwareOptions, asks_for_perceptions, check_commands, command_for, find_profile,
};
use super::codec;
use super::error::HardwareError;

/// One Bottle that would have been sent.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct SentBottle {
    /// How many actions came before it (0 for the first perception).
    pub step: usize,
    /// The port it would go to.
    pub port: String,
    /// The Bottle in YARP's text form, exactly as the text carrier would carry it.
    pub bottle: String,
    /// What it was for: `act reach 25.0 75.0` or `perceive`.
    pub purpose: String,
}

/// A shared record of what a dry run would have sent; clone it before handing the body over.
#[derive(Clone, Debug, Default)]
pub struct DryRunLog(Arc<Mutex<Vec<SentBottle>>>);

impl DryRunLog {
    /// Everything recorded so far.
    pub fn entries(&self) -> Vec<SentBottle> {
        self.0.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// Everything recorded since the last `take`.
    pub fn take(&self) -> Vec<SentBottle> {
        self.0
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    fn push(&self, s: SentBottle) {
        if let Ok(mut v) = self.0.lock() {
            v.push(s);
        }
    }
}

/// The simulated world behind a hardware profile's protocol, recording the Bottles.
pub struct DryRunBody {
    world: World,
    profile: HardwareProfile,
    options: HardwareOptions,
    log: DryRunLog,
    step: usize,
}

impl DryRunBody {
    /// A dry-run body for `profile` of `scenario`, its world seeded with `seed`.
    pub fn new(
        scenario: &Scenario,
        profile: &str,
        seed: u64,
        options: &HardwareOptions,
    ) -> Result<DryRunBody, HardwareError> {
        let profile = find_profile(scenario, profile)?.clone();
        let world = World::new(scenario, seed);
        check_commands(&profile, world.spec())?;
        Ok(DryRunBody {
            world,
            profile,
            options: options.clone(),
            log: DryRunLog::default(),
            step: 0,
        })
    }

    /// The record of what would have been sent (shared: it fills as the body is used).
    pub fn log(&self) -> DryRunLog {
        self.log.clone()
    }

    /// The simulated world behind the profile.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The simulated world, to reset it between stages or check a stage's `until`.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    fn record(&self, port: &str, bottle: &Bottle, purpose: String) {
        self.log.push(SentBottle {
            step: self.step,
            port: self.options.port(port),
            bottle: bottle.to_string(),
            purpose,
        });
    }
}

impl Body for DryRunBody {
    fn spec(&self) -> &BodySpec {
        self.world.spec()
    }

    fn perceive(&mut self) -> Result<Vec<Observation>, BodyError> {
        match &self.profile.perception {
            PerceptionSource::Send { command } => {
                let b = Bottle(command.iter().map(codec::item_value).collect());
                self.record(&self.profile.command_port, &b, "perceive".into());
            }
            PerceptionSource::Read { .. } if asks_for_perceptions(&self.profile) => {
                let b = Bottle(vec![Value::str("sensors")]);
                self.record(&self.profile.command_port, &b, "perceive".into());
            }
            PerceptionSource::Read { .. } => {}
        }
        self.world.perceive()
    }

    fn act(&mut self, call: &ActionCall) -> Result<Performed, BodyError> {
        let cmd = command_for(&self.profile, self.world.spec(), call)
            .map_err(HardwareError::into_body_error)?;
        self.record(&self.profile.command_port, &cmd, format!("act {call}"));
        let done = self.world.act(call);
        self.step += 1;
        done
    }
}
