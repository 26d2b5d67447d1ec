//! A robot over YARP as a [`Body`]: each action sent as its profile says, each perception read
//! and mapped as its profile says.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use crate::body::{ActionCall, Body, BodyError, BodySpec, Observation, Performed};
use crate::model::{HardwareProfile, PerceptionSource, Scenario};
use crate::yarp::{Bottle, NameServer, RpcClient, Subscriber, Timeouts, YarpError};

use super::codec::{self, Verdict};
use super::error::HardwareError;

/// The longest dps spends throwing away messages that were waiting on a port before it sends a
/// command or reads a perception; a port that streams without a pause cannot keep it longer.
const DRAIN_BUDGET: Duration = Duration::from_millis(200);

/// A message as quoted in a diagnostic: its start, when it is long.
fn shorten(text: &str) -> String {
    const SHOWN: usize = 300;
    if text.chars().count() <= SHOWN {
        text.to_string()
    } else {
        let head: String = text.chars().take(SHOWN).collect();
        format!("{head} … ({} characters in all)", text.chars().count())
    }
}

/// How to reach the robot, beyond what the profile says.
#[derive(Clone, Debug)]
pub struct HardwareOptions {
    /// The YARP name server; `None`: the one in `yarp.conf` (as YARP's own tools find it).
    pub name_server: Option<SocketAddr>,
    /// Serve or reach the profile's ports under this prefix instead of their own first path
    /// element (`/sandbox/Sensors:o` under `/sim` is `/sim/Sensors:o`): what `dps serve
    /// --yarp PREFIX` uses.
    pub prefix: Option<String>,
    /// How long one action may take; `None`: the profile's `timeout`.
    pub action_timeout: Option<Duration>,
    /// How long to wait for a perception, and to connect to a port.
    pub io_timeout: Duration,
}

impl Default for HardwareOptions {
    fn default() -> Self {
        HardwareOptions {
            name_server: None,
            prefix: None,
            action_timeout: None,
            io_timeout: Duration::from_secs(10),
        }
    }
}

impl HardwareOptions {
    pub(crate) fn name_server(&self) -> Result<NameServer, YarpError> {
        match self.name_server {
            Some(a) => Ok(NameServer::at(a).with_timeout(self.io_timeout)),
            None => Ok(NameServer::locate()?.with_timeout(self.io_timeout)),
        }
    }

    pub(crate) fn port(&self, name: &str) -> String {
        codec::under_prefix(self.prefix.as_deref(), name)
    }

    pub(crate) fn action_timeout(&self, profile: &HardwareProfile) -> Duration {
        self.action_timeout
            .unwrap_or_else(|| Duration::from_secs_f64(profile.timeout_s.max(0.001)))
    }
}

/// The profile of this name, or an error that lists the ones there are.
pub fn find_profile<'a>(
    scenario: &'a Scenario,
    name: &str,
) -> Result<&'a HardwareProfile, HardwareError> {
    scenario.hardware_profile(name).ok_or_else(|| {
        let names: Vec<&str> = scenario.hardware.iter().map(|h| h.name.as_str()).collect();
        let help = match crate::model::closest_name(name, names.iter().copied()) {
            Some(close) => format!("did you mean `{close}`?"),
            None if names.is_empty() => {
                "the scenario declares no `hardware` block; `use std::sandbox` or `use std::icub-are` brings one in".into()
            }
            None => format!("the scenario has: {}", names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")),
        };
        HardwareError::UnknownProfile {
            name: name.into(),
            help,
        }
    })
}

/// Check that every action the agent may take has a command.
pub(crate) fn check_commands(
    profile: &HardwareProfile,
    spec: &BodySpec,
) -> Result<(), HardwareError> {
    for a in &spec.actions {
        if !profile.actions.contains_key(&a.name) {
            return Err(HardwareError::NoCommand {
                profile: profile.name.clone(),
                action: a.name.clone(),
            });
        }
    }
    Ok(())
}

/// The command Bottle for one call.
pub(crate) fn command_for(
    profile: &HardwareProfile,
    spec: &BodySpec,
    call: &ActionCall,
) -> Result<Bottle, HardwareError> {
    let template = profile
        .actions
        .get(&call.name)
        .ok_or_else(|| HardwareError::NoCommand {
            profile: profile.name.clone(),
            action: call.name.clone(),
        })?;
    let bad = || HardwareError::BadCall {
        call: call.to_string(),
        template: template.text.clone(),
    };
    let action = spec.action(&call.name).ok_or_else(bad)?;
    codec::command(template, action, call).ok_or_else(bad)
}

/// The sandbox protocol asks for perceptions with `sensors` on its command port; a robot
/// without a status port (ARE) streams them unasked.
pub(crate) fn asks_for_perceptions(profile: &HardwareProfile) -> bool {
    profile.status_port.is_some()
}

/// A robot reached over YARP, carrying out one hardware profile.
pub struct HardwareBody {
    profile: HardwareProfile,
    spec: BodySpec,
    commands: RpcClient,
    status: Option<Subscriber>,
    sensors: Option<Subscriber>,
    action_timeout: Duration,
    io_timeout: Duration,
}

