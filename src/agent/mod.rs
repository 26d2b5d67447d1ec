//! The Dev-PSchema agent (the paper, sections 2–2.2): schemas, excitation, chains, learning.
//!
//! Architecture invariant: nothing here depends on `crate::world`, `crate::model` or
//! `crate::hardware`; the agent knows its body only through `crate::body::Body`.
//!
//! One [`Agent::step`] is one time step of the paper: perceive, select the most excited schema
//! or chain (Alg. 1–2), execute it (Alg. 3), learn from what happened. `docs/model.md` lists
//! every reading of the paper this module makes.

pub mod adapt;
#[cfg(test)]
mod aim_check;
pub mod config;
pub mod excitation;
mod generalise;
pub mod graph;
mod hierarchy;
mod json_split;
mod links;
pub mod memory;
mod part_runs;
mod path_cache;
pub mod plan;
#[cfg(test)]
mod reference;
pub mod schema;
mod step_hash;
mod transfer;

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;

use crate::body::{ActionCall, Body, BodyError, BodySpec, Observation, ParamKind, Value};
pub use config::AgentConfig;
use config::{
    Aim, BootstrapLinks, BootstrapStats, ChainDepth, ChainScore, Change, Conditions, Failure,
    GeneralisedStats, Links, PathChoice, Recency, Success, Ties,
};
use excitation::{ChainStatics, Ctx, Scores};
pub use graph::SchemaGraph;
pub use memory::Memory;
use path_cache::{Found, PathCache, Paths};
use schema::{
    ActionTemplate, Binding, ChainId, ChainRecord, Matcher, Pattern, Schema, SchemaId, State,
};
use step_hash::{StepMap, StepSet};

/// Whether a step ran one schema or a chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StepKind {
    Schema,
    Chain,
}

/// How a step was executed: one schema, a chain reflex (the world checked after every schema)
/// or a motor program (only the final postconditions checked), section 2.2.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    Single,
    Reflex,
    Motor,
    /// One schema of a plan towards a stage's goal (`plan.rs`), not chosen by excitation.
    Plan,
}

/// One scored candidate of a selection step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    pub id: String,
    pub kind: StepKind,
    pub actions: Vec<String>,
    pub excitation: f64,
    pub similarity: f64,
    pub novelty: f64,
    pub habituation: f64,
    pub lambda: f64,
}

/// What one execution did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Step {
    /// The time step (1 for the first execution).
    pub time: u64,
    pub kind: StepKind,
    /// The schema (`s7`) or chain (`c3`) executed.
    pub id: String,
    /// The actions sent to the body (fewer than the chain's schemas if a reflex stopped).
    pub actions: Vec<ActionCall>,
    pub mode: Mode,
    pub excitation: f64,
    /// The schema's postconditions (a chain: every checked schema's) matched the world.
    pub success: bool,
    /// Ids of schemas learned in this step.
    pub learned: Vec<String>,
    /// Every candidate, most excited first (`AgentConfig::trace_candidates` bounds the list).
    pub candidates: Vec<Candidate>,
    /// A chain's members in order and what became of each (empty for a schema).
    pub members: Vec<Member>,
    /// The weights in force when it was chosen; only with `adapt` rules (`adapt.rs`).
    pub weights: Option<config::Weights>,
}

/// One member of an executed chain: whether it ran, and whether its postconditions matched
/// (`None` when they were not looked at: a motor program's inner members, or it did not run).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Member {
    pub id: String,
    pub ran: bool,
    pub success: Option<bool>,
}

/// A Dev-PSchema agent: its configuration, what it knows of its body, and its memory.
#[derive(Clone)]
pub struct Agent {
    config: AgentConfig,
    spec: BodySpec,
    matcher: Matcher,
    memory: Memory,
    /// `failure: actions`: when each action sequence last failed as a chain (rebuilt from the
    /// chains on load; the chains' own `failed_at` is the record).
    failed_actions: BTreeMap<Vec<ActionTemplate>, u64>,
    /// `recency: actions`: per action sequence run as a chain, its last run, successes and
    /// runs over every chain with those actions (rebuilt from the chains on load).
    ran_actions: BTreeMap<Vec<ActionTemplate>, (u64, u32, u32)>,
    /// `links: experienced`: the schema that describes what the last executed action did (the
    /// one learned from it, or the one that ran and succeeded); not saved.
    last_described: Option<SchemaId>,
    /// The action call of every schema without preconditions, if the body can take it: it
    /// never changes, and bootstrap reaches are most of the schemas (one per cell), so they are
    /// not instantiated and checked again every step (issue 9). Filled by `cache_fixed_calls`;
    /// a schema not yet in it is instantiated as before.
    fixed_calls: FixedCalls,
    /// Each start's chain search, kept while the graph and the kept chains stay the same
    /// (`path_cache.rs`); not saved.
    paths: PathCache,
}

/// A selectable thing in one step.
#[derive(Clone, Debug)]
enum Pick {
    Schema {
        id: SchemaId,
        binding: Binding,
        call: ActionCall,
    },
    Chain {
        id: ChainId,
        /// A generalised form's bindings, one per member (`transfer.rs`); `None` for a chain of
        /// concrete schemas.
        bound: Option<Vec<Binding>>,
    },
}

struct Scored {
    pick: Pick,
    scores: Scores,
    len: usize,
}

/// Objects by the values of some properties: values → positions in the scene, ascending.
type Places = StepMap<Vec<Value>, Vec<usize>>;

/// With a numeric tolerance, the objects with a value of one property, per sensor: the
/// tolerance's reach for it there ([`Matcher::reach`]; `None`: no fixed reach), the finite
/// numbers in order of value with their positions in the scene, and the positions of the
/// other values (always candidates).
type Numbered<'a> = Vec<(&'a str, Option<f64>, Vec<(f64, usize)>, Vec<usize>)>;

/// The property values a world state shows, per sensor: a concrete pattern value no
/// observation has rules a condition out without matching it (issue 9: a learned schema's
/// postconditions are the whole world, and are checked against it for every candidate).
struct Present<'a>(Option<StepSet<(&'a str, bool, &'a str, &'a Value)>>);

impl<'a> Present<'a> {
    /// Without a numeric tolerance ≅ compares values exactly, so a set lookup decides; with
    /// one, nothing is ruled out here.
    fn of(ws: &'a [Observation], m: &Matcher) -> Present<'a> {
        if m.tolerant() {
            return Present(None);
        }
        let set = ws
            .iter()
            .flat_map(|o| {
                o.props
                    .iter()
                    .map(move |(k, v)| (o.sensor.as_str(), o.body, k.as_str(), v))
            })
            .collect();
        Present(Some(set))
    }

    /// Whether some concrete value of `pats` is nowhere in the state (then they cannot all
    /// match, under any binding).
    fn rules_out(&self, pats: &[Pattern]) -> bool {
        let Some(set) = &self.0 else { return false };
        pats.iter().any(|p| {
            p.props.iter().any(|(k, t)| match t {
                schema::Term::Val(v) => !set.contains(&(p.sensor.as_str(), p.body, k.as_str(), v)),
                schema::Term::Var { .. } => false,
            })
        })
    }
}

/// Whether every pattern is concrete and equals a distinct observation of `ws`: then the
/// patterns hold (≅) without searching for an assignment. A learned schema's postconditions
/// are the whole world after it, so its success check is mostly this (issue 9). `false` says
/// nothing: the caller then asks [`Matcher::satisfied`].
fn holds_exactly(pats: &[Pattern], ws: &[Observation]) -> bool {
    Exact::of(ws).holds(pats)
}

/// The observations of one state counted by value, for [`holds_exactly`]'s question asked of
/// many schemas against one state: counted once, not once per schema (the 400 reaches a step
/// scores in a world of 1,000 objects counted the whole state 400 times, issue 9).
struct Exact<'a> {
    counts: StepMap<&'a Observation, usize>,
    len: usize,
}

impl<'a> Exact<'a> {
    fn of(ws: &'a [Observation]) -> Exact<'a> {
        let mut counts: StepMap<&Observation, usize> = StepMap::default();
        counts.reserve(ws.len());
        for o in ws {
            *counts.entry(o).or_default() += 1;
        }
        Exact {
            counts,
            len: ws.len(),
        }
    }

    /// Whether every pattern is concrete and equals a distinct observation of the state. The
    /// first pattern without an equal ends the check (in a noisy world, almost always the
    /// first pattern).
    fn holds(&self, pats: &[Pattern]) -> bool {
        if pats.len() > self.len {
            return false;
        }
        let mut found: Vec<Observation> = Vec::with_capacity(pats.len());
        for p in pats {
            let Some(o) = p.instantiate(&Binding::default()) else {
                return false;
            };
            if !self.counts.contains_key(&o) {
                return false;
            }
            found.push(o);
        }
        // Each pattern needs an observation of its own.
        let mut used: StepMap<&Observation, usize> = StepMap::default();
        found.iter().all(|o| {
            let n = used.entry(o).or_default();
            *n += 1;
            self.counts.get(o).is_some_and(|have| *n <= *have)
        })
    }
}

/// See `Agent::fixed_calls`: the calls by schema id, and how many schemas have been looked at.
/// Indexed by the id (ids are positions in the memory), so that the thousands of lookups a
/// step makes hash nothing.
#[derive(Clone, Debug, Default)]
struct FixedCalls {
    /// `None`: not a schema without preconditions (or not looked at); `Some(None)`: one
    /// whose call the body cannot take.
    calls: Vec<Option<Option<ActionCall>>>,
    scanned: usize,
}

impl FixedCalls {
    /// The cached call of schema `id`, if it has no preconditions.
    fn get(&self, id: SchemaId) -> Option<&Option<ActionCall>> {
        self.calls.get(id.0 as usize)?.as_ref()
    }

