//! A reference selection written plainly from Alg. 1 and 2 (with the readings of
//! docs/model.md): every schema scanned, every link tested on the spot, every chain found by
//! walking the whole memory. It is slow on purpose; a property test checks that the indexed
//! engine (feature indexes, the petgraph graph, incremental links) picks the same winner.

use std::collections::BTreeMap;

use super::excitation::{self, Ctx};
use super::schema::{Binding, Schema, SchemaId};
use super::{Agent, Pick, TIE, winner};
use crate::body::{ActionCall, Observation};

/// What a selection chose, by content (chain ids depend on discovery order).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Choice {
    Schema(SchemaId, ActionCall),
    Chain(Vec<SchemaId>),
}

impl Agent {
    /// The indexed engine's choice for `ws` (what [`Agent::step`] would execute).
    pub(crate) fn choose(&mut self, ws: &[Observation]) -> Option<(Choice, f64)> {
        let now = self.memory.time + 1;
        self.memory.count_perceived(ws);
        let scored = self.score_all(ws, now);
        let w = winner(&scored, None)?;
        let c = match &scored[w].pick {
            Pick::Schema { id, call, .. } => Choice::Schema(*id, call.clone()),
            Pick::Chain { id, .. } => Choice::Chain(self.memory.chain(*id).members.clone()),
        };
        Some((c, scored[w].scores.excitation))
    }

    /// Alg. 1–2 by plain scans.
    pub(crate) fn choose_reference(&mut self, ws: &[Observation]) -> Option<(Choice, f64)> {
        let now = self.memory.time + 1;
        self.memory.count_perceived(ws);
        let (applicable, paths) = self.reference_paths(ws);
        // Register and score.
        let mut ids = Vec::new();
        for p in &paths {
            ids.push(self.memory.chain_for(p));
        }
        let m = &self.matcher;
        let schemas: &[Schema] = &self.memory.schemas;
        let mut chain_scores: Vec<(Vec<SchemaId>, f64)> = Vec::new();
        let ctx = Ctx {
            readings: self.config.readings,
            weights: self.config.weights,
            memory: &self.memory,
            matcher: &self.matcher,
            ws,
            now,
            cache: Default::default(),
        };
        for (p, cid) in paths.iter().zip(ids) {
            let c = self.memory.chain(cid);
            if now > 1 && c.failed_at == Some(now - 1) {
                continue;
            }
            let members: Vec<&Schema> = p.iter().map(|i| &schemas[i.0 as usize]).collect();
            if m.satisfied(&members[members.len() - 1].post, ws, &Binding::default()) {
                continue;
            }
            let st = excitation::ChainStatics::of(&members);
            chain_scores.push((
                p.clone(),
                excitation::score_chain(&ctx, c.record(), &members, st, None).excitation,
            ));
        }
        // Schemas: object–action pairs, the most specific per call, no no-ops (docs/model.md).
        let mut most: BTreeMap<ActionCall, usize> = BTreeMap::new();
        for (id, _, call) in &applicable {
            let n = schemas[id.0 as usize].pre.len();
            let e = most.entry(call.clone()).or_insert(0);
            *e = (*e).max(n);
        }
        let paper = self.config.readings.aim == super::config::Aim::Pair;
        let any_aimed = paper
            && applicable
                .iter()
                .any(|(_, _, c)| !self.targets(c, ws).0.is_empty());
        let mut schema_scores: Vec<(SchemaId, Binding, ActionCall, f64)> = Vec::new();
        for (id, b, call) in &applicable {
            let s = &schemas[id.0 as usize];
            let (targets, located) = self.targets(call, ws);
            if any_aimed && targets.is_empty() {
                continue;
            }
            if s.pre.len() < most[call] {
                continue;
            }
            if !s.post.is_empty() && m.satisfied(&s.post, ws, b) {
                continue;
            }
            let e = excitation::score_schema(&ctx, s, b, &targets, located).excitation;
            schema_scores.push((*id, b.clone(), call.clone(), e));
        }
        self.reference_winner(&schema_scores, &chain_scores)
    }

