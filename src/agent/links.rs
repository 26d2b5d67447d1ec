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
use crate::body::{Observation, Value};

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

/// `links: along`: what `t`'s action took along to where the body ended is, in `after`, where
/// the body is then, like it in every property but its place. What it took along is a percept
/// of `post(t)` at the body's place there, of a sensor one of `t`'s effects moved (a change of
/// place only), that `pre(t)` did not have: the red cube a carrying reach brought to the hole.
/// So the reach learned carrying the cube does not follow a grasp of another toy that feels
/// the same (`felt` compares only percepts without a place). A schema whose body or whose
/// `after` has no place asks nothing.
pub(crate) fn carried_along(
    m: &Matcher,
    location: &BTreeSet<String>,
    t: &Schema,
    after: &[Observation],
) -> bool {
    let at = |props: &dyn Fn(&str) -> Option<Value>| -> Option<Vec<(String, Value)>> {
        let mut place = Vec::new();
        for k in location {
            place.push((k.clone(), props(k)?));
        }
        Some(place)
    };
    let val = |p: &Pattern, k: &str| match p.props.get(k) {
        Some(Term::Val(v)) => Some(v.clone()),
        _ => None,
    };
    // Where t's body ended, and where it is in `after`.
    let Some(ended) = t
        .post
        .iter()
        .filter(|p| p.body)
        .find_map(|p| at(&|k| val(p, k)))
    else {
        return true;
    };
    let Some(now) = after
        .iter()
        .filter(|o| o.body)
        .find_map(|o| at(&|k| o.props.get(k).cloned()))
    else {
        return true;
    };
    let here = |p: &Pattern, place: &[(String, Value)]| {
        place.iter().all(|(k, v)| matches!(p.props.get(k.as_str()), Some(Term::Val(w)) if m.same(&p.sensor, k, w, v)))
    };
    // Had before (≅, as a re-perception within the noise is no change).
    let had = |p: &Pattern| {
        t.pre.contains(p)
            || p.instantiate(&Binding::default()).is_some_and(|o| {
                t.pre.iter().any(|q| {
                    q.instantiate(&Binding::default())
                        .is_some_and(|was| m.alike(&o, &was))
                })
            })
    };
    // Something of that sensor moved there (an effect that is a change of place only).
    let moved = |sensor: &str| {
        t.effects.iter().any(|e| {
            !e.body
                && e.sensor == sensor
                && !e.props.is_empty()
                && e.props.keys().all(|k| location.contains(k.as_str()))
                && here(e, &ended)
        })
    };
    t.post
        .iter()
        .filter(|p| {
            !p.body && here(p, &ended) && moved(&p.sensor) && !had(p)
        })
        .all(|c| {
            after.iter().any(|o| {
                !o.body
                    && o.sensor == c.sensor
                    && now.iter().all(|(k, v)| o.props.get(k.as_str()).is_some_and(|w| m.same(&o.sensor, k, w, v)))
                    && c.props.iter().all(|(k, want)| {
                        location.contains(k.as_str())
                            || matches!(want, Term::Val(w) if o.props.get(k.as_str()).is_some_and(|v| m.same(&o.sensor, k, v, w)))
                    })
            })
        })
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

    fn seen(colour: &str, x: i64, y: i64) -> Pattern {
        let mut p = obs("visual", false, &[("x", x), ("y", y)]);
        p.props
            .insert("colour".into(), Term::Val(Value::Sym(colour.into())));
        p
    }

    #[test]
    fn a_carrying_reach_follows_only_a_grasp_of_what_it_carried() {
        let m = Matcher::default();
        let location: BTreeSet<String> = ["x", "y"].iter().map(|s| s.to_string()).collect();
        let hole = seen("green", 3, 1);
        // reach 3 1 learned carrying the red cube from (1, 3): its preconditions are the
        // hole and a closed hand; the cube came along (an effect that is a change of place).
        let carry = schema(
            "reach",
            vec![hole.clone(), obs("hand", true, &[("grip", 1)])],
            vec![
                hole.clone(),
                seen("red", 3, 1),
                obs("hand", true, &[("x", 3), ("y", 1), ("grip", 1)]),
            ],
            vec![
                obs("visual", false, &[("x", 3), ("y", 1)]),
                obs("hand", true, &[("x", 3), ("y", 1)]),
            ],
        );
        let state = |toy: &str, at: (i64, i64), hand: (i64, i64)| -> Vec<Observation> {
            [
                hole.clone(),
                seen(toy, at.0, at.1),
                obs("hand", true, &[("x", hand.0), ("y", hand.1), ("grip", 1)]),
            ]
            .iter()
            .filter_map(|p| p.instantiate(&Binding::default()))
            .collect()
        };
        // After grasping the red cube at (1, 3): it is where the hand is.
        assert!(carried_along(
            &m,
            &location,
            &carry,
            &state("red", (1, 3), (1, 3))
        ));
        // After grasping a yellow cylinder at (4, 3), the red cube being elsewhere: no.
        assert!(!carried_along(
            &m,
            &location,
            &carry,
            &state("yellow", (4, 3), (4, 3))
        ));
        // A red thing somewhere, but not in the hand: no.
        assert!(!carried_along(
            &m,
            &location,
            &carry,
            &state("red", (1, 3), (4, 3))
        ));
        // A schema that moved nothing along (the hole was there before) asks nothing.
        let reach_hole = schema(
            "reach",
            vec![hole.clone(), obs("hand", true, &[("grip", 0)])],
            vec![
                hole.clone(),
                obs("hand", true, &[("x", 3), ("y", 1), ("grip", 0)]),
            ],
            vec![obs("hand", true, &[("x", 3), ("y", 1)])],
        );
        assert!(carried_along(
            &m,
            &location,
            &reach_hole,
            &state("yellow", (4, 3), (4, 3))
        ));
        // A press that turned a switch on where the hand is changed a property, not a place:
        // nothing was carried, so nothing is asked.
        let mut on = seen("yellow", 1, 2);
        on.props
            .insert("active".into(), Term::Val(Value::Bool(true)));
        let mut off = on.clone();
        off.props
            .insert("active".into(), Term::Val(Value::Bool(false)));
        let press = schema(
            "press",
            vec![off, obs("hand", true, &[("x", 1), ("y", 2)])],
            vec![on.clone(), obs("hand", true, &[("x", 1), ("y", 2)])],
            vec![{
                let mut e = on.clone();
                e.props.retain(|k, _| k == "active");
                e
            }],
        );
        assert!(carried_along(
            &m,
            &location,
            &press,
            &state("red", (4, 3), (4, 3))
        ));
    }
}
