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
#[derive(Clone, Debug, Deserialize)]
#[serde(from = "MemoryData")]
pub struct Memory {
    pub(crate) schemas: Vec<Schema>,
    pub(crate) chains: ChainStore,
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
        let chains: Vec<Chain> = d
            .chains
            .into_iter()
            .filter(|c| c.members.iter().all(|m| (m.0 as usize) < n))
            .collect();
        let chains = ChainStore::from_saved(chains);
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

/// The saved form is [`MemoryData`]'s, written from borrowed parts: serde's `into` would
/// clone the whole memory, indexes included, to save it.
impl Serialize for Memory {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        struct Chains<'a>(&'a ChainStore);
        impl Serialize for Chains<'_> {
            fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
                ser.collect_seq(self.0.iter())
            }
        }
        /// As `Vec<(StatKey, Stat)>`: a list of `[key, stat]` pairs.
        struct Stats<'a>(&'a BTreeMap<StatKey, Stat>);
        impl Serialize for Stats<'_> {
            fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
                ser.collect_seq(self.0.iter())
            }
        }
        let mut st = ser.serialize_struct("MemoryData", 6)?;
        st.serialize_field("version", &1u32)?;
        st.serialize_field("time", &self.time)?;
        st.serialize_field("location_props", &self.location_props)?;
        st.serialize_field("schemas", &self.schemas)?;
        st.serialize_field("chains", &Chains(&self.chains))?;
        st.serialize_field("stats", &Stats(&self.stats))?;
        st.end()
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
    pub(crate) chain_by_members: HashMap<Vec<SchemaId>, ChainId>,
    /// Concrete non-bootstrap schemas by (action name, shape), for generalisation.
    pub(crate) by_shape: BTreeMap<String, Vec<SchemaId>>,
    /// Generalised schemas by shape, so the same generalisation is formed once.
    pub(crate) general_by_shape: BTreeMap<String, SchemaId>,
}

/// The chains the agent holds, by id. Ids are never reused: a forgotten chain found again is
/// a new chain. Iterates in id order (outputs and snapshots depend on it).
#[derive(Clone, Debug, Default)]
pub struct ChainStore {
    by_id: BTreeMap<ChainId, Chain>,
    /// The next id to hand out.
    next: u32,
    /// The size at which the next sweep of never-run chains runs (0 at first: the first new
    /// chain sweeps, with nothing to forget, and sets it from the readings).
    high_water: usize,
}

impl ChainStore {
    /// Saved chains keep their ids when they are strictly increasing (as dps saves them);
    /// otherwise (a hand-edited file) they are renumbered by position.
    fn from_saved(mut chains: Vec<Chain>) -> ChainStore {
        let increasing = chains.windows(2).all(|w| w[0].id < w[1].id);
        if !increasing {
            for (i, c) in chains.iter_mut().enumerate() {
                c.id = ChainId(i as u32);
            }
        }
        let next = chains.last().map_or(0, |c| c.id.0 + 1);
        let mut store = ChainStore {
            next,
            ..ChainStore::default()
        };
        for c in chains {
            store.by_id.insert(c.id, c);
        }
        store
    }

    #[cfg(test)]
    fn into_vec(self) -> Vec<Chain> {
        self.by_id.into_values().collect()
    }

    /// The chains, in id order.
    pub fn iter(&self) -> impl Iterator<Item = &Chain> {
        self.by_id.values()
    }

    pub fn len(&self) -> usize {
        self.by_id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.by_id.is_empty()
    }

    /// Chains ever handed an id (kept or forgotten): how many paths the agent has found.
    pub fn found(&self) -> u32 {
        self.next
    }
}

impl<'a> IntoIterator for &'a ChainStore {
    type Item = &'a Chain;
    type IntoIter = std::collections::btree_map::Values<'a, ChainId, Chain>;
    fn into_iter(self) -> Self::IntoIter {
        self.by_id.values()
    }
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
            chains: ChainStore::default(),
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