    fn insert(&mut self, id: SchemaId, call: Option<ActionCall>) {
        let at = id.0 as usize;
        if self.calls.len() <= at {
            self.calls.resize(at + 1, None);
        }
        self.calls[at] = Some(call);
    }
}

/// The objects of a world state and where the body is, for aiming actions.
struct Scene<'a> {
    objects: Vec<&'a Observation>,
    observed: BTreeSet<&'a str>,
    body_at: BTreeMap<String, Value>,
    /// Without a numeric tolerance ≅ is equality, so the objects at a place can be looked
    /// up: by the properties asked for, their values → the objects' positions, ascending
    /// (built on first use in the step).
    /// Keyed by the property names, in order; a step asks for one or two sets of names, so
    /// a list is searched without building a key.
    by_place: RefCell<Vec<(Vec<String>, Places)>>,
    /// With a numeric tolerance, per property name (built on first use in the step): aiming
    /// looks up the objects within reach of a number instead of comparing every object
    /// (issue 9: a noisy world's 400 reaches a step, each against 1,000 blobs).
    by_number: RefCell<Vec<(String, Numbered<'a>)>>,
    /// Per action of the body, which arguments aim it (see [`AimPlan`]), worked out once per
    /// step instead of once per call: bootstrap reaches, one per cell, are thousands of calls
    /// (issue 9).
    plans: Vec<(String, AimPlan)>,
    /// The objects where the body is, for every action without location arguments (the same
    /// for all of them in a step; built on first use).
    at_body: std::cell::OnceCell<Vec<&'a Observation>>,
}

/// How one action of the body is aimed in a step (exactly as [`Agent::targets_in`] reads
/// its parameters): the observed parameter names, sorted (the last of a repeated name
/// wins), with the position of the argument each takes its value from.
struct AimPlan {
    /// The parameter count: a call with another number of arguments takes the slow path.
    params: usize,
    keys: Vec<String>,
    args: Vec<usize>,
    /// `args` is `0, 1, …, params - 1`: the call's arguments are the place as they are.
    identity: bool,
}

/// Two excitations closer than this are equal (winner-takes-all ties, Alg. 1 line 42).
const TIE: f64 = 1e-12;

impl Agent {
    /// A fresh agent with the bootstrap schemas of its agent block.
    pub fn new(config: AgentConfig, spec: BodySpec) -> Agent {
        let memory = Memory::new(location_props(&spec));
        Agent::with_memory(config, spec, memory)
    }

    /// Resume with a memory saved earlier (schemas, chains, counters, time and statistics are
    /// all in it). An empty memory is seeded with the bootstrap schemas.
    pub fn with_memory(config: AgentConfig, spec: BodySpec, mut memory: Memory) -> Agent {
        // Schemas filed without location properties have shapes (generalisation's keys) that
        // count a place as a value: filed again once the body says which properties are places.
        let mut refile = false;
        if memory.location_props.is_empty() {
            memory.location_props = location_props(&spec);
            refile = !memory.location_props.is_empty() && !memory.schemas.is_empty();
        }
        memory.param_names = spec
            .actions
            .iter()
            .map(|a| {
                (
                    a.name.clone(),
                    a.params.iter().map(|p| p.name.clone()).collect(),
                )
            })
            .collect();
        let matcher = Matcher::new(&spec, config.tolerance);
        let relink = memory.readings.links != config.readings.links;
        memory.readings = config.readings;
        if memory.matcher.agrees_with(&matcher) && !relink && !refile {
            memory.matcher = matcher.clone();
        } else {
            memory.reindex(matcher.clone());
        }
        let mut failed_actions: BTreeMap<Vec<ActionTemplate>, u64> = BTreeMap::new();
        for c in &memory.chains {
            if let Some(t) = c.failed_at {
                let key = c
                    .members
                    .iter()
                    .map(|m| memory.schema(*m).action.clone())
                    .collect();
                let e = failed_actions.entry(key).or_insert(t);
                *e = (*e).max(t);
            }
        }
        let mut ran_actions: BTreeMap<Vec<ActionTemplate>, (u64, u32, u32)> = BTreeMap::new();
        for c in memory.chains.iter().filter(|c| c.activations > 0) {
            let key = c
                .members
                .iter()
                .map(|m| memory.schema(*m).action.clone())
                .collect();
            let e = ran_actions.entry(key).or_insert((0, 0, 0));
            e.0 = e.0.max(c.last_run);
            e.1 += c.successes;
            e.2 += c.activations;
        }
        let mut config = config;
        if let Some(saved) = memory.weights.filter(|_| !config.adapt.is_empty()) {
            adapt::resume(&config.adapt, &mut config.weights, &saved);
        }
        let mut agent = Agent {
            config,
            spec,
            matcher,
            memory,
            failed_actions,
            ran_actions,
            last_described: None,
            fixed_calls: FixedCalls::default(),
            paths: PathCache::default(),
        };
        if agent.memory.schemas.is_empty() {
            for b in agent.config.bootstrap.clone() {
                let s = Schema {
                    id: SchemaId(0),
                    action: ActionTemplate::of(&b.action),
                    pre: Vec::new(),
                    post: b.post.iter().map(Pattern::of).collect(),
                    activations: 0,
                    successes: 0,
                    last_run: 0,
                    generalised: false,
                    bootstrap: true,
                    sources: Vec::new(),
                    focus: Vec::new(),
                    effects: Vec::new(),
                };
                if agent.memory.find(&s).is_none() {
                    agent.memory.add(s);
                }
            }
        }
        agent
    }

    /// Everything learned so far (serialise it to resume).
    pub fn memory(&self) -> &Memory {
        &self.memory
    }

    pub fn config(&self) -> &AgentConfig {
        &self.config
    }

    /// A plain view of the schema graph for DOT, JSON and snapshots.
    pub fn graph(&self) -> SchemaGraph {
        SchemaGraph::of(&self.memory)
    }

    /// One execution: perceive, select (Alg. 1–2), execute (Alg. 3), learn.
    ///
    /// If the body fails part-way, what was done so far stays counted (a half-run chain counts
    /// as an unsuccessful activation), the clock still advances, and the error is returned.
    pub fn step(&mut self, body: &mut dyn Body) -> Result<Step, BodyError> {
        let ws = body.perceive()?;
        self.step_from(body, ws)
    }

    /// [`Agent::step`] from a state already perceived.
    fn step_from(&mut self, body: &mut dyn Body, ws: Vec<Observation>) -> Result<Step, BodyError> {
        let now = self.memory.time + 1;
        self.memory.count_perceived(&ws);
        self.memory.set_context(&ws);
        let scored = self.score_all(&ws, now);
        let win = match self.config.readings.ties {
            Ties::Age => winner(&scored, None),
            Ties::Random => winner(&scored, Some(tie_seed(self.config.seed, now))),
            Ties::Action => self.winner_by_action(&scored, tie_seed(self.config.seed, now)),
        };
        let Some(win) = win else {
            return Err(BodyError::new("the agent has no schema it can apply")
                .with_help("give the agent block at least one bootstrap schema"));
        };
        let chosen = scored[win].pick.clone();
        let excitation = scored[win].scores.excitation;
        let n = self.config.trace_candidates.unwrap_or(usize::MAX);
        let candidates = self.candidates(&scored, &order(&scored, n));
        let mut members = Vec::new();
        let result = match chosen {
            Pick::Schema { id, binding, call } => {
                self.run_schema(body, id, &binding, call, ws, now)
            }
            Pick::Chain { id, bound } => self.run_chain(body, id, bound, ws, now, &mut members),
        };
        self.memory.time = now;
        let (kind, id, actions, mode, success, learned) = result?;
        let weights = self.adapt_weights(success);
        Ok(Step {
            time: now,
            kind,
            id,
            actions,
            mode,
            excitation,
            success,
            learned: learned.iter().map(|s| s.to_string()).collect(),
            candidates,
            members,
            weights,
        })
    }

    /// `ties: action`: the age rule's winner, unless it is a bootstrap schema; then a seeded
    /// choice among the equal bootstrap schemas of the same action (the same name: where it
    /// is aimed is what the seed decides).
    fn winner_by_action(&self, scored: &[Scored], seed: u64) -> Option<usize> {
        let best = winner(scored, None)?;
        let Pick::Schema { id, .. } = &scored[best].pick else {
            return Some(best);
        };
        let first = self.memory.schema(*id);
        if !first.bootstrap {
            return Some(best);
        }
        let e = scored[best].scores.excitation;
        let equals: Vec<usize> = scored
            .iter()
            .enumerate()
            .filter(|(_, s)| match &s.pick {
                Pick::Schema { id, .. } => {
                    let other = self.memory.schema(*id);
                    other.bootstrap
                        && other.action.name == first.action.name
                        && (s.scores.excitation - e).abs() <= TIE
                }
                Pick::Chain { .. } => false,
            })
            .map(|(i, _)| i)
            .collect();
        Some(seeded_pick(&equals, seed).unwrap_or(best))
    }

    /// After learning: the `adapt` rules move the weights once (`adapt.rs`); the weights the
    /// step was chosen with, if there are rules.
    fn adapt_weights(&mut self, success: bool) -> Option<config::Weights> {
        if self.config.adapt.is_empty() {
            return None;
        }
        let before = self.config.weights;
        adapt::after_execution(&self.config.adapt, &mut self.config.weights, success);
        self.memory.weights = Some(self.config.weights);
        Some(before)
    }