    /// Applicable schemas and every chain path, by plain scans.
    #[allow(clippy::type_complexity)]
    fn reference_paths(
        &self,
        ws: &[Observation],
    ) -> (Vec<(SchemaId, Binding, ActionCall)>, Vec<Vec<SchemaId>>) {
        let m = &self.matcher;
        let schemas: &[Schema] = &self.memory.schemas;
        // S_s: every schema whose preconditions the world state satisfies (Alg. 2 line 2).
        let mut applicable: Vec<(SchemaId, Binding, ActionCall)> = Vec::new();
        for s in schemas {
            let limit = if s.generalised { 64 } else { 1 };
            for b in m.bindings(&s.pre, ws, limit) {
                if let Some(call) = s.action.instantiate(&b)
                    && self.callable(&call)
                {
                    applicable.push((s.id, b, call));
                }
            }
        }
        // Chains: from each applicable concrete schema, every path of linked schemas of up to
        // chain_limit members (each path ends in some schema's postconditions, its target).
        let linked = |a: &Schema, b: &Schema| -> bool {
            if b.generalised || b.pre.is_empty() || a.id == b.id {
                return false;
            }
            let post: Vec<Observation> = a
                .post
                .iter()
                .filter_map(|p| p.instantiate(&Binding::default()))
                .collect();
            !post.is_empty()
                && m.satisfied(&b.pre, &post, &Binding::default())
                && !m.satisfied(&b.post, &post, &Binding::default())
        };
        let mut paths: Vec<Vec<SchemaId>> = Vec::new();
        let mut stack: Vec<Vec<SchemaId>> = applicable
            .iter()
            .filter(|(id, _, _)| {
                !schemas[id.0 as usize].generalised && !schemas[id.0 as usize].post.is_empty()
            })
            .map(|(id, _, _)| vec![*id])
            .collect();
        stack.sort();
        stack.dedup();
        while let Some(p) = stack.pop() {
            if p.len() >= 2 {
                paths.push(p.clone());
            }
            if p.len() >= self.config.chain_limit {
                continue;
            }
            let last = &schemas[p[p.len() - 1].0 as usize];
            for s in schemas {
                if !p.contains(&s.id) && linked(last, s) {
                    let mut q = p.clone();
                    q.push(s.id);
                    stack.push(q);
                }
            }
        }
        paths.sort();
        (applicable, paths)
    }

    #[allow(clippy::type_complexity)]
    fn reference_winner(
        &self,
        schema_scores: &[(SchemaId, Binding, ActionCall, f64)],
        chain_scores: &[(Vec<SchemaId>, f64)],
    ) -> Option<(Choice, f64)> {
        // Winner takes all (Alg. 1 lines 20 and 37–46): MaxEx over schemas (older wins a tie),
        // MaxChainExcitation over chains (longer wins a tie), a chain wins an equal excitation.
        let mut best_s: Option<&(SchemaId, Binding, ActionCall, f64)> = None;
        for s in schema_scores {
            if best_s.is_none_or(|b| {
                s.3 > b.3 + TIE || ((s.3 - b.3).abs() <= TIE && (s.0, &s.1) < (b.0, &b.1))
            }) {
                best_s = Some(s);
            }
        }
        let mut best_c: Option<&(Vec<SchemaId>, f64)> = None;
        for c in chain_scores {
            let better = match best_c {
                None => true,
                Some(b) => {
                    c.1 > b.1 + TIE
                        || ((c.1 - b.1).abs() <= TIE
                            && (c.0.len() > b.0.len()
                                || (c.0.len() == b.0.len()
                                    && self.memory.index.chain_by_members[&c.0]
                                        < self.memory.index.chain_by_members[&b.0])))
                }
            };
            if better {
                best_c = Some(c);
            }
        }
        match (best_s, best_c) {
            (Some(s), Some(c)) if c.1 + TIE < s.3 => Some((Choice::Schema(s.0, s.2.clone()), s.3)),
            (_, Some(c)) => Some((Choice::Chain(c.0.clone()), c.1)),
            (Some(s), None) => Some((Choice::Schema(s.0, s.2.clone()), s.3)),
            (None, None) => None,
        }
    }
}

#[cfg(test)]
pub(super) mod tests {

    use proptest::prelude::*;

    use super::super::config::{AgentConfig, BootstrapSchema, ExcitationModel};
    use super::super::schema::{ActionTemplate, Pattern, Schema, SchemaId};
    use super::Agent;
    use crate::body::{ActionCall, ActionSpec, BodySpec, Observation, ParamKind, ParamSpec, Value};

