//! The rules of stdlib/grid.dps give the paper's outcomes (section 2.3, CONTRACT.md).

use dps::body::{ActionCall, Body, Observation, Value};
use dps::model::{StageOp, load, load_str};
use dps::world::{World, parse_action};

fn world(src: &str) -> World {
    match load_str("test.dps", src) {
        Ok(s) => World::new(&s, 0),
        Err(d) => panic!("scenario does not check:\n{d}"),
    }
}

const EXP2: &str = r#"
use std::grid
use std::senses
body hand { at: (0, 0) }
object cube { colour: red, shape: cube, feel: hard, at: (1, 3) }
object hole { colour: green, shape: cube, at: (3, 1), graspable: false, touchable: false }
"#;

fn act(w: &mut World, text: &str) {
    let call = parse_action(w.spec(), text).unwrap_or_else(|p| panic!("{text}: {}", p.message));
    w.act(&call).unwrap_or_else(|e| panic!("{text}: {e}"));
}

fn at(w: &World, name: &str) -> Option<serde_json::Value> {
    w.state().get(name).and_then(|p| p.get("at").cloned())
}

fn prop(w: &World, name: &str, p: &str) -> Option<serde_json::Value> {
    w.state().get(name).and_then(|e| e.get(p).cloned())
}

fn of<'a>(obs: &'a [Observation], sensor: &str) -> Vec<&'a Observation> {
    obs.iter().filter(|o| o.sensor == sensor).collect()
}

fn props(pairs: &[(&str, Value)]) -> dps::body::Props<Value> {
    pairs
        .iter()
        .map(|(k, v)| (dps::body::Name::from(*k), v.clone()))
        .collect()
}

#[test]
fn initial_perception_matches_the_contract() {
    let mut w = world(EXP2);
    let obs = w.perceive().unwrap();
    let sensors: Vec<&str> = obs.iter().map(|o| o.sensor.as_str()).collect();
    assert_eq!(sensors, ["visual", "visual", "proprioception"]);
    assert_eq!(
        obs[0].props,
        props(&[
            ("colour", Value::Sym("red".into())),
            ("shape", Value::Sym("cube".into())),
            ("x", Value::Int(1)),
            ("y", Value::Int(3)),
        ])
    );
    assert!(!obs[0].body);
    assert_eq!(
        obs[2].props,
        props(&[
            ("x", Value::Int(0)),
            ("y", Value::Int(0)),
            ("grip", Value::Float(0.0))
        ])
    );
    assert!(obs[2].body);
}

#[test]
fn spec_has_ranged_actions_and_property_ranges() {
    let w = world(EXP2);
    let names: Vec<&str> = w.spec().actions.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["reach", "grasp", "release"]);
    let reach = w.spec().action("reach").unwrap();
    assert_eq!(reach.params[0].name, "x");
    assert_eq!(
        reach.params[0].kind,
        dps::body::ParamKind::Int { min: 0, max: 4 }
    );
    assert_eq!(w.spec().range("visual", "x"), Some((0.0, 4.0)));
    assert_eq!(w.spec().range("proprioception", "grip"), Some((0.0, 1.0)));
}

#[test]
fn reach_touches_and_reach_while_holding_carries_the_object() {
    let mut w = world(EXP2);
    act(&mut w, "reach 1 3");
    let obs = w.perceive().unwrap();
    let touch = of(&obs, "touch");
    assert_eq!(touch.len(), 1);
    assert_eq!(
        touch[0].props,
        props(&[
            ("feel", Value::Sym("hard".into())),
            ("holding", Value::Bool(false))
        ])
    );
    assert!(!touch[0].body);
    act(&mut w, "grasp");
    assert_eq!(prop(&w, "cube", "held"), Some(serde_json::json!(true)));
    act(&mut w, "reach 4 4");
    assert_eq!(at(&w, "cube"), Some(serde_json::json!([4, 4])));
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([4, 4])));
    let obs = w.perceive().unwrap();
    assert_eq!(
        of(&obs, "touch")[0].get("holding"),
        Some(&Value::Bool(true))
    );
}

#[test]
fn reach_without_holding_leaves_objects_where_they_are() {
    let mut w = world(EXP2);
    act(&mut w, "reach 1 3");
    act(&mut w, "reach 2 2");
    assert_eq!(at(&w, "cube"), Some(serde_json::json!([1, 3])));
}

