//! Reaching a goal with what the agent learned (docs/model.md, "Goals and plans").
//!
//! The paper's agent plays; its conclusion asks for one that uses what it learned to reach a
//! goal it is given. [`Agent::plan`] searches the agent's *predictions*: from a perceived
//! state, every schema applicable there (the most specific one per action call, as in
//! selection) and every chain whose members apply one after the other lead to the state their
//! postconditions predict. Nothing is simulated: the world is not asked, so a plan is only as
//! good as what the agent learned. The search is Dijkstra's over predicted states, with cost
//!
//! * a schema: `1 / S_r`, the actions expected until it does what it predicts (`S_r` of
//!   eq. 7; a schema that never did is no move);
//! * a chain of `n` schemas: `n / C_r` (its actions, as often as it is expected to be run), so
//!   a reliable chain costs no more than its members and wins a tie with them.
//!
//! In a goal stage, each move the world refuted (what followed was not what it predicted)
//! doubles its schema's cost for the rest of the stage (a disturbance is not the schema's
//! fault, so it is not ruled out), so a schema whose preconditions miss something (learned with
//! `conditions: focus`) stops being the shortcut the plan keeps trying; after every
//! [`MAX_REFUTATIONS`] refuted moves the agent plays one execution (and learns)
//! before it plans again.
//!
//! λ's recency factor is left out of the cost: it rewards what was not done lately, which is
//! exploration, not reaching. [`Agent::step_towards`] runs a plan one schema at a time through
//! the `Body`, learns from each execution as a play step does, and replans whenever the world
//! is not what the plan predicted; with no plan it plays.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BTreeSet, BinaryHeap};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use super::config::{Conditions, Links};
use super::schema::{Binding, ChainId, Schema, SchemaId};
use super::step_hash::{StepMap, StepSet};
use super::{Agent, Mode, Step, StepKind};
use crate::body::{ActionCall, Body, BodyError, Observation};

/// The most predicted states one search settles before it gives up: a memory of 10^5 schemas
/// must not make one plan take minutes.
pub const MAX_PLAN_STATES: usize = 20_000;

/// After every this many refuted moves, a goal stage plays one execution before it plans
/// again: what the plans kept missing is likely something the agent has not learned yet.
pub const MAX_REFUTATIONS: u32 = 3;

/// One action of a plan: the schema that predicts it, the call, and what it predicts.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanStep {
    pub schema: SchemaId,
    pub call: ActionCall,
    /// The chain this step belongs to, when the search took a chain as one move.
    pub chain: Option<ChainId>,
    /// The perceived state the schema predicts after the action, sorted.
    pub expected: Vec<Observation>,
    binding: Binding,
}

/// A way from a perceived state to one where the goal holds, as the agent predicts it.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The state the plan starts from (sorted); after a step, the state it predicted.
    pub start: Vec<Observation>,
    pub steps: Vec<PlanStep>,
    /// The sum of the moves' costs (module docs).
    pub cost: f64,
    /// How many predicted states the search settled.
    pub explored: usize,
}

impl Plan {
    /// The state the plan predicts at its end.
    pub fn expected(&self) -> &[Observation] {
        self.steps.last().map_or(&self.start, |s| &s.expected)
    }
}

/// What a goal stage keeps between executions: the plan it follows, and the moves the world
/// refuted (a schema from a perceived state), which make that schema dearer, so a prediction
/// the world keeps refuting is not followed forever.
#[derive(Clone, Debug, Default)]
pub struct Pursuit {
    pub plan: Option<Plan>,
    failed: BTreeSet<(Vec<Observation>, SchemaId)>,
    /// The last move: the state it was made from, its schema, the state it predicted.
    last: Option<(Vec<Observation>, SchemaId, Vec<Observation>)>,
    /// Refuted moves so far.
    refuted: u32,
    /// Set when the run is interrupted (Ctrl-C, SIGTERM): a search looks at it as it goes, so
    /// stopping does not wait for a plan over thousands of predicted states.
    stop: Option<Arc<AtomicBool>>,
}

impl Pursuit {
    /// A pursuit whose searches end as soon as `stop` is set.
    pub fn stoppable(stop: Arc<AtomicBool>) -> Pursuit {
        Pursuit {
            stop: Some(stop),
            ..Pursuit::default()
        }
    }

    /// How many moves failed so far.
    pub fn failures(&self) -> usize {
        self.failed.len()
    }
}

