//! The hardware profiles' mappings, without a robot or a name server: commands from calls
//! (and back), perception tokens to observations (and back), and the dry-run record.

use dps::body::{ActionCall, Body, Value as BValue};
use dps::hardware::{HardwareOptions, codec};
use dps::model::Scenario;
use dps::world::World;
use dps::yarp::Bottle;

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

fn call(name: &str, args: &[f64]) -> ActionCall {
    ActionCall::new(name, args.iter().map(|a| BValue::Float(*a)).collect())
}

fn command(s: &Scenario, profile: &str, c: &ActionCall) -> String {
    let p = s.hardware_profile(profile).unwrap();
    let world = World::new(s, 0);
    let spec = world.spec().action(&c.name).unwrap().clone();
    codec::command(&p.actions[&c.name], &spec, c)
        .unwrap()
        .to_string()
}

#[test]
fn sandbox_commands() {
    let s = scenario();
    assert_eq!(
        command(&s, "sandbox", &call("reach", &[25.0, 75.0])),
        "reach x 25.0 y 75.0"
    );
    assert_eq!(command(&s, "sandbox", &call("grasp", &[])), "grasp");
    assert_eq!(command(&s, "sandbox", &call("release", &[])), "release");
}

#[test]
fn are_commands_in_metres() {
    let s = scenario();
    // x = -0.45 + 0.0025 gaze_y, y = -0.15 + 0.003 gaze_x, z = -0.05 (stdlib/icub-are.dps),
    // printed as YARP prints floats (%.21g)
    assert_eq!(
        command(&s, "icub-are", &call("reach", &[50.0, 50.0])),
        "touch (-0.325000000000000011102 0.0 -0.0500000000000000027756) right still"
    );
    assert_eq!(
        command(&s, "icub-are", &call("reach", &[25.0, 75.0])),
        "touch (-0.262500000000000011102 -0.0749999999999999972244 -0.0500000000000000027756) right still"
    );
    // ARE has no `release`: the hand is opened instead
    assert_eq!(
        command(&s, "icub-are", &call("release", &[])),
        "hand release_hand right"
    );
    assert_eq!(
        command(&s, "icub-are", &call("grasp", &[])),
        "hand close_hand right"
    );
}

