//! `dps serve FILE --yarp PREFIX [--hardware NAME]`: the scenario's simulated world as a YARP
//! robot, speaking the hardware profile's protocol on the profile's ports renamed under PREFIX,
//! until Ctrl-C or SIGTERM (which unregister the ports).

use std::sync::mpsc;

use super::{CmdResult, Failure, ServeArgs};
use crate::hardware::{HardwareError, HardwareOptions, SimulatedRobot};
use crate::model;

pub fn run(args: &ServeArgs) -> CmdResult {
    if !args.yarp.starts_with('/') || args.yarp.len() < 2 || args.yarp.contains(char::is_whitespace)
    {
        return Err(Failure::Usage(format!(
            "--yarp `{}`: a port prefix starts with `/` and has no spaces, e.g. `--yarp /sandbox`",
            args.yarp
        )));
    }
    let scenario = model::load(&args.file).map_err(|d| Failure::Diagnostics(d.into()))?;
    let profile = match &args.hardware {
        Some(name) => name.clone(),
        None => match scenario.hardware.first() {
            Some(p) => p.name.clone(),
            None => {
                return Err(HardwareError::UnknownProfile {
                    name: "(the first)".into(),
                    help: "the scenario declares no `hardware` block; `use std::sandbox` or `use std::icub-are` brings one in".into(),
                }
                .into());
            }
        },
    };
    let options = HardwareOptions {
        prefix: Some(args.yarp.clone()),
        ..HardwareOptions::default()
    };
    let (tx, rx) = mpsc::channel();
    // Install the handler before registering anything, so that Ctrl-C (or SIGTERM, from
    // `kill` or a service manager) always unregisters.
    if ctrlc::set_handler(move || {
        let _ = tx.send(());
    })
    .is_err()
    {
        return Err(Failure::Usage("cannot catch Ctrl-C in this process".into()));
    }
    // like YARP itself: `YARP_IP` picks the address other machines reach us on
    let host = std::env::var("YARP_IP").unwrap_or_else(|_| "127.0.0.1".into());
    let robot = SimulatedRobot::serve(&scenario, &profile, args.seed, &host, &options)?;
    eprintln!(
        "serving `{}` as the `{profile}` robot on {}; Ctrl-C stops",
        args.file.display(),
        robot.port_names().join(", ")
    );
    let _ = rx.recv();
    robot.close()?;
    eprintln!("stopped; ports unregistered");
    Ok(())
}

// ---- `dps run --hardware NAME [--dry-run]` ----

use std::collections::BTreeMap;
use std::io::IsTerminal;

use super::RunArgs;
use crate::agent::{Agent, AgentConfig, Memory};
use crate::body::{ActionCall, Body, BodyError, BodySpec, Observation, Performed};
use crate::experiment::run::Environment;
use crate::hardware::{DryRunBody, HardwareBody};
use crate::model::{Condition, Scenario, StageOp};

/// `dps run --hardware NAME`: the agent plays on the robot of profile `name` (or, with
/// `--dry-run`, on the simulated world while every Bottle the robot would get is printed).
pub fn run_on_hardware(
    scenario: &Scenario,
    config: AgentConfig,
    memory: Option<Memory>,
    name: &str,
    args: &RunArgs,
) -> CmdResult {
    let options = HardwareOptions {
        prefix: args.yarp.clone(),
        ..HardwareOptions::default()
    };
    // `dps run` has already kept only the stages of `--stage`
    let stages = &scenario.stages;
    let make_agent = |spec: BodySpec| match memory {
        Some(m) => Agent::with_memory(config, spec, m),
        None => Agent::new(config, spec),
    };
    if args.dry_run {
        let body = crate::hardware::dry_run(scenario, name, args.agent.seed, &options)?;
        let mut env = DryRun { body };
        let mut agent = make_agent(env.body.spec().clone());
        return super::run::play(scenario, &mut agent, &mut env, args);
    }
    let body = HardwareBody::connect(scenario, name, &options)?;
    if stages.iter().any(|s| s.until.is_some()) {
        eprintln!(
            "note: on a robot dps cannot see whether a stage's `until` holds; each stage runs to its `at most` limit (Ctrl-C stops between executions)"
        );
    }
    let mut env = Robot { body };
    let mut agent = make_agent(env.body.spec().clone());
    super::run::play(scenario, &mut agent, &mut env, args)
}

/// The dry run as an environment: the simulated world does the stage work, and the Bottles
/// are printed as they would be sent.
struct DryRun {
    body: DryRunBody,
}

impl DryRun {
    fn print_sent(&self) {
        for s in self.body.log().take() {
            println!("  yarp  {} <- {}    ({})", s.port, s.bottle, s.purpose);
        }
    }
}

impl Body for DryRun {
    fn spec(&self) -> &BodySpec {
        self.body.spec()
    }
    fn perceive(&mut self) -> Result<Vec<Observation>, BodyError> {
        let r = self.body.perceive();
        self.print_sent();
        r
    }
    fn act(&mut self, call: &ActionCall) -> Result<Performed, BodyError> {
        let r = self.body.act(call);
        self.print_sent();
        r
    }
}

impl Environment for DryRun {
    fn body(&mut self) -> &mut dyn Body {
        self
    }
    fn apply(&mut self, op: &StageOp) -> Result<(), BodyError> {
        Environment::apply(self.body.world_mut(), op)
    }
    fn holds(&mut self, condition: &Condition) -> Result<bool, BodyError> {
        Environment::holds(self.body.world_mut(), condition)
    }
    fn state(&self) -> BTreeMap<String, BTreeMap<String, serde_json::Value>> {
        Environment::state(self.body.world())
    }
}

/// The robot as an environment: it cannot change its own scene nor tell what the scene is,
/// so stage operations are asked of the person running it.
struct Robot {
    body: HardwareBody,
}

impl Environment for Robot {
    fn body(&mut self) -> &mut dyn Body {
        &mut self.body
    }
    fn apply(&mut self, op: &StageOp) -> Result<(), BodyError> {
        let what = match op {
            StageOp::ResetWorld => "put every object back where the scenario starts it".to_string(),
            StageOp::ResetEntity(n) => format!("put `{n}` back as the scenario starts it"),
            StageOp::Add(e) => format!("add `{}` to the scene", e.name),
            StageOp::Remove(n) => format!("take `{n}` out of the scene"),
        };
        if matches!(op, StageOp::ResetWorld | StageOp::ResetEntity(_)) {
            self.body
                .home()
                .map_err(crate::hardware::HardwareError::into_body_error)?;
        }
        if std::io::stdin().is_terminal() {
            eprintln!("the stage asks you to {what}; press Enter when done");
            let mut line = String::new();
            let _ = std::io::stdin().read_line(&mut line);
        } else {
            eprintln!("note: the stage asks to {what}; no terminal to wait on, going on");
        }
        Ok(())
    }
    fn holds(&mut self, _condition: &Condition) -> Result<bool, BodyError> {
        Ok(false)
    }
    fn state(&self) -> BTreeMap<String, BTreeMap<String, serde_json::Value>> {
        BTreeMap::new()
    }
}
