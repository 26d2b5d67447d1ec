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

/// Whether each pattern can be given its own observation that `matches` it under `start`
/// (Kuhn's augmenting paths over every pair): the plain answer for patterns without an
/// unbound variable, compared with no index at all.
fn pairwise_satisfied(m: &Matcher, pats: &[Pattern], ws: &[Observation], start: &Binding) -> bool {
    let fits: Vec<Vec<usize>> = pats
        .iter()
        .map(|p| {
            (0..ws.len())
                .filter(|&i| m.matches(p, &ws[i], &mut start.clone()))
                .collect()
        })
        .collect();
    fn place(
        p: usize,
        fits: &[Vec<usize>],
        seen: &mut [bool],
        owner: &mut [Option<usize>],
    ) -> bool {
        for &o in &fits[p] {
            if seen[o] {
                continue;
            }
            seen[o] = true;
            if owner[o].is_none_or(|q| place(q, fits, seen, owner)) {
                owner[o] = Some(p);
                return true;
            }
        }
        false
    }
    let mut owner = vec![None; ws.len()];
    (0..pats.len()).all(|p| place(p, &fits, &mut vec![false; ws.len()], &mut owner))
}

/// A noisy world's colour blob: four ranged numbers (hue 0..100, gaze -5..5 and others), a
/// number without a range, a symbol; now and then an int, a number outside its range or a
/// property missing.
fn blob(r: &mut impl FnMut(u64) -> u64) -> Observation {
    let mut props = dps::body::Props::new();
    for (k, lo, hi) in [
        ("hue", 0.0, 100.0),
        ("gaze", -5.0, 5.0),
        ("area", 0.0, 100.0),
    ] {
        let v = match r(20) {
            0 => Value::Int(lo as i64 + r(hi as u64 + 1) as i64),
            1 => continue,
            2 => Value::Float(hi + 1.0),
            _ => Value::Float(lo + r(10_000) as f64 * (hi - lo) / 10_000.0),
        };
        props.insert(k.into(), v);
    }
    props.insert("free".into(), Value::Float(r(500) as f64 / 10.0));
    props.insert("tag".into(), Value::Sym(["a", "b"][r(2) as usize].into()));
    Observation {
        sensor: ["colour", "touch"][usize::from(r(8) == 0)].into(),
        body: r(12) == 0,
        props,
    }
}

/// Many patterns (the assignment's index, not its scan) against noisy observations: whole
/// states perceived again with every number moved by up to one and a half times the
/// tolerance's reach, and some patterns of things not there. `satisfied` and `bindings` give
/// what pairwise matching gives, with a tolerance (several) and without.
#[test]
fn many_noisy_patterns_agree_with_pairwise_matching() {
    let range = |prop: &str, min: f64, max: f64| PropRange {
        sensor: "colour".into(),
        prop: prop.into(),
        min,
        max,
    };
    let spec = BodySpec {
        actions: vec![],
        ranges: vec![
            range("hue", 0.0, 100.0),
            range("gaze", -5.0, 5.0),
            range("area", 0.0, 100.0),
        ],
    };
    let mut state = 99u64;
    let mut r = |n: u64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) % n
    };
    let (mut yes, mut no) = (0, 0);
    for tolerance in [0.0, 0.02, 0.1, 0.3] {
        let m = Matcher::new(&spec, tolerance);
        for _ in 0..120 {
            let ws: Vec<Observation> = (0..10 + r(150)).map(|_| blob(&mut r)).collect();
            // Half the states are perceived again whole (each pattern from its own
            // observation, its numbers within the reach: satisfied unless the tolerance pairs
            // them otherwise); the rest mixes numbers moved further, repeated sources and
            // things not there.
            let again = r(2) == 0;
            let mut order: Vec<usize> = (0..ws.len()).collect();
            for i in (1..order.len()).rev() {
                order.swap(i, r(i as u64 + 1) as usize);
            }
            let count = 9 + r(ws.len() as u64 - 8) as usize;
            let pats: Vec<Pattern> = (0..count)
                .map(|j| {
                    let from = if again {
                        ws[order[j]].clone()
                    } else if r(15) == 0 {
                        blob(&mut r)
                    } else {
                        ws[r(ws.len() as u64) as usize].clone()
                    };
                    let mut p = concrete(&from);
                    let shake = r(3);
                    for (k, t) in p.props.iter_mut() {
                        let Term::Val(v) = t else { continue };
                        let (Some(x), Some((lo, hi))) = (v.as_f64(), m.range("colour", k)) else {
                            continue;
                        };
                        let reach = tolerance * (hi - lo);
                        let d = match (again, shake, r(4)) {
                            (_, 0, _) => 0.0,
                            (true, _, _) => (r(181) as f64 - 90.0) / 100.0 * reach,
                            (false, _, 0) => reach,
                            (false, _, 1) => -reach,
                            _ => (r(301) as f64 - 150.0) / 100.0 * reach,
                        };
                        if d != 0.0 {
                            *t = Term::Val(Value::Float(x + d));
                        }
                    }
                    p
                })
                .collect();
            let none = Binding::default();
            let want = pairwise_satisfied(&m, &pats, &ws, &none);
            assert_eq!(
                m.satisfied(&pats, &ws, &none),
                want,
                "tolerance {tolerance}"
            );
            let bindings = if want { vec![none.clone()] } else { vec![] };
            assert_eq!(m.bindings(&pats, &ws, 4), bindings);
            if want {
                yes += 1;
            } else {
                no += 1;
            }
        }
    }
    assert!(yes > 40 && no > 40, "{yes} satisfied, {no} not");
}
