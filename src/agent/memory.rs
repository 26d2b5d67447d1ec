//! The agent's memory: schemas, chains, the clock and the observation statistics, with the
//! indexes that keep a selection step from rescanning every schema.
//!
//! Only the data is serialised; the indexes (feature → schemas, the petgraph pre/post graph,
//! chain lookup) are rebuilt on load, so a saved memory stays small and cannot disagree with
//! itself.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::hash::{Hash, Hasher};

use petgraph::graph::{DiGraph, NodeIndex};
use serde::{Deserialize, Serialize};

use super::config::{Habituation, Keys, Links, Novelty, Readings};
use super::excitation::ChainStatics;
use super::schema::{Chain, ChainId, Matcher, Pattern, Schema, SchemaId, Term};
use crate::body::{Observation, Value};

/// How an observation is counted for novelty and habituation (eqs. 2–5).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum StatKey {
    /// One property value of an object perception (`visual colour red`): the `paper` model's
    /// per-feature novelty.
    Feature {
        sensor: String,
        prop: String,
        value: Value,
    },
    /// The object perception without its location properties: the `authors` model's identity.
    Object {
        sensor: String,
        props: Vec<(String, Value)>,
    },
    /// The whole object perception (`keys: object`; the denominator of `keys: pair`).
    Whole {
        sensor: String,
        props: Vec<(String, Value)>,
    },
    /// An object perception and the action done with it (`keys: pair`).
    Pair {
        action: String,
        sensor: String,
        props: Vec<(String, Value)>,
    },
}

/// Counters of one [`StatKey`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// `C(O_e)`: time steps at which it was in the perceived world state.
    pub perceived: u64,
    /// `C(O_s)`: time steps at which it appeared in an executed or learned schema's outcome.
    pub in_schemas: u64,
    #[serde(default)]
    pub last_in_schemas: u64,
    /// Eq. 4: how many schemas containing it were executed at least twice, and the sum of their
    /// last execution times.
    pub hab_n: u64,
    pub hab_sum: u64,
    /// The last three time steps at which a schema containing it ran (the `authors` model).
    #[serde(default)]
    pub recent: Vec<u64>,
}

