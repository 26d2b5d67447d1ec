//! Hardware bodies over the real name server: `dps serve` and the hardware bodies end to end,
//! a fake ARE for the `icub-are` mapping, and the faults.

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dps::body::{ActionCall, Body, Performed, Value as BValue};
use dps::hardware::{HardwareBody, HardwareOptions, SimulatedRobot};
use dps::model::Scenario;
use dps::world::World;
use dps::yarp::{Bottle, Port};

use super::live::{Live, render, unique};

fn scenario() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/experiment-2-icub.dps"
    );
    match dps::model::load(std::path::Path::new(path)) {
        Ok(s) => s,
        Err(_) => panic!("{path} does not load"),
    }
}

fn options(live: &Live, prefix: &str) -> HardwareOptions {
    HardwareOptions {
        name_server: Some(live.ns().addr()),
        prefix: Some(prefix.into()),
        action_timeout: Some(Duration::from_secs(5)),
        io_timeout: Duration::from_secs(3),
    }
}

fn call(name: &str, args: &[f64]) -> ActionCall {
    ActionCall::new(name, args.iter().map(|a| BValue::Float(*a)).collect())
}

/// The Exp 2 play: reach the ball, grasp it, carry it to the hole, release it there, and a few
/// more (grasping nothing, reaching an empty cell).
fn chain() -> Vec<ActionCall> {
    vec![
        call("reach", &[25.0, 75.0]),
        call("grasp", &[]),
        call("reach", &[75.0, 25.0]),
        call("release", &[]),
        call("grasp", &[]),
        call("reach", &[0.0, 0.0]),
        call("release", &[]),
    ]
}

#[test]
fn sandbox_robot_plays_exactly_as_the_simulator() {
    let Some(live) = Live::get() else { return };
    let s = scenario();
    let prefix = unique("/dps/test/sandbox");
    let opts = options(live, &prefix);
    let robot = SimulatedRobot::serve(&s, "sandbox", 11, "127.0.0.1", &opts).unwrap();
    let mut body = HardwareBody::connect(&s, "sandbox", &opts).unwrap();
    let mut sim = World::new(&s, 11);
    assert_eq!(body.spec().actions, sim.spec().actions);
    let first = body.perceive().unwrap();
    assert_eq!(first, sim.perceive().unwrap());
    assert!(first.iter().any(|o| o.sensor == "colour"), "{first:?}");
    for c in chain() {
        assert_eq!(body.act(&c).unwrap(), sim.act(&c).unwrap(), "{c}");
        assert_eq!(
            body.perceive().unwrap(),
            sim.perceive().unwrap(),
            "after {c}"
        );
    }
    // the ball went into the hole: one colour blob fewer than at the start
    let colours = |v: &[dps::body::Observation]| v.iter().filter(|o| o.sensor == "colour").count();
    assert_eq!(colours(&sim.perceive().unwrap()), colours(&first) - 1);
    drop(body);
    robot.close().unwrap();
    for p in ["/ActionsCommand:i", "/ActionStatus:o", "/Sensors:o"] {
        assert!(
            live.ns().query(&format!("{prefix}{p}")).is_err(),
            "{p} still registered"
        );
    }
}

/// A fake actionsRenderingEngine: answers `[ack]`, or `[nack]` to `hand close_hand ...`, and
/// records every line it was sent, byte for byte.
fn fake_are(
    live: &Live,
    name: &str,
    reply: fn(&str) -> Option<&'static str>,
) -> (Arc<Mutex<Vec<String>>>, std::thread::JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    live.ns()
        .register(name, "127.0.0.1", listener.local_addr().unwrap().port())
        .unwrap();
    let seen: Arc<Mutex<Vec<String>>> = Arc::default();
    let s = seen.clone();
    let t = std::thread::spawn(move || {
        let (mut out, _) = listener.accept().unwrap();
        let mut r = BufReader::new(out.try_clone().unwrap());
        let mut line = String::new();
        r.read_line(&mut line).unwrap();
        assert_eq!(line, "CONNACK /dps\n");
        out.write_all(b"Welcome /dps\r\n").unwrap();
        loop {
            let mut cmd = String::new();
            if r.read_line(&mut cmd).unwrap_or(0) == 0 {
                return;
            }
            if cmd == "q\n" {
                return;
            }
            let mut body = String::new();
            r.read_line(&mut body).unwrap();
            s.lock().unwrap().push(format!("{cmd}{body}"));
            match reply(body.trim_end()) {
                Some(text) => out
                    .write_all(format!("{text}\r\n<ACK>\r\n").as_bytes())
                    .unwrap(),
                // say nothing, hold the line open
                None => {
                    let mut sink = String::new();
                    let _ = r.read_line(&mut sink);
                    return;
                }
            }
        }
    });
    (seen, t)
}