    /// Score every applicable schema and every chain starting from one (Alg. 1 and 2).
    fn score_all(&mut self, ws: &[Observation], now: u64) -> Vec<Scored> {
        let mut out: Vec<Scored> = Vec::new();
        self.cache_fixed_calls();
        let candidates = self.memory.candidates_for(ws, true);
        let applicable = self.applicable_among(ws, &candidates);
        let starts: Vec<SchemaId> = applicable.iter().map(|(id, _, _)| *id).collect();
        let scene = self.scene(ws);
        // What each applicable schema's action is aimed at, worked out once for the step
        // (the predicted links and the scoring below both need it).
        let aimed: Vec<(Vec<&Observation>, bool)> = applicable
            .iter()
            .map(|(id, _, call)| match self.call_of(*id, call) {
                Some(call) => self.targets_in(call, &scene),
                None => (Vec::new(), false),
            })
            .collect();
        let first_links = self.predicted_links(ws, &applicable, &aimed, &candidates);
        // Chains first (this registers new ones in memory), then score everything.
        let mut chain_ids = self.find_chains(&starts, first_links, now);
        chain_ids.extend(self.find_chains_of_chains(&starts, now));
        let general = self.bound_general_chains(ws);
        out.reserve(chain_ids.len() + applicable.len() + general.len());
        // A fixed call is the one `fixed_calls` holds: borrowed now, cloned only if it is
        // scored (issue 9: thousands of bootstrap reaches a step). Every applicable schema
        // has a call (`applicable_among`), so this keeps `aimed`'s order.
        let (applicable, aimed): (Vec<(SchemaId, &Binding, &ActionCall)>, Vec<_>) = applicable
            .iter()
            .zip(aimed)
            .filter_map(|((id, b, call), aim)| Some(((*id, b, self.call_of(*id, call)?), aim)))
            .unzip();
        let ctx = Ctx {
            readings: self.config.readings,
            weights: self.config.weights,
            memory: &self.memory,
            matcher: &self.matcher,
            ws,
            now,
            cache: Default::default(),
        };
        // Candidates are object–action pairs: a schema whose action is aimed at no object is
        // left out, unless no schema is aimed at any (docs/model.md).
        let present = Present::of(ws, &self.matcher);
        let aim = self.config.readings.aim;
        let any_aimed =
            matches!(aim, Aim::Pair | Aim::Here) && aimed.iter().any(|(t, _)| !t.is_empty());
        // Left out: aimed at nothing while something else is aimed at (`aim: here` keeps an
        // action without location arguments, done where the body is).
        let left_out = |(targets, located): &(Vec<&Observation>, bool)| {
            any_aimed && targets.is_empty() && (aim != Aim::Here || *located)
        };
        // Of the applicable schemas for one action call, only the most specific (most
        // preconditions) speaks for it: it describes the present context best (docs/model.md).
        // Schemas with the same call have the same targets, so the ones left out for aiming
        // at nothing are left out together and need not be counted here.
        let mut specificity: StepMap<&ActionCall, usize> = StepMap::default();
        for ((id, _, call), aim) in applicable.iter().zip(aimed.iter()) {
            if left_out(aim) {
                continue;
            }
            let n = self.memory.schema(*id).pre.len();
            let e = specificity.entry(*call).or_insert(n);
            *e = (*e).max(n);
        }
        let exact = Exact::of(ws);
        // The state, indexed once for the step's many "already holds" checks.
        let state = self.matcher.state(ws);
        for ((id, binding, call), aim) in applicable.iter().zip(aimed.iter()) {
            if left_out(aim) {
                continue;
            }
            let (targets, located) = aim;
            if self.memory.schema(*id).pre.len() < specificity.get(*call).copied().unwrap_or(0) {
                continue;
            }
            let s = self.memory.schema(*id);
            // A schema whose every prediction already holds predicts no change: nothing to do.
            if !s.post.is_empty()
                && !present.rules_out(&s.post)
                && (exact.holds(&s.post) || state.satisfies(&s.post, binding))
            {
                continue;
            }
            let scores = excitation::score_schema(&ctx, s, binding, targets, *located);
            out.push(Scored {
                pick: Pick::Schema {
                    id: *id,
                    binding: (*binding).clone(),
                    call: (*call).clone(),
                },
                scores,
                len: 1,
            });
        }
        // Whether a schema's postconditions already hold, memoised per last member.
        let mut holds: StepMap<SchemaId, bool> = StepMap::default();
        // `chain: eq8`: each member's object part, memoised per (member, first or not).
        let eq8 = matches!(
            self.config.readings.chain,
            ChainScore::Eq8 | ChainScore::Eq8Max | ChainScore::Eq8Own
        );
        let best_member = self.config.readings.chain == ChainScore::Eq8Max;
        let mut parts: StepMap<(SchemaId, bool), Option<excitation::ObjectPart>> =
            StepMap::default();
        // `recency: part`: each member's action as `PartRuns` keys it, memoised per member.
        let mut action_ids: StepMap<SchemaId, Option<u32>> = StepMap::default();
        // One buffer for every chain's members (a chain is scored from them, then dropped).
        let mut members: Vec<&Schema> = Vec::new();
        // `paths: best`: per last member, the slot of its best path so far and that path's
        // prob (Alg. 2 line 29); the chains are appended in the order their slots were opened.
        let paths = self.config.readings.paths;
        let mut best: StepMap<SchemaId, (usize, f64)> = StepMap::default();
        let mut kept: Vec<Scored> = Vec::new();
        for (cid, statics) in chain_ids {
            let c = self.memory.chain(cid);
            let Some(&last) = c.members.last() else {
                continue;
            };
            // A chain whose target state already holds has nothing to achieve.
            let done = *holds.entry(last).or_insert_with(|| {
                let post = &self.memory.schema(last).post;
                !present.rules_out(post) && state.satisfies(post, &Binding::default())
            });
            if done {
                continue;
            }
            members.clear();
            members.extend(c.members.iter().map(|m| self.memory.schema(*m)));
            let object = eq8.then(|| {
                combine_parts(
                    members.iter().enumerate().map(|(i, m)| {
                        *parts
                            .entry((m.id, i == 0))
                            .or_insert_with(|| self.member_part(&ctx, m, i == 0, &scene))
                    }),
                    best_member,
                )
            });
            // `recency: actions`: the chain's recency and C_r are its action sequence's.
            let pooled = (self.config.readings.recency == Recency::Actions
                || (self.config.readings.recency == Recency::Inherit && c.activations == 0))
                .then(|| {
                    let key: Vec<ActionTemplate> =
                        members.iter().map(|m| m.action.clone()).collect();
                    self.ran_actions
                        .get(&key)
                        .map(|&(last, succ, act)| ChainRecord {
                            last_run: last.max(c.last_run),
                            successes: succ,
                            activations: act,
                        })
                })
                .flatten();
            // `recency: part`: a never-run chain last ran when its actions last ran, one
            // after another, inside a chain that did.
            let part =
                (self.config.readings.recency == Recency::Part && c.activations == 0).then(|| {
                    let runs = &self.memory.part_runs;
                    let last = runs.last_run_of(members.iter().map(|m| {
                        *action_ids
                            .entry(m.id)
                            .or_insert_with(|| runs.action_id(&m.action))
                    }));
                    ChainRecord {
                        last_run: last.max(c.last_run),
                        ..c.record()
                    }
                });
            let record = pooled.or(part).unwrap_or_else(|| c.record());
            let scores = excitation::score_chain(&ctx, record, &members, statics, object.flatten());
            let scored = Scored {
                pick: Pick::Chain {
                    id: cid,
                    bound: None,
                },
                scores,
                len: members.len(),
            };
            let prob = |p: &dyn Fn(&Schema) -> f64| {
                members.iter().map(|m| p(m)).sum::<f64>() / members.len() as f64
            };
            let prob = match paths {
                PathChoice::All => {
                    out.push(scored);
                    continue;
                }
                PathChoice::Best => prob(&|m| excitation::lambda(&ctx, m)),
                PathChoice::BestRate => prob(&|m| m.success_rate()),
            };
            match best.get(&last).copied() {
                None => {
                    best.insert(last, (kept.len(), prob));
                    kept.push(scored);
                }
                Some((slot, p)) => {
                    let better = prob > p
                        || (prob == p && scored.scores.excitation > kept[slot].scores.excitation);
                    if better {
                        best.insert(last, (slot, prob));
                        kept[slot] = scored;
                    }
                }
            }
        }
        out.extend(kept);
        self.score_general_chains(&ctx, ws, &scene, general, &mut out);
        out
    }

    /// `chain_members: generalised`: score the generalised forms bound to `ws`, as chains of
    /// the schemas they stand for here. A form bound exactly as a concrete candidate chain is
    /// left out (that chain speaks for it), as is one whose target state already holds.
    fn score_general_chains(
        &self,
        ctx: &Ctx<'_>,
        ws: &[Observation],
        scene: &Scene<'_>,
        general: Vec<transfer::BoundChain>,
        out: &mut Vec<Scored>,
    ) {
        if general.is_empty() {
            return;
        }
        let calls = |members: &[&Schema]| -> Vec<Option<ActionCall>> {
            members
                .iter()
                .map(|m| m.action.instantiate(&Binding::default()))
                .collect()
        };
        let concrete: BTreeSet<Vec<Option<ActionCall>>> = out
            .iter()
            .filter_map(|s| match &s.pick {
                Pick::Chain { id, bound: None } => Some(*id),
                _ => None,
            })
            .map(|id| {
                let c = self.memory.chain(id);
                let members: Vec<&Schema> =
                    c.members.iter().map(|m| self.memory.schema(*m)).collect();
                calls(&members)
            })
            .collect();
        let eq8 = matches!(
            self.config.readings.chain,
            ChainScore::Eq8 | ChainScore::Eq8Max | ChainScore::Eq8Own
        );
        let best_member = self.config.readings.chain == ChainScore::Eq8Max;
        for g in general {
            let Some(c) = self.memory.get_chain(g.id) else {
                continue;
            };
            let members: Vec<&Schema> = g.members.iter().collect();
            if concrete.contains(&calls(&members)) {
                continue;
            }
            let Some(last) = members.last() else { continue };
            if self.matcher.satisfied(&last.post, ws, &Binding::default()) {
                continue;
            }
            let statics = excitation::ChainStatics::of(&members);
            let object = eq8.then(|| {
                combine_parts(
                    members
                        .iter()
                        .enumerate()
                        .map(|(i, m)| self.member_part(ctx, m, i == 0, scene)),
                    best_member,
                )
            });
            let scores =
                excitation::score_chain(ctx, c.record(), &members, statics, object.flatten());
            out.push(Scored {
                pick: Pick::Chain {
                    id: g.id,
                    bound: Some(g.bindings),
                },
                scores,
                len: members.len(),
            });
        }
    }