/// Everything the agent has learned; serialise it to resume a run.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "MemoryData", into = "MemoryData")]
pub struct Memory {
    pub(crate) schemas: Vec<Schema>,
    pub(crate) chains: Vec<Chain>,
    /// Completed time steps (an execution of a schema or a chain is one step).
    pub(crate) time: u64,
    pub(crate) stats: BTreeMap<StatKey, Stat>,
    /// Location properties (`x`, `y`): action parameters named like observed properties.
    pub(crate) location_props: BTreeSet<String>,
    /// Parameter names by action (from the body spec; not saved), for naming variables.
    pub(crate) param_names: BTreeMap<String, Vec<String>>,
    /// How values compare (tolerance, ranges), for the links and the indexes; not saved.
    pub(crate) matcher: Matcher,
    /// The readings the statistics and links follow (from the agent block; not saved).
    pub(crate) readings: Readings,
    pub(crate) index: Index,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct MemoryData {
    version: u32,
    time: u64,
    location_props: BTreeSet<String>,
    schemas: Vec<Schema>,
    chains: Vec<Chain>,
    stats: Vec<(StatKey, Stat)>,
}

impl From<MemoryData> for Memory {
    fn from(d: MemoryData) -> Memory {
        // Ids are positions; a hand-edited file cannot make them disagree, and chains whose
        // members are not stored are dropped rather than trusted.
        let mut schemas = d.schemas;
        for (i, s) in schemas.iter_mut().enumerate() {
            s.id = SchemaId(i as u32);
        }
        let n = schemas.len();
        let mut chains: Vec<Chain> = d
            .chains
            .into_iter()
            .filter(|c| c.members.iter().all(|m| (m.0 as usize) < n))
            .collect();
        for (i, c) in chains.iter_mut().enumerate() {
            c.id = ChainId(i as u32);
        }
        let mut m = Memory {
            schemas,
            chains,
            time: d.time,
            stats: d.stats.into_iter().collect(),
            location_props: d.location_props,
            param_names: BTreeMap::new(),
            matcher: Matcher::default(),
            readings: Readings::default(),
            index: Index::default(),
        };
        m.reindex(Matcher::default());
        m
    }
}

impl From<Memory> for MemoryData {
    fn from(m: Memory) -> MemoryData {
        MemoryData {
            version: 1,
            time: m.time,
            location_props: m.location_props,
            schemas: m.schemas,
            chains: m.chains,
            stats: m.stats.into_iter().collect(),
        }
    }
}

/// A property a condition requires, for the inverted indexes, hashed: sensor, property and
/// value, where a variable (or a number compared with a tolerance) has no value and matches
/// any. Lists under a hash are a superset of those under the feature (a collision only adds
/// schemas that the exact check then rejects).
pub(crate) type Feature = u64;

/// A sensor and some constant property values, hashed: the key schemas are filed under.
pub(crate) type PatternKey = u64;

/// The deterministic hasher of the index keys (the same keys on every run and machine).
fn hasher() -> std::hash::DefaultHasher {
    std::hash::DefaultHasher::new()
}

#[derive(Clone, Debug, Default)]
pub(crate) struct Index {
    /// Each schema with preconditions, filed under one of its precondition patterns (the one
    /// with the most constant properties): its sensor and constant properties. A state can only
    /// satisfy the schema if one of its observations has those properties, so a lookup reads the
    /// lists of the sub-patterns of the state's observations and nothing else.
    pre_key: HashMap<PatternKey, Vec<u32>>,
    /// Schemas with no preconditions (always applicable).
    no_pre: Vec<u32>,
    /// Feature → concrete schemas whose postconditions contain it.
    post: HashMap<Feature, Vec<u32>>,
    /// Hash of (generalised, action, pre, post) → the schemas with it, so an experience is
    /// stored once; the schemas are compared in full, a collision cannot merge two.
    by_content: HashMap<u64, Vec<SchemaId>>,
    /// The pre/post graph: an edge s → t when s's postconditions entail t's preconditions,
    /// weighted with the link's share of a chain's `Diff`, so chain bookkeeping is a sum.
    pub(crate) graph: DiGraph<SchemaId, ChainStatics>,
    pub(crate) chain_by_members: BTreeMap<Vec<SchemaId>, ChainId>,
    /// Concrete non-bootstrap schemas by (action name, shape), for generalisation.
    pub(crate) by_shape: BTreeMap<String, Vec<SchemaId>>,
    /// Generalised schemas by shape, so the same generalisation is formed once.
    pub(crate) general_by_shape: BTreeMap<String, SchemaId>,
}

impl Default for Memory {
    fn default() -> Self {
        Memory::new(BTreeSet::new())
    }
}

impl Memory {
    pub(crate) fn new(location_props: BTreeSet<String>) -> Memory {
        Memory {
            schemas: Vec::new(),
            chains: Vec::new(),
            time: 0,
            stats: BTreeMap::new(),
            location_props,
            param_names: BTreeMap::new(),
            matcher: Matcher::default(),
            readings: Readings::default(),
            index: Index::default(),
        }
    }

    /// Rebuild every index and link with this way of comparing values (on load, and when the
    /// agent's tolerance is known).
    pub(crate) fn reindex(&mut self, matcher: Matcher) {
        self.matcher = matcher;
        self.index = Index::default();
        for i in 0..self.schemas.len() {
            self.index_schema(SchemaId(i as u32));
        }
        // Edges need every schema indexed first; then each edge is some schema's out-edge.
        for i in 0..self.schemas.len() {
            self.link(SchemaId(i as u32), false);
        }
        for c in &self.chains {
            self.index.chain_by_members.insert(c.members.clone(), c.id);
        }
    }

    /// All schemas, by id.
    pub fn schemas(&self) -> &[Schema] {
        &self.schemas
    }

    /// All chains found so far, by id.
    pub fn chains(&self) -> &[Chain] {
        &self.chains
    }

    /// Completed time steps.
    pub fn time(&self) -> u64 {
        self.time
    }

    pub fn schema(&self, id: SchemaId) -> &Schema {
        &self.schemas[id.0 as usize]
    }

    pub(crate) fn schema_mut(&mut self, id: SchemaId) -> &mut Schema {
        &mut self.schemas[id.0 as usize]
    }

    pub fn chain(&self, id: ChainId) -> &Chain {
        &self.chains[id.0 as usize]
    }

    pub(crate) fn chain_mut(&mut self, id: ChainId) -> &mut Chain {
        &mut self.chains[id.0 as usize]
    }

    pub fn stat(&self, key: &StatKey) -> Option<&Stat> {
        self.stats.get(key)
    }