#[test]
fn grasp_on_the_hole_makes_a_fist_and_holds_nothing() {
    let mut w = world(EXP2);
    act(&mut w, "reach 3 1");
    // The hole is not touchable: no touch over it.
    assert!(of(&w.perceive().unwrap(), "touch").is_empty());
    act(&mut w, "grasp");
    assert_eq!(prop(&w, "hand", "grip"), Some(serde_json::json!(1.0)));
    assert_eq!(prop(&w, "hole", "held"), Some(serde_json::json!(false)));
    assert_eq!(prop(&w, "cube", "held"), Some(serde_json::json!(false)));
    // A fist moves nothing.
    act(&mut w, "reach 0 0");
    assert_eq!(at(&w, "hole"), Some(serde_json::json!([3, 1])));
}

#[test]
fn grasp_in_an_empty_cell_closes_the_hand_only() {
    let mut w = world(EXP2);
    act(&mut w, "grasp");
    let obs = w.perceive().unwrap();
    assert_eq!(
        of(&obs, "proprioception")[0].get("grip"),
        Some(&Value::Float(1.0))
    );
    assert_eq!(prop(&w, "cube", "held"), Some(serde_json::json!(false)));
}

#[test]
fn release_over_the_hole_makes_the_cube_vanish() {
    let mut w = world(EXP2);
    for a in ["reach 1 3", "grasp", "reach 3 1", "release"] {
        act(&mut w, a);
    }
    assert!(!w.state().contains_key("cube"));
    let obs = w.perceive().unwrap();
    assert_eq!(of(&obs, "visual").len(), 1);
    assert_eq!(
        of(&obs, "visual")[0].get("colour"),
        Some(&Value::Sym("green".into()))
    );
    assert!(of(&obs, "touch").is_empty());
    assert_eq!(
        of(&obs, "proprioception")[0].get("grip"),
        Some(&Value::Float(0.0))
    );
    // The stage condition of Experiment 2 now holds.
    let s = load_str(
        "t.dps",
        &format!("{EXP2}\nexperiment {{ stage play {{ until gone(cube); at most 100 }} }}"),
    )
    .unwrap();
    let mut w2 = World::new(&s, 0);
    let until = s.stages[0].until.clone().unwrap();
    assert!(!w2.holds(&until));
    for a in ["reach 1 3", "grasp", "reach 3 1", "release"] {
        act(&mut w2, a);
    }
    assert!(w2.holds(&until));
}

#[test]
fn release_elsewhere_drops_the_object_in_the_hands_cell() {
    let mut w = world(EXP2);
    for a in ["reach 1 3", "grasp", "reach 2 2", "release"] {
        act(&mut w, a);
    }
    assert_eq!(at(&w, "cube"), Some(serde_json::json!([2, 2])));
    assert_eq!(prop(&w, "cube", "held"), Some(serde_json::json!(false)));
    let obs = w.perceive().unwrap();
    assert_eq!(
        of(&obs, "touch")[0].props,
        props(&[
            ("feel", Value::Sym("hard".into())),
            ("holding", Value::Bool(false))
        ])
    );
    // Released, it stays when the hand leaves.
    act(&mut w, "reach 0 0");
    assert_eq!(at(&w, "cube"), Some(serde_json::json!([2, 2])));
}

#[test]
fn a_ball_over_a_cube_shaped_hole_does_not_fall_in() {
    let mut w = world(&EXP2.replace(
        "colour: red, shape: cube, feel: hard",
        "colour: red, shape: ball, feel: soft",
    ));
    for a in ["reach 1 3", "grasp", "reach 3 1", "release"] {
        act(&mut w, a);
    }
    assert_eq!(at(&w, "cube"), Some(serde_json::json!([3, 1])));
}