    /// A chain member's object part (eq. 8 for chains): the first member is scored by what its
    /// action is aimed at now, the later ones by the objects they are about (their focus).
    /// `None` when the member is about no object.
    fn member_part(
        &self,
        ctx: &Ctx<'_>,
        m: &Schema,
        first: bool,
        scene: &Scene<'_>,
    ) -> Option<excitation::ObjectPart> {
        let call = m.action.instantiate(&Binding::default())?;
        let (objects, located) = if first {
            self.targets_in(&call, scene)
        } else {
            let focus: Vec<Observation> = m
                .focus
                .iter()
                .filter(|p| !p.body)
                .filter_map(|p| p.instantiate(&Binding::default()))
                .collect();
            if focus.is_empty() {
                return None;
            }
            let located = self.spec.action(&call.name).is_some_and(|a| {
                a.params
                    .iter()
                    .any(|p| scene.observed.contains(p.name.as_str()))
            });
            let (mut object, mut similarity, novelty, habituation) = excitation::object_part(
                ctx,
                m,
                &Binding::default(),
                &focus.iter().collect::<Vec<_>>(),
                located,
            );
            // `chain: eq8_own`: its focus is its own experience, similarity 1 (the mean's
            // similarity term raised to ω1).
            if ctx.readings.chain == ChainScore::Eq8Own {
                object += ctx.weights.similarity * (1.0 - similarity);
                similarity = 1.0;
            }
            return Some((object, similarity, novelty, habituation));
        };
        if objects.is_empty() {
            return None;
        }
        Some(excitation::object_part(
            ctx,
            m,
            &Binding::default(),
            &objects,
            located,
        ))
    }

    /// Schemas whose preconditions the world state satisfies, with their bindings and the
    /// concrete action they would send (calls the body cannot take are left out).
    fn applicable(&self, ws: &[Observation]) -> Vec<(SchemaId, Binding, ActionCall)> {
        self.applicable_among(ws, &self.memory.candidates_for(ws, true))
            .into_iter()
            .filter_map(|(id, b, call)| {
                let call = call.or_else(|| self.fixed_calls.get(id).cloned().flatten())?;
                Some((id, b, call))
            })
            .collect()
    }

    /// The call of an entry of [`Agent::applicable_among`]: its own, or its schema's fixed
    /// call.
    fn call_of<'c>(&'c self, id: SchemaId, call: &'c Option<ActionCall>) -> Option<&'c ActionCall> {
        call.as_ref().or_else(|| self.fixed_calls.get(id)?.as_ref())
    }

    /// [`Agent::applicable`] of these candidates (`Memory::candidates_for`), for a selection
    /// step: a schema's call is `None` when it is its fixed call (`fixed_calls`), which is
    /// then not cloned. Same schemas, same order.
    fn applicable_among(
        &self,
        ws: &[Observation],
        candidates: &[u32],
    ) -> Vec<(SchemaId, Binding, Option<ActionCall>)> {
        // Mostly one entry per candidate (thousands of bootstrap reaches): grown, the list
        // was copied a dozen times a step.
        let mut out = Vec::with_capacity(candidates.len());
        for &sid in candidates {
            if let Some(call) = self.fixed_calls.get(SchemaId(sid)) {
                if call.is_some() {
                    out.push((SchemaId(sid), Binding::default(), None));
                }
                continue;
            }
            let s = self.memory.schema(SchemaId(sid));
            let limit = if s.generalised { 64 } else { 1 };
            for b in self.matcher.bindings(&s.pre, ws, limit) {
                if let Some(call) = s.action.instantiate(&b)
                    && self.callable(&call)
                {
                    out.push((s.id, b, Some(call)));
                }
            }
        }
        out
    }

    /// Brings `fixed_calls` up to date with the schemas learned since it was last called.
    fn cache_fixed_calls(&mut self) {
        let schemas = self.memory.schemas();
        for s in &schemas[self.fixed_calls.scanned.min(schemas.len())..] {
            if s.pre.is_empty() {
                let call = s
                    .action
                    .instantiate(&Binding::default())
                    .filter(|c| self.callable(c));
                self.fixed_calls.insert(s.id, call);
            }
        }
        self.fixed_calls.scanned = schemas.len();
    }

    /// Whether the body declares this action with these argument types and ranges.
    pub(crate) fn callable(&self, call: &ActionCall) -> bool {
        let Some(a) = self.spec.action(&call.name) else {
            return false;
        };
        a.params.len() == call.args.len()
            && a.params
                .iter()
                .zip(&call.args)
                .all(|(p, v)| match (&p.kind, v) {
                    (ParamKind::Int { min, max }, Value::Int(i)) => min <= i && i <= max,
                    (ParamKind::Float { min, max }, v) => {
                        v.as_f64().is_some_and(|f| *min <= f && f <= *max)
                    }
                    (ParamKind::Sym { choices }, Value::Sym(s)) => {
                        choices.iter().any(|c| *c == **s)
                    }
                    (ParamKind::Bool, Value::Bool(_)) => true,
                    _ => false,
                })
    }

    /// The objects an action is aimed at (docs/model.md, "object–action pairs"): those observed
    /// with the values of its location arguments (`reach 1 3` → the object at x 1, y 3); for an
    /// action without them, the objects where the body is; with no body position, all objects.
    /// The flag says whether the action has location arguments.
    fn targets<'a>(
        &self,
        call: &ActionCall,
        ws: &'a [Observation],
    ) -> (Vec<&'a Observation>, bool) {
        self.targets_in(call, &self.scene(ws))
    }