    /// The schema with this action and conditions, if it is already stored, or a generalised
    /// schema of its shape that covers it.
    pub(crate) fn find(&self, s: &Schema) -> Option<SchemaId> {
        if let Some(id) = self.same_content(s) {
            return Some(id);
        }
        let g = self
            .index
            .general_by_shape
            .get(&shape_key(s, &self.location_props))?;
        super::generalise::covers(self, self.schema(*g), s).then_some(*g)
    }

    /// Store a new schema and index it; returns its id.
    pub(crate) fn add(&mut self, mut s: Schema) -> SchemaId {
        let id = SchemaId(self.schemas.len() as u32);
        s.id = id;
        self.schemas.push(s);
        self.index_schema(id);
        self.link(id, true);
        id
    }

    /// The stored schema with the same action and conditions as `s` (the latest stored).
    fn same_content(&self, s: &Schema) -> Option<SchemaId> {
        let same = |t: &Schema| {
            t.generalised == s.generalised
                && t.action == s.action
                && t.pre == s.pre
                && t.post == s.post
        };
        self.index
            .by_content
            .get(&content_key(s))?
            .iter()
            .rev()
            .copied()
            .find(|id| same(self.schema(*id)))
    }

    fn index_schema(&mut self, id: SchemaId) {
        let s = &self.schemas[id.0 as usize];
        let node = self.index.graph.add_node(id);
        debug_assert_eq!(node.index(), id.0 as usize);
        self.index
            .by_content
            .entry(content_key(s))
            .or_default()
            .push(id);
        // Filed under the precondition with the most constant properties; of those, the one
        // fewest schemas are filed under yet (schemas that share a bystander, e.g. the hole,
        // are then told apart by what differs).
        let key = s
            .pre
            .iter()
            .map(|p| {
                let (k, n) = pattern_key(p, &self.matcher);
                let filed = self.index.pre_key.get(&k).map_or(0, |v| v.len());
                (std::cmp::Reverse(n), filed, k)
            })
            .min_by_key(|&(n, filed, _)| (n, filed))
            .map(|(_, _, k)| k);
        match key {
            None => self.index.no_pre.push(id.0),
            Some(k) => self.index.pre_key.entry(k).or_default().push(id.0),
        }
        if !s.generalised {
            let mut pf: Vec<Feature> = s
                .post
                .iter()
                .flat_map(|p| features(p, &self.matcher))
                .collect();
            pf.sort_unstable();
            pf.dedup();
            for f in pf {
                self.index.post.entry(f).or_default().push(id.0);
            }
        }
        if s.generalised {
            self.index
                .general_by_shape
                .insert(shape_key(s, &self.location_props), id);
        } else if !s.bootstrap {
            self.index
                .by_shape
                .entry(shape_key(s, &self.location_props))
                .or_default()
                .push(id);
        }
    }

    /// Add the pre/post graph edges of a newly stored schema, found through the indexes: those
    /// it leads to and, with `incoming`, those that lead to it.
    fn link(&mut self, id: SchemaId, incoming: bool) {
        let s = &self.schemas[id.0 as usize];
        if s.generalised {
            return;
        }
        let matcher = &self.matcher;
        // Out-edges: schemas whose preconditions this one's postconditions entail.
        let post_obs: Vec<Observation> = s
            .post
            .iter()
            .filter_map(|p| p.instantiate(&Default::default()))
            .collect();
        let mut outs = Vec::new();
        if !post_obs.is_empty() {
            for t in self.candidates_for(&post_obs, false) {
                let ts = &self.schemas[t as usize];
                if ts.generalised || ts.pre.is_empty() || t == id.0 {
                    continue;
                }
                // A link needs the next schema to change something from here.
                if matcher.satisfied(&ts.pre, &post_obs, &Default::default())
                    && !matcher.satisfied(&ts.post, &post_obs, &Default::default())
                    && self.linkable(s, ts)
                {
                    outs.push(t);
                }
            }
        }
        // In-edges: schemas whose postconditions entail this one's preconditions.
        let mut ins = Vec::new();
        if incoming && !s.pre.is_empty() {
            let feats: Vec<Feature> = s
                .pre
                .iter()
                .flat_map(|p| features(p, &self.matcher))
                .collect();
            let rarest = feats
                .iter()
                .map(|f| self.index.post.get(f).map_or(&[][..], |v| v.as_slice()))
                .min_by_key(|v| v.len())
                .unwrap_or(&[]);
            for &src in rarest {
                if src == id.0 {
                    continue;
                }
                let ss = &self.schemas[src as usize];
                let obs: Vec<Observation> = ss
                    .post
                    .iter()
                    .filter_map(|p| p.instantiate(&Default::default()))
                    .collect();
                if matcher.satisfied(&s.pre, &obs, &Default::default())
                    && !matcher.satisfied(&s.post, &obs, &Default::default())
                    && self.linkable(ss, s)
                {
                    ins.push(src);
                }
            }
        }
        let me = NodeIndex::new(id.0 as usize);
        for t in outs {
            let w = ChainStatics::of(&[self.schema(id), self.schema(SchemaId(t))]);
            self.index
                .graph
                .update_edge(me, NodeIndex::new(t as usize), w);
        }
        for src in ins {
            let w = ChainStatics::of(&[self.schema(SchemaId(src)), self.schema(id)]);
            self.index
                .graph
                .update_edge(NodeIndex::new(src as usize), me, w);
        }
    }