#[test]
fn a_stack_of_two_grasps_the_top_one() {
    let src = r#"
use std::grid
use std::senses
body hand { at: (0, 0) }
object lower { colour: red, shape: cube, feel: hard, at: (2, 2) }
object upper { colour: blue, shape: ball, feel: soft, at: (2, 2) }
"#;
    let mut w = world(src);
    act(&mut w, "reach 2 2");
    // Only the top of the tower is touched: the hand is on it.
    let obs = w.perceive().unwrap();
    let touched = of(&obs, "touch");
    assert_eq!(touched.len(), 1, "{touched:?}");
    assert_eq!(touched[0].get("feel"), Some(&Value::Sym("soft".into())));
    act(&mut w, "grasp");
    assert_eq!(prop(&w, "upper", "held"), Some(serde_json::json!(true)));
    assert_eq!(prop(&w, "lower", "held"), Some(serde_json::json!(false)));
    act(&mut w, "reach 0 1");
    assert_eq!(at(&w, "upper"), Some(serde_json::json!([0, 1])));
    assert_eq!(at(&w, "lower"), Some(serde_json::json!([2, 2])));
    // Put it back: now `top` arrived last again; take it off, `bottom` is the top.
    act(&mut w, "release");
    act(&mut w, "reach 2 2");
    let obs = w.perceive().unwrap();
    let touched = of(&obs, "touch");
    assert_eq!(touched.len(), 1, "{touched:?}");
    assert_eq!(touched[0].get("feel"), Some(&Value::Sym("hard".into())));
    act(&mut w, "grasp");
    assert_eq!(prop(&w, "lower", "held"), Some(serde_json::json!(true)));
}

#[test]
fn the_top_is_the_last_to_arrive() {
    let mut w = world(EXP2);
    // Drop the cube on the cell of a second cube: it is on top.
    for a in ["reach 1 3", "grasp", "reach 2 2", "release", "reach 1 3"] {
        act(&mut w, a);
    }
    w.apply(&StageOp::ResetEntity("hand".into())).unwrap();
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([0, 0])));
    assert_eq!(at(&w, "cube"), Some(serde_json::json!([2, 2])));
}

#[test]
fn grasping_while_holding_changes_nothing_but_grip() {
    let mut w = world(
        r#"
use std::grid
use std::senses
body hand { at: (2, 2) }
object a { colour: red, shape: cube, feel: hard, at: (2, 2) }
object b { colour: blue, shape: cube, feel: hard, at: (3, 3) }
"#,
    );
    act(&mut w, "grasp");
    act(&mut w, "reach 3 3");
    act(&mut w, "grasp");
    assert_eq!(prop(&w, "a", "held"), Some(serde_json::json!(true)));
    assert_eq!(prop(&w, "b", "held"), Some(serde_json::json!(false)));
    assert_eq!(prop(&w, "hand", "grip"), Some(serde_json::json!(1.0)));
}

#[test]
fn press_and_squish_emit_the_same_press_observation_once() {
    let s = load(std::path::Path::new("scenarios/experiment-1b.dps")).unwrap();
    let mut w = World::new(&s, 0);
    let names: Vec<&str> = w.spec().actions.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["press", "squish"]);
    for a in ["press", "squish"] {
        act(&mut w, a);
        let obs = w.perceive().unwrap();
        let press = of(&obs, "press");
        assert_eq!(press.len(), 1);
        assert_eq!(
            press[0].props,
            props(&[
                ("colour", Value::Sym("red".into())),
                ("shape", Value::Sym("cube".into()))
            ])
        );
        assert_eq!(obs.last().map(|o| o.sensor.as_str()), Some("press"));
        // Only in the perception right after the action.
        assert!(of(&w.perceive().unwrap(), "press").is_empty());
    }
}

#[test]
fn stage_ops_add_remove_and_reset() {
    let mut w = world(EXP2);
    let s = load(std::path::Path::new(
        "scenarios/experiment-1a-blue-ball.dps",
    ))
    .unwrap();
    let StageOp::Add(novel) = &s.stages[1].on_start[0] else {
        panic!("the test stage adds novel first")
    };
    w.apply(&StageOp::Add(novel.clone())).unwrap();
    assert_eq!(prop(&w, "novel", "colour"), Some(serde_json::json!("blue")));
    assert_eq!(of(&w.perceive().unwrap(), "visual").len(), 3);
    w.apply(&StageOp::Remove("novel".into())).unwrap();
    assert_eq!(of(&w.perceive().unwrap(), "visual").len(), 2);
    for a in ["reach 1 3", "grasp", "reach 3 1", "release"] {
        act(&mut w, a);
    }
    assert!(!w.state().contains_key("cube"));
    w.apply(&StageOp::ResetWorld).unwrap();
    assert_eq!(at(&w, "cube"), Some(serde_json::json!([1, 3])));
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([0, 0])));
    assert_eq!(prop(&w, "hand", "grip"), Some(serde_json::json!(0.0)));
}

