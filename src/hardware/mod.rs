//! Hardware bodies: a scenario's `hardware` block carried out over YARP.
//!
//! A checked [`HardwareProfile`](crate::model::HardwareProfile) says, for each action, the port
//! and the Bottle to send (arguments converted to the robot's units), which replies mean success
//! or refusal, and where perceptions come from and how their fields become observation
//! properties. Three things carry it out:
//!
//! - [`connect`]: a [`HardwareBody`] talking to the robot (`dps run --hardware NAME`);
//! - [`dry_run`]: the simulated world behind the profile, recording every Bottle it would send
//!   (`dps run --hardware NAME --dry-run`);
//! - [`SimulatedRobot::serve`]: the simulated world served as the robot (`dps serve`), so that
//!   the other two can be tried end to end without one.
//!
//! `docs/hardware.md` is the user's guide.

mod body;
pub mod codec;
mod dry_run;
mod error;
mod robot;

pub use body::{HardwareBody, HardwareOptions, find_profile};
pub use dry_run::{DryRunBody, DryRunLog, SentBottle};
pub use error::HardwareError;
pub use robot::SimulatedRobot;

use crate::body::Body;
use crate::model::Scenario;

/// The robot of `profile` (a hardware profile of `scenario`) as a body for the agent.
pub fn connect(
    scenario: &Scenario,
    profile: &str,
    options: &HardwareOptions,
) -> Result<Box<dyn Body>, HardwareError> {
    Ok(Box::new(HardwareBody::connect(scenario, profile, options)?))
}

/// A body that plays `scenario`'s simulated world (seeded with `seed`) and records, in its
/// [`DryRunBody::log`], the Bottles the robot of `profile` would have been sent, step by step.
/// Its [`DryRunBody::world_mut`] gives the world for stage resets and `until` conditions.
pub fn dry_run(
    scenario: &Scenario,
    profile: &str,
    seed: u64,
    options: &HardwareOptions,
) -> Result<DryRunBody, HardwareError> {
    DryRunBody::new(scenario, profile, seed, options)
}