    /// The `links` reading's extra condition on an edge `s → t` (entailment is checked by the
    /// caller).
    fn linkable(&self, s: &Schema, t: &Schema) -> bool {
        self.readings.links == Links::Entail || super::links::enables(&self.matcher, s, t)
    }

    /// Schemas that may be satisfied by `ws` (a superset of the applicable ones, sorted by
    /// id): those filed under a sub-pattern of one of the state's observations, and (with
    /// `no_pre`) those without preconditions.
    pub(crate) fn candidates_for(&self, ws: &[Observation], no_pre: bool) -> Vec<u32> {
        let mut out: Vec<u32> = if no_pre {
            self.index.no_pre.clone()
        } else {
            Vec::new()
        };
        let mut seen: std::collections::HashSet<PatternKey> = Default::default();
        for o in ws {
            let props: Vec<(&String, &Value)> = o
                .props
                .iter()
                .filter(|(_, v)| !(self.matcher.tolerant() && v.as_f64().is_some()))
                .collect();
            // Every subset of the constant properties (observations have a handful), hashed
            // as `pattern_key` hashes a pattern, without building the subset.
            let n = props.len().min(16);
            for mask in 0u32..(1 << n) {
                let mut h = hasher();
                o.sensor.hash(&mut h);
                for (k, v) in (0..n).filter(|i| mask & (1 << i) != 0).map(|i| props[i]) {
                    k.hash(&mut h);
                    v.hash(&mut h);
                }
                let key = h.finish();
                if let Some(list) = self.index.pre_key.get(&key)
                    && seen.insert(key)
                {
                    out.extend_from_slice(list);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The schemas an edge leads to from `id`, sorted.
    pub(crate) fn successors(&self, id: SchemaId) -> Vec<SchemaId> {
        self.links(id).into_iter().map(|(t, _)| t).collect()
    }

    /// The edges from `id` with their weights, sorted by target.
    pub(crate) fn links(&self, id: SchemaId) -> Vec<(SchemaId, ChainStatics)> {
        use petgraph::visit::EdgeRef;
        let mut v: Vec<(SchemaId, ChainStatics)> = self
            .index
            .graph
            .edges(NodeIndex::new(id.0 as usize))
            .map(|e| (self.index.graph[e.target()], *e.weight()))
            .collect();
        v.sort_unstable_by_key(|(t, _)| *t);
        v
    }

    /// The chain with these members, registering it (Alg. 2, line 17) if it is new.
    pub(crate) fn chain_for(&mut self, members: &[SchemaId]) -> ChainId {
        if let Some(&c) = self.index.chain_by_members.get(members) {
            return c;
        }
        let id = ChainId(self.chains.len() as u32);
        self.chains.push(Chain {
            id,
            members: members.to_vec(),
            activations: 0,
            successes: 0,
            last_run: 0,
            motor: false,
            failed_at: None,
        });
        self.index.chain_by_members.insert(members.to_vec(), id);
        id
    }

    /// The keys an object perception is counted under for novelty and habituation (eqs. 2–5):
    /// `(numerator, denominator)` pairs, the numerator counting `C(O_s)` and habituation, the
    /// denominator `C(O_e)`. They differ only for `keys: pair`, whose perceptions are counted
    /// per object and whose executions per object–action pair.
    pub(crate) fn stat_keys(&self, o: &Observation, action: &str) -> Vec<(StatKey, StatKey)> {
        match self.readings.keys {
            Keys::Feature => Self::feature_keys(o).map(|k| (k.clone(), k)).collect(),
            Keys::Kind => {
                let k = self.object_key(o);
                vec![(k.clone(), k)]
            }
            Keys::Object => {
                let k = self.whole_key(o);
                vec![(k.clone(), k)]
            }
            Keys::Pair | Keys::PairKind => {
                let object = if self.readings.keys == Keys::Pair {
                    self.whole_key(o)
                } else {
                    self.pair_object_key(o)
                };
                let (StatKey::Whole { sensor, props } | StatKey::Object { sensor, props }) =
                    object.clone()
                else {
                    return Vec::new();
                };
                vec![(
                    StatKey::Pair {
                        action: action.to_string(),
                        sensor,
                        props,
                    },
                    object,
                )]
            }
        }
    }

    /// The keys a perception is counted under when it is perceived (`C(O_e)`).
    fn perceived_keys(&self, o: &Observation) -> Vec<StatKey> {
        match self.readings.keys {
            Keys::Feature => Self::feature_keys(o).collect(),
            Keys::Kind => vec![self.object_key(o)],
            Keys::PairKind => vec![self.pair_object_key(o)],
            Keys::Object | Keys::Pair => vec![self.whole_key(o)],
        }
    }

    /// The `paper` model's keys of an object perception: one per property value.
    pub(crate) fn feature_keys(o: &Observation) -> impl Iterator<Item = StatKey> + '_ {
        o.props.iter().map(|(k, v)| StatKey::Feature {
            sensor: o.sensor.clone(),
            prop: k.clone(),
            value: v.clone(),
        })
    }

    /// The `authors` model's identity of an object perception: without its location.
    pub(crate) fn object_key(&self, o: &Observation) -> StatKey {
        StatKey::Object {
            sensor: o.sensor.clone(),
            props: o
                .props
                .iter()
                .filter(|(k, _)| !self.location_props.contains(*k))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
        }
    }

    /// The object of an object–action pair: without its location, numbers taken to the
    /// tolerance's grid (as [`Memory::whole_key`]).
    fn pair_object_key(&self, o: &Observation) -> StatKey {
        StatKey::Object {
            sensor: o.sensor.clone(),
            props: o
                .props
                .iter()
                .filter(|(k, _)| !self.location_props.contains(*k))
                .map(|(k, v)| (k.clone(), self.matcher.quantise(&o.sensor, k, v)))
                .collect(),
        }
    }

    /// The whole perception as one key; with a numeric tolerance, numbers are taken to the
    /// tolerance's grid so that a noisy re-perception of the same object is the same object.
    pub(crate) fn whole_key(&self, o: &Observation) -> StatKey {
        StatKey::Whole {
            sensor: o.sensor.clone(),
            props: o
                .props
                .iter()
                .map(|(k, v)| (k.clone(), self.matcher.quantise(&o.sensor, k, v)))
                .collect(),
        }
    }

    /// Count a perceived world state (`C(O_e)`, eq. 3), once per time step.
    pub(crate) fn count_perceived(&mut self, ws: &[Observation]) {
        let mut keys = BTreeSet::new();
        for o in ws.iter().filter(|o| !o.body) {
            keys.extend(self.perceived_keys(o));
        }
        for k in keys {
            self.stats.entry(k).or_default().perceived += 1;
        }
    }

    /// `novelty: eq2`, `C(O_s)` (eq. 3): the perceptions an executed or learned schema is about
    /// (its focus) that were observed, at most once per time step.
    pub(crate) fn count_featured(&mut self, featured: &[Observation], action: &str, t: u64) {
        if self.readings.novelty != Novelty::Eq2 {
            return;
        }
        let mut keys = BTreeSet::new();
        for o in featured.iter().filter(|o| !o.body) {
            keys.extend(self.stat_keys(o, action).into_iter().map(|(n, _)| n));
        }
        for k in keys {
            let st = self.stats.entry(k).or_default();
            if st.last_in_schemas != t {
                st.last_in_schemas = t;
                st.in_schemas += 1;
            }
        }
    }

    /// `novelty: authors`, `C(O_s)`: each execution whose postconditions contained the
    /// perception and in which it was observed.
    pub(crate) fn count_confirmed(&mut self, confirmed: &[Observation], action: &str) {
        if self.readings.novelty != Novelty::Authors {
            return;
        }
        let keys: BTreeSet<StatKey> = confirmed
            .iter()
            .filter(|o| !o.body)
            .flat_map(|o| self.stat_keys(o, action).into_iter().map(|(n, _)| n))
            .collect();
        for k in keys {
            self.stats.entry(k).or_default().in_schemas += 1;
        }
    }

    /// Record that a schema ran at step `t`, keeping the habituation statistics of the
    /// perceptions it contains up to date without rescanning schemas: `eq4` over the schema's
    /// focus, `recent3` (the last three executions) over its postconditions.
    pub(crate) fn record_run(&mut self, id: SchemaId, t: u64) {
        let old_last = self.schemas[id.0 as usize].last_run;
        self.schemas[id.0 as usize].record_run(t);
        let s = &self.schemas[id.0 as usize];
        if s.generalised {
            return;
        }
        let acts = s.activations;
        let action = s.action.name.as_str();
        let mut keys = BTreeSet::new();
        match self.readings.habituation {
            Habituation::Eq4 => {
                for p in s.focus.iter().filter(|p| !p.body) {
                    if let Some(o) = p.instantiate(&Default::default()) {
                        keys.extend(self.stat_keys(&o, action).into_iter().map(|(n, _)| n));
                    }
                }
            }
            Habituation::Recent3 => {
                for p in s.post.iter().filter(|p| !p.body) {
                    if let Some(o) = p.instantiate(&Default::default()) {
                        keys.extend(self.stat_keys(&o, action).into_iter().map(|(n, _)| n));
                    }
                }
            }
        }
        let eq4 = self.readings.habituation == Habituation::Eq4;
        for k in keys {
            let st = self.stats.entry(k).or_default();
            if eq4 {
                if acts == 2 {
                    st.hab_n += 1;
                    st.hab_sum += t;
                } else if acts > 2 {
                    st.hab_sum = st.hab_sum + t - old_last;
                }
            } else if st.recent.last() != Some(&t) {
                st.recent.push(t);
                if st.recent.len() > 3 {
                    st.recent.remove(0);
                }
            }
        }
    }
}

/// The key a pattern is filed under: its sensor and its constant properties (variables, and
/// numbers compared with a tolerance, are left out: they match many values), hashed; with the
/// number of those properties.
fn pattern_key(p: &Pattern, m: &Matcher) -> (PatternKey, usize) {
    let mut h = hasher();
    p.sensor.hash(&mut h);
    let mut n = 0;
    for (k, t) in &p.props {
        match t {
            Term::Val(v) if m.tolerant() && v.as_f64().is_some() => {}
            Term::Val(v) => {
                k.hash(&mut h);
                v.hash(&mut h);
                n += 1;
            }
            Term::Var { .. } => {}
        }
    }
    (h.finish(), n)
}

/// The features a pattern requires (variables, and numbers compared with a tolerance, match
/// any value), hashed.
fn features<'a>(p: &'a Pattern, m: &Matcher) -> impl Iterator<Item = Feature> + 'a {
    let tolerant = m.tolerant();
    p.props.iter().map(move |(k, t)| {
        let v = match t {
            Term::Val(v) if tolerant && v.as_f64().is_some() => None,
            Term::Val(v) => Some(v),
            Term::Var { .. } => None,
        };
        let mut h = hasher();
        (&p.sensor, k, v).hash(&mut h);
        h.finish()
    })
}

/// The hash of what makes two schemas the same experience: kind, action, pre and post.
fn content_key(s: &Schema) -> u64 {
    let mut h = hasher();
    (s.generalised, &s.action, &s.pre, &s.post).hash(&mut h);
    h.finish()
}

/// Action name plus the sensors and property names (not values) of pre and post, with the
/// values of non-location properties: schemas of one shape differ only where they could be
/// generalised.
pub(crate) fn shape_key(s: &Schema, location: &BTreeSet<String>) -> String {
    let mut k = format!("{}/{}|", s.action.name, s.action.args.len());
    for (name, pats) in [("pre", &s.pre), ("post", &s.post)] {
        k.push_str(name);
        let mut parts: Vec<String> = pats
            .iter()
            .map(|p| {
                let mut q = format!("{}{{", p.sensor);
                for (prop, t) in &p.props {
                    if location.contains(prop) {
                        q.push_str(&format!("{prop}:_,"));
                    } else {
                        q.push_str(&format!("{prop}:{t},"));
                    }
                }
                q.push('}');
                q
            })
            .collect();
        parts.sort();
        k.push_str(&parts.join(";"));
        k.push('|');
    }
    k
}
