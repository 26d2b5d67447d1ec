//! What the agent learned as a PDDL domain, and the present world with a goal as a problem,
//! so that any classical planner can use it (docs/model.md, "PDDL export").
//!
//! The encoding is plain STRIPS (`:strips`, unit costs), what every planner reads:
//!
//! * **Facts** are whole observations (`(o3)` is `visual { colour: red, shape: cube, x: 1,
//!   y: 3 }`, listed in comments): those perceived now, those the learned schemas predict,
//!   and those the bootstrap schemas make of them (the closure; at most [`MAX_FACTS`]).
//! * **A learned schema** becomes one action per way of meeting its preconditions with facts
//!   (a partial pattern such as `proprioception { grip: 0 }` matches every hand position). It
//!   adds its postconditions and deletes every other fact: its postconditions are the whole
//!   state after it, as the agent predicts (`dps plan` reads them the same way).
//! * **A bootstrap schema** predicts only what it sets: one action per observation of its
//!   sensor, replacing that observation by the one with the new values.
//! * **The goal** is the fact `goal-reached`, added by every action whose predicted state
//!   satisfies the goal (read as `dps plan` reads it) and deleted by every other. It is exact for
//!   learned schemas, whose predicted state is whole. A bootstrap schema's state depends on
//!   the state it starts from: every predicted state is a whole one (now, or a learned
//!   schema's) with its bootstrap-set observations moved, so a bootstrap action reaches the
//!   goal here only if it does from every whole state with its observation put in (sound,
//!   and exact for goals on what it sets alone, such as `hand.at == (2, 2)`).
//!
//! Action names are `<action>-<arg>…--<schema>-<n>` (`reach-1-3--s27-0`): the part before
//! `--`, with `-` read as a space, is the action to send (`m` stands for a minus sign and
//! `p` for a decimal point in numbers).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;

use crate::agent::Agent;
use crate::agent::schema::{Binding, Matcher, Schema};
use crate::body::{ActionCall, BodySpec, Observation, Value};

/// The most facts an export grounds: a memory of big worlds must not write gigabytes.
pub const MAX_FACTS: usize = 20_000;
/// The most ground actions one schema becomes.
pub const MAX_GROUNDINGS: usize = 10_000;

/// A domain and a problem, as PDDL text.
#[derive(Clone, Debug, PartialEq)]
pub struct Pddl {
    pub domain: String,
    pub problem: String,
    /// How many ground actions the domain has.
    pub actions: usize,
    /// How many facts.
    pub facts: usize,
}

/// Why the export is refused.
#[derive(Clone, Debug, PartialEq)]
pub enum PddlError {
    /// More than [`MAX_FACTS`] facts.
    TooBig { facts: usize },
}

struct Ground {
    name: String,
    pre: Vec<usize>,
    add: Vec<usize>,
    del: Vec<usize>,
    goal: bool,
}

