//! A scenario's simulated world served as a YARP robot speaking a hardware profile's protocol
//! (`dps serve`): the same ports, commands, replies and perception tokens as the real thing,
//! so that a hardware body (or `yarp rpc`) can be tried end to end without a robot.
//!
//! Sandbox protocol (a profile with a status port): a command is carried out on the world,
//! `In_Progress` then `SUCCESS` / `Failed` is written on the status port (and is the reply, for
//! callers that want one); `sensors` writes the world's perceptions on the sensor port; `home`
//! and `proceed` succeed and change nothing. RPC protocol (ARE): the reply is the profile's
//! first `success` / `failure` word, and the perceptions are streamed after every action and
//! once a second.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::body::{ActionSpec, Body, Performed};
use crate::model::{HardwareProfile, PerceptionSource, Scenario};
use crate::world::World;
use crate::yarp::{Bottle, Handler, NameServer, Port, Value};

use super::body::{HardwareOptions, asks_for_perceptions, find_profile};
use super::codec;
use super::error::HardwareError;

/// A running simulated robot; closing (or dropping) it unregisters its ports.
pub struct SimulatedRobot {
    ports: Vec<Arc<Port>>,
    stop: Arc<AtomicBool>,
    streamer: Option<JoinHandle<()>>,
    world: Arc<Mutex<World>>,
}

struct Robot {
    world: Arc<Mutex<World>>,
    profile: HardwareProfile,
    actions: Vec<ActionSpec>,
    status: Option<Arc<Port>>,
    sensors: Option<Arc<Port>>,
}

fn lock(w: &Mutex<World>) -> MutexGuard<'_, World> {
    w.lock().unwrap_or_else(|p| p.into_inner())
}

/// The first word of a profile's reply list as a Bottle (`[ack]`, `SUCCESS`).
fn word_bottle(words: &[String], fallback: &str) -> Bottle {
    words
        .first()
        .and_then(|w| Bottle::parse(w).ok())
        .unwrap_or_else(|| Bottle(vec![Value::str(fallback)]))
}

impl Robot {
    fn perception(&self) -> Bottle {
        let obs = lock(&self.world).perceive().unwrap_or_default();
        codec::perception_bottle(&self.profile, &obs)
    }

    fn publish_status(&self, b: &Bottle) {
        if let Some(s) = &self.status {
            s.write(b);
        }
    }

    fn handle(&self, msg: &Bottle) -> Option<Bottle> {
        let success = word_bottle(&self.profile.success, "SUCCESS");
        let failure = word_bottle(&self.profile.failure, "Failed");
        let first = msg.get(0).and_then(Value::as_word).unwrap_or_default();
        if let PerceptionSource::Send { command } = &self.profile.perception {
            let ask = Bottle(command.iter().map(codec::item_value).collect());
            if *msg == ask {
                return Some(self.perception());
            }
        }
        if asks_for_perceptions(&self.profile) {
            match first.as_str() {
                "sensors" => {
                    let p = self.perception();
                    if let Some(s) = &self.sensors {
                        s.write(&p);
                    }
                    return Some(p);
                }
                "home" | "proceed" => {
                    self.publish_status(&success);
                    return Some(success);
                }
                _ => {}
            }
        }
        let verdict = match codec::call_from_command(&self.profile, &self.actions, msg) {
            Some(call) => {
                if let Some(p) = self
                    .profile
                    .pending
                    .first()
                    .and_then(|w| Bottle::parse(w).ok())
                {
                    self.publish_status(&p);
                }
                match lock(&self.world).act(&call) {
                    Ok(Performed::Done) => success,
                    Ok(Performed::Refused(_)) | Err(_) => failure,
                }
            }
            None => failure,
        };
        if !asks_for_perceptions(&self.profile)
            && let Some(s) = &self.sensors
        {
            s.write(&self.perception());
        }
        self.publish_status(&verdict);
        Some(verdict)
    }
}

impl SimulatedRobot {
    /// Serve `scenario`'s world (seeded with `seed`) as the robot of `profile`, its ports
    /// renamed under `options.prefix`, registered with the name server of `options`, listening
    /// on `host`.
    pub fn serve(
        scenario: &Scenario,
        profile: &str,
        seed: u64,
        host: &str,
        options: &HardwareOptions,
    ) -> Result<SimulatedRobot, HardwareError> {
        let profile = find_profile(scenario, profile)?.clone();
        let ns: NameServer = options.name_server()?;
        let world = World::new(scenario, seed);
        let actions = world.spec().actions.clone();
        let world = Arc::new(Mutex::new(world));
        let mut ports = Vec::new();
        let status = match &profile.status_port {
            Some(p) => Some(Arc::new(Port::open(&ns, &options.port(p), host, None)?)),
            None => None,
        };
        let sensors = match &profile.perception {
            PerceptionSource::Read { port } => {
                Some(Arc::new(Port::open(&ns, &options.port(port), host, None)?))
            }
            PerceptionSource::Send { .. } => None,
        };
        ports.extend(status.iter().cloned());
        ports.extend(sensors.iter().cloned());
        let streams = !asks_for_perceptions(&profile) && sensors.is_some();
        let robot = Arc::new(Robot {
            world: world.clone(),
            profile: profile.clone(),
            actions,
            status,
            sensors,
        });
        let r = robot.clone();
        let handler: Handler = Arc::new(move |msg: &Bottle| r.handle(msg));
        ports.push(Arc::new(Port::open(
            &ns,
            &options.port(&profile.command_port),
            host,
            Some(handler),
        )?));
        let stop = Arc::new(AtomicBool::new(false));
        let streamer = if streams {
            let stop = stop.clone();
            let r = robot.clone();
            Some(std::thread::spawn(move || {
                while !stop.load(Ordering::SeqCst) {
                    for _ in 0..10 {
                        std::thread::sleep(Duration::from_millis(100));
                        if stop.load(Ordering::SeqCst) {
                            return;
                        }
                    }
                    if let Some(s) = &r.sensors
                        && s.reader_count() > 0
                    {
                        s.write(&r.perception());
                    }
                }
            }))
        } else {
            None
        };
        Ok(SimulatedRobot {
            ports,
            stop,
            streamer,
            world,
        })
    }

    /// The names of the ports being served.
    pub fn port_names(&self) -> Vec<String> {
        self.ports.iter().map(|p| p.name().to_string()).collect()
    }

    /// The world being served, e.g. to compare it with a simulator.
    pub fn world(&self) -> Arc<Mutex<World>> {
        self.world.clone()
    }

    /// Stop serving and unregister every port.
    pub fn close(mut self) -> Result<(), HardwareError> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<(), HardwareError> {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.streamer.take() {
            let _ = t.join();
        }
        let mut first_err = None;
        // the command port first, so that no command arrives at a half-closed robot
        for p in self.ports.drain(..).rev() {
            if let Err(e) = p.stop() {
                first_err.get_or_insert(e);
            }
        }
        match first_err {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }
}

impl Drop for SimulatedRobot {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}
