//! The planned aiming of a step (`Agent::targets_planned`, issue 9) against the definition
//! (`Agent::targets_general`): the same objects in the same order, and the same flag, for
//! every call, in worlds with and without a body position and with repeated objects.

use proptest::prelude::*;

use super::Agent;
use super::config::AgentConfig;
use super::reference::tests::obs;
use crate::body::{ActionCall, ActionSpec, BodySpec, Observation, ParamKind, ParamSpec, Value};

fn spec() -> BodySpec {
    let p = |n: &str| ParamSpec {
        name: n.into(),
        kind: ParamKind::Int { min: 0, max: 3 },
    };
    BodySpec {
        actions: vec![
            ActionSpec {
                name: "reach".into(),
                params: vec![p("x"), p("y")],
            },
            // Parameters out of name order, and one no object has.
            ActionSpec {
                name: "push".into(),
                params: vec![p("y"), p("x"), p("force")],
            },
            // A repeated name: the last one aims it, as a map of names would keep.
            ActionSpec {
                name: "poke".into(),
                params: vec![p("x"), p("x")],
            },
            ActionSpec {
                name: "grasp".into(),
                params: vec![],
            },
        ],
        ranges: vec![],
    }
}

fn an_obs() -> impl Strategy<Value = Observation> {
    prop_oneof![
        (0..2usize, 0..3i64, 0..3i64).prop_map(|(c, x, y)| obs(
            "visual",
            false,
            &[
                ("colour", Value::Sym(["red", "blue"][c].into())),
                ("x", Value::Int(x)),
                ("y", Value::Int(y))
            ]
        )),
        (0..3i64).prop_map(|x| obs("sound", false, &[("x", Value::Int(x))])),
        any::<bool>().prop_map(|h| obs("touch", false, &[("holding", Value::Bool(h))])),
        (0..3i64, 0..3i64).prop_map(|(x, y)| obs(
            "proprioception",
            true,
            &[("x", Value::Int(x)), ("y", Value::Int(y))]
        )),
    ]
}

fn a_call() -> impl Strategy<Value = ActionCall> {
    let int = || (0..3i64).prop_map(Value::Int);
    prop_oneof![
        (int(), int()).prop_map(|(x, y)| ActionCall::new("reach", vec![x, y])),
        (int(), int(), int()).prop_map(|(y, x, f)| ActionCall::new("push", vec![y, x, f])),
        (int(), int()).prop_map(|(a, b)| ActionCall::new("poke", vec![a, b])),
        Just(ActionCall::new("grasp", vec![])),
        // Not an action of the body, and one with too few arguments.
        Just(ActionCall::new("wave", vec![Value::Int(1)])),
        int().prop_map(|x| ActionCall::new("reach", vec![x])),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn planned_aiming_is_the_definition(
        ws in proptest::collection::vec(an_obs(), 0..8),
        calls in proptest::collection::vec(a_call(), 1..12),
    ) {
        let agent = Agent::new(AgentConfig::default(), spec());
        let scene = agent.scene(&ws);
        for call in &calls {
            let (fast, fl) = agent.targets_in(call, &scene);
            let (slow, sl) = agent.targets_general(call, &scene);
            let pos = |t: &[&Observation]| -> Vec<usize> {
                t.iter().map(|o| (*o as *const Observation as usize - ws.as_ptr() as usize) / std::mem::size_of::<Observation>()).collect()
            };
            prop_assert_eq!(pos(&fast), pos(&slow), "{}", call);
            prop_assert_eq!(fl, sl, "{}", call);
        }
    }
}

/// A noisy world's objects: numbers near a few places (some exactly at the tolerance's edge
/// of them), of a ranged sensor and of one without ranges, and a few that are no finite number.
fn a_noisy_obs() -> impl Strategy<Value = Observation> {
    let number = prop_oneof![
        (0..4i64, -12..=12i64).prop_map(|(c, d)| Value::Float(c as f64 * 10.0 + d as f64 * 0.25)),
        (0..4i64).prop_map(Value::Int),
        Just(Value::Float(f64::NAN)),
        Just(Value::Float(f64::INFINITY)),
        Just(Value::Sym("left".into())),
    ];
    (0..2usize, number.clone(), number)
        .prop_map(|(s, x, y)| obs(["colour", "sound"][s], false, &[("x", x), ("y", y)]))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn tolerant_aiming_by_lookup_is_the_scan(
        ws in proptest::collection::vec(a_noisy_obs(), 0..40),
        calls in proptest::collection::vec(
            (0..4i64, -12..=12i64, 0..4i64).prop_map(|(c, d, y)| ActionCall::new(
                "reach",
                vec![Value::Float(c as f64 * 10.0 + d as f64 * 0.25), Value::Int(y)],
            )),
            1..12,
        ),
    ) {
        // Tolerance 0.05 of a range 0..40 for the colour sensor: a reach of 2, exactly eight
        // steps of 0.25 away from a place.
        let mut spec = spec();
        for prop in ["x", "y"] {
            spec.ranges.push(crate::body::PropRange {
                sensor: "colour".into(),
                prop: prop.into(),
                min: 0.0,
                max: 40.0,
            });
        }
        let config = AgentConfig { tolerance: 0.05, ..AgentConfig::default() };
        let agent = Agent::new(config, spec);
        let scene = agent.scene(&ws);
        for call in &calls {
            let (got, _) = agent.targets_general(call, &scene);
            let want: Vec<&Observation> = ws
                .iter()
                .filter(|o| {
                    ["x", "y"].iter().zip(&call.args).all(|(k, v)| {
                        o.props.get(*k).is_some_and(|ov| agent.matcher.same(&o.sensor, k, ov, v))
                    })
                })
                .collect();
            prop_assert_eq!(got, want, "{}", call);
        }
    }
}

#[test]
fn a_reach_is_aimed_at_the_objects_of_its_cell_only() {
    let ws = vec![
        obs(
            "visual",
            false,
            &[("x", Value::Int(1)), ("y", Value::Int(2))],
        ),
        obs(
            "visual",
            false,
            &[("x", Value::Int(2)), ("y", Value::Int(1))],
        ),
        obs(
            "proprioception",
            true,
            &[("x", Value::Int(2)), ("y", Value::Int(1))],
        ),
    ];
    let agent = Agent::new(AgentConfig::default(), spec());
    let scene = agent.scene(&ws);
    let reach = ActionCall::new("reach", vec![Value::Int(1), Value::Int(2)]);
    let (t, located) = agent.targets_in(&reach, &scene);
    assert!(located);
    assert_eq!(t, vec![&ws[0]]);
    // push takes y first: `push 1 2 0` is aimed at x 2, y 1.
    let push = ActionCall::new("push", vec![Value::Int(1), Value::Int(2), Value::Int(0)]);
    assert_eq!(agent.targets_in(&push, &scene).0, vec![&ws[1]]);
    // grasp has no location: aimed where the hand is.
    let (t, located) = agent.targets_in(&ActionCall::new("grasp", vec![]), &scene);
    assert!(!located);
    assert_eq!(t, vec![&ws[1]]);
}