#[test]
fn received_commands_read_back_as_the_calls() {
    let s = scenario();
    let actions = World::new(&s, 0).spec().actions.clone();
    for profile in ["sandbox", "icub-are"] {
        let p = s.hardware_profile(profile).unwrap();
        for c in [
            call("reach", &[25.0, 75.0]),
            call("reach", &[100.0, 0.0]),
            call("grasp", &[]),
            call("release", &[]),
        ] {
            let b = Bottle::parse(&command(&s, profile, &c)).unwrap();
            let back = codec::call_from_command(p, &actions, &b)
                .unwrap_or_else(|| panic!("{profile}: `{b}` not read back"));
            assert_eq!(back.name, c.name);
            for (a, b) in back.args.iter().zip(&c.args) {
                assert!(
                    (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-9,
                    "{profile}: {back} vs {c}"
                );
            }
        }
        assert!(codec::call_from_command(p, &actions, &Bottle::parse("dance").unwrap()).is_none());
    }
}

#[test]
fn replies_read_as_the_profile_says() {
    use codec::Verdict::*;
    let s = scenario();
    let are = s.hardware_profile("icub-are").unwrap();
    let sbx = s.hardware_profile("sandbox").unwrap();
    let v = |p, t: &str| codec::verdict(p, &Bottle::parse(t).unwrap());
    assert_eq!(v(are, "[ack]"), Success);
    assert_eq!(v(are, "[nack] \"cannot reach\""), Failure);
    assert_eq!(v(are, "ack"), Success); // a word matches a vocab of the same text
    assert_eq!(v(are, "[ok]"), Unknown);
    assert_eq!(v(sbx, "SUCCESS"), Success);
    assert_eq!(v(sbx, "Failed"), Failure);
    assert_eq!(v(sbx, "In_Progress"), Pending);
    assert_eq!(v(sbx, ""), Unknown);
}

#[test]
fn perception_tokens_to_observations() {
    let s = scenario();
    let are = s.hardware_profile("icub-are").unwrap();
    let raw = Bottle::parse(
        "observation name colour Self_flag 0 hue 180 saturation 51 value 255 area 2500 gaze_x 0 gaze_y -35 \
         observation name proprioceptive Self_flag 1 grip 40 gaze_x 60 gaze_y -70 \
         observation name sound Self_flag 0 loud 3",
    )
    .unwrap();
    let parsed = codec::parse_perceptions(&raw).unwrap();
    let obs = codec::observations(are, &parsed);
    assert_eq!(obs.len(), 2, "the unmapped `sound` is not perceived");
    let c = &obs[0];
    assert_eq!((c.sensor.as_str(), c.body), ("colour", false));
    let f = |o: &dps::body::Observation, k: &str| o.get(k).and_then(BValue::as_f64).unwrap();
    // hue 0..360 -> 180 is 50; saturation 0..255 -> 51 is 20; gaze_y -70..0 -> -35 is 50
    assert_eq!(f(c, "hue"), 50.0);
    assert_eq!(f(c, "saturation"), 20.0);
    assert_eq!(f(c, "value"), 100.0);
    assert_eq!(f(c, "area"), 50.0);
    assert_eq!(f(c, "gaze_x"), 50.0);
    assert_eq!(f(c, "gaze_y"), 50.0);
    let p = &obs[1];
    assert!(p.body);
    // grip has no `from`: kept as it is (an integer here)
    assert_eq!(p.get("grip"), Some(&BValue::Int(40)));
    assert_eq!(f(p, "gaze_x"), 100.0);
    assert_eq!(f(p, "gaze_y"), 0.0);
    // nested lists, one per observation, read the same
    let nested =
        Bottle::parse("(observation name proprioceptive Self_flag 1 grip 40 gaze_x 60 gaze_y -70)")
            .unwrap();
    assert_eq!(
        codec::observations(are, &codec::parse_perceptions(&nested).unwrap()),
        vec![p.clone()]
    );
    for bad in [
        "name colour",
        "observation Self_flag 0",
        "observation name colour hue",
    ] {
        assert!(
            codec::parse_perceptions(&Bottle::parse(bad).unwrap()).is_err(),
            "{bad}"
        );
    }
}

#[test]
fn simulated_perceptions_survive_the_sandbox_tokens() {
    let s = scenario();
    let sbx = s.hardware_profile("sandbox").unwrap();
    let mut w = World::new(&s, 3);
    w.act(&call("reach", &[25.0, 75.0])).unwrap();
    w.act(&call("grasp", &[])).unwrap();
    let obs = w.perceive().unwrap();
    assert!(obs.iter().any(|o| o.sensor == "tactile"));
    let text = codec::perception_bottle(sbx, &obs).to_string();
    let back = codec::observations(
        sbx,
        &codec::parse_perceptions(&Bottle::parse(&text).unwrap()).unwrap(),
    );
    assert_eq!(back, obs, "through `{text}`");
}

#[test]
fn dry_run_records_what_would_be_sent() {
    let s = scenario();
    let options = HardwareOptions {
        prefix: Some("/robot".into()),
        ..HardwareOptions::default()
    };
    let mut body = dps::hardware::dry_run(&s, "icub-are", 0, &options).unwrap();
    let log = body.log();
    let mut sim = World::new(&s, 0);
    assert_eq!(body.perceive().unwrap(), sim.perceive().unwrap());
    body.act(&call("reach", &[50.0, 50.0])).unwrap();
    body.act(&call("release", &[])).unwrap();
    let sent = log.entries();
    assert_eq!(
        sent.len(),
        2,
        "ARE streams perceptions: nothing is sent to perceive"
    );
    assert_eq!(sent[0].port, "/robot/cmd:io");
    assert_eq!(
        sent[0].bottle,
        "touch (-0.325000000000000011102 0.0 -0.0500000000000000027756) right still"
    );
    assert_eq!((sent[0].step, sent[1].step), (0, 1));
    assert_eq!(sent[1].bottle, "hand release_hand right");

    let mut body = dps::hardware::dry_run(&s, "sandbox", 0, &HardwareOptions::default()).unwrap();
    let log = body.log();
    body.perceive().unwrap();
    body.act(&call("grasp", &[])).unwrap();
    let sent: Vec<(String, String)> = log.take().into_iter().map(|s| (s.port, s.bottle)).collect();
    assert_eq!(
        sent,
        vec![
            ("/sandbox/ActionsCommand:i".into(), "sensors".into()),
            ("/sandbox/ActionsCommand:i".into(), "grasp".into())
        ]
    );
    assert!(log.take().is_empty());
}

#[test]
fn unknown_profile_says_which_there_are() {
    let s = scenario();
    let err = dps::hardware::dry_run(&s, "sandbx", 0, &HardwareOptions::default())
        .err()
        .unwrap();
    let mut text = String::new();
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .render_report(&mut text, &err)
        .unwrap();
    assert!(text.contains("dps::hardware::unknown_profile"), "{text}");
    assert!(text.contains("did you mean `sandbox`?"), "{text}");
}

#[test]
fn ports_under_a_prefix() {
    assert_eq!(
        codec::under_prefix(Some("/sim"), "/sandbox/Sensors:o"),
        "/sim/Sensors:o"
    );
    assert_eq!(
        codec::under_prefix(Some("/sim/"), "/actionsRenderingEngine/cmd:io"),
        "/sim/cmd:io"
    );
    assert_eq!(codec::under_prefix(Some("/sim"), "/root"), "/sim/root");
    assert_eq!(
        codec::under_prefix(None, "/sandbox/Sensors:o"),
        "/sandbox/Sensors:o"
    );
}

#[test]
fn a_perception_of_too_many_observations_is_refused_with_its_count() {
    let one = "(observation name o Self_flag 0 x 1 y 2) ";
    let at_cap = Bottle::parse(&one.repeat(codec::MAX_OBSERVATIONS)).unwrap();
    assert_eq!(
        codec::parse_perceptions(&at_cap).unwrap().len(),
        codec::MAX_OBSERVATIONS
    );
    let flood = Bottle::parse(&one.repeat(60_000)).unwrap();
    let err = codec::parse_perceptions(&flood).unwrap_err();
    assert!(err.contains("60000 observations"), "{err}");
    assert!(err.contains("more than the 1000"), "{err}");
}