    /// The chains kept (every chain that has run, and the never-run ones the store keeps),
    /// in id order.
    pub fn chains(&self) -> &ChainStore {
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

    /// A chain the agent holds: one found this step or one that has run. A forgotten id is a
    /// bug in the caller (ids come from `chain_for` in the same step).
    pub fn chain(&self, id: ChainId) -> &Chain {
        &self.chains.by_id[&id]
    }

    /// A chain by id, if it is still held (a never-run chain may have been forgotten).
    pub fn get_chain(&self, id: ChainId) -> Option<&Chain> {
        self.chains.by_id.get(&id)
    }

    /// A chain to update, if it is still held (ids handed out this step always are).
    pub(crate) fn chain_mut(&mut self, id: ChainId) -> Option<&mut Chain> {
        self.chains.by_id.get_mut(&id)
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
        // Each schema is linked once (when added, or once per schema on a rebuild), so these
        // edges are new: `add_edge`, not petgraph's `update_edge`, which scans the node's edges
        // and made loading quadratic in a schema's degree.
        let me = NodeIndex::new(id.0 as usize);
        for t in outs {
            let w = ChainStatics::of(&[self.schema(id), self.schema(SchemaId(t))]);
            self.index.graph.add_edge(me, NodeIndex::new(t as usize), w);
        }
        for src in ins {
            let w = ChainStatics::of(&[self.schema(SchemaId(src)), self.schema(id)]);
            self.index
                .graph
                .add_edge(NodeIndex::new(src as usize), me, w);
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
    /// The chain with these members, registering it (Alg. 2, line 17) if it is new. Chains
    /// found in this step are never forgotten in it; when the never-run chains outgrow
    /// `readings.chain_store`, those found longest ago are forgotten (docs/model.md).
    pub(crate) fn chain_for(&mut self, members: &[SchemaId]) -> ChainId {
        let now = self.time + 1;
        if let Some(&c) = self.index.chain_by_members.get(members) {
            if let Some(chain) = self.chains.by_id.get_mut(&c) {
                chain.seen = now;
            }
            return c;
        }
        if self.chains.by_id.len() >= self.chains.high_water {
            self.forget_chains(now);
        }
        let id = ChainId(self.chains.next);
        self.chains.next += 1;
        self.chains.by_id.insert(
            id,
            Chain {
                id,
                members: members.to_vec(),
                activations: 0,
                successes: 0,
                last_run: 0,
                motor: false,
                failed_at: None,
                seen: now,
            },
        );
        self.index.chain_by_members.insert(members.to_vec(), id);
        id
    }

    /// Forget never-run chains not found in step `now`, those found longest ago first, down to
    /// nine tenths of the store's limit; the next sweep comes a tenth of the limit later, so
    /// the sorting is paid once per many new chains.
    fn forget_chains(&mut self, now: u64) {
        let limit = self.readings.chain_store.max(1) as usize;
        let mut unrun: Vec<(u64, ChainId)> = self
            .chains
            .by_id
            .values()
            .filter(|c| c.activations == 0 && c.seen < now)
            .map(|c| (c.seen, c.id))
            .collect();
        let keep = limit - limit / 10;
        if unrun.len() > keep {
            unrun.sort_unstable();
            for (_, id) in &unrun[..unrun.len() - keep] {
                if let Some(c) = self.chains.by_id.remove(id) {
                    self.index.chain_by_members.remove(&c.members);
                }
            }
        }
        self.chains.high_water = self.chains.by_id.len() + limit / 10 + 1;
        self.chains.high_water = self.chains.high_water.max(limit);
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

#[cfg(test)]
mod tests {
    use super::*;

    fn store_with_limit(limit: u32) -> Memory {
        let mut m = Memory::default();
        m.readings.chain_store = limit;
        m
    }

    /// Chains are paths of schema ids; the store does not look at the schemas themselves.
    fn path(i: u32) -> Vec<SchemaId> {
        vec![SchemaId(i), SchemaId(i + 1)]
    }

    #[test]
    fn never_run_chains_are_forgotten_oldest_first_and_run_ones_kept() {
        let mut m = store_with_limit(10);
        // Step 1: chain 0 is found and run.
        let ran = m.chain_for(&path(0));
        if let Some(c) = m.chain_mut(ran) {
            c.activations = 1;
        }
        m.time = 1;
        // Steps 2..=41: one new never-run chain each.
        for step in 2..=41u32 {
            m.chain_for(&path(step * 10));
            m.time = u64::from(step);
        }
        let unrun = m.chains().iter().filter(|c| c.activations == 0).count();
        // At most the limit plus a tenth of it between sweeps.
        assert!(unrun <= 11, "kept {unrun} never-run chains");
        assert!(unrun >= 9, "forgot too much: {unrun}");
        assert!(m.get_chain(ran).is_some(), "a chain that ran is kept");
        assert_eq!(m.chains().found(), 41);
        // The newest are the ones kept.
        let newest = m.index.chain_by_members.get(&path(410)).copied();
        assert_eq!(newest, Some(ChainId(40)));
        assert!(!m.index.chain_by_members.contains_key(&path(20)));
        // Ids are never reused: found again, a forgotten path is a new chain.
        let again = m.chain_for(&path(20));
        assert_eq!(again, ChainId(41));
    }

    #[test]
    fn chains_found_in_this_step_are_never_forgotten_in_it() {
        let mut m = store_with_limit(5);
        m.time = 7;
        let ids: Vec<ChainId> = (0..50).map(|i| m.chain_for(&path(i * 10))).collect();
        for id in ids {
            assert!(
                m.get_chain(id).is_some(),
                "{id} found this step was forgotten"
            );
        }
        // The next step's first new chain sweeps the old ones.
        m.time = 8;
        m.chain_for(&path(999));
        assert!(m.chains().len() <= 6, "{} kept", m.chains().len());
    }

    #[test]
    fn saved_chain_ids_survive_a_save_and_load() {
        let mut m = store_with_limit(2);
        for step in 0..6u32 {
            m.chain_for(&path(step * 10));
            m.time = u64::from(step + 1);
        }
        let kept: Vec<ChainId> = m.chains().iter().map(|c| c.id).collect();
        assert!(
            kept.len() < 6 && kept.first() != Some(&ChainId(0)),
            "{kept:?}"
        );
        let back = ChainStore::from_saved(m.chains.clone().into_vec());
        let ids: Vec<ChainId> = back.iter().map(|c| c.id).collect();
        assert_eq!(ids, kept);
        assert_eq!(back.found(), 6);
        // A hand-edited file with ids out of order is renumbered by position.
        let mut shuffled = m.chains.into_vec();
        shuffled.reverse();
        let back = ChainStore::from_saved(shuffled);
        let ids: Vec<u32> = back.iter().map(|c| c.id.0).collect();
        assert_eq!(ids, (0..kept.len() as u32).collect::<Vec<_>>());
    }
}
