//! The agent's assignment of patterns to distinct observations (`Matcher::bindings`,
//! `Matcher::satisfied`): the same answers as a plain depth-first search, without its
//! exponential backtracking over look-alike observations.

use std::collections::BTreeMap;

use dps::agent::schema::{Binding, Matcher, Pattern, Term};
use dps::body::{BodySpec, Observation, PropRange, Value};
use proptest::prelude::*;

/// The search `Matcher` used before it matched by bipartite assignment: every pattern tried
/// against every unused observation in order; a concrete pattern stops after one witness once
/// anything was found. Exponential, so only for small cases.
fn reference(
    m: &Matcher,
    pats: &[Pattern],
    ws: &[Observation],
    used: &mut [bool],
    b: &mut Binding,
    out: &mut Vec<Binding>,
    limit: usize,
) {
    if out.len() >= limit {
        return;
    }
    let Some((first, rest)) = pats.split_first() else {
        out.push(b.clone());
        return;
    };
    for i in 0..ws.len() {
        if used[i] {
            continue;
        }
        let saved = b.clone();
        if m.matches(first, &ws[i], b) {
            used[i] = true;
            reference(m, rest, ws, used, b, out, limit);
            used[i] = false;
            if first.is_concrete() && !out.is_empty() {
                *b = saved;
                return;
            }
        }
        *b = saved;
    }
}

fn reference_bindings(
    m: &Matcher,
    pats: &[Pattern],
    ws: &[Observation],
    start: &Binding,
    limit: usize,
) -> Vec<Binding> {
    let mut out = Vec::new();
    let mut b = start.clone();
    reference(
        m,
        pats,
        ws,
        &mut vec![false; ws.len()],
        &mut b,
        &mut out,
        limit,
    );
    out.sort();
    out.dedup();
    out
}

fn obs(sensor: &str, props: &[(&str, Value)]) -> Observation {
    Observation {
        sensor: sensor.into(),
        body: false,
        props: props
            .iter()
            .map(|(k, v)| (k.to_string().into(), v.clone()))
            .collect(),
    }
}

fn concrete(o: &Observation) -> Pattern {
    Pattern::of(o)
}

fn cube(x: i64, y: i64) -> Observation {
    obs(
        "visual",
        &[
            ("colour", Value::Sym("red".into())),
            ("x", Value::Int(x)),
            ("y", Value::Int(y)),
        ],
    )
}

#[test]
fn look_alike_objects_do_not_backtrack() {
    // 200 identical cubes in one cell, and a condition that needs 200 of them and one more
    // thing that is not there: a search over permutations would never finish.
    let m = Matcher::default();
    let ws: Vec<Observation> = (0..200).map(|_| cube(1, 1)).collect();
    let mut pats: Vec<Pattern> = ws.iter().map(concrete).collect();
    assert!(m.satisfied(&pats, &ws, &Binding::default()));
    assert_eq!(m.bindings(&pats, &ws, 1), vec![Binding::default()]);
    pats.push(concrete(&cube(2, 2)));
    assert!(!m.satisfied(&pats, &ws, &Binding::default()));
    assert!(m.bindings(&pats, &ws, 1).is_empty());
    // 201 cubes for 201 patterns of one cell: one too few in that cell.
    pats.pop();
    pats.push(concrete(&cube(1, 1)));
    assert!(!m.satisfied(&pats, &ws, &Binding::default()));
}

#[test]
fn a_variable_pattern_among_look_alikes() {
    // `visual { colour: red, x: $x, y: 1 }` plus 100 concrete cubes at (1, 1): the variable
    // pattern may take any cube, so $x is 1 (from the 100 at (1, 1), one being spare) or 3.
    // The limit counts every binding found, repeats included: 64 finds of $x = 1 come first.
    let m = Matcher::default();
    let mut ws: Vec<Observation> = (0..101).map(|_| cube(1, 1)).collect();
    ws.push(cube(3, 1));
    let mut pats: Vec<Pattern> = (0..100).map(|_| concrete(&cube(1, 1))).collect();
    let mut var = concrete(&cube(0, 1));
    var.props.insert(
        "x".into(),
        Term::Var {
            var: "x".into(),
            offset: 0,
        },
    );
    pats.insert(0, var);
    let want: Vec<Binding> = [1, 3]
        .iter()
        .map(|x| Binding(BTreeMap::from([("x".to_string(), Value::Int(*x))])))
        .collect();
    assert_eq!(m.bindings(&pats, &ws, 64), want[..1].to_vec());
    assert_eq!(m.bindings(&pats, &ws, 1000), want);
    // Only the cube at (3, 1) is left once 101 concrete ones need the (1, 1) cubes.
    pats.push(concrete(&cube(1, 1)));
    assert_eq!(m.bindings(&pats, &ws, 64), want[1..].to_vec());
}

fn value() -> impl Strategy<Value = Value> {
    prop_oneof![
        (0i64..3).prop_map(Value::Int),
        prop_oneof![Just("red"), Just("blue")].prop_map(|s| Value::Sym(s.into())),
    ]
}

fn observation() -> impl Strategy<Value = Observation> {
    (
        prop_oneof![Just("visual"), Just("touch")],
        value(),
        value(),
        proptest::option::of(value()),
    )
        .prop_map(|(s, a, b, c)| {
            let mut o = obs(s, &[("a", a), ("b", b)]);
            if let Some(c) = c {
                o.props.insert("c".into(), c);
            }
            o
        })
}

fn term() -> impl Strategy<Value = Term> {
    prop_oneof![
        3 => value().prop_map(Term::Val),
        1 => (prop_oneof![Just("x"), Just("y")], -1i64..2).prop_map(|(v, offset)| Term::Var {
            var: v.into(),
            offset,
        }),
    ]
}

fn pattern() -> impl Strategy<Value = Pattern> {
    (
        prop_oneof![Just("visual"), Just("touch")],
        proptest::option::of(term()),
        proptest::option::of(term()),
        proptest::option::of(term()),
    )
        .prop_map(|(s, a, b, c)| {
            let mut props = dps::body::Props::new();
            for (k, t) in [("a", a), ("b", b), ("c", c)] {
                if let Some(t) = t {
                    props.insert(k.into(), t);
                }
            }
            Pattern {
                sensor: s.into(),
                body: false,
                props,
            }
        })
}

fn matchers() -> Vec<Matcher> {
    let spec = BodySpec {
        actions: vec![],
        ranges: vec![PropRange {
            sensor: "visual".into(),
            prop: "a".into(),
            min: 0.0,
            max: 4.0,
        }],
    };
    vec![Matcher::default(), Matcher::new(&spec, 0.3)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn agrees_with_the_plain_search(
        ws in proptest::collection::vec(observation(), 0..7),
        pats in proptest::collection::vec(pattern(), 0..6),
        limit in prop_oneof![Just(0usize), Just(1), Just(2), Just(64)],
        bound in proptest::option::of(value()),
    ) {
        for m in matchers() {
            let start = match &bound {
                Some(v) => Binding(BTreeMap::from([("x".to_string(), v.clone())])),
                None => Binding::default(),
            };
            let want = reference_bindings(&m, &pats, &ws, &Binding::default(), limit);
            prop_assert_eq!(m.bindings(&pats, &ws, limit), want);
            let sat = !reference_bindings(&m, &pats, &ws, &start, 1).is_empty();
            prop_assert_eq!(m.satisfied(&pats, &ws, &start), sat);
        }
    }
}