    /// What [`Agent::targets`] needs of a world state, computed once per step.
    fn scene<'a>(&self, ws: &'a [Observation]) -> Scene<'a> {
        let objects: Vec<&Observation> = ws.iter().filter(|o| !o.body).collect();
        let observed: BTreeSet<&'a str> = objects
            .iter()
            .flat_map(|o| o.props.keys().map(|k| k.as_str()))
            .collect();
        let mut body_at: BTreeMap<String, Value> = BTreeMap::new();
        for b in ws.iter().filter(|o| o.body) {
            for (k, v) in &b.props {
                if self.memory.location_props.contains(k.as_str()) && observed.contains(k.as_str())
                {
                    body_at.insert(k.to_string(), v.clone());
                }
            }
        }
        let plans = self
            .spec
            .actions
            .iter()
            .map(|a| {
                let mut want: BTreeMap<&str, usize> = BTreeMap::new();
                for (i, p) in a.params.iter().enumerate() {
                    if observed.contains(p.name.as_str()) {
                        want.insert(p.name.as_str(), i);
                    }
                }
                let keys: Vec<String> = want.keys().map(|k| k.to_string()).collect();
                let args: Vec<usize> = want.values().copied().collect();
                let identity =
                    args.len() == a.params.len() && args.iter().enumerate().all(|(i, &a)| i == a);
                let plan = AimPlan {
                    params: a.params.len(),
                    keys,
                    args,
                    identity,
                };
                (a.name.clone(), plan)
            })
            .collect();
        Scene {
            objects,
            observed,
            body_at,
            by_place: RefCell::default(),
            by_number: RefCell::default(),
            plans,
            at_body: std::cell::OnceCell::new(),
        }
    }

    /// The objects observed with these values of these properties, in order (`Places`,
    /// built on first use per set of names).
    fn objects_at<'a>(scene: &Scene<'a>, keys: &[String], vals: &[Value]) -> Vec<&'a Observation> {
        let mut by_place = scene.by_place.borrow_mut();
        let at = match by_place.iter().position(|(k, _)| k[..] == *keys) {
            Some(at) => at,
            None => {
                let mut places: Places = StepMap::default();
                for (i, o) in scene.objects.iter().enumerate() {
                    let vals: Option<Vec<Value>> = keys
                        .iter()
                        .map(|k| o.props.get(k.as_str()).cloned())
                        .collect();
                    if let Some(vals) = vals {
                        places.entry(vals).or_default().push(i);
                    }
                }
                by_place.push((keys.to_vec(), places));
                by_place.len() - 1
            }
        };
        by_place[at].1.get(vals).map_or_else(Vec::new, |ix| {
            ix.iter().map(|&i| scene.objects[i]).collect()
        })
    }

    /// [`Agent::targets_in`] without a numeric tolerance, from the step's [`AimPlan`]s: no
    /// map or key is built per call. `None` when the call does not fit its action's plan
    /// (another number of arguments); the caller then takes the general path.
    fn targets_planned<'a>(
        &self,
        call: &ActionCall,
        scene: &Scene<'a>,
    ) -> Option<(Vec<&'a Observation>, bool)> {
        let plan = scene
            .plans
            .iter()
            .find(|(n, _)| *n == call.name)
            .map(|(_, p)| p);
        let Some(plan) = plan.filter(|p| !p.keys.is_empty()) else {
            // No location argument observed (or no such action): aimed where the body is.
            if scene.body_at.is_empty() {
                return None;
            }
            let t = scene.at_body.get_or_init(|| {
                let keys: Vec<String> = scene.body_at.keys().cloned().collect();
                let vals: Vec<Value> = scene.body_at.values().cloned().collect();
                Agent::objects_at(scene, &keys, &vals)
            });
            return Some((t.clone(), false));
        };
        if call.args.len() != plan.params {
            return None;
        }
        let t = if plan.identity {
            Agent::objects_at(scene, &plan.keys, &call.args)
        } else {
            let vals: Vec<Value> = plan.args.iter().map(|&i| call.args[i].clone()).collect();
            Agent::objects_at(scene, &plan.keys, &vals)
        };
        Some((t, true))
    }

    fn targets_in<'a>(&self, call: &ActionCall, scene: &Scene<'a>) -> (Vec<&'a Observation>, bool) {
        if !self.matcher.tolerant()
            && let Some(t) = self.targets_planned(call, scene)
        {
            return t;
        }
        self.targets_general(call, scene)
    }

    /// [`Agent::targets_in`] read directly off the action's parameters (the definition; the
    /// planned path must agree with it, `aim_check.rs`).
    fn targets_general<'a>(
        &self,
        call: &ActionCall,
        scene: &Scene<'a>,
    ) -> (Vec<&'a Observation>, bool) {
        let mut want: BTreeMap<&str, &Value> = BTreeMap::new();
        if let Some(a) = self.spec.action(&call.name) {
            for (p, v) in a.params.iter().zip(&call.args) {
                if scene.observed.contains(p.name.as_str()) {
                    want.insert(p.name.as_str(), v);
                }
            }
        }
        let located = !want.is_empty();
        if want.is_empty() {
            want = scene.body_at.iter().map(|(k, v)| (k.as_str(), v)).collect();
        }
        if want.is_empty() {
            return (scene.objects.clone(), located);
        }
        if !self.matcher.tolerant() {
            // Exactly the objects the filter below keeps, in the same order.
            let keys: Vec<String> = want.keys().map(|k| k.to_string()).collect();
            let vals: Vec<Value> = want.values().map(|v| (*v).clone()).collect();
            return (Agent::objects_at(scene, &keys, &vals), located);
        }
        let keeps = |o: &Observation| {
            want.iter().all(|(k, v)| {
                o.props
                    .get(*k)
                    .is_some_and(|ov| self.matcher.same(&o.sensor, k, ov, v))
            })
        };
        // The objects a number of the first wanted property admits, looked up; the filter
        // then decides, so these are exactly the objects it keeps of all, in scene order.
        let t: Vec<&Observation> = match self.within_reach(scene, &want) {
            Some(cands) => cands
                .into_iter()
                .map(|i| scene.objects[i])
                .filter(|o| keeps(o))
                .collect(),
            None => scene.objects.iter().copied().filter(|o| keeps(o)).collect(),
        };
        (t, located)
    }

    /// With a numeric tolerance: the positions (ascending) of the scene's objects whose value
    /// of the first wanted property may be the same as the wanted number (a superset of those
    /// [`Matcher::same`] accepts); `None` when that value is not a finite number.
    fn within_reach(&self, scene: &Scene<'_>, want: &BTreeMap<&str, &Value>) -> Option<Vec<usize>> {
        let (&key, value) = want.iter().next()?;
        let v = value.as_f64().filter(|v| v.is_finite())?;
        let mut by_number = scene.by_number.borrow_mut();
        let at = match by_number.iter().position(|(k, _)| k == key) {
            Some(at) => at,
            None => {
                let mut numbered: Numbered<'_> = Vec::new();
                for (i, o) in scene.objects.iter().enumerate() {
                    let Some(ov) = o.props.get(key) else {
                        continue;
                    };
                    let at = match numbered.iter().position(|(s, ..)| *s == o.sensor.as_str()) {
                        Some(at) => at,
                        None => {
                            let reach = self.matcher.reach(&o.sensor, key);
                            numbered.push((o.sensor.as_str(), reach, Vec::new(), Vec::new()));
                            numbered.len() - 1
                        }
                    };
                    match ov.as_f64().filter(|x| x.is_finite()) {
                        Some(x) => numbered[at].2.push((x, i)),
                        None => numbered[at].3.push(i),
                    }
                }
                for (_, _, sorted, _) in numbered.iter_mut() {
                    sorted.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                }
                by_number.push((key.to_string(), numbered));
                by_number.len() - 1
            }
        };
        let mut out: Vec<usize> = Vec::new();
        for (_, reach, sorted, other) in &by_number[at].1 {
            out.extend_from_slice(other);
            match reach {
                // Widened a little: rounding at the edge must not lose an object `same`
                // would keep (the filter after this decides).
                Some(r) => {
                    let r = r * (1.0 + 1e-9) + 1e-9;
                    let lo = sorted.partition_point(|(x, _)| *x < v - r);
                    let hi = sorted.partition_point(|(x, _)| *x <= v + r);
                    out.extend(sorted[lo..hi].iter().map(|(_, i)| *i));
                }
                None => out.extend(sorted.iter().map(|(_, i)| *i)),
            }
        }
        out.sort_unstable();
        Some(out)
    }

    /// Alg. 2 as a path search on the pre/post graph: every path of 2..=chain_limit schemas
    /// from a schema applicable now ends in a target state (its last schema's postconditions).
    /// New paths are registered as chains; chains that failed last step sit this one out.
    fn find_chains(
        &mut self,
        applicable: &[SchemaId],
        mut first_links: StepMap<SchemaId, Vec<(SchemaId, ChainStatics)>>,
        now: u64,
    ) -> Vec<(ChainId, ChainStatics)> {
        let limit = self.config.chain_limit;
        // In id order, once each (a sorted vector: thousands of bootstrap reaches a step).
        let mut starts: Vec<SchemaId> = applicable
            .iter()
            .filter(|id| !self.memory.schema(**id).generalised)
            .copied()
            .collect();
        starts.sort_unstable();
        starts.dedup();
        let budget = self.config.readings.chain_budget as usize;
        let mut cache = std::mem::take(&mut self.paths);
        cache.check((
            self.memory.index.links_version,
            self.memory.chains.epoch(),
            limit,
        ));
        // The starts searched from, in order, with how many of their paths the budget keeps
        // and whether their chains are known from an earlier step.
        let mut used: Vec<(SchemaId, usize, bool)> = Vec::new();
        if limit >= 2 {
            let mut links: StepMap<SchemaId, std::rc::Rc<[(SchemaId, ChainStatics)]>> =
                StepMap::default();
            let mut total = 0;
            let mut path = Vec::with_capacity(limit);
            for s in starts {
                if total >= budget {
                    break;
                }
                let left = budget - total;
                // A bootstrap start's links from the present state (`bootstrap_links:
                // predicted`) join its graph links; a bootstrap schema is never a later member
                // (nothing links to a schema without preconditions), so they hold for the
                // first step only, and a search from another start never reads them.
                let own = first_links.remove(&s).map(|mut extra| {
                    extra.extend(self.memory.links(s));
                    extra.sort_unstable_by_key(|(t, _)| *t);
                    extra.dedup_by_key(|(t, _)| *t);
                    extra
                });
                // A start with no out-links (most bootstrap reaches: nothing links from a
                // schema whose prediction is the body alone) leads nowhere: not searched.
                if own.is_none() && !self.memory.has_links(s) {
                    continue;
                }
                let kept = cache.find(s, &own, left);
                if !kept {
                    let mut found = Paths::default();
                    if let Some(own) = &own {
                        links.insert(s, own.as_slice().into());
                    }
                    path.clear();
                    path.push(s);
                    self.extend_paths(
                        &mut path,
                        ChainStatics::default(),
                        (limit, left),
                        &mut links,
                        &mut found,
                    );
                    // Most starts (the bootstrap reaches aimed at nothing) lead nowhere:
                    // searching them again costs less than keeping that.
                    if found.len() == 0 && own.is_none() {
                        continue;
                    }
                    let complete = found.len() < left;
                    cache.insert(
                        s,
                        Found {
                            own,
                            paths: found,
                            chains: Vec::new(),
                            complete,
                            used: now,
                        },
                    );
                }
                let Some(f) = cache.front(s) else {
                    continue;
                };
                f.used = now;
                let n = f.paths.len().min(left);
                used.push((s, n, kept));
                total += n;
            }
        }
        // A failure rules out the chain (or, `failure: actions`, every chain with its actions)
        // for `sit_out` steps (section 2.2.1: the next one).
        let sit_out = u64::from(self.config.readings.sit_out);
        let recent = |f: u64| f < now && now - f <= sit_out;
        self.failed_actions.retain(|_, f| recent(*f));
        let by_actions =
            self.config.readings.failure == Failure::Actions && !self.failed_actions.is_empty();
        let epoch = self.memory.chains.epoch();
        let mut ids = Vec::with_capacity(used.iter().map(|u| u.1).sum());
        for &(s, n, kept) in &used {
            let Some(f) = cache.front(s) else {
                continue;
            };
            for i in 0..n {
                let (p, st) = f.paths.get(i);
                // A kept search's chains are the ones looking its paths up would find, while
                // no chain has been forgotten (a new chain found earlier in this step may
                // have swept some).
                let c = match f.chains.get(i) {
                    Some(&c) if kept && self.memory.chains.epoch() == epoch => {
                        self.memory.chains.see(c, now);
                        c
                    }
                    _ => self.memory.chain_for(p),
                };
                if i < f.chains.len() {
                    f.chains[i] = c;
                } else {
                    f.chains.push(c);
                }
                if self.memory.chain(c).failed_at.is_some_and(recent) {
                    continue;
                }
                if by_actions && self.failed_by_actions(p) {
                    continue;
                }
                ids.push((c, st));
            }
        }
        // A sweep in this step may have forgotten chains that searches not used up to their
        // end name: those are searched again.
        if self.memory.chains.epoch() != epoch {
            cache.by_start.clear();
        }
        cache.drop_unused(now);
        self.paths = cache;
        ids
    }

    /// `failure: actions`: whether a chain of these members has the action sequence of a chain
    /// that failed recently (`failed_actions` holds only those); compared in place, without
    /// building the sequence (one per path found).
    fn failed_by_actions(&self, members: &[SchemaId]) -> bool {
        self.failed_actions.keys().any(|k| {
            k.len() == members.len()
                && k.iter()
                    .zip(members)
                    .all(|(a, m)| *a == self.memory.schema(*m).action)
        })
    }

    /// `bootstrap_links: predicted`: for each applicable bootstrap schema aimed at an object,
    /// the learned schemas its prediction written over `ws` would let run (and would still
    /// change something), with the link weights. A link needs the start to bring about a
    /// value the next schema's preconditions ask for (`links::enables`), so the step's
    /// candidates are indexed by the values their preconditions ask for, and each start
    /// looks up only those its prediction sets (with a numeric tolerance, values are not
    /// keys: every candidate is checked).
    /// `aimed`: what each applicable schema is aimed at, in the same order.
    fn predicted_links(
        &self,
        ws: &[Observation],
        applicable: &[(SchemaId, Binding, Option<ActionCall>)],
        aimed: &[(Vec<&Observation>, bool)],
        candidates: &[u32],
    ) -> StepMap<SchemaId, Vec<(SchemaId, ChainStatics)>> {
        let mut out: StepMap<SchemaId, Vec<(SchemaId, ChainStatics)>> = StepMap::default();
        if self.config.readings.bootstrap_links != BootstrapLinks::Predicted {
            return out;
        }
        let tolerant = self.matcher.tolerant();
        // Learned schemas filed under what `ws` shows (a bootstrap prediction changes only
        // the body, so a schema filed under the body as predicted, not as it is, is missed).
        let learned: Vec<&Schema> = candidates
            .iter()
            .map(|&t| self.memory.schema(SchemaId(t)))
            .filter(|t| !t.generalised && !t.bootstrap && !t.pre.is_empty())
            .collect();
        if learned.is_empty() {
            return out;
        }
        type Wanted<'v> = (&'v str, bool, &'v str, &'v Value);
        let mut wants: StepMap<Wanted<'_>, Vec<SchemaId>> = StepMap::default();
        if !tolerant {
            for t in &learned {
                for q in &t.pre {
                    for (k, term) in &q.props {
                        if let schema::Term::Val(v) = term {
                            let key = (q.sensor.as_str(), q.body, k.as_str(), v);
                            wants.entry(key).or_default().push(t.id);
                        }
                    }
                }
            }
        }
        let mut predicted: Option<Vec<Observation>> = None;
        for ((id, binding, _), (targets, _)) in applicable.iter().zip(aimed) {
            let s = self.memory.schema(*id);
            if !s.pre.is_empty() || s.generalised || targets.is_empty() {
                continue;
            }
            let mut next: Vec<SchemaId> = if tolerant {
                learned
                    .iter()
                    .filter(|t| links::enables(&self.matcher, s, t))
                    .map(|t| t.id)
                    .collect()
            } else {
                let sets: Vec<Observation> = s
                    .post
                    .iter()
                    .filter_map(|p| p.instantiate(binding))
                    .collect();
                sets.iter()
                    .flat_map(|o| {
                        o.props.iter().filter_map(|(k, v)| {
                            wants.get(&(o.sensor.as_str(), o.body, k.as_str(), v))
                        })
                    })
                    .flatten()
                    .copied()
                    .collect()
            };
            if next.is_empty() {
                continue;
            }
            next.sort_unstable();
            next.dedup();
            // The start's prediction (`Agent::predict`), written over one copy of the world
            // and undone after: whether a condition holds does not depend on the order.
            let state = predicted.get_or_insert_with(|| ws.to_vec());
            let Some(undo) = plan::write_prediction(s, binding, state) else {
                continue;
            };
            let found: Vec<(SchemaId, ChainStatics)> = next
                .into_iter()
                .filter_map(|t| Some((t, self.memory.predicted_link(*id, t, state)?)))
                .collect();
            undo.undo(state);
            if !found.is_empty() {
                out.insert(*id, found);
            }
        }
        out
    }

    /// Depth-first over the graph, carrying the sum of the link weights (the chain's Diff).
    /// `links` memoises each schema's out-links for the search (the graph does not change
    /// while it runs, and a schema is reached by many paths).
    fn extend_paths(
        &self,
        path: &mut Vec<SchemaId>,
        sum: ChainStatics,
        (limit, budget): (usize, usize),
        links: &mut StepMap<SchemaId, std::rc::Rc<[(SchemaId, ChainStatics)]>>,
        out: &mut Paths,
    ) {
        if path.len() >= limit {
            return;
        }
        let Some(&last) = path.last() else { return };
        let next_links = links
            .entry(last)
            .or_insert_with(|| self.memory.links(last).into())
            .clone();
        for &(next, w) in next_links.iter() {
            if out.len() >= budget {
                return;
            }
            if path.contains(&next) {
                continue;
            }
            path.push(next);
            out.push(path, sum + w);
            self.extend_paths(path, sum + w, (limit, budget), links, out);
            path.pop();
        }
    }

    /// The trace's candidates: `scored` in the order `order` gives.
    fn candidates(&self, scored: &[Scored], order: &[u32]) -> Vec<Candidate> {
        order
            .iter()
            .map(|&i| &scored[i as usize])
            .map(|s| {
                let (id, kind, actions) = match &s.pick {
                    Pick::Schema { id, call, .. } => {
                        (id.to_string(), StepKind::Schema, vec![call.to_string()])
                    }
                    Pick::Chain { id, bound } => (
                        id.to_string(),
                        StepKind::Chain,
                        self.memory
                            .chain(*id)
                            .members
                            .iter()
                            .enumerate()
                            .map(|(i, m)| {
                                let a = &self.memory.schema(*m).action;
                                bound
                                    .as_ref()
                                    .and_then(|b| b.get(i))
                                    .and_then(|b| a.instantiate(b))
                                    .map_or_else(|| a.to_string(), |c| c.to_string())
                            })
                            .collect(),
                    ),
                };
                Candidate {
                    id,
                    kind,
                    actions,
                    excitation: s.scores.excitation,
                    similarity: s.scores.similarity,
                    novelty: s.scores.novelty,
                    habituation: s.scores.habituation,
                    lambda: s.scores.lambda,
                }
            })
            .collect()
    }

    #[allow(clippy::type_complexity)]
    fn run_schema(
        &mut self,
        body: &mut dyn Body,
        id: SchemaId,
        binding: &Binding,
        call: ActionCall,
        before: Vec<Observation>,
        now: u64,
    ) -> Result<(StepKind, String, Vec<ActionCall>, Mode, bool, Vec<SchemaId>), BodyError> {
        body.act(&call)?;
        self.memory.record_run(id, now);
        let after = body.perceive()?;
        let (success, learned) = self.learn(id, binding, &call, &before, &after, now);
        self.note_succession(id, success, &learned);
        Ok((
            StepKind::Schema,
            id.to_string(),
            vec![call],
            Mode::Single,
            success,
            learned.into_iter().collect(),
        ))
    }

    /// Alg. 3 for a chain: a chain reflex checks the world after every schema and stops at the
    /// first mismatch; a motor program checks only the final postconditions.
    #[allow(clippy::type_complexity)]
    #[allow(clippy::too_many_arguments)]
    fn run_chain(
        &mut self,
        body: &mut dyn Body,
        cid: ChainId,
        bound: Option<Vec<Binding>>,
        ws: Vec<Observation>,
        now: u64,
        outcomes: &mut Vec<Member>,
    ) -> Result<(StepKind, String, Vec<ActionCall>, Mode, bool, Vec<SchemaId>), BodyError> {
        let th = self.config.motor_program;
        let (members, motor) = {
            let Some(c) = self.memory.chain_mut(cid) else {
                return Err(BodyError::new(format!("chain {cid} is no longer held"))
                    .with_help("this is a bug in dps: please report it with the scenario"));
            };
            let reliability = if c.activations == 0 {
                0.0
            } else {
                f64::from(c.successes) / f64::from(c.activations)
            };
            let motor = c.successes >= th.min_successes && reliability > th.min_rate;
            c.activations += 1;
            c.last_run = now;
            c.motor = motor;
            (c.members.clone(), motor)
        };
        let mode = if motor { Mode::Motor } else { Mode::Reflex };
        let mut actions = Vec::new();
        let mut learned = Vec::new();
        let mut before = ws;
        let mut ok = true;
        let n = members.len();
        outcomes.extend(members.iter().map(|m| Member {
            id: m.to_string(),
            ran: false,
            success: None,
        }));
        let outcome: Result<(), BodyError> = (|| {
            for (i, m) in members.iter().enumerate() {
                let s = self.memory.schema(*m);
                let binding = bound
                    .as_ref()
                    .and_then(|b| b.get(i).cloned())
                    .unwrap_or_default();
                let Some(call) = s.action.instantiate(&binding) else {
                    ok = false;
                    return Ok(());
                };
                body.act(&call)?;
                self.memory.set_context(&before);
                self.memory.record_run(*m, now);
                actions.push(call.clone());
                outcomes[i].ran = true;
                // Inside a motor program's range of a chain of chains, only its last schema is
                // checked (`hierarchy.rs`).
                if (!motor && !self.memory.programs.inner(cid, i)) || i + 1 == n {
                    let after = body.perceive()?;
                    let (success, l) = self.learn(*m, &binding, &call, &before, &after, now);
                    self.note_succession(*m, success, &l);
                    learned.extend(l);
                    before = after;
                    outcomes[i].success = Some(success);
                    let s = self.memory.schema(*m);
                    let goes_on = success
                        || (self.config.readings.success == Success::Chains
                            && self.came_about(s, &binding, &self.matcher.state(&before), true));
                    if !goes_on {
                        ok = false;
                        return Ok(());
                    }
                } else {
                    // A motor program does not look; the member counts as run.
                }
            }
            Ok(())
        })();
        if outcome.is_err() {
            ok = false;
        }
        if ok {
            // The final state confirms the whole program (or a program's range): the members
            // that ran unchecked count as successes too.
            for (m, o) in members.iter().zip(outcomes.iter()) {
                if o.ran && o.success.is_none() {
                    self.memory.schema_mut(*m).successes += 1;
                }
            }
        }
        // A chain that has run is never forgotten (it has an activation now).
        if ok {
            self.chain_succeeded(cid);
        }
        if let Some(c) = self.memory.chain_mut(cid) {
            if ok {
                c.successes += 1;
            } else {
                c.failed_at = Some(now);
                c.motor = false;
            }
        }
        if self.config.readings.chain_depth == ChainDepth::Two {
            let motor_now = self.memory.get_chain(cid).is_some_and(|c| c.motor);
            self.memory.note_program(cid, motor_now);
        }
        let key: Vec<ActionTemplate> = members
            .iter()
            .map(|m| self.memory.schema(*m).action.clone())
            .collect();
        if self.config.readings.recency == Recency::Part {
            // The members that ran (a failure ends the run), as `recency: part` counts them.
            let ran = outcomes.iter().take_while(|o| o.ran).count().min(key.len());
            self.memory.part_runs.record(&key[..ran], now);
        }
        if matches!(
            self.config.readings.recency,
            Recency::Actions | Recency::Inherit
        ) {
            let e = self.ran_actions.entry(key.clone()).or_insert((0, 0, 0));
            e.0 = e.0.max(now);
            e.1 += u32::from(ok);
            e.2 += 1;
        }
        if !ok {
            self.failed_actions.insert(key, now);
        }
        outcome?;
        Ok((StepKind::Chain, cid.to_string(), actions, mode, ok, learned))
    }

    /// `links: experienced`: record that what this execution did followed what the last one
    /// did. What it did is the schema learned from it, else the schema itself if it
    /// succeeded; an execution that failed and taught nothing breaks the succession.
    fn note_succession(&mut self, ran: SchemaId, success: bool, learned: &[SchemaId]) {
        if self.config.readings.links != Links::Experienced {
            return;
        }
        let described = learned
            .iter()
            .copied()
            .find(|l| !self.memory.schema(*l).generalised)
            .or(success.then_some(ran));
        if let (Some(a), Some(b)) = (self.last_described, described) {
            self.memory.add_succession(a, b);
        }
        self.last_described = described;
    }

    /// Whether what `s` predicts came about in `after`: its effects (`by_effects`, for a
    /// schema that has any: `success: effects`, and a chain's going on under `chains`), else
    /// its postconditions.
    fn came_about(&self, s: &Schema, binding: &Binding, after: &State, by_effects: bool) -> bool {
        if by_effects && !s.effects.is_empty() {
            self.effects_came_about(s, binding, after)
        } else {
            holds_exactly(&s.post, after.observations()) || after.satisfies(&s.post, binding)
        }
    }

    /// `success: effects`: what schema `s` brought about when it was learned came about again
    /// in `after`, and the objects of its preconditions that it changed or removed are gone.
    fn effects_came_about(&self, s: &Schema, binding: &Binding, after: &State) -> bool {
        after.satisfies(&s.effects, binding)
            && s.pre
                .iter()
                .filter(|p| !p.body && !s.post.contains(p))
                .all(|p| {
                    p.instantiate(binding)
                        .is_none_or(|o| !after.observations().contains(&o))
                })
    }

    /// Count the outcome of one executed schema and, when the world did something it did not
    /// predict, record the experience as a new schema (section 2). Returns success and what was
    /// learned.
    fn learn(
        &mut self,
        id: SchemaId,
        binding: &Binding,
        call: &ActionCall,
        before: &[Observation],
        after: &[Observation],
        now: u64,
    ) -> (bool, Vec<SchemaId>) {
        let s = self.memory.schema(id);
        // Under `effects`, what it brought about came about again and what it changed or
        // removed is gone (docs/model.md, "Success"): a bystander that differs is no failure.
        let reading = self.config.readings.success;
        let by_effects = matches!(reading, Success::Effects | Success::EffectsPost);
        // The state after, indexed once for both questions.
        let after_state = self.matcher.state(after);
        let success = self.came_about(s, binding, &after_state, by_effects);
        // `effects_post`: learned from whenever the postconditions do not hold, success or not.
        let as_predicted = if reading == Success::EffectsPost {
            self.came_about(s, binding, &after_state, false)
        } else {
            success
        };
        // The schema's focus as observed afterwards: it appeared in a schema (eq. 3).
        let mut featured: Vec<Observation> = after
            .iter()
            .filter(|o| {
                s.focus
                    .iter()
                    .any(|p| self.matcher.matches(p, o, &mut binding.clone()))
            })
            .cloned()
            .collect();
        // Set lookups, not `contains` scans: a world of n objects costs n, not n² (issue 9).
        let before_set: StepSet<&Observation> = before.iter().collect();
        let after_set: StepSet<&Observation> = after.iter().collect();
        let mut appeared: Vec<&Observation> =
            after.iter().filter(|o| !before_set.contains(o)).collect();
        let mut vanished: Vec<&Observation> =
            before.iter().filter(|o| !after_set.contains(o)).collect();
        if self.config.readings.change == Change::Tolerant && self.matcher.tolerant() {
            // An observation that appeared and one that vanished, alike within the tolerance,
            // are one thing perceived twice: neither changed. Only the inexact ones are
            // compared, so a noise-free world compares nothing.
            let (was, now) = (vanished.clone(), appeared.clone());
            appeared = self.matcher.without_alike(&now, &was);
            vanished = self.matcher.without_alike(&was, &now);
        }
        let unpredicted = appeared.iter().any(|o| {
            !s.post
                .iter()
                .any(|p| self.matcher.matches(p, o, &mut binding.clone()))
        });
        let changed = !appeared.is_empty() || !vanished.is_empty();
        let generalised = s.generalised;
        let bootstrap = s.bootstrap;
        // The action of the object–action pairs this execution counts (eqs. 2–5).
        let action = self.memory.pair_action_of(call);
        if success {
            self.memory.schema_mut(id).successes += 1;
        }
        let focus_of = |agent: &Agent| -> Vec<Pattern> {
            let (targets, _) = agent.targets(call, before);
            let mut focus: Vec<Pattern> = Vec::new();
            for o in targets
                .into_iter()
                .chain(appeared.iter().copied())
                .chain(vanished.iter().copied())
                .filter(|o| !o.body)
            {
                let p = Pattern::of(o);
                if !focus.contains(&p) {
                    focus.push(p);
                }
            }
            focus
        };
        // `generalised_stats: bound`: a generalised schema counts, for the perceptions it was
        // bound to here, as the concrete schema it stands for (its stored focus is not theirs).
        // `bootstrap_stats: bound`: so does a bootstrap schema (its focus is empty).
        let readings = &self.config.readings;
        if (generalised && readings.generalised_stats == GeneralisedStats::Bound)
            || (bootstrap && readings.bootstrap_stats == BootstrapStats::Bound)
        {
            let here: Vec<Observation> = focus_of(self)
                .iter()
                .filter_map(|p| p.instantiate(&Binding::default()))
                .collect();
            featured.extend(here.iter().filter(|o| after_set.contains(o)).cloned());
            self.memory.record_bound_run(id, &action, &here, now);
        }
        let mut learned = Vec::new();
        if changed && (!as_predicted || unpredicted) {
            let focus = focus_of(self);
            let new = Schema {
                id: SchemaId(0),
                action: ActionTemplate::of(call),
                pre: self.preconditions(call, before, &vanished),
                post: after.iter().map(Pattern::of).collect(),
                activations: 0,
                successes: 0,
                last_run: 0,
                generalised: false,
                bootstrap: false,
                sources: Vec::new(),
                focus,
                effects: effects(&vanished, &appeared),
            };
            if self.memory.find(&new).is_none() {
                featured.extend(
                    new.focus
                        .iter()
                        .filter_map(|p| p.instantiate(&Binding::default()))
                        .filter(|o| after_set.contains(o)),
                );
                let nid = self.memory.add(new);
                learned.push(nid);
                if let Some(g) = generalise::generalise(&mut self.memory, nid) {
                    learned.push(g);
                }
            }
        }
        let confirmed: Vec<Observation> = {
            let s = self.memory.schema(id);
            let hit = self.matcher.matched_by_any(&s.post, after, binding);
            after
                .iter()
                .zip(hit)
                .filter(|(o, hit)| !o.body && *hit)
                .map(|(o, _)| o.clone())
                .collect()
        };
        self.memory.count_featured(&featured, &action, now);
        self.memory.count_confirmed(&confirmed, &action);
        (success, learned)
    }
}