/// Why there is no plan.
#[derive(Clone, Debug, PartialEq)]
pub enum NoPlan {
    /// Every predicted state the agent's schemas reach from here was explored, and the goal
    /// holds in none. `predicting` are the schemas whose own postconditions satisfy the goal
    /// (reached from nowhere the search got to); empty when no learned schema predicts it.
    Unreachable {
        explored: usize,
        predicting: Vec<SchemaId>,
    },
    /// The search settled [`MAX_PLAN_STATES`] states without reaching the goal.
    Budget { explored: usize },
    /// The run was interrupted while the search went on.
    Interrupted { explored: usize },
}

/// A node of the search: a predicted state, how it was reached and at what cost.
struct Node {
    state: StateId,
    cost: f64,
    parent: Option<usize>,
    via: Vec<Move>,
}

/// A predicted state of one search, by its place in [`States`].
type StateId = u32;

/// Chains that run to their end from a state, each with the state after each member.
type ChainRuns = Rc<[(ChainId, Vec<StateId>)]>;

/// One action of a move, as the search keeps it: a [`PlanStep`] whose expected state is an
/// id (the state is copied out only for the plan found).
struct Move {
    schema: SchemaId,
    call: ActionCall,
    chain: Option<ChainId>,
    expected: StateId,
    binding: Binding,
}

/// The predicted states one search met, each kept once, and what each schema is expected to
/// do from each (issue 9). In a big world most of a search is the same predictions made
/// again: a reach leads to the same state from wherever the hand was, and a chain's members
/// after it were worked out from that state for every state the search settled. These are
/// pure functions of the schema and the state, so each is worked out once per search.
#[derive(Default)]
struct States {
    states: Vec<Vec<Observation>>,
    ids: StepMap<Vec<Observation>, StateId>,
    /// `expected_after` of a schema (unbound) from a state.
    after: StepMap<(SchemaId, StateId), Option<StateId>>,
    /// Whether a chain member can run from a state, and where it leads (`Agent::member_move`).
    member: StepMap<(SchemaId, StateId), Option<StateId>>,
    /// The chains starting with a schema whose later members all run from the state that
    /// schema led to, with the state after each member (`Agent::chains_on`).
    chains_on: StepMap<(SchemaId, StateId), ChainRuns>,
}

impl States {
    /// The id of this (sorted) state, kept if new.
    fn intern(&mut self, state: Vec<Observation>) -> StateId {
        if let Some(&id) = self.ids.get(&state) {
            return id;
        }
        let id = self.states.len() as StateId;
        self.ids.insert(state.clone(), id);
        self.states.push(state);
        id
    }

    fn get(&self, id: StateId) -> &[Observation] {
        &self.states[id as usize]
    }
}

/// Heap order: cheapest first, then the earliest found (deterministic).
#[derive(PartialEq)]
struct Open(f64, usize);

impl Eq for Open {}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Two costs closer than this are equal: the first way found is kept.
const COST_TIE: f64 = 1e-9;

impl Agent {
    /// The cheapest way (module docs) from the perceived state `ws` to a predicted state in
    /// which `goal` holds, over the agent's schemas and chains.
    pub fn plan(
        &self,
        ws: &[Observation],
        goal: &dyn Fn(&[Observation]) -> bool,
    ) -> Result<Plan, NoPlan> {
        self.plan_avoiding(ws, goal, &BTreeSet::new(), None)
    }

