//! When one schema *enables* another (`links: enable`, docs/model.md "Chains").
//!
//! Section 2.2 links schemas whose postconditions match the next one's preconditions. Read
//! literally, that links every reach to every other reach (the world after any reach satisfies
//! the next reach's conditions), and such chains do nothing a single schema does not. The
//! `enable` reading also asks that the first schema bring about a property value the second
//! requires: reach the cube → grasp (the hand is now where the grasp needs it), grasp → carry
//! (the grip), not reach → reach.

use std::collections::BTreeSet;

use super::schema::{Binding, Matcher, Pattern, Schema, Term};
use crate::body::Observation;

/// Whether `s` brings about some property value that `t`'s preconditions require: a value among
/// `s`'s effects (for a bootstrap schema, its predictions) that a pattern of `pre(t)` asks for.
pub(crate) fn enables(m: &Matcher, s: &Schema, t: &Schema) -> bool {
    let effects = if s.effects.is_empty() && s.pre.is_empty() {
        &s.post
    } else {
        &s.effects
    };
    t.pre.iter().any(|q| {
        q.props.iter().any(|(k, want)| {
            let Term::Val(want) = want else { return false };
            effects.iter().any(|p| {
                p.sensor == q.sensor
                    && p.body == q.body
                    && matches!(p.props.get(k), Some(Term::Val(v)) if m.same(&p.sensor, k, v, want))
            })
        })
    })
}

/// `links: felt`: what `t` was learned feeling through its action is felt in `after` (the state
/// the schema before it leads to): the percepts of `post(t)` without a place (no location
/// property) of a sensor whose reading `t`'s action did not change (none of its effects is of
/// that sensor), such as the touch of the block a carrying reach moved along.
pub(crate) fn felt(
    m: &Matcher,
    location: &BTreeSet<String>,
    t: &Schema,
    after: &[Observation],
) -> bool {
    let carried: Vec<Pattern> = t
        .post
        .iter()
        .filter(|p| {
            !p.body
                && !p.props.keys().any(|k| location.contains(k.as_str()))
                && !t.effects.iter().any(|e| e.sensor == p.sensor && !e.body)
        })
        .cloned()
        .collect();
    carried.is_empty() || m.satisfied(&carried, after, &Binding::default())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::schema::{ActionTemplate, Pattern, SchemaId};
    use crate::body::{Observation, Value};

    fn obs(sensor: &str, body: bool, props: &[(&str, i64)]) -> Pattern {
        Pattern::of(&Observation {
            sensor: sensor.into(),
            body,
            props: props
                .iter()
                .map(|(k, v)| (k.to_string().into(), Value::Int(*v)))
                .collect(),
        })
    }

    fn schema(
        action: &str,
        pre: Vec<Pattern>,
        post: Vec<Pattern>,
        effects: Vec<Pattern>,
    ) -> Schema {
        Schema {
            id: SchemaId(0),
            action: ActionTemplate {
                name: action.into(),
                args: vec![],
            },
            pre,
            post,
            activations: 0,
            successes: 0,
            last_run: 0,
            generalised: false,
            bootstrap: false,
            sources: vec![],
            focus: vec![],
            effects,
        }
    }

    #[test]
    fn a_reach_enables_a_grasp_there_but_not_another_reach() {
        let m = Matcher::default();
        let cube = obs("visual", false, &[("x", 1), ("y", 3)]);
        let ball = obs("visual", false, &[("x", 0), ("y", 4)]);
        // reach 0 4: the hand ends at (0, 4), grip unchanged.
        let reach_ball = schema(
            "reach",
            vec![ball.clone(), obs("hand", true, &[("grip", 0)])],
            vec![
                ball.clone(),
                obs("hand", true, &[("x", 0), ("y", 4), ("grip", 0)]),
            ],
            vec![obs("hand", true, &[("x", 0), ("y", 4)])],
        );
        // reach 1 3 needs the cube and an open hand: nothing reach 0 4 brought about.
        let reach_cube = schema(
            "reach",
            vec![cube.clone(), obs("hand", true, &[("grip", 0)])],
            vec![
                cube.clone(),
                obs("hand", true, &[("x", 1), ("y", 3), ("grip", 0)]),
            ],
            vec![obs("hand", true, &[("x", 1), ("y", 3)])],
        );
        // grasp at (0, 4) needs the hand there: reach 0 4 brought that about.
        let grasp_ball = schema(
            "grasp",
            vec![
                ball.clone(),
                obs("hand", true, &[("x", 0), ("y", 4), ("grip", 0)]),
            ],
            vec![ball, obs("hand", true, &[("x", 0), ("y", 4), ("grip", 1)])],
            vec![obs("hand", true, &[("grip", 1)])],
        );
        assert!(!enables(&m, &reach_ball, &reach_cube));
        assert!(enables(&m, &reach_ball, &grasp_ball));
        // The grasp changes the grip, which reach 1 3 requires to be 0: no.
        assert!(!enables(&m, &grasp_ball, &reach_cube));
    }

    fn touch(feel: &str, holding: bool) -> Observation {
        Observation {
            sensor: "touch".into(),
            body: false,
            props: [
                ("feel".into(), Value::Sym(feel.into())),
                ("holding".into(), Value::Bool(holding)),
            ]
            .into_iter()
            .collect(),
        }
    }

    #[test]
    fn a_carrying_reach_is_felt_only_after_grasping_what_it_carried() {
        let m = Matcher::default();
        let location: BTreeSet<String> = ["x", "y"].iter().map(|s| s.to_string()).collect();
        let hole = obs("visual", false, &[("x", 3), ("y", 1)]);
        let hand = obs("hand", true, &[("x", 3), ("y", 1), ("grip", 1)]);
        // reach 3 1 learned carrying the hard block: the touch did not change on the way.
        let carry = schema(
            "reach",
            vec![hole.clone(), obs("hand", true, &[("grip", 1)])],
            vec![
                hole.clone(),
                hand.clone(),
                Pattern::of(&touch("hard", true)),
            ],
            vec![
                obs("visual", false, &[("x", 3), ("y", 1)]),
                obs("hand", true, &[("x", 3), ("y", 1)]),
            ],
        );
        let state = |t: Observation| {
            vec![
                hole.instantiate(&Default::default()).unwrap(),
                hand.instantiate(&Default::default()).unwrap(),
                t,
            ]
        };
        assert!(felt(&m, &location, &carry, &state(touch("hard", true))));
        assert!(!felt(&m, &location, &carry, &state(touch("soft", true))));
        // A schema whose action changed the touch (a grasp) asks nothing of it.
        let grasp = schema(
            "grasp",
            vec![hole.clone()],
            vec![hole.clone(), Pattern::of(&touch("hard", true))],
            vec![Pattern::of(&touch("hard", true))],
        );
        assert!(felt(&m, &location, &grasp, &state(touch("soft", false))));
    }
}