impl Agent {
    /// What held before an action, as the preconditions of the schema that records it: the
    /// whole world state (`conditions: world`) or the objects the action was aimed at and the
    /// body (`conditions: focus`), except the body properties the action's own arguments set
    /// (the hand position before `reach x y` is no condition of reaching; its grip is).
    /// `changed` are the observations of `before` the action changed (`conditions: changed`).
    fn preconditions(
        &self,
        call: &ActionCall,
        before: &[Observation],
        changed: &[&Observation],
    ) -> Vec<Pattern> {
        let set: BTreeSet<&str> = self
            .spec
            .action(&call.name)
            .map(|a| a.params.iter().map(|p| p.name.as_str()).collect())
            .unwrap_or_default();
        let kept = self.kept(call, before, changed);
        before
            .iter()
            .filter(|o| kept.as_ref().is_none_or(|k| k.contains(o)))
            .map(|o| {
                let mut p = Pattern::of(o);
                if o.body {
                    p.props.retain(|k, _| !set.contains(k.as_str()));
                }
                p
            })
            .filter(|p| !p.props.is_empty())
            .collect()
    }

    /// `conditions: focus`: the observations of a state a learned schema's preconditions keep
    /// (the body and the objects the action is aimed at; `changed` also those the action
    /// changed); `None` keeps the whole state. The postconditions always keep the whole state
    /// after: they are what the next schema of a chain is checked against.
    fn kept<'a>(
        &self,
        call: &ActionCall,
        ws: &'a [Observation],
        changed: &[&Observation],
    ) -> Option<Vec<&'a Observation>> {
        let conditions = self.config.readings.conditions;
        if conditions == Conditions::World {
            return None;
        }
        let (targets, _) = self.targets(call, ws);
        let also_changed = conditions == Conditions::Changed;
        let carried = conditions == Conditions::Carried;
        let placeless = |o: &Observation| {
            !o.props
                .keys()
                .any(|k| self.memory.location_props.contains(k.as_str()))
        };
        Some(
            ws.iter()
                .filter(|o| {
                    o.body
                        || targets.contains(o)
                        || (also_changed && changed.contains(o))
                        || (carried && placeless(o) && !changed.contains(o))
                })
                .collect(),
        )
    }
}