    /// [`Agent::plan`] without the moves in `failed` (a schema from a state), ending early
    /// when `stop` is set.
    fn plan_avoiding(
        &self,
        ws: &[Observation],
        goal: &dyn Fn(&[Observation]) -> bool,
        failed: &BTreeSet<(Vec<Observation>, SchemaId)>,
        stop: Option<&AtomicBool>,
    ) -> Result<Plan, NoPlan> {
        // A schema refuted k times in this pursuit costs 2^k times more (module docs).
        let mut refuted: BTreeMap<SchemaId, i32> = BTreeMap::new();
        for (_, s) in failed {
            *refuted.entry(*s).or_insert(0) += 1;
        }
        let penalty = |steps: &[Move]| -> f64 {
            steps
                .iter()
                .map(|st| 2f64.powi(refuted.get(&st.schema).copied().unwrap_or(0)))
                .fold(1.0, f64::max)
        };
        let start = sorted(ws.to_vec());
        let mut states = States::default();
        let first = states.intern(start.clone());
        let mut nodes: Vec<Node> = vec![Node {
            state: first,
            cost: 0.0,
            parent: None,
            via: Vec::new(),
        }];
        let mut index: StepMap<StateId, usize> = StepMap::default();
        index.insert(first, 0);
        let mut settled = vec![false];
        let mut open = BinaryHeap::from([Open(0.0, 0)]);
        let by_first = self.chains_by_first();
        let mut explored = 0usize;
        while let Some(Open(cost, n)) = open.pop() {
            if settled[n] || cost > nodes[n].cost + COST_TIE {
                continue;
            }
            settled[n] = true;
            explored += 1;
            if goal(states.get(nodes[n].state)) {
                return Ok(self.path(&nodes, n, start, explored, &states));
            }
            if explored >= MAX_PLAN_STATES {
                return Err(NoPlan::Budget { explored });
            }
            // One load per settled state: nothing beside the 0.5 ms a big world's state costs.
            if stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::SeqCst)) {
                return Err(NoPlan::Interrupted { explored });
            }
            for (c, via, next) in self.moves(nodes[n].state, &by_first, &mut states) {
                let total = nodes[n].cost + c * penalty(&via);
                match index.get(&next) {
                    Some(&m) if total + COST_TIE >= nodes[m].cost => {}
                    Some(&m) => {
                        nodes[m].cost = total;
                        nodes[m].parent = Some(n);
                        nodes[m].via = via;
                        open.push(Open(total, m));
                    }
                    None => {
                        let m = nodes.len();
                        index.insert(next, m);
                        nodes.push(Node {
                            state: next,
                            cost: total,
                            parent: Some(n),
                            via,
                        });
                        settled.push(false);
                        open.push(Open(total, m));
                    }
                }
            }
        }
        let predicting = self
            .memory
            .schemas()
            .iter()
            .filter(|s| !s.pre.is_empty())
            .filter(|s| {
                let post: Option<Vec<Observation>> = s
                    .post
                    .iter()
                    .map(|p| p.instantiate(&Binding::default()))
                    .collect();
                post.is_some_and(|p| goal(&sorted(p)))
            })
            .map(|s| s.id)
            .collect();
        Err(NoPlan::Unreachable {
            explored,
            predicting,
        })
    }

    fn path(
        &self,
        nodes: &[Node],
        end: usize,
        start: Vec<Observation>,
        explored: usize,
        states: &States,
    ) -> Plan {
        let mut moves: Vec<&Vec<Move>> = Vec::new();
        let mut at = end;
        while let Some(p) = nodes[at].parent {
            moves.push(&nodes[at].via);
            at = p;
        }
        let steps = moves
            .into_iter()
            .rev()
            .flatten()
            .map(|m| PlanStep {
                schema: m.schema,
                call: m.call.clone(),
                chain: m.chain,
                expected: states.get(m.expected).to_vec(),
                binding: m.binding.clone(),
            })
            .collect();
        Plan {
            start,
            steps,
            cost: nodes[end].cost,
            explored,
        }
    }

    /// Chains by their first member, for the search's chain moves.
    fn chains_by_first(&self) -> BTreeMap<SchemaId, Vec<ChainId>> {
        let mut out: BTreeMap<SchemaId, Vec<ChainId>> = BTreeMap::new();
        for c in self.memory.chains() {
            if let Some(f) = c.members.first() {
                out.entry(*f).or_default().push(c.id);
            }
        }
        out
    }

    /// Every move from a predicted state: its cost, its steps and the state it predicts.
    fn moves(
        &self,
        at: StateId,
        by_first: &BTreeMap<SchemaId, Vec<ChainId>>,
        states: &mut States,
    ) -> Vec<(f64, Vec<Move>, StateId)> {
        let mut out = Vec::new();
        let ws = states.get(at).to_vec();
        let applicable = self.applicable(&ws);
        // Of the schemas for one action call, the most specific speaks for it (as in
        // selection, docs/model.md).
        let mut specificity: BTreeMap<&ActionCall, usize> = BTreeMap::new();
        for (id, _, call) in &applicable {
            let n = self.memory.schema(*id).pre.len();
            let e = specificity.entry(call).or_insert(n);
            *e = (*e).max(n);
        }
        let firsts: BTreeSet<SchemaId> = applicable.iter().map(|(id, _, _)| *id).collect();
        for first in firsts {
            let Some(x1) = self.member_move(first, at, states) else {
                continue;
            };
            // Where the first member leads, the rest of each chain is the same whatever state
            // it was run from (a reach from wherever the hand was).
            for (cid, path) in self.chains_on(first, x1, by_first, states).iter() {
                let c = self.memory.chain(*cid);
                let state = path.last().copied().unwrap_or(at);
                let rate = c.success_rate();
                if state != at && rate > 0.0 {
                    let steps: Option<Vec<Move>> = c
                        .members
                        .iter()
                        .zip(path)
                        .map(|(m, &expected)| {
                            let b = Binding::default();
                            let call = self.memory.schema(*m).action.instantiate(&b)?;
                            Some(Move {
                                schema: *m,
                                call,
                                chain: Some(*cid),
                                expected,
                                binding: b,
                            })
                        })
                        .collect();
                    let Some(steps) = steps else { continue };
                    let cost = steps.len() as f64 / rate;
                    out.push((cost, steps, state));
                }
            }
        }
        for (id, binding, call) in &applicable {
            let s = self.memory.schema(*id);
            if s.pre.len() < specificity.get(call).copied().unwrap_or(0)
                || !self.feels_as_learned(s, &ws)
            {
                continue;
            }
            let next = if binding.0.is_empty() {
                self.after_memo(s, at, states)
            } else {
                self.expected_after(s, binding, &ws)
                    .map(|next| states.intern(next))
            };
            let Some(next) = next else {
                continue;
            };
            if next == at {
                continue;
            }
            let rate = s.success_rate();
            if rate <= 0.0 {
                continue;
            }
            let cost = 1.0 / rate;
            out.push((
                cost,
                vec![Move {
                    schema: s.id,
                    call: call.clone(),
                    chain: None,
                    expected: next,
                    binding: binding.clone(),
                }],
                next,
            ));
        }
        out
    }

    /// Where chain member `m` leads from state `at`, if it can run there: not generalised,
    /// its preconditions hold (unbound), it feels as learned, its call is one the body takes,
    /// and a state after it is expected. Worked out once per member and state of a search.
    fn member_move(&self, m: SchemaId, at: StateId, states: &mut States) -> Option<StateId> {
        if let Some(&known) = states.member.get(&(m, at)) {
            return known;
        }
        let s = self.memory.schema(m);
        let b = Binding::default();
        let runs = {
            let state = states.get(at);
            !s.generalised
                && self.matcher.satisfied(&s.pre, state, &b)
                && self.feels_as_learned(s, state)
                && s.action.instantiate(&b).is_some_and(|c| self.callable(&c))
        };
        let next = if runs {
            self.after_memo(s, at, states)
        } else {
            None
        };
        states.member.insert((m, at), next);
        next
    }

    /// The chains starting with `first` whose later members each run (`member_move`) from
    /// `x1`, where `first` led, on: each with the state after each member (`x1` first), in
    /// `by_first`'s order. Once per first member and state of a search.
    fn chains_on(
        &self,
        first: SchemaId,
        x1: StateId,
        by_first: &BTreeMap<SchemaId, Vec<ChainId>>,
        states: &mut States,
    ) -> ChainRuns {
        if let Some(known) = states.chains_on.get(&(first, x1)) {
            return Rc::clone(known);
        }
        let mut out = Vec::new();
        for cid in by_first.get(&first).into_iter().flatten() {
            let c = self.memory.chain(*cid);
            let mut path = vec![x1];
            let mut state = x1;
            for m in c.members.iter().skip(1) {
                let Some(next) = self.member_move(*m, state, states) else {
                    break;
                };
                state = next;
                path.push(next);
            }
            if path.len() == c.members.len() {
                out.push((*cid, path));
            }
        }
        let out: ChainRuns = out.into();
        states.chains_on.insert((first, x1), Rc::clone(&out));
        out
    }

    /// [`Agent::expected_after`] of schema `s`, unbound, from state `at`, once per search.
    fn after_memo(&self, s: &Schema, at: StateId, states: &mut States) -> Option<StateId> {
        if let Some(&known) = states.after.get(&(s.id, at)) {
            return known;
        }
        let next = self
            .expected_after(s, &Binding::default(), states.get(at))
            .map(|next| states.intern(next));
        states.after.insert((s.id, at), next);
        next
    }

    /// What a plan expects after a schema. With the whole world as preconditions
    /// (`conditions: world`) this is [`Agent::predict`]. With focused preconditions a learned
    /// schema's postconditions still hold the whole state after it when it was learned, and
    /// the bystanders there were only where they happened to be (the cube lying elsewhere when
    /// the empty grasp at the hole was learned): the plan then takes away what the schema is
    /// about (its preconditions' objects and its focus) as it was before, where its
    /// postconditions no longer hold it (the cube dropped in the hole, the touch of it), and
    /// writes over the present state what it is about as it is after, and the body. A
    /// generalised schema's focus is its first experience's, so it is predicted as before.
    fn expected_after(
        &self,
        s: &Schema,
        b: &Binding,
        ws: &[Observation],
    ) -> Option<Vec<Observation>> {
        if s.pre.is_empty() || s.generalised || self.config.readings.conditions == Conditions::World
        {
            return self.predict(s, b, ws);
        }
        let post: Vec<Observation> = s
            .post
            .iter()
            .map(|p| p.instantiate(b))
            .collect::<Option<_>>()?;
        let post_set: StepSet<&Observation> = post.iter().collect();
        let about: Vec<Observation> = s.focus.iter().filter_map(|p| p.instantiate(b)).collect();
        let about_set: StepSet<&Observation> = about.iter().collect();
        // How many of each are gone: one observation of the state is taken per mention.
        let mut gone: StepMap<Observation, usize> = StepMap::default();
        for o in s
            .pre
            .iter()
            .filter(|p| !p.body)
            .filter_map(|p| p.instantiate(b))
            .chain(about.iter().cloned())
            .filter(|o| !post_set.contains(o))
        {
            *gone.entry(o).or_default() += 1;
        }
        let mut state: Vec<Observation> = Vec::with_capacity(ws.len() + 1);
        for o in ws {
            if let Some(n) = gone.get_mut(o).filter(|n| **n > 0) {
                *n -= 1;
                continue;
            }
            state.push(o.clone());
        }
        let present: StepSet<&Observation> = state.iter().collect();
        let brought: Vec<Observation> = post
            .iter()
            .filter(|q| (q.body || about_set.contains(q)) && !present.contains(q))
            .cloned()
            .collect();
        // Each replaces the observation of its sensor it shares most values with, among those
        // the schema's postconditions do not hold as they are (those stay); or is added.
        let mut kept: Vec<bool> = state.iter().map(|o| post_set.contains(o)).collect();
        for q in brought {
            let target = state
                .iter()
                .enumerate()
                .filter(|(i, o)| !kept[*i] && o.sensor == q.sensor && o.body == q.body)
                .filter(|(_, o)| q.body || q.shared_values(o) > 0)
                .max_by_key(|(_, o)| q.shared_values(o))
                .map(|(i, _)| i);
            match target {
                Some(i) => {
                    state[i] = q;
                    kept[i] = true;
                }
                None => {
                    state.push(q);
                    kept.push(true);
                }
            }
        }
        Some(sorted(state))
    }

    /// `links: felt` (and `along`) in a plan: a learned schema is expected to do what it did
    /// only where what it was learned feeling is felt (the block in the hand of the carrying
    /// reach), and under `along` where what it took along is where the body is, as a chain link
    /// asks (`links.rs`). Other readings, bootstrap and generalised schemas (which keep no
    /// effects to tell what their action changed): always.
    fn feels_as_learned(&self, s: &Schema, state: &[Observation]) -> bool {
        let links = self.config.readings.links;
        let location = &self.memory.location_props;
        s.pre.is_empty()
            || s.generalised
            || !matches!(links, Links::Felt | Links::Along)
            || (super::links::felt(&self.matcher, location, s, state)
                && (links != Links::Along
                    || super::links::carried_along(&self.matcher, location, s, state)))
    }

    /// What the agent expects to perceive after a schema (module docs): a learned schema's
    /// postconditions are the whole state after its action; a bootstrap schema's are only the
    /// properties it sets, written over the present state. Sorted.
    pub fn predict(&self, s: &Schema, b: &Binding, ws: &[Observation]) -> Option<Vec<Observation>> {
        if !s.pre.is_empty() {
            let post: Vec<Observation> = s
                .post
                .iter()
                .map(|p| p.instantiate(b))
                .collect::<Option<_>>()?;
            return Some(sorted(post));
        }
        let mut state = ws.to_vec();
        write_prediction(s, b, &mut state)?;
        Some(sorted(state))
    }
}