#[test]
fn invalid_calls_are_refused_before_they_reach_the_rules() {
    let mut w = world(EXP2);
    let spec = w.spec().clone();
    let e = parse_action(&spec, "reach 5 0").unwrap_err();
    assert_eq!(e.code, "dps::simulate::out_of_range");
    let e = parse_action(&spec, "reach 1").unwrap_err();
    assert_eq!(e.code, "dps::simulate::arity");
    let e = parse_action(&spec, "grap").unwrap_err();
    assert_eq!(e.help.as_deref(), Some("did you mean `grasp`?"));
    assert!(
        w.act(&ActionCall::new(
            "reach",
            vec![Value::Int(-1), Value::Int(0)]
        ))
        .is_err()
    );
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([0, 0])));
}

#[test]
fn two_rules_setting_one_property_differently_are_a_conflict() {
    let src =
        format!("{EXP2}\nrule stubborn: on grasp when body b, b.grip == 0.0 => set b.grip = 0.5\n");
    let mut w = world(&src);
    let e = w.act(&ActionCall::new("grasp", vec![])).unwrap_err();
    let inner = miette::Diagnostic::diagnostic_source(&e).expect("the conflict diagnostic is kept");
    assert_eq!(
        inner.code().map(|c| c.to_string()).as_deref(),
        Some("dps::world::rule_conflict")
    );
    let msg = inner.to_string();
    assert!(
        msg.contains("`grasp_closes`") && msg.contains("`stubborn`"),
        "{msg}"
    );
    assert_eq!(e.message, "the world could not carry out `grasp`");
    // One span per rule: grasp_closes is in std::grid, so its span is a related note there.
    let here = inner.labels().map(|l| l.count()).unwrap_or(0);
    let related: usize = inner
        .related()
        .map(|r| r.map(|d| d.labels().map(|l| l.count()).unwrap_or(0)).sum())
        .unwrap_or(0);
    assert_eq!(here + related, 2);
    // Nothing was applied.
    assert_eq!(prop(&w, "hand", "grip"), Some(serde_json::json!(0.0)));
    // Without a condition, the checker sees the conflict before anything runs.
    let d = load_str(
        "t.dps",
        &format!("{EXP2}\nrule stubborn: on grasp when body b => set b.grip = 0.5\n"),
    )
    .unwrap_err();
    assert_eq!(d.codes(), ["dps::check::rule_conflict"]);
    // Agreeing rules are fine.
    let mut w = world(&format!(
        "{EXP2}\nrule agree: on grasp when body b => set b.grip = 1.0\n"
    ));
    assert!(w.act(&ActionCall::new("grasp", vec![])).is_ok());
}

#[test]
fn noise_is_seeded_and_deterministic() {
    let s = load(std::path::Path::new("scenarios/experiment-2-icub.dps")).unwrap();
    let mut a = World::new(&s, 7);
    let mut b = World::new(&s, 7);
    let mut c = World::new(&s, 8);
    let (pa, pb, pc) = (
        a.perceive().unwrap(),
        b.perceive().unwrap(),
        c.perceive().unwrap(),
    );
    assert_eq!(pa, pb);
    assert_ne!(pa, pc);
    for o in &pa {
        for v in o.props.values() {
            if let Some(x) = v.as_f64() {
                assert!((0.0..=100.0).contains(&x), "{o}");
            }
        }
    }
    // The hue of the red ball (1.1) stays within a few noise deviations.
    let hue = pa[0].get("hue").and_then(Value::as_f64).unwrap();
    assert!((hue - 1.1).abs() < 8.0, "{hue}");
}

#[test]
fn icub_reach_aims_by_gaze_coordinates() {
    let s = load(std::path::Path::new("scenarios/experiment-2-icub.dps")).unwrap();
    let mut w = World::new(&s, 0);
    let reach = w.spec().action("reach").unwrap();
    let names: Vec<&str> = reach.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["gaze_x", "gaze_y"]);
    act(&mut w, "reach 25 75");
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([1, 3])));
    act(&mut w, "grasp");
    act(&mut w, "reach 75 25");
    act(&mut w, "release");
    assert!(!w.state().contains_key("ball"));
}