/// Export what `agent` learned, with `ws` (perceived now) as the initial state and `goal`
/// (read in predicted states) as the goal; `name` names the domain and problem.
pub fn export(
    agent: &Agent,
    spec: &BodySpec,
    ws: &[Observation],
    goal: &dyn Fn(&[Observation]) -> bool,
    name: &str,
    goal_text: &str,
) -> Result<Pddl, PddlError> {
    let matcher = Matcher::new(spec, agent.config().tolerance);
    let schemas: Vec<&Schema> = agent
        .memory()
        .schemas()
        .iter()
        .filter(|s| !s.generalised)
        .filter(|s| {
            s.action
                .instantiate(&Binding::default())
                .is_some_and(|c| agent.callable(&c))
        })
        .collect();
    // The facts: now, the learned predictions, then the bootstrap schemas' closure.
    let mut facts: Vec<Observation> = Vec::new();
    let mut index: BTreeMap<Observation, usize> = BTreeMap::new();
    let mut fact = |o: &Observation, facts: &mut Vec<Observation>| -> usize {
        *index.entry(o.clone()).or_insert_with(|| {
            facts.push(o.clone());
            facts.len() - 1
        })
    };
    let start: Vec<usize> = ws.iter().map(|o| fact(o, &mut facts)).collect();
    let mut whole_states: Vec<Vec<Observation>> = vec![sorted(ws.to_vec())];
    for s in schemas.iter().filter(|s| !s.pre.is_empty()) {
        if let Some(post) = concrete(&s.post) {
            for o in &post {
                fact(o, &mut facts);
            }
            whole_states.push(sorted(post));
        }
    }
    let boots: Vec<&Schema> = schemas
        .iter()
        .copied()
        .filter(|s| s.pre.is_empty() && !s.post.is_empty())
        .collect();
    let mut done = 0;
    while done < facts.len() {
        if facts.len() > MAX_FACTS {
            return Err(PddlError::TooBig { facts: facts.len() });
        }
        let o = facts[done].clone();
        done += 1;
        for s in &boots {
            for p in concrete(&s.post).into_iter().flatten() {
                if p.sensor == o.sensor && p.body == o.body {
                    let mut n = o.clone();
                    n.props.extend(p.props.clone());
                    fact(&n, &mut facts);
                }
            }
        }
    }
    let all: BTreeSet<usize> = (0..facts.len()).collect();
    let mut actions: Vec<Ground> = Vec::new();
    for s in &schemas {
        let Some(call) = s.action.instantiate(&Binding::default()) else {
            continue;
        };
        let base = action_name(&call, &s.id.to_string());
        let mut n = 0usize;
        if !s.pre.is_empty() {
            let Some(post) = concrete(&s.post) else {
                continue;
            };
            let add: Vec<usize> = post.iter().filter_map(|o| index.get(o).copied()).collect();
            let keep: BTreeSet<usize> = add.iter().copied().collect();
            let del: Vec<usize> = all.difference(&keep).copied().collect();
            let reaches = goal(&sorted(post));
            for pre in groundings(&matcher, &s.pre, &facts) {
                actions.push(Ground {
                    name: format!("{base}-{n}"),
                    pre,
                    add: add.clone(),
                    del: del.clone(),
                    goal: reaches,
                });
                n += 1;
            }
        } else {
            let Some(post) = concrete(&s.post) else {
                continue;
            };
            let [p] = post.as_slice() else {
                continue;
            };
            for (i, o) in facts.iter().enumerate() {
                if o.sensor != p.sensor || o.body != p.body {
                    continue;
                }
                let mut new = o.clone();
                new.props.extend(p.props.clone());
                if &new == o {
                    continue;
                }
                let Some(&j) = index.get(&new) else {
                    continue;
                };
                // The states it can start from are the whole ones (now, the learned
                // predictions) with their observation of this sensor moved: it reaches the
                // goal only if it does from every one of them.
                let reaches = whole_states.iter().all(|w| {
                    let mut next: Vec<Observation> = w
                        .iter()
                        .map(|x| {
                            if x.sensor == new.sensor && x.body == new.body {
                                new.clone()
                            } else {
                                x.clone()
                            }
                        })
                        .collect();
                    next.sort();
                    next.dedup();
                    goal(&next)
                });
                actions.push(Ground {
                    name: format!("{base}-{n}"),
                    pre: vec![i],
                    add: vec![j],
                    del: vec![i],
                    goal: reaches,
                });
                n += 1;
            }
        }
    }
    let mut d = String::new();
    let _ = writeln!(
        d,
        "; What a dps agent learned, as STRIPS (dps graph --format pddl; docs/model.md).\n\
         ; Action names: <action>-<args>--<schema>-<n>; the part before `--` is the action."
    );
    let _ = writeln!(d, "(define (domain {name})");
    let _ = writeln!(d, "  (:requirements :strips)");
    let _ = writeln!(d, "  (:predicates");
    for (i, o) in facts.iter().enumerate() {
        let _ = writeln!(d, "    (o{i}) ; {}", describe(o));
    }
    let _ = writeln!(d, "    (goal-reached))");
    for a in &actions {
        let _ = writeln!(d, "  (:action {}", a.name);
        let _ = writeln!(d, "    :parameters ()");
        let _ = writeln!(d, "    :precondition (and{})", atoms(&a.pre));
        let mut eff = atoms(&a.add);
        for x in a.del.iter().filter(|x| !a.add.contains(x)) {
            let _ = write!(eff, " (not (o{x}))");
        }
        if a.goal {
            eff.push_str(" (goal-reached)");
        } else {
            eff.push_str(" (not (goal-reached))");
        }
        let _ = writeln!(d, "    :effect (and{eff}))");
    }
    d.push_str(")\n");
    let mut p = String::new();
    let _ = writeln!(
        p,
        "; The world now and the goal `{}`.",
        goal_text.replace('\n', " ")
    );
    let _ = writeln!(p, "(define (problem {name}-goal)");
    let _ = writeln!(p, "  (:domain {name})");
    let mut init = atoms(&start);
    if goal(&sorted(ws.to_vec())) {
        init.push_str(" (goal-reached)");
    }
    let _ = writeln!(p, "  (:init{init})");
    let _ = writeln!(p, "  (:goal (and (goal-reached))))");
    Ok(Pddl {
        domain: d,
        problem: p,
        actions: actions.len(),
        facts: facts.len(),
    })
}

/// Every way of giving each pattern its own fact (at most [`MAX_GROUNDINGS`]).
fn groundings(
    m: &Matcher,
    pats: &[crate::agent::schema::Pattern],
    facts: &[Observation],
) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = vec![Vec::new()];
    for p in pats {
        let options: Vec<usize> = (0..facts.len())
            .filter(|&i| m.matches(p, &facts[i], &mut Binding::default()))
            .collect();
        let mut next = Vec::new();
        for g in &out {
            for &i in &options {
                if !g.contains(&i) && next.len() < MAX_GROUNDINGS {
                    let mut h = g.clone();
                    h.push(i);
                    next.push(h);
                }
            }
        }
        out = next;
    }
    out
}

fn concrete(pats: &[crate::agent::schema::Pattern]) -> Option<Vec<Observation>> {
    pats.iter()
        .map(|p| p.instantiate(&Binding::default()))
        .collect()
}

fn sorted(mut v: Vec<Observation>) -> Vec<Observation> {
    v.sort();
    v
}

fn atoms(ids: &[usize]) -> String {
    ids.iter().map(|i| format!(" (o{i})")).collect()
}

fn describe(o: &Observation) -> String {
    let props: Vec<String> = o.props.iter().map(|(k, v)| format!("{k}: {v}")).collect();
    let body = if o.body { " (body)" } else { "" };
    format!("{} {{ {} }}{body}", o.sensor, props.join(", "))
}

/// `reach 1 3` of `s27` → `reach-1-3--s27`.
fn action_name(call: &ActionCall, schema: &str) -> String {
    let mut s = word(&call.name);
    for a in &call.args {
        s.push('-');
        s.push_str(&match a {
            Value::Int(i) if *i < 0 => format!("m{}", i.unsigned_abs()),
            Value::Int(i) => i.to_string(),
            Value::Float(f) => format!("{f}").replace('-', "m").replace('.', "p"),
            Value::Bool(b) => b.to_string(),
            Value::Sym(x) => word(x),
        });
    }
    format!("{s}--{schema}")
}

fn word(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