/// Write a schema's postconditions over `state` as [`Agent::predict`] does for a bootstrap
/// schema (each onto the observation of its sensor that shares most of its values, or added),
/// in place and unsorted: what it replaced, by position, and how many it added, so that the
/// caller can undo it (the predicted links of a step write each bootstrap start over one copy
/// of the world instead of copying and sorting it per start: issue 9). `None` (and `state`
/// untouched) when a postcondition cannot be instantiated.
pub(super) fn write_prediction(
    s: &Schema,
    b: &Binding,
    state: &mut Vec<Observation>,
) -> Option<Prediction> {
    let post: Vec<Observation> = s
        .post
        .iter()
        .map(|p| p.instantiate(b))
        .collect::<Option<_>>()?;
    let mut undo = Prediction {
        replaced: Vec::new(),
        added: 0,
    };
    for p in post {
        let target = state
            .iter()
            .enumerate()
            .filter(|(_, o)| o.sensor == p.sensor && o.body == p.body)
            .max_by_key(|(_, o)| p.shared_values(o))
            .map(|(i, _)| i);
        match target {
            Some(i) => {
                if !undo.replaced.iter().any(|(j, _)| *j == i) {
                    undo.replaced.push((i, state[i].clone()));
                }
                state[i].props.extend(p.props);
            }
            None => {
                state.push(p);
                undo.added += 1;
            }
        }
    }
    Some(undo)
}