#[test]
fn stage_conditions_may_bind_entities() {
    let s = load_str(
        "t.dps",
        &format!("{EXP2}\nexperiment {{ stage s {{ until object o, o.held; at most 3 }} stage t {{ until no object o where o.colour == red; at most 3 }} }}"),
    )
    .unwrap();
    let held = s.stages[0].until.clone().unwrap();
    let no_red = s.stages[1].until.clone().unwrap();
    let mut w = World::new(&s, 0);
    assert!(!w.holds(&held) && !w.holds(&no_red));
    act(&mut w, "reach 1 3");
    act(&mut w, "grasp");
    assert!(w.holds(&held) && !w.holds(&no_red));
    act(&mut w, "reach 3 1");
    act(&mut w, "release");
    assert!(!w.holds(&held) && w.holds(&no_red));
}

#[test]
fn expressions_compute_as_documented() {
    let src = r#"
use std::grid
property n: int = 0
property f: float = 0.0
body hand { at: (2, 2) }
action go(v: int 0..9)
rule ints: on go when body b => set b.n = v * 3 - 1 + min(v, 2) + abs(0 - 4)
rule floats: on go when body b => set b.f = v / 4 + round(2.5) + max(0.5, v)
rule moves: on go when body b, v > 4 or v == 0 => set b.at = (b.at.x + 1, round(v / 3))
"#;
    let mut w = world(src);
    act(&mut w, "go 5");
    // 5 * 3 - 1 + 2 + 4 = 20; 5 / 4 + 3 + 5 = 9.25 (round half away from zero).
    assert_eq!(prop(&w, "hand", "n"), Some(serde_json::json!(20)));
    assert_eq!(prop(&w, "hand", "f"), Some(serde_json::json!(9.25)));
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([3, 2])));
    act(&mut w, "go 1");
    assert_eq!(prop(&w, "hand", "n"), Some(serde_json::json!(7)));
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([3, 2])));
}

#[test]
fn state_is_entity_name_to_properties_with_positions_as_pairs() {
    let w = world(EXP2);
    let state = w.state();
    let names: Vec<&str> = state.keys().map(String::as_str).collect();
    assert_eq!(names, ["cube", "hand", "hole"]);
    assert_eq!(state["cube"]["at"], serde_json::json!([1, 3]));
    assert_eq!(state["cube"]["colour"], serde_json::json!("red"));
    assert_eq!(state["hole"]["graspable"], serde_json::json!(false));
    assert_eq!(state["hand"]["grip"], serde_json::json!(0.0));
    let text = w.render();
    assert!(text.starts_with("H . . . .\n. . . h .\n"), "{text}");
    assert!(
        text.contains("legend: H hand (body), c cube, h hole\n"),
        "{text}"
    );
}

mod random_play {
    use super::*;
    use proptest::prelude::*;

    fn call(spec: &dps::body::BodySpec, pick: (usize, i64, i64)) -> ActionCall {
        let a = &spec.actions[pick.0 % spec.actions.len()];
        let args = a
            .params
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let raw = if i == 0 { pick.1 } else { pick.2 };
                match &p.kind {
                    dps::body::ParamKind::Int { min, max } => {
                        Value::Int(min + raw.rem_euclid(max - min + 1))
                    }
                    dps::body::ParamKind::Float { min, max } => {
                        Value::Float(min + (raw.rem_euclid(101) as f64 / 100.0) * (max - min))
                    }
                    _ => unreachable!("the paper's actions have numeric parameters only"),
                }
            })
            .collect();
        ActionCall::new(a.name.clone(), args)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, .. ProptestConfig::default() })]

        /// Whatever the agent does, the paper's rules never conflict, and: at most one object is
        /// held, it is in the hand's cell, the grip is 0 or 1, and a vanished object stays gone.
        #[test]
        fn the_grid_rules_keep_their_invariants(
            file in prop::sample::select(vec!["experiment-2-sim", "experiment-2-icub", "experiment-1b", "experiment-1a-identical"]),
            picks in prop::collection::vec((0..5usize, 0..100i64, 0..100i64), 1..40),
        ) {
            let s = load(std::path::Path::new(&format!("scenarios/{file}.dps"))).unwrap();
            let mut w = World::new(&s, 1);
            let mut gone: Vec<String> = Vec::new();
            for pick in picks {
                let c = call(&w.spec().clone(), pick);
                prop_assert!(w.act(&c).is_ok(), "{c}");
                let state = w.state();
                let hand = &state["hand"];
                let held: Vec<&String> = state.iter().filter(|(_, p)| p.get("held") == Some(&serde_json::json!(true))).map(|(n, _)| n).collect();
                prop_assert!(held.len() <= 1, "{held:?}");
                for h in held {
                    prop_assert_eq!(&state[h]["at"], &hand["at"]);
                }
                let grip = hand["grip"].as_f64().unwrap();
                prop_assert!(grip == 0.0 || grip == 1.0);
                for g in &gone {
                    prop_assert!(!state.contains_key(g));
                }
                for e in &s.world.entities {
                    if !state.contains_key(&e.name) && !gone.contains(&e.name) {
                        gone.push(e.name.clone());
                    }
                }
                // Observations: one visual (or colour) per present object.
                let obs = w.perceive().unwrap();
                let objects = state.len() - 1;
                let seen = obs.iter().filter(|o| o.sensor == "visual" || o.sensor == "colour").count();
                prop_assert_eq!(seen, objects);
            }
        }
    }
}