/// Our output port hears of a reader a moment after the reader connected.
fn wait_for_reader(port: &Port) {
    let deadline = Instant::now() + Duration::from_secs(5);
    while port.reader_count() == 0 {
        assert!(Instant::now() < deadline, "nobody reads {}", port.name());
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn are_replies(cmd: &str) -> Option<&'static str> {
    Some(if cmd.starts_with("hand close_hand") {
        "[nack] \"nothing to grasp\""
    } else {
        "[ack]"
    })
}

#[test]
fn icub_are_mapping_byte_for_byte_against_a_fake_are() {
    let Some(live) = Live::get() else { return };
    let s = scenario();
    let prefix = unique("/dps/test/are");
    let opts = options(live, &prefix);
    let (seen, are) = fake_are(live, &format!("{prefix}/cmd:io"), are_replies);
    let sensors = Port::open(
        &live.ns(),
        &format!("{prefix}/Sensors:o"),
        "127.0.0.1",
        None,
    )
    .unwrap();
    let mut body = HardwareBody::connect(&s, "icub-are", &opts).unwrap();
    assert_eq!(
        body.act(&call("reach", &[50.0, 50.0])).unwrap(),
        Performed::Done
    );
    assert_eq!(
        body.act(&call("grasp", &[])).unwrap(),
        Performed::Refused("[nack] \"nothing to grasp\"".into())
    );
    assert_eq!(body.act(&call("release", &[])).unwrap(), Performed::Done);
    // a perception streamed by the low-level system, in raw units
    wait_for_reader(&sensors);
    sensors.write(
        &Bottle::parse("observation name proprioceptive Self_flag 1 grip 40 gaze_x 0 gaze_y -35")
            .unwrap(),
    );
    let obs = body.perceive().unwrap();
    assert_eq!(obs.len(), 1);
    assert_eq!(obs[0].get("gaze_x"), Some(&BValue::Float(50.0)));
    assert_eq!(obs[0].get("gaze_y"), Some(&BValue::Float(50.0)));
    assert_eq!(obs[0].get("grip"), Some(&BValue::Int(40)));
    drop(body);
    are.join().unwrap();
    assert_eq!(
        *seen.lock().unwrap(),
        vec![
            "d\ntouch (-0.325000000000000011102 0.0 -0.0500000000000000027756) right still\n",
            "d\nhand close_hand right\n",
            "d\nhand release_hand right\n",
        ]
    );
    sensors.close().unwrap();
    live.ns().unregister(&format!("{prefix}/cmd:io")).unwrap();
}

#[test]
fn icub_are_body_against_the_served_are_robot() {
    let Some(live) = Live::get() else { return };
    let s = scenario();
    let prefix = unique("/dps/test/arerobot");
    let opts = options(live, &prefix);
    let robot = SimulatedRobot::serve(&s, "icub-are", 5, "127.0.0.1", &opts).unwrap();
    let mut body = HardwareBody::connect(&s, "icub-are", &opts).unwrap();
    let mut sim = World::new(&s, 5);
    for c in chain() {
        assert_eq!(body.act(&c).unwrap(), sim.act(&c).unwrap(), "{c}");
        let got = body.perceive().unwrap();
        let want = sim.perceive().unwrap();
        // the same things perceived; values through metres and back agree to rounding
        // (noise differs: the served robot also streams once a second)
        assert_eq!(
            got.iter().map(|o| &o.sensor).collect::<Vec<_>>(),
            want.iter().map(|o| &o.sensor).collect::<Vec<_>>(),
            "after {c}"
        );
    }
    drop(body);
    robot.close().unwrap();
}

fn dps_serve(live: &Live, prefix: &str) -> std::process::Child {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/experiment-2-icub.dps"
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args([
            "serve",
            file,
            "--yarp",
            prefix,
            "--hardware",
            "sandbox",
            "--seed",
            "3",
        ])
        .env("YARP_CONFIG_HOME", live.conf_dir())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    let port = format!("{prefix}/ActionsCommand:i");
    while live.ns().query(&port).is_err() {
        if let Ok(Some(status)) = child.try_wait() {
            let mut err = String::new();
            let _ = std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err);
            panic!("dps serve exited ({status}): {err}");
        }
        assert!(
            Instant::now() < deadline,
            "dps serve did not register {port}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child
}

fn interrupt(child: &mut std::process::Child) -> std::process::ExitStatus {
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("dps serve did not stop on Ctrl-C");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn yarp_rpc_talks_to_dps_serve_and_ctrl_c_unregisters() {
    let Some(live) = Live::get() else { return };
    let prefix = unique("/dps/test/serve");
    let mut child = dps_serve(live, &prefix);
    let cmd = format!("{prefix}/ActionsCommand:i");
    let out = live.run_tool(
        &["rpc", &cmd],
        "reach x 25.0 y 75.0\ngrasp\nsensors\ndance\n",
    );
    let status = interrupt(&mut child);
    assert!(out.contains("Response: SUCCESS"), "{out}");
    assert!(
        out.contains("Response: Failed"),
        "an unknown command fails: {out}"
    );
    // after reaching the ball and grasping it, the hand feels it and is closed
    assert!(
        out.contains("observation name tactile Self_flag 0"),
        "{out}"
    );
    assert!(
        out.contains("observation name proprioceptive Self_flag 1 grip"),
        "{out}"
    );
    assert!(status.success(), "{status}");
    for p in ["/ActionsCommand:i", "/ActionStatus:o", "/Sensors:o"] {
        assert!(
            live.ns().query(&format!("{prefix}{p}")).is_err(),
            "{p} still registered"
        );
    }
}

#[test]
fn sigterm_stops_dps_serve_and_unregisters_its_ports() {
    let Some(live) = Live::get() else { return };
    let prefix = unique("/dps/test/term");
    let mut child = dps_serve(live, &prefix);
    let ok = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let deadline = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(
            Instant::now() < deadline,
            "dps serve did not stop on SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status}");
    for p in ["/ActionsCommand:i", "/ActionStatus:o", "/Sensors:o"] {
        assert!(
            live.ns().query(&format!("{prefix}{p}")).is_err(),
            "{p} still registered"
        );
    }
}

#[test]
fn hardware_body_against_dps_serve_the_binary() {
    let Some(live) = Live::get() else { return };
    let s = scenario();
    let prefix = unique("/dps/test/servebin");
    let mut child = dps_serve(live, &prefix);
    let mut body = HardwareBody::connect(&s, "sandbox", &options(live, &prefix)).unwrap();
    let mut sim = World::new(&s, 3);
    assert_eq!(body.perceive().unwrap(), sim.perceive().unwrap());
    for c in chain().into_iter().take(4) {
        assert_eq!(body.act(&c).unwrap(), sim.act(&c).unwrap());
        assert_eq!(
            body.perceive().unwrap(),
            sim.perceive().unwrap(),
            "after {c}"
        );
    }
    assert!(interrupt(&mut child).success());
    // the robot is gone: the next action is a clear error, not a hang
    let t = Instant::now();
    let err = body.act(&call("grasp", &[])).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(5));
    let text = render(&err);
    assert!(text.contains("dps::yarp::"), "{text}");
}

#[test]
fn robot_vanishing_mid_chain_is_a_clear_error() {
    let Some(live) = Live::get() else { return };
    let s = scenario();
    let prefix = unique("/dps/test/vanish");
    let opts = options(live, &prefix);
    let robot = SimulatedRobot::serve(&s, "sandbox", 1, "127.0.0.1", &opts).unwrap();
    let mut body = HardwareBody::connect(&s, "sandbox", &opts).unwrap();
    let steps = chain();
    assert_eq!(body.act(&steps[0]).unwrap(), Performed::Done);
    assert_eq!(body.act(&steps[1]).unwrap(), Performed::Done);
    robot.close().unwrap();
    let t = Instant::now();
    let err = body.act(&steps[2]).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    let text = render(&err);
    assert!(
        text.contains("dps::yarp::no_such_port") || text.contains("dps::yarp::disconnected"),
        "{text}"
    );
    let err = body.perceive().unwrap_err();
    assert!(render(&err).contains("dps::yarp::"), "{}", render(&err));
}

#[test]
fn name_server_down_for_a_hardware_body() {
    let free = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    let s = scenario();
    let opts = HardwareOptions {
        name_server: Some(free),
        io_timeout: Duration::from_millis(500),
        ..HardwareOptions::default()
    };
    let t = Instant::now();
    let err = HardwareBody::connect(&s, "sandbox", &opts).err().unwrap();
    assert!(t.elapsed() < Duration::from_secs(3));
    let text = render(&err);
    assert!(text.contains("dps::yarp::name_server_down"), "{text}");
}

#[test]
fn garbage_from_the_robot_is_a_clear_error() {
    let Some(live) = Live::get() else { return };
    let s = scenario();
    let prefix = unique("/dps/test/arejunk");
    let (_seen, are) = fake_are(live, &format!("{prefix}/cmd:io"), |_| Some("hello there"));
    let sensors = Port::open(
        &live.ns(),
        &format!("{prefix}/Sensors:o"),
        "127.0.0.1",
        None,
    )
    .unwrap();
    let mut body = HardwareBody::connect(&s, "icub-are", &options(live, &prefix)).unwrap();
    let err = body.act(&call("grasp", &[])).unwrap_err();
    let text = render(&err);
    assert!(text.contains("dps::hardware::unexpected_reply"), "{text}");
    assert!(text.contains("hello there"), "{text}");
    // a perception that is not perception tokens
    wait_for_reader(&sensors);
    sensors.write(&Bottle::parse("42 (1 2)").unwrap());
    let text = render(&body.perceive().unwrap_err());
    assert!(text.contains("dps::hardware::bad_perception"), "{text}");
    drop(body);
    are.join().unwrap();
    sensors.close().unwrap();
    live.ns().unregister(&format!("{prefix}/cmd:io")).unwrap();
}

#[test]
fn robot_that_never_answers_times_out() {
    let Some(live) = Live::get() else { return };
    let s = scenario();
    let prefix = unique("/dps/test/aresilent");
    let (_seen, are) = fake_are(live, &format!("{prefix}/cmd:io"), |_| None);
    let sensors = Port::open(
        &live.ns(),
        &format!("{prefix}/Sensors:o"),
        "127.0.0.1",
        None,
    )
    .unwrap();
    let opts = HardwareOptions {
        action_timeout: Some(Duration::from_millis(600)),
        ..options(live, &prefix)
    };
    let mut body = HardwareBody::connect(&s, "icub-are", &opts).unwrap();
    let t = Instant::now();
    let err = body.act(&call("reach", &[0.0, 0.0])).unwrap_err();
    let took = t.elapsed();
    assert!(
        took >= Duration::from_millis(500) && took < Duration::from_secs(3),
        "{took:?}"
    );
    let text = render(&err);
    assert!(text.contains("dps::yarp::timeout"), "{text}");
    assert!(text.contains("600 ms"), "{text}");
    // and a perception that never comes
    let t = Instant::now();
    let err = body.perceive().unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(5));
    assert!(render(&err).contains("dps::yarp::timeout"));
    drop(body);
    are.join().unwrap();
    sensors.close().unwrap();
    live.ns().unregister(&format!("{prefix}/cmd:io")).unwrap();
}

/// The agent's actions, step by step, from a `--trace` file.
fn actions_in(trace: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(trace)
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|r| r.get("actions").map(|a| a.to_string()))
        .collect()
}