impl HardwareBody {
    /// Connect to the robot `profile` of `scenario` describes.
    pub fn connect(
        scenario: &Scenario,
        profile: &str,
        options: &HardwareOptions,
    ) -> Result<HardwareBody, HardwareError> {
        let profile = find_profile(scenario, profile)?.clone();
        let world = crate::world::World::new(scenario, 0);
        let spec = codec::body_spec(&profile, world.spec());
        check_commands(&profile, &spec)?;
        let ns = options.name_server()?;
        let action_timeout = options.action_timeout(&profile);
        let timeouts = Timeouts {
            connect: options.io_timeout,
            reply: action_timeout,
            reconnects: 2,
        };
        let commands =
            RpcClient::connect(&ns, &options.port(&profile.command_port), timeouts.clone())?;
        let status = match &profile.status_port {
            Some(p) => Some(Subscriber::connect(&ns, &options.port(p), &timeouts)?),
            None => None,
        };
        let sensors = match &profile.perception {
            PerceptionSource::Read { port } => {
                Some(Subscriber::connect(&ns, &options.port(port), &timeouts)?)
            }
            PerceptionSource::Send { .. } => None,
        };
        Ok(HardwareBody {
            profile,
            spec,
            commands,
            status,
            sensors,
            action_timeout,
            io_timeout: options.io_timeout,
        })
    }

    /// The profile this body carries out.
    pub fn profile(&self) -> &HardwareProfile {
        &self.profile
    }

    /// Send the arm home between stages, where the protocol has a command for it (the
    /// sandbox's `home`); a robot without one is left as it is.
    pub fn home(&mut self) -> Result<(), HardwareError> {
        if !asks_for_perceptions(&self.profile) {
            return Ok(());
        }
        let cmd = Bottle(vec![crate::yarp::Value::str("home")]);
        match self.send_and_wait(&cmd)? {
            Performed::Done => Ok(()),
            Performed::Refused(why) => Err(HardwareError::UnexpectedReply {
                port: self.commands.port().into(),
                command: cmd.to_string(),
                reply: why,
                success: self.profile.success.join(", "),
                failure: "(none expected for `home`)".into(),
            }),
        }
    }

    fn act_inner(&mut self, call: &ActionCall) -> Result<Performed, HardwareError> {
        let cmd = command_for(&self.profile, &self.spec, call)?;
        self.send_and_wait(&cmd)
    }

    /// Send one command and wait for its outcome: on the status port when there is one, else
    /// in the reply.
    fn send_and_wait(&mut self, cmd: &Bottle) -> Result<Performed, HardwareError> {
        let cmd = cmd.clone();
        let port = self.commands.port().to_string();
        match self.status.as_mut() {
            Some(status) => {
                // the sandbox: the command goes one way, the outcome comes on the status port
                status.drain(DRAIN_BUDGET)?;
                self.commands.send(&cmd)?;
                let deadline = Instant::now() + self.action_timeout;
                loop {
                    let left = deadline.saturating_duration_since(Instant::now());
                    let msg = status.read(left).map_err(|e| match e {
                        YarpError::Timeout { port, .. } => YarpError::Timeout {
                            port,
                            request: cmd.to_string(),
                            timeout: self.action_timeout,
                        },
                        e => e,
                    })?;
                    match codec::verdict(&self.profile, &msg) {
                        Verdict::Success => return Ok(Performed::Done),
                        Verdict::Failure => return Ok(Performed::Refused(msg.to_string())),
                        Verdict::Pending => continue,
                        Verdict::Unknown => {
                            let port = status.port().to_string();
                            return Err(self.unexpected(&port, &cmd, &msg));
                        }
                    }
                }
            }
            None => {
                let reply = self.commands.call(&cmd)?;
                match codec::verdict(&self.profile, &reply) {
                    Verdict::Success => Ok(Performed::Done),
                    Verdict::Failure => Ok(Performed::Refused(reply.to_string())),
                    _ => Err(self.unexpected(&port, &cmd, &reply)),
                }
            }
        }
    }

    fn unexpected(&self, port: &str, cmd: &Bottle, reply: &Bottle) -> HardwareError {
        let list = |v: &[String]| {
            v.iter()
                .map(|s| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        HardwareError::UnexpectedReply {
            port: port.into(),
            command: cmd.to_string(),
            reply: reply.to_string(),
            success: list(&self.profile.success),
            failure: list(&self.profile.failure),
        }
    }

    fn perceive_inner(&mut self) -> Result<Vec<Observation>, HardwareError> {
        let (port, msg) = match (&self.profile.perception, self.sensors.as_mut()) {
            (PerceptionSource::Send { command }, _) => {
                let cmd = Bottle(command.iter().map(codec::item_value).collect());
                let port = self.commands.port().to_string();
                let timeout = self.io_timeout;
                (port, self.commands.call_within(&cmd, timeout)?)
            }
            (PerceptionSource::Read { .. }, Some(sub)) => {
                let port = sub.port().to_string();
                if asks_for_perceptions(&self.profile) {
                    sub.drain(DRAIN_BUDGET)?;
                    self.commands
                        .send(&Bottle(vec![crate::yarp::Value::str("sensors")]))?;
                    (port, sub.read(self.io_timeout)?)
                } else {
                    // a streaming robot: the newest message already here, else the next one
                    let (newest, _) = sub.newest(DRAIN_BUDGET)?;
                    let msg = match newest {
                        Some(m) => m,
                        None => sub.read(self.io_timeout)?,
                    };
                    (port, msg)
                }
            }
            (PerceptionSource::Read { port }, None) => {
                return Err(YarpError::Disconnected {
                    port: port.clone(),
                    during: "before perceiving".into(),
                }
                .into());
            }
        };
        let raw =
            codec::parse_perceptions(&msg).map_err(|reason| HardwareError::BadPerception {
                port,
                reason,
                message: shorten(&msg.to_string()),
            })?;
        Ok(codec::observations(&self.profile, &raw))
    }
}

impl Body for HardwareBody {
    fn spec(&self) -> &BodySpec {
        &self.spec
    }

    fn perceive(&mut self) -> Result<Vec<Observation>, BodyError> {
        self.perceive_inner()
            .map_err(HardwareError::into_body_error)
    }

    fn act(&mut self, call: &ActionCall) -> Result<Performed, BodyError> {
        self.act_inner(call).map_err(HardwareError::into_body_error)
    }
}