#[test]
fn emitted_observations_report_the_world_before_the_step() {
    let src = r#"
use std::grid
body hand { at: (1, 1) }
action look
rule look_moves: on look when body b => set b.at = (2, 2)
rule look_reports: on look when body b => emit seen { x: b.at.x, y: b.at.y }
"#;
    let mut w = world(src);
    act(&mut w, "look");
    let obs = w.perceive().unwrap();
    let seen = of(&obs, "seen");
    assert_eq!(
        seen[0].props,
        props(&[("x", Value::Int(1)), ("y", Value::Int(1))])
    );
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([2, 2])));
}

#[test]
fn matches_keep_entity_order_with_cell_lookups_and_early_tests() {
    // Pairs of objects sharing a cell, the first red, the second not held, and nothing held at
    // all: binders read the cell index and the tests run early, but the observations come in
    // entity order of the first binder, then of the second, as written.
    let mut w = world(
        r#"
use std::grid
use std::senses
body hand { at: (0, 0) }
object r1 { colour: red, shape: cube, at: (1, 1) }
object b1 { colour: blue, shape: cube, at: (1, 1) }
object r2 { colour: red, shape: ball, at: (2, 2) }
object g { colour: green, shape: cube, at: (2, 2) }
object b2 { colour: blue, shape: ball, at: (1, 1) }
sensor pair for object o, object p at o.at, o.colour == red, not p.held, no object q where q.held { a: o.shape, b: p.colour }
"#,
    );
    let pairs = |w: &mut World| -> Vec<(String, String)> {
        let obs = w.perceive().unwrap_or_else(|e| panic!("{e}"));
        of(&obs, "pair")
            .iter()
            .map(|o| {
                let text = |k: &str| o.get(k).map(ToString::to_string).unwrap_or_default();
                (text("a"), text("b"))
            })
            .collect()
    };
    let want = |v: &[(&str, &str)]| -> Vec<(String, String)> {
        v.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    };
    assert_eq!(
        pairs(&mut w),
        want(&[
            ("cube", "red"),
            ("cube", "blue"),
            ("cube", "blue"),
            ("ball", "red"),
            ("ball", "green"),
        ])
    );
    // Removed entities leave the cell; a held one is not a `p`, and then nothing matches.
    w.apply(&StageOp::Remove("b1".into()))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        pairs(&mut w),
        want(&[
            ("cube", "red"),
            ("cube", "blue"),
            ("ball", "red"),
            ("ball", "green")
        ])
    );
    act(&mut w, "reach 2 2");
    act(&mut w, "grasp");
    assert!(pairs(&mut w).is_empty());
}

/// A pushing world: the hand moves one cell and pushes the crate in front of it.
const PUSH: &str = r#"
use std::entities
use std::senses
grid 3 x 1
body hand { at: (0, 0) }
object crate { colour: brown, shape: cube, at: (1, 0) }
action push
rule push_moves_hand: on push when body b => set b.at = (b.at.x + 1, b.at.y)
rule push_moves_crate: on push when body b, object o at (b.at.x + 1, b.at.y)
  => set o.at = (o.at.x + 1, o.at.y)