/// What [`write_prediction`] changed: the observations it wrote over (position, as they were)
/// and how many it appended.
pub(super) struct Prediction {
    replaced: Vec<(usize, Observation)>,
    added: usize,
}

impl Prediction {
    /// Put `state` back as it was before the prediction was written over it.
    pub(super) fn undo(self, state: &mut Vec<Observation>) {
        state.truncate(state.len() - self.added);
        for (i, o) in self.replaced {
            state[i] = o;
        }
    }
}

impl Agent {
    /// One execution towards a goal: keep following the plan while the world is what it
    /// predicted, plan again when it is not (the last move failed, and is not planned again
    /// from where it was made, or there was no plan), run the next schema and learn from it
    /// as a play step does. With no way to the goal, play.
    pub fn step_towards(
        &mut self,
        body: &mut dyn Body,
        goal: &dyn Fn(&[Observation]) -> bool,
        pursuit: &mut Pursuit,
    ) -> Result<Step, BodyError> {
        let ws = body.perceive()?;
        let now_state = sorted(ws.clone());
        if let Some((before, schema, expected)) = pursuit.last.take()
            && expected != now_state
        {
            pursuit.failed.insert((before, schema));
            pursuit.plan = None;
            pursuit.refuted += 1;
            if pursuit.refuted.is_multiple_of(MAX_REFUTATIONS) {
                return self.step_from(body, ws);
            }
        }
        let on_track = pursuit
            .plan
            .as_ref()
            .is_some_and(|p| !p.steps.is_empty() && p.start == now_state);
        if !on_track {
            match self.plan_avoiding(&ws, goal, &pursuit.failed, pursuit.stop.as_deref()) {
                // Nothing was done: the caller sees its stop flag and ends the run.
                Err(NoPlan::Interrupted { .. }) => {
                    return Err(BodyError::new("interrupted while planning"));
                }
                found => pursuit.plan = found.ok(),
            }
        }
        let Some(p) = pursuit.plan.as_mut().filter(|p| !p.steps.is_empty()) else {
            pursuit.plan = None;
            return self.step_from(body, ws);
        };
        let next = p.steps.remove(0);
        p.start = next.expected.clone();
        pursuit.last = Some((now_state, next.schema, next.expected.clone()));
        let now = self.memory.time + 1;
        self.memory.count_perceived(&ws);
        let result = self.run_schema(body, next.schema, &next.binding, next.call, ws, now);
        self.memory.time = now;
        let (_, id, actions, _, success, learned) = result?;
        let weights = self.adapt_weights(success);
        Ok(Step {
            time: now,
            kind: StepKind::Schema,
            id,
            actions,
            mode: Mode::Plan,
            excitation: 0.0,
            success,
            learned: learned.iter().map(|s| s.to_string()).collect(),
            candidates: Vec::new(),
            members: Vec::new(),
            weights,
        })
    }
}

fn sorted(mut v: Vec<Observation>) -> Vec<Observation> {
    v.sort();
    v
}