/// What an action brought about: for each observation that appeared, the properties whose
/// values are new (against the vanished observation of the same sensor that shares the most
/// values with it: the same thing before); all of them when nothing of that sensor vanished.
fn effects(vanished: &[&Observation], appeared: &[&Observation]) -> Vec<Pattern> {
    appeared
        .iter()
        .filter_map(|a| {
            let was = vanished
                .iter()
                .filter(|v| v.sensor == a.sensor && v.body == a.body)
                .max_by_key(|v| a.shared_values(v));
            let mut p = Pattern::of(a);
            if let Some(was) = was {
                p.props.retain(|k, _| was.props.get(k) != a.props.get(k));
            }
            (!p.props.is_empty()).then_some(p)
        })
        .collect()
}

/// The seed of one step's random tie-break: the run's seed and the step, so a resumed run
/// breaks its ties as an uninterrupted one would.
fn tie_seed(seed: u64, now: u64) -> u64 {
    // SplitMix64's finaliser spreads neighbouring steps over the whole range.
    let mut z = seed ^ now.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Eq. 8 for a chain: its object part from its members' (`chain: eq8`, the mean of those about
/// some object; `eq8_max`, the most exciting one). `None` if no member is about an object.
fn combine_parts(
    parts: impl Iterator<Item = Option<excitation::ObjectPart>>,
    best_member: bool,
) -> Option<excitation::ObjectPart> {
    let mut sum = (0.0, 0.0, 0.0, 0.0);
    let mut best: Option<excitation::ObjectPart> = None;
    let mut n = 0.0;
    for p in parts.flatten() {
        sum = (sum.0 + p.0, sum.1 + p.1, sum.2 + p.2, sum.3 + p.3);
        n += 1.0;
        if best.is_none_or(|b| p.0 > b.0) {
            best = Some(p);
        }
    }
    if best_member {
        best
    } else {
        (n > 0.0).then(|| (sum.0 / n, sum.1 / n, sum.2 / n, sum.3 / n))
    }
}

/// The winner (Alg. 1 lines 20 and 42): the most excited schema or chain; a chain wins an
/// equal excitation, a longer chain wins among equal chains, then the older (lower id).
fn winner(scored: &[Scored], random: Option<u64>) -> Option<usize> {
    let mut best_schema: Option<usize> = None;
    let mut best_chain: Option<usize> = None;
    for (i, s) in scored.iter().enumerate() {
        let e = s.scores.excitation;
        match s.pick {
            Pick::Schema { .. } => {
                let better = best_schema.is_none_or(|b| {
                    let f = scored[b].scores.excitation;
                    e > f + TIE
                        || ((e - f).abs() <= TIE && pick_key(&s.pick) < pick_key(&scored[b].pick))
                });
                if better {
                    best_schema = Some(i);
                }
            }
            Pick::Chain { .. } => {
                let better = best_chain.is_none_or(|b| {
                    let f = scored[b].scores.excitation;
                    e > f + TIE
                        || ((e - f).abs() <= TIE
                            && (s.len > scored[b].len
                                || (s.len == scored[b].len
                                    && pick_key(&s.pick) < pick_key(&scored[b].pick))))
                });
                if better {
                    best_chain = Some(i);
                }
            }
        }
    }
    let best = match (best_schema, best_chain) {
        (Some(s), Some(c)) => {
            if scored[c].scores.excitation + TIE >= scored[s].scores.excitation {
                Some(c)
            } else {
                Some(s)
            }
        }
        (s, c) => s.or(c),
    }?;
    let Some(seed) = random else {
        return Some(best);
    };
    // `ties: random`: a seeded choice among everything the age rule would have decided.
    let b = &scored[best];
    let chain = matches!(b.pick, Pick::Chain { .. });
    let equals: Vec<usize> = scored
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            matches!(s.pick, Pick::Chain { .. }) == chain
                && s.len == b.len
                && (s.scores.excitation - b.scores.excitation).abs() <= TIE
        })
        .map(|(i, _)| i)
        .collect();
    Some(seeded_pick(&equals, seed).unwrap_or(best))
}