    fn spec() -> BodySpec {
        let p = |n: &str| ParamSpec {
            name: n.into(),
            kind: ParamKind::Int { min: 0, max: 2 },
        };
        BodySpec {
            actions: vec![
                ActionSpec {
                    name: "reach".into(),
                    params: vec![p("x"), p("y")],
                },
                ActionSpec {
                    name: "grasp".into(),
                    params: vec![],
                },
                ActionSpec {
                    name: "release".into(),
                    params: vec![],
                },
            ],
            ranges: vec![],
        }
    }

    /// An observation from its sensor, body flag and property values.
    pub(in crate::agent) fn obs(sensor: &str, body: bool, props: &[(&str, Value)]) -> Observation {
        Observation {
            sensor: sensor.into(),
            body,
            props: props
                .iter()
                .map(|(k, v)| (k.to_string().into(), v.clone()))
                .collect::<crate::body::Props<_>>(),
        }
    }

    /// One of a small universe of observations, so that links and matches happen.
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
            any::<bool>().prop_map(|h| obs(
                "touch",
                false,
                &[
                    ("feel", Value::Sym("hard".into())),
                    ("holding", Value::Bool(h))
                ]
            )),
            (0..3i64, 0..3i64, 0..2u8).prop_map(|(x, y, g)| obs(
                "proprioception",
                true,
                &[
                    ("x", Value::Int(x)),
                    ("y", Value::Int(y)),
                    ("grip", Value::Float(f64::from(g)))
                ]
            )),
        ]
    }

    fn a_state() -> impl Strategy<Value = Vec<Observation>> {
        proptest::collection::vec(an_obs(), 1..4).prop_map(|mut v| {
            v.sort();
            v.dedup();
            v
        })
    }

    fn an_action() -> impl Strategy<Value = ActionCall> {
        prop_oneof![
            (0..3i64, 0..3i64)
                .prop_map(|(x, y)| ActionCall::new("reach", vec![Value::Int(x), Value::Int(y)])),
            Just(ActionCall::new("grasp", vec![])),
            Just(ActionCall::new("release", vec![])),
        ]
    }

    #[derive(Debug, Clone)]
    struct Raw {
        action: ActionCall,
        pre: Vec<Observation>,
        post: Vec<Observation>,
        runs: Vec<u8>,
        fails: u8,
    }

    fn a_schema() -> impl Strategy<Value = Raw> {
        (
            an_action(),
            a_state(),
            a_state(),
            proptest::collection::vec(1..30u8, 0..4),
            0..3u8,
        )
            .prop_map(|(action, pre, post, runs, fails)| Raw {
                action,
                pre,
                post,
                runs,
                fails,
            })
    }

    fn build(model: ExcitationModel, raws: &[Raw], perceived: &[Vec<Observation>]) -> Agent {
        let cfg = AgentConfig {
            excitation: model,
            readings: model.readings(),
            bootstrap: vec![
                BootstrapSchema {
                    action: ActionCall::new("grasp", vec![]),
                    post: vec![],
                },
                BootstrapSchema {
                    action: ActionCall::new("reach", vec![Value::Int(1), Value::Int(1)]),
                    post: vec![obs(
                        "proprioception",
                        true,
                        &[("x", Value::Int(1)), ("y", Value::Int(1))],
                    )],
                },
            ],
            ..AgentConfig::default()
        };
        let mut agent = Agent::new(cfg, spec());
        let mut events: Vec<(u64, SchemaId, bool)> = Vec::new();
        for r in raws {
            let s = Schema {
                id: SchemaId(0),
                action: ActionTemplate::of(&r.action),
                pre: r.pre.iter().map(Pattern::of).collect(),
                post: r.post.iter().map(Pattern::of).collect(),
                activations: 0,
                successes: 0,
                last_run: 0,
                generalised: false,
                bootstrap: false,
                sources: vec![],
                focus: r.post.iter().filter(|o| !o.body).map(Pattern::of).collect(),
                effects: Vec::new(),
            };
            if agent.memory.find(&s).is_some() {
                continue;
            }
            let id = agent.memory.add(s);
            for (i, t) in r.runs.iter().enumerate() {
                events.push((u64::from(*t), id, i as u8 >= r.fails));
            }
        }
        events.sort();
        let mut time = 0;
        for (t, id, ok) in events {
            agent.memory.record_run(id, t);
            if ok {
                agent.memory.schema_mut(id).successes += 1;
            }
            let post: Vec<Observation> = agent
                .memory
                .schema(id)
                .post
                .iter()
                .filter_map(|p| p.instantiate(&Default::default()))
                .collect();
            let action = agent
                .memory
                .pair_action(&agent.memory.schema(id).action, &Default::default())
                .into_owned();
            agent.memory.count_featured(&post, &action, t);
            agent.memory.count_confirmed(&post, &action);
            time = t;
        }
        for ws in perceived {
            agent.memory.count_perceived(ws);
        }
        agent.memory.time = time + 1;
        agent
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The indexed engine and the plain reading of Alg. 1–2 choose the same winner.
        #[test]
        fn fast_engine_matches_reference(
            raws in proptest::collection::vec(a_schema(), 1..25),
            seen in proptest::collection::vec(a_state(), 0..4),
            ws in a_state(),
            authors in any::<bool>(),
        ) {
            let model = if authors { ExcitationModel::Authors } else { ExcitationModel::Paper };
            let agent = build(model, &raws, &seen);
            let fast = agent.clone().choose(&ws);
            let slow = agent.clone().choose_reference(&ws);
            match (&fast, &slow) {
                (Some((a, ea)), Some((b, eb))) => {
                    prop_assert_eq!(a, b);
                    prop_assert!((ea - eb).abs() < 1e-12);
                }
                _ => prop_assert_eq!(fast.is_some(), slow.is_some()),
            }
        }
    }

    #[test]
    fn the_reference_finds_chains_too() {
        // reach 1 1 (learned) then grasp there: a 2-chain both engines must see.
        let at = |g: f64| {
            obs(
                "proprioception",
                true,
                &[
                    ("x", Value::Int(1)),
                    ("y", Value::Int(1)),
                    ("grip", Value::Float(g)),
                ],
            )
        };
        let cube = obs(
            "visual",
            false,
            &[
                ("colour", Value::Sym("red".into())),
                ("x", Value::Int(1)),
                ("y", Value::Int(1)),
            ],
        );
        let touch = |h| {
            obs(
                "touch",
                false,
                &[
                    ("feel", Value::Sym("hard".into())),
                    ("holding", Value::Bool(h)),
                ],
            )
        };
        let raws = vec![
            Raw {
                action: ActionCall::new("reach", vec![Value::Int(1), Value::Int(1)]),
                pre: vec![cube.clone()],
                post: vec![cube.clone(), touch(false), at(0.0)],
                runs: vec![],
                fails: 0,
            },
            Raw {
                action: ActionCall::new("grasp", vec![]),
                pre: vec![cube.clone(), touch(false), at(0.0)],
                post: vec![cube.clone(), touch(true), at(1.0)],
                runs: vec![],
                fails: 0,
            },
        ];
        let agent = build(ExcitationModel::Paper, &raws, &[]);
        let ws = vec![
            cube,
            obs(
                "proprioception",
                true,
                &[
                    ("x", Value::Int(0)),
                    ("y", Value::Int(0)),
                    ("grip", Value::Float(0.0)),
                ],
            ),
        ];
        let mut fast = agent.clone();
        let mut slow = agent.clone();
        assert_eq!(fast.choose(&ws), slow.choose_reference(&ws));
        for a in [&fast, &slow] {
            let chains: Vec<_> = a
                .memory
                .chains()
                .iter()
                .map(|c| c.members.clone())
                .collect();
            assert_eq!(chains, [vec![SchemaId(2), SchemaId(3)]]);
        }
    }

    /// The random memories exercise chains: a fair share of winners are chains.
    #[test]
    fn random_cases_include_chain_winners() {
        use proptest::strategy::ValueTree;
        use proptest::test_runner::TestRunner;
        let strat = (
            proptest::collection::vec(a_schema(), 1..25),
            proptest::collection::vec(a_state(), 0..4),
            a_state(),
        );
        let mut runner = TestRunner::deterministic();
        let (mut chains, mut schemas) = (0, 0);
        for _ in 0..300 {
            let (raws, seen, ws) = strat.new_tree(&mut runner).unwrap().current();
            let agent = build(ExcitationModel::Paper, &raws, &seen);
            match agent.clone().choose(&ws) {
                Some((super::Choice::Chain(_), _)) => chains += 1,
                Some(_) => schemas += 1,
                None => {}
            }
        }
        assert!(
            chains >= 20 && schemas >= 20,
            "chains {chains}, schemas {schemas}"
        );
    }
}