"#;

#[test]
fn an_effect_off_the_grid_blocks_the_action_and_changes_nothing() {
    let mut w = world(PUSH);
    let push = ActionCall::new("push", vec![]);
    // The first push fits: the crate goes to the last cell, the hand follows.
    assert_eq!(w.act(&push).unwrap(), dps::body::Performed::Done);
    assert_eq!(at(&w, "crate"), Some(serde_json::json!([2, 0])));
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([1, 0])));
    let before = w.state();
    let seen = w.perceive().unwrap();
    // The second would push the crate off the grid: blocked, the hand does not move either.
    match w.act(&push).unwrap() {
        dps::body::Performed::Refused(why) => {
            assert!(why.contains("blocked"), "{why}");
            assert!(why.contains("`crate` to `(3, 0)`"), "{why}");
        }
        other => panic!("expected a blocked push, got {other:?}"),
    }
    assert_eq!(w.state(), before);
    assert_eq!(
        w.perceive().unwrap(),
        seen,
        "the agent perceives the world unchanged"
    );
    // `perform` says the same, with the rule's span.
    match w.perform(&push).unwrap() {
        dps::world::Outcome::Blocked(p) => {
            assert_eq!(p.code, "dps::world::blocked");
            assert!(p.span().is_some());
        }
        dps::world::Outcome::Done => panic!("pushing off the grid went through"),
    }
}

#[test]
fn rules_read_the_grid_and_a_guarded_push_is_never_blocked() {
    let guarded = PUSH
        .replace(
            "on push when body b =>",
            "on push when body b, inside(b.at.x + 2, b.at.y) =>",
        )
        .replace(
            "object o at (b.at.x + 1, b.at.y)\n",
            "object o at (b.at.x + 1, b.at.y), inside((o.at.x + 1, o.at.y))\n",
        );
    let mut w = world(&guarded);
    let push = ActionCall::new("push", vec![]);
    assert_eq!(w.act(&push).unwrap(), dps::body::Performed::Done);
    // Now neither rule fires: the push does nothing, and is not blocked.
    assert_eq!(w.act(&push).unwrap(), dps::body::Performed::Done);
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([1, 0])));
    assert_eq!(at(&w, "crate"), Some(serde_json::json!([2, 0])));
    // `grid.width` and `grid.height` are the declared sides.
    let corner = "use std::entities\ngrid 4 x 3\nbody hand { at: (0, 0) }\naction corner\n\
                  rule r: on corner when body b => set b.at = (grid.width - 1, grid.height - 1)";
    let mut w = world(corner);
    act(&mut w, "corner");
    assert_eq!(at(&w, "hand"), Some(serde_json::json!([3, 2])));
}

#[test]
fn the_map_has_a_legend_and_entities_show_only_their_properties() {
    let src = r#"
use std::grid
use std::senses
property lidded: bool = false
property stored: bool = false
rule store: on release when object o, o.held, object b at o.at, b.lidded => set o.stored = true
body hand { at: (0, 0) }
object ball { colour: red, shape: ball, at: (1, 1) }
object box { colour: brown, shape: box, at: (2, 1), lidded: true, graspable: false }
"#;
    let mut w = world(src);
    let text = w.render();
    let lines: Vec<&str> = text.lines().collect();
    // `ball` and `box` both begin with `b`: the box takes the next letter of its name.
    assert_eq!(lines[1], ". b o . .", "{text}");
    assert_eq!(lines[5], "legend: H hand (body), b ball, o box", "{text}");
    // The hand has its cell and its grip (the rules set it), not the objects' properties.
    assert_eq!(lines[6], "body hand { at: (0, 0), grip: 0.0 }", "{text}");
    assert_eq!(
        lines[7], "object ball { at: (1, 1), colour: red, shape: ball }",
        "{text}"
    );
    assert_eq!(
        lines[8],
        "object box { at: (2, 1), colour: brown, graspable: false, lidded: true, shape: box }",
        "{text}"
    );
    // What a rule changed shows up.
    for a in ["reach 1 1", "grasp", "reach 2 1", "release"] {
        act(&mut w, a);
    }
    let text = w.render();
    assert!(
        text.contains("object ball { at: (2, 1), colour: red, shape: ball, stored: true }"),
        "{text}"
    );
}