#[test]
fn dps_run_on_dps_serve_plays_as_dps_run_on_the_simulator() {
    let Some(live) = Live::get() else { return };
    // `dps run --hardware` reaches the profile's own port names: serve them unprefixed
    let mut child = dps_serve(live, "/sandbox");
    let dir = std::env::temp_dir().join(format!("dps-hw-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/experiment-2-icub.dps"
    );
    let run = |extra: &[&str], trace: &std::path::Path| {
        let out = Command::new(env!("CARGO_BIN_EXE_dps"))
            .args([
                "run", file, "--stage", "play", "--seed", "3", "--quiet", "--trace",
            ])
            .arg(trace)
            .args(extra)
            .env("YARP_CONFIG_HOME", live.conf_dir())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&["--hardware", "sandbox"], &dir.join("robot.jsonl"));
    assert!(interrupt(&mut child).success());
    run(&[], &dir.join("sim.jsonl"));
    let robot = actions_in(&dir.join("robot.jsonl"));
    let sim = actions_in(&dir.join("sim.jsonl"));
    let _ = std::fs::remove_dir_all(&dir);
    assert!(sim.len() >= 10, "{sim:?}");
    // the same play, step for step, for as long as the simulator plays (it stops early if it
    // sees `until gone(ball)` hold); a robot cannot see that and plays to the stage's limit
    assert!(robot.len() >= sim.len(), "{} robot steps", robot.len());
    assert_eq!(robot[..sim.len()], sim[..]);
    assert_eq!(robot.len(), 100, "the play stage's `at most 100`");
}