/// One of the equals, chosen by the step's tie seed (`None` if there are none).
fn seeded_pick(equals: &[usize], seed: u64) -> Option<usize> {
    equals
        .get((seed % equals.len().max(1) as u64) as usize)
        .copied()
}

/// The positions of the first `n` of `scored`, most excited first; ties as [`winner`] breaks
/// them, so the list reads top-down.
///
/// "Within [`TIE`]" is not transitive (a ≈ b and b ≈ c while a and c are apart), so it cannot
/// be a sort comparator: the standard sort may panic on such an order. The positions are
/// sorted by excitation alone, then cut into runs whose members are within `TIE` of the run's
/// first (most excited) one, as [`winner`] measures equals, and each run is put in tie order.
/// Positions are sorted, not the candidates (moving thousands of candidates through a sort
/// was a tenth of a step, issue 9), and when the trace lists only `n`, only the candidates
/// that can be among the first `n` are: those at least as excited as the `n`-th, less `TIE`
/// (every run that reaches the `n`-th lies among them).
fn order(scored: &[Scored], n: usize) -> Vec<u32> {
    let ex = |i: u32| scored[i as usize].scores.excitation;
    let by_excitation = |i: &u32, j: &u32| ex(*j).total_cmp(&ex(*i)).then(i.cmp(j));
    let mut at: Vec<u32> = (0..scored.len() as u32).collect();
    if n == 0 {
        return Vec::new();
    }
    if n < at.len() {
        at.select_nth_unstable_by(n - 1, by_excitation);
        let floor = ex(at[n - 1]) - TIE;
        let mut kept = at[..n].to_vec();
        kept.extend(at[n..].iter().copied().filter(|&i| ex(i) >= floor));
        at = kept;
    }
    at.sort_unstable_by(by_excitation);
    let mut start = 0;
    while start < at.len() {
        let top = ex(at[start]);
        let end = at[start..]
            .iter()
            .position(|&i| (top - ex(i)).abs() > TIE)
            .map_or(at.len(), |k| start + k);
        at[start..end].sort_unstable_by(|&i, &j| {
            let (a, b) = (&scored[i as usize], &scored[j as usize]);
            let ka = matches!(a.pick, Pick::Chain { .. });
            let kb = matches!(b.pick, Pick::Chain { .. });
            kb.cmp(&ka)
                .then(b.len.cmp(&a.len))
                .then_with(|| pick_key(&a.pick).cmp(&pick_key(&b.pick)))
                .then(i.cmp(&j))
        });
        start = end;
    }
    at.truncate(n);
    at
}

fn pick_key(p: &Pick) -> (u32, Option<&Binding>) {
    match p {
        Pick::Schema { id, binding, .. } => (id.0, Some(binding)),
        Pick::Chain { id, .. } => (id.0, None),
    }
}

/// Action parameter names: where they equal observed property names they are locations.
fn location_props(spec: &BodySpec) -> BTreeSet<String> {
    spec.actions
        .iter()
        .flat_map(|a| a.params.iter().map(|p| p.name.clone()))
        .collect()
}

#[cfg(test)]
mod order_tests {
    use super::*;

    fn chain(id: u32, excitation: f64, len: usize) -> Scored {
        Scored {
            pick: Pick::Chain {
                id: ChainId(id),
                bound: None,
            },
            scores: Scores {
                excitation,
                ..Scores::default()
            },
            len,
        }
    }

    fn ids(scored: &[Scored]) -> Vec<u32> {
        scored
            .iter()
            .map(|s| match s.pick {
                Pick::Chain { id, .. } => id.0,
                Pick::Schema { id, .. } => id.0,
            })
            .collect()
    }

    /// Excitations 0.5, 0.5 + 0.8 TIE, 0.5 + 1.6 TIE: each is within TIE of the next but the
    /// ends are not, which a comparator cannot express. The runs are cut from the top: the two
    /// highest tie (the longer chain first), the lowest stands alone.
    #[test]
    fn near_ties_that_do_not_chain_are_ordered_from_the_most_excited() {
        let scored: Vec<Scored> = (0..40)
            .map(|i| chain(i, 0.5 + f64::from(i % 3) * 0.8 * TIE, 1 + (i as usize % 5)))
            .collect();
        let at = order(&scored, scored.len());
        // The first n alone are the first n of the whole order, for every n.
        for n in 0..=scored.len() {
            assert_eq!(order(&scored, n), at[..n], "n = {n}");
        }
        let scored: Vec<Scored> = at
            .iter()
            .map(|&i| {
                let s = &scored[i as usize];
                chain(ids(std::slice::from_ref(s))[0], s.scores.excitation, s.len)
            })
            .collect();
        let top = 0.5 + 1.6 * TIE;
        for w in scored.windows(2) {
            assert!(w[0].scores.excitation + TIE >= w[1].scores.excitation);
        }
        let first_run = scored
            .iter()
            .take_while(|s| (top - s.scores.excitation).abs() <= TIE)
            .count();
        // ids ≡ 2 and ≡ 1 (mod 3) are within TIE of the top: 13 + 13 of the 40.
        assert_eq!(first_run, 26);
        for w in scored[..first_run].windows(2) {
            assert!(w[0].len >= w[1].len, "{:?}", ids(&scored));
        }
        assert!(
            scored[first_run..]
                .iter()
                .all(|s| s.scores.excitation == 0.5)
        );
    }
}

#[cfg(test)]
mod exact_tests {
    use super::*;
    use crate::body::Value;

    fn blob(x: i64) -> Observation {
        Observation {
            sensor: "visual".into(),
            body: false,
            props: [("x".into(), Value::Int(x))].into_iter().collect(),
        }
    }

    /// `Exact` answers as the per-call count did: each pattern needs an equal observation of
    /// its own, and a pattern that is not concrete or has no equal says no.
    #[test]
    fn exact_needs_an_observation_for_every_pattern() {
        let ws = vec![blob(1), blob(2), blob(2)];
        let exact = Exact::of(&ws);
        let pats =
            |xs: &[i64]| -> Vec<Pattern> { xs.iter().map(|x| Pattern::of(&blob(*x))).collect() };
        assert!(exact.holds(&pats(&[1, 2])));
        assert!(exact.holds(&pats(&[2, 2, 1])));
        assert!(
            !exact.holds(&pats(&[1, 1])),
            "one observation cannot stand for two patterns"
        );
        assert!(!exact.holds(&pats(&[2, 3])));
        assert!(!exact.holds(&pats(&[1, 2, 2, 2])));
        assert!(exact.holds(&[]));
        let mut var = Pattern::of(&blob(1));
        var.props.insert(
            "x".into(),
            schema::Term::Var {
                var: "x".into(),
                offset: 0,
            },
        );
        assert!(!exact.holds(&[var]), "a variable is not concrete");
        assert_eq!(
            holds_exactly(&pats(&[2, 1]), &ws),
            exact.holds(&pats(&[2, 1]))
        );
    }
}
