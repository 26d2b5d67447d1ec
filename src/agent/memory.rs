//! The agent's memory: schemas, chains, the clock and the observation statistics, with the
//! indexes that keep a selection step from rescanning every schema.
//!
//! Only the data is serialised; the indexes (feature → schemas, the petgraph pre/post graph,
//! chain lookup) are rebuilt on load, so a saved memory stays small and cannot disagree with
//! itself.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use petgraph::graph::{DiGraph, NodeIndex};
use serde::{Deserialize, Serialize};

use super::config::{Habituation, Keys, Links, Novelty, PairAction, Readings};
use super::excitation::ChainStatics;
use super::schema::{
    ActionTemplate, Binding, Chain, ChainId, Matcher, Pattern, Schema, SchemaId, Term,
};
use super::step_hash::StepHasher as KeyHasher;
use crate::body::{ActionCall, Name, Observation, Value};

/// How an observation is counted for novelty and habituation (eqs. 2–5).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum StatKey {
    /// One property value of an object perception (`visual colour red`): the `paper` model's
    /// per-feature novelty.
    Feature {
        sensor: Name,
        prop: Name,
        value: Value,
    },
    /// The object perception without its location properties: the `authors` model's identity.
    Object {
        sensor: Name,
        props: Vec<(Name, Value)>,
    },
    /// The whole object perception (`keys: object`; the denominator of `keys: pair`).
    Whole {
        sensor: Name,
        props: Vec<(Name, Value)>,
    },
    /// An object perception and the action done with it (`keys: pair`).
    Pair {
        action: String,
        sensor: Name,
        props: Vec<(Name, Value)>,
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

impl Stat {
    /// A schema containing this perception ran at step `t`, for the `acts`-th time (its run
    /// before was at `old_last`): eq. 4 counts it once it has run twice, with its last run
    /// time (`eq4`); `recent3` keeps the last three steps.
    fn habituate(&mut self, eq4: bool, acts: u32, old_last: u64, t: u64) {
        if eq4 {
            if acts == 2 {
                self.hab_n += 1;
                self.hab_sum += t;
            } else if acts > 2 {
                self.hab_sum = (self.hab_sum + t).saturating_sub(old_last);
            }
        } else if self.recent.last() != Some(&t) {
            self.recent.push(t);
            if self.recent.len() > 3 {
                self.recent.remove(0);
            }
        }
    }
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
    /// `keys: pair_body`: the body's state before the current action (not saved).
    pub(crate) context: String,
    /// `links: experienced`: the schemas that ran (or were learned) right after one another.
    pub(crate) successions: BTreeSet<(SchemaId, SchemaId)>,
    /// `recency: part`: when each action sequence last ran inside a chain.
    pub(crate) part_runs: super::part_runs::PartRuns,
    /// `chain_members: generalised`: the generalised forms of the chains that succeeded.
    pub(crate) general_chains: super::transfer::GeneralChains,
    /// `generalised_stats: bound`: each generalised schema's runs and last run per perception
    /// it was bound to (eq. 4 counts them as a concrete schema's).
    pub(crate) bound_runs: BTreeMap<(SchemaId, StatKey), (u32, u64)>,
    /// `chain_depth: 2`: the motor programs by first member, and the chains of chains.
    pub(crate) programs: super::hierarchy::Programs,
    /// The weights `adapt` rules moved them to, so a resumed run continues (`adapt.rs`);
    /// saved only when there are rules.
    pub(crate) weights: Option<super::config::Weights>,
}

/// The saved form of a [`Memory`], as read (it is written from borrowed parts, see
/// `impl Serialize for Memory`).
#[derive(Deserialize)]
struct MemoryData {
    /// Required (a file without one is refused); `memory_file` checks its value.
    #[allow(dead_code)]
    version: u32,
    time: u64,
    #[serde(deserialize_with = "load::location_props")]
    location_props: BTreeSet<String>,
    schemas: load::Schemas,
    chains: Vec<Chain>,
    stats: Vec<(StatKey, Stat)>,
    #[serde(default)]
    successions: Vec<(SchemaId, SchemaId)>,
    #[serde(default)]
    part_runs: Vec<(Vec<super::schema::ActionTemplate>, u64)>,
    #[serde(default)]
    bound_runs: Vec<((SchemaId, StatKey), (u32, u64))>,
    #[serde(default)]
    programs: Vec<(ChainId, Vec<(u32, u32)>)>,
    #[serde(default)]
    weights: Option<super::config::Weights>,
}

impl From<MemoryData> for Memory {
    fn from(d: MemoryData) -> Memory {
        // Ids are positions; a hand-edited file cannot make them disagree, and chains whose
        // members are not stored are dropped rather than trusted.
        let load::Schemas {
            list: mut schemas,
            filings,
        } = d.schemas;
        // Keys worked out with other location properties (the file gave them after the
        // schemas) have their shapes worked out again.
        let filings = filings.map(|(f, location)| (f, location == d.location_props));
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
        let programs = super::hierarchy::Programs::from_spans(
            d.programs
                .into_iter()
                .filter(|(c, spans)| {
                    chains.get(*c).is_some_and(|c| {
                        spans.iter().all(|&(s, l)| {
                            l > 1 && u64::from(s) + u64::from(l) <= c.members.len() as u64
                        })
                    })
                })
                .collect(),
        );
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
            context: String::new(),
            successions: d
                .successions
                .into_iter()
                .filter(|(a, b)| (a.0 as usize) < n && (b.0 as usize) < n)
                .collect(),
            part_runs: super::part_runs::PartRuns::from_saved(d.part_runs),
            general_chains: Default::default(),
            bound_runs: d
                .bound_runs
                .into_iter()
                .filter(|((s, _), _)| (s.0 as usize) < n)
                .collect(),
            programs,
            weights: d.weights,
        };
        m.reindex_filed(Matcher::default(), filings);
        m
    }
}

/// A large memory's JSON text split for reading on every core: the ranges of its schemas
/// (found by `json_split`) and the rest of the text, with the schema array emptied, which is
/// small and can be read apart (`memory_file` reads its version and fingerprint from it).
pub(crate) struct SplitJson<'a> {
    text: &'a str,
    schemas: Vec<std::ops::Range<usize>>,
    /// The text with `"schemas": []`.
    pub rest: String,
}

impl<'a> SplitJson<'a> {
    /// `None` for a memory too small to be worth splitting, or a text `json_split` does not
    /// expect (read it as one).
    pub fn of(text: &'a str) -> Option<SplitJson<'a>> {
        // The shortest schema dps reads, its seven required keys with one-character values, is
        // longer than this.
        const SHORTEST: usize = 64;
        let (array, schemas) = super::json_split::array_of(text, "schemas", SHORTEST)?;
        if schemas.len() < load::SPLIT {
            return None;
        }
        let mut rest = String::with_capacity(text.len() - array.len() + 2);
        rest.push_str(&text[..array.start]);
        rest.push_str("[]");
        rest.push_str(&text[array.end..]);
        Some(SplitJson {
            text,
            schemas,
            rest,
        })
    }

    /// The memory: the rest read here, each schema read (and its filing keys worked out) on
    /// any core. `None` if any part is not what it should be (read the whole text as one for
    /// the error and where it is).
    pub fn read(self) -> Option<Memory> {
        use rayon::prelude::*;
        let mut d: MemoryData = serde_json::from_str(&self.rest).ok()?;
        let (m, location, text) = (Matcher::default(), &d.location_props, self.text);
        let read: Vec<Option<(Schema, Filing)>> = self
            .schemas
            .par_iter()
            .map(|r| {
                let s: Schema = serde_json::from_str(&text[r.clone()]).ok()?;
                let f = Filing::of(&s, &m, location);
                Some((s, f))
            })
            .collect();
        let mut list = Vec::with_capacity(read.len());
        let mut filings = Vec::with_capacity(read.len());
        for (s, f) in read.into_iter().collect::<Option<Vec<_>>>()? {
            list.push(s);
            filings.push(f);
        }
        d.schemas = load::Schemas {
            list,
            filings: Some((filings, d.location_props.clone())),
        };
        Some(Memory::from(d))
    }
}

/// The saved form is [`MemoryData`]'s, written from borrowed parts: serde's `into` would
/// clone the whole memory, indexes included, to save it.
impl Serialize for Memory {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        self.serialize_with(ser, &self.schemas)
    }
}

/// A memory saved with an empty schema list: the rest of its JSON, which a large memory's
/// file is written around (see [`Memory::schemas_json`]).
pub(crate) struct WithoutSchemas<'a>(pub &'a Memory);

impl Serialize for WithoutSchemas<'_> {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        self.0.serialize_with(ser, &[])
    }
}

impl Memory {
    /// The schema list as compact JSON, exactly as `serde_json::to_string` writes it, each
    /// schema written on any core (issue 9: one core wrote 10^5 schemas in half a second).
    pub(crate) fn schemas_json(&self) -> serde_json::Result<Vec<u8>> {
        use rayon::prelude::*;
        let parts: Vec<Vec<u8>> = self
            .schemas
            .par_chunks(1024)
            .map(|chunk| {
                let mut out = Vec::with_capacity(chunk.len() * 1024);
                for (i, s) in chunk.iter().enumerate() {
                    if i > 0 {
                        out.push(b',');
                    }
                    serde_json::to_writer(&mut out, s)?;
                }
                Ok(out)
            })
            .collect::<serde_json::Result<_>>()?;
        let mut out = Vec::with_capacity(parts.iter().map(|p| p.len() + 1).sum::<usize>() + 2);
        out.push(b'[');
        for (i, p) in parts.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            out.extend_from_slice(p);
        }
        out.push(b']');
        Ok(out)
    }

    fn serialize_with<S: serde::Serializer>(
        &self,
        ser: S,
        schemas: &[Schema],
    ) -> Result<S::Ok, S::Error> {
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
        st.serialize_field("schemas", schemas)?;
        st.serialize_field("chains", &Chains(&self.chains))?;
        st.serialize_field("stats", &Stats(&self.stats))?;
        if !self.successions.is_empty() {
            st.serialize_field("successions", &self.successions)?;
        }
        if !self.part_runs.is_empty() {
            st.serialize_field("part_runs", &self.part_runs.saved())?;
        }
        if !self.bound_runs.is_empty() {
            struct Runs<'a>(&'a BTreeMap<(SchemaId, StatKey), (u32, u64)>);
            impl Serialize for Runs<'_> {
                fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
                    ser.collect_seq(self.0.iter())
                }
            }
            st.serialize_field("bound_runs", &Runs(&self.bound_runs))?;
        }
        let programs: Vec<(&ChainId, &Vec<(u32, u32)>)> = self
            .programs
            .spans
            .iter()
            .filter(|(c, _)| self.chains.contains(**c))
            .collect();
        if !programs.is_empty() {
            st.serialize_field("programs", &programs)?;
        }
        if let Some(w) = &self.weights {
            st.serialize_field("weights", w)?;
        }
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

/// The deterministic hasher of the index keys (the same keys on every run and machine): the
/// step's (`step_hash.rs`); std's SipHash was a fifth of a large memory's load, and a
/// collision only adds a candidate that the exact check rejects.
fn hasher() -> KeyHasher {
    KeyHasher::default()
}

/// A map keyed by an index key: the keys are already [`KeyHasher`] hashes, so the map hashes
/// them with one multiply and mix instead of SipHash (every lookup of a selection step and of
/// a load goes through one).
type KeyMap<V> = HashMap<u64, V, std::hash::BuildHasherDefault<KeyHasher>>;

#[derive(Clone, Debug, Default)]
pub(crate) struct Index {
    /// Each schema with preconditions, filed under one of its precondition patterns (the one
    /// with the most constant properties): its sensor and constant properties. A state can only
    /// satisfy the schema if one of its observations has those properties, so a lookup reads the
    /// lists of the sub-patterns of the state's observations and nothing else.
    pre_key: KeyMap<Vec<u32>>,
    /// By sensor, the property names of the keys in `pre_key` (each set once, in property
    /// order): a lookup hashes an observation's values under these names only, instead of
    /// every subset of its properties.
    filed_names: HashMap<Name, Vec<Vec<Name>>>,
    /// Schemas with no preconditions (always applicable).
    no_pre: Vec<u32>,
    /// Feature → concrete schemas whose postconditions contain it.
    post: KeyMap<Vec<u32>>,
    /// Hash of (generalised, action, pre, post) → the schemas with it, so an experience is
    /// stored once; the schemas are compared in full, a collision cannot merge two.
    by_content: KeyMap<Vec<SchemaId>>,
    /// The pre/post graph: an edge s → t when s's postconditions entail t's preconditions,
    /// weighted with the link's share of a chain's `Diff`, so chain bookkeeping is a sum.
    pub(crate) graph: DiGraph<SchemaId, ChainStatics>,
    /// Counts the changes to `graph` (every edge added, every rebuild): the agent keeps each
    /// start's path search while it stays the same (`path_cache.rs`).
    pub(crate) links_version: u64,
    /// Members → the chain (the store keeps when each was last found). Looked up for every
    /// new path a step finds, so it takes the step's fast hasher; iterated only to forget,
    /// where the order is by (step, id).
    pub(crate) chain_by_members: super::step_hash::StepMap<Vec<SchemaId>, ChainId>,
    /// Concrete non-bootstrap schemas by (action name, shape), for generalisation.
    pub(crate) by_shape: BTreeMap<Arc<str>, Vec<SchemaId>>,
    /// Generalised schemas by shape, so the same generalisation is formed once.
    pub(crate) general_by_shape: BTreeMap<Arc<str>, SchemaId>,
    /// Each schema's shape key ([`shape_key`]; `None` for a bootstrap schema), by id, each
    /// distinct key held once: what a stored schema generalises under is looked up, not
    /// written out again (deriving the generalised forms of 10^5 chains wrote one per member).
    shape_of: Vec<Option<Arc<str>>>,
}

/// The chains the agent holds, by id. Ids are never reused: a forgotten chain found again is
/// a new chain. Iterates in id order (outputs and snapshots depend on it).
///
/// A vector in id order with a hashed id → position index: a selection step looks up every
/// chain it finds (thousands) more than once, and an ordered map of 20,000 chains was a tenth
/// of a step in cache misses (issue 9). New chains get the highest id, so they are appended;
/// forgetting removes many at once and rebuilds the index.
#[derive(Clone, Debug, Default)]
pub struct ChainStore {
    /// The chains, in id order.
    list: Vec<Chain>,
    /// When a path search last found each chain (by position in `list`; 0: not since it was
    /// loaded). The chain store forgets the never-run chains found longest ago first.
    seen: Vec<u64>,
    /// Id → position in `list`.
    at: super::step_hash::StepMap<ChainId, u32>,
    /// The next id to hand out.
    next: u32,
    /// The size at which the next sweep of never-run chains runs (0 at first: the first new
    /// chain sweeps, with nothing to forget, and sets it from the readings).
    high_water: usize,
    /// How many sweeps forgot something: the ids a step found stay held while this stays
    /// the same (the agent's kept searches, `path_cache.rs`).
    forgotten: u64,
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
            seen: vec![0; chains.len()],
            list: chains,
            ..ChainStore::default()
        };
        store.reindex();
        store
    }

    /// Rebuilds the id → position index from `list`.
    fn reindex(&mut self) {
        self.at.clear();
        self.at.reserve(self.list.len());
        for (i, c) in self.list.iter().enumerate() {
            self.at.insert(c.id, i as u32);
        }
    }

    #[cfg(test)]
    fn into_vec(self) -> Vec<Chain> {
        self.list
    }

    /// The chains, in id order.
    pub fn iter(&self) -> impl Iterator<Item = &Chain> {
        self.list.iter()
    }

    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The chain with this id, if it is held.
    fn get(&self, id: ChainId) -> Option<&Chain> {
        self.list.get(*self.at.get(&id)? as usize)
    }

    fn get_mut(&mut self, id: ChainId) -> Option<&mut Chain> {
        self.list.get_mut(*self.at.get(&id)? as usize)
    }

    fn contains(&self, id: ChainId) -> bool {
        self.at.contains_key(&id)
    }

    /// Appends a new chain; its id is the highest (`next` handed it out).
    fn push(&mut self, c: Chain, seen: u64) {
        self.at.insert(c.id, self.list.len() as u32);
        self.list.push(c);
        self.seen.push(seen);
    }

    /// Notes that a path search found chain `id` in step `now`.
    pub(crate) fn see(&mut self, id: ChainId, now: u64) {
        if let Some(&i) = self.at.get(&id) {
            self.seen[i as usize] = now;
        }
    }

    /// When a path search last found chain `id`.
    fn seen(&self, id: ChainId) -> Option<u64> {
        Some(self.seen[*self.at.get(&id)? as usize])
    }

    /// See `forgotten`.
    pub(crate) fn epoch(&self) -> u64 {
        self.forgotten
    }

    /// Removes these chains (in one pass, then the index is rebuilt); returns them.
    fn remove_all(&mut self, ids: &std::collections::BTreeSet<ChainId>) -> Vec<Chain> {
        let mut gone = Vec::with_capacity(ids.len());
        let (list, seen) = (
            std::mem::take(&mut self.list),
            std::mem::take(&mut self.seen),
        );
        for (c, t) in list.into_iter().zip(seen) {
            if ids.contains(&c.id) {
                gone.push(c);
            } else {
                self.list.push(c);
                self.seen.push(t);
            }
        }
        self.reindex();
        gone
    }

    /// Chains ever handed an id (kept or forgotten): how many paths the agent has found.
    pub fn found(&self) -> u32 {
        self.next
    }
}

impl<'a> IntoIterator for &'a ChainStore {
    type Item = &'a Chain;
    type IntoIter = std::slice::Iter<'a, Chain>;
    fn into_iter(self) -> Self::IntoIter {
        self.list.iter()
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
            context: String::new(),
            successions: BTreeSet::new(),
            part_runs: Default::default(),
            general_chains: Default::default(),
            bound_runs: BTreeMap::new(),
            programs: Default::default(),
            weights: None,
        }
    }

    /// Rebuild every index and link with this way of comparing values (on load, and when the
    /// agent's tolerance is known).
    pub(crate) fn reindex(&mut self, matcher: Matcher) {
        self.reindex_filed(matcher, None);
    }

    /// [`Memory::reindex`], with the schemas' filing keys already worked out under `matcher`
    /// (but their shapes) where the load did so while it read them.
    /// `filings`: the keys, and whether their shapes were worked out with this memory's
    /// location properties.
    fn reindex_filed(&mut self, matcher: Matcher, filings: Option<(Vec<Filing>, bool)>) {
        use rayon::prelude::*;
        self.matcher = matcher;
        let version = self.index.links_version + 1;
        self.index = Index {
            links_version: version,
            ..Index::default()
        };
        let n = self.schemas.len();
        // What each schema is filed under depends on it alone: worked out on every core (or
        // while the memory was read), then filed in id order (the lists and the choice of
        // filing pattern are those of filing one schema after another).
        let (m, location) = (&self.matcher, &self.location_props);
        let filings: Vec<Filing> = match filings {
            Some((f, true)) if f.len() == n => f,
            Some((mut f, false)) if f.len() == n => {
                f.par_iter_mut()
                    .zip(self.schemas.par_iter())
                    .for_each(|(f, s)| f.shape = Filing::shape(s, location));
                f
            }
            _ => self
                .schemas
                .par_iter()
                .map(|s| Filing::of(s, m, location))
                .collect(),
        };
        self.index.pre_key.reserve(n);
        self.index.by_content.reserve(n);
        for (i, f) in filings.into_iter().enumerate() {
            self.file(SchemaId(i as u32), f);
        }
        // Edges need every schema indexed first; then each edge is some schema's out-edge.
        // A schema's out-edges read the indexes only, so they are found on every core and
        // added in id order (the graph is the one linking schema by schema builds).
        let outs: Vec<Vec<(u32, ChainStatics)>> = (0..n)
            .into_par_iter()
            .map(|i| self.out_links(SchemaId(i as u32)))
            .collect();
        for (i, out) in outs.into_iter().enumerate() {
            let me = NodeIndex::new(i);
            for (t, w) in out {
                self.index.graph.add_edge(me, NodeIndex::new(t as usize), w);
            }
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
        &self.chains.list[self.chains.at[&id] as usize]
    }

    /// A chain by id, if it is still held (a never-run chain may have been forgotten).
    pub fn get_chain(&self, id: ChainId) -> Option<&Chain> {
        self.chains.get(id)
    }

    /// A chain to update, if it is still held (ids handed out this step always are).
    pub(crate) fn chain_mut(&mut self, id: ChainId) -> Option<&mut Chain> {
        self.chains.get_mut(id)
    }

    pub fn stat(&self, key: &StatKey) -> Option<&Stat> {
        self.stats.get(key)
    }

    /// The schema with this action and conditions, if it is already stored, or a generalised
    /// schema of its shape that covers it.
    pub(crate) fn find(&self, s: &Schema) -> Option<SchemaId> {
        self.same_content(s).or_else(|| self.covering(s))
    }

    /// The generalised schema of `s`'s shape, if it covers `s`.
    pub(crate) fn covering(&self, s: &Schema) -> Option<SchemaId> {
        self.covering_as(&shape_key(s, &self.location_props), s)
    }

    /// [`Memory::covering`] of stored schema `id`, by the shape it was filed under.
    pub(crate) fn covering_stored(&self, id: SchemaId) -> Option<SchemaId> {
        self.covering_as(self.shape_of(id)?, self.schema(id))
    }

    /// The generalised schema filed under `shape` (`s`'s), if it covers `s`.
    fn covering_as(&self, shape: &str, s: &Schema) -> Option<SchemaId> {
        let g = *self.index.general_by_shape.get(shape)?;
        super::generalise::covers(self, self.schema(g), s).then_some(g)
    }

    /// Store a new schema and index it; returns its id.
    pub(crate) fn add(&mut self, mut s: Schema) -> SchemaId {
        let id = SchemaId(self.schemas.len() as u32);
        s.id = id;
        let f = Filing::of(&s, &self.matcher, &self.location_props);
        self.schemas.push(s);
        self.file(id, f);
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

    /// File schema `id` in the indexes, with the keys [`Filing::of`] worked out for it.
    fn file(&mut self, id: SchemaId, f: Filing) {
        let s = &self.schemas[id.0 as usize];
        let node = self.index.graph.add_node(id);
        debug_assert_eq!(node.index(), id.0 as usize);
        self.index.by_content.entry(f.content).or_default().push(id);
        // Filed under the precondition with the most constant properties; of those, the one
        // fewest schemas are filed under yet (schemas that share a bystander, e.g. the hole,
        // are then told apart by what differs).
        let key = f
            .pre
            .iter()
            .zip(&s.pre)
            .map(|(&(k, n), p)| {
                let filed = self.index.pre_key.get(&k).map_or(0, |v| v.len());
                (std::cmp::Reverse(n), filed, k, p)
            })
            .min_by_key(|&(n, filed, _, _)| (n, filed))
            .map(|(_, _, k, p)| (k, p));
        match key {
            None => self.index.no_pre.push(id.0),
            Some((k, p)) => {
                self.index.pre_key.entry(k).or_default().push(id.0);
                // (Checked for every schema, not only a key's first: two patterns whose keys
                // collide still both have their names looked up.)
                let names = || {
                    p.props
                        .iter()
                        .filter(|(_, t)| constant(t, &self.matcher).is_some())
                        .map(|(k, _)| k)
                };
                let known = self
                    .index
                    .filed_names
                    .get(&p.sensor)
                    .is_some_and(|sets| sets.iter().any(|s| s.iter().eq(names())));
                if !known {
                    let set = names().cloned().collect();
                    self.index
                        .filed_names
                        .entry(p.sensor.clone())
                        .or_default()
                        .push(set);
                }
            }
        }
        for ft in f.post {
            self.index.post.entry(ft).or_default().push(id.0);
        }
        let shape = f.shape.map(|shape| {
            let held = (self.index.by_shape.get_key_value(shape.as_str()))
                .map(|(k, _)| k)
                .or_else(|| {
                    (self.index.general_by_shape.get_key_value(shape.as_str())).map(|(k, _)| k)
                });
            let shape: Arc<str> = held.cloned().unwrap_or_else(|| shape.into());
            if s.generalised {
                self.index.general_by_shape.insert(shape.clone(), id);
            } else {
                self.index
                    .by_shape
                    .entry(shape.clone())
                    .or_default()
                    .push(id);
            }
            shape
        });
        debug_assert_eq!(self.index.shape_of.len(), id.0 as usize);
        self.index.shape_of.push(shape);
    }

    /// The shape key schema `id` was filed under ([`shape_key`] of it), if it has one.
    pub(crate) fn shape_of(&self, id: SchemaId) -> Option<&str> {
        self.index.shape_of.get(id.0 as usize)?.as_deref()
    }

    /// Add the pre/post graph edges of a newly stored schema, found through the indexes: those
    /// it leads to and, with `incoming`, those that lead to it.
    fn link(&mut self, id: SchemaId, incoming: bool) {
        let outs = self.out_links(id);
        let s = &self.schemas[id.0 as usize];
        if s.generalised {
            return;
        }
        // In-edges: schemas whose postconditions entail this one's preconditions.
        let mut ins = Vec::new();
        if incoming && !s.pre.is_empty() {
            let mut feats: Vec<Feature> = s
                .pre
                .iter()
                .flat_map(|p| features(p, &self.matcher))
                .collect();
            feats.sort_unstable();
            feats.dedup();
            // A schema whose postconditions entail these preconditions has every one of their
            // features in its postconditions: the sources are in every feature's list, not
            // only in the rarest (issue 9: with 10^5 schemas sharing the hole's features,
            // instantiating each source of the rarest list was most of a step that learned).
            // The lists are in id order (schemas are filed in id order), so each is searched.
            let mut lists: Vec<&[u32]> = feats
                .iter()
                .map(|f| self.index.post.get(f).map_or(&[][..], |v| v.as_slice()))
                .collect();
            lists.sort_by_key(|v| v.len());
            let mut sources: Vec<u32> = lists.first().map_or_else(Vec::new, |v| v.to_vec());
            for list in lists.iter().skip(1) {
                if sources.is_empty() {
                    break;
                }
                sources.retain(|src| list.binary_search(src).is_ok());
            }
            for src in sources {
                if src == id.0 {
                    continue;
                }
                let ss = &self.schemas[src as usize];
                // What the schemas alone decide first: most sources that entail the
                // preconditions do not enable them, and need not be instantiated.
                if !self.may_link(ss, s) {
                    continue;
                }
                let obs: Vec<Observation> = ss
                    .post
                    .iter()
                    .filter_map(|p| p.instantiate(&Default::default()))
                    .collect();
                if self.leads_to(&obs, s) && self.linkable(ss, s, Some(&obs)) {
                    ins.push(src);
                }
            }
        }
        // Each schema is linked once (when added, or once per schema on a rebuild), so these
        // edges are new: `add_edge`, not petgraph's `update_edge`, which scans the node's edges
        // and made loading quadratic in a schema's degree.
        let me = NodeIndex::new(id.0 as usize);
        for (t, w) in outs {
            self.index.graph.add_edge(me, NodeIndex::new(t as usize), w);
            self.index.links_version += 1;
        }
        for src in ins {
            let w = ChainStatics::of(&[self.schema(SchemaId(src)), self.schema(id)]);
            self.index
                .graph
                .add_edge(NodeIndex::new(src as usize), me, w);
            self.index.links_version += 1;
        }
    }

    /// The out-edges of schema `id` with their weights, in the order they are added: the
    /// schemas whose preconditions its postconditions entail, found through the indexes. Reads
    /// the memory only (a rebuild finds every schema's at once, on every core).
    fn out_links(&self, id: SchemaId) -> Vec<(u32, ChainStatics)> {
        let s = &self.schemas[id.0 as usize];
        if s.generalised {
            return Vec::new();
        }
        let post_obs: Vec<Observation> = s
            .post
            .iter()
            .filter_map(|p| p.instantiate(&Default::default()))
            .collect();
        let mut outs = Vec::new();
        if !post_obs.is_empty() {
            let state = self.matcher.state(&post_obs);
            for t in self.candidates_for(&post_obs, false) {
                let ts = &self.schemas[t as usize];
                if ts.generalised || ts.pre.is_empty() || t == id.0 {
                    continue;
                }
                // A link needs the next schema to change something from here.
                if self.may_link(s, ts)
                    && self.leads_to_state(&state, ts)
                    && self.linkable(s, ts, Some(&post_obs))
                {
                    outs.push((t, ChainStatics::of(&[s, ts])));
                }
            }
        }
        outs
    }

    /// `bootstrap_links: predicted`: the link `s → t` (and its weight) when `predicted` is the
    /// state bootstrap schema `s` is expected to bring about from the present one.
    pub(crate) fn predicted_link(
        &self,
        s: SchemaId,
        t: SchemaId,
        predicted: &[Observation],
    ) -> Option<ChainStatics> {
        let (ss, ts) = (self.schema(s), self.schema(t));
        (s != t
            && !ts.generalised
            && !ts.pre.is_empty()
            && self.may_link(ss, ts)
            && self.leads_to(predicted, ts)
            && self.linkable(ss, ts, None))
        .then(|| ChainStatics::of(&[ss, ts]))
    }

    /// Section 2.2's link condition on the state after a schema: `t`'s preconditions hold there
    /// and `t` would still change something.
    fn leads_to(&self, post: &[Observation], t: &Schema) -> bool {
        // Asked once of this state: indexing it would cost more than the check.
        let none = Binding::default();
        self.matcher.satisfied(&t.pre, post, &none) && !self.matcher.satisfied(&t.post, post, &none)
    }

    /// [`Memory::leads_to`] on a state indexed once for many schemas.
    fn leads_to_state(&self, post: &super::schema::State, t: &Schema) -> bool {
        let none = Binding::default();
        post.satisfies(&t.pre, &none) && !post.satisfies(&t.post, &none)
    }

    /// The part of [`Memory::linkable`] the two schemas decide alone (no state): checked
    /// before a state is built or matched, since it rules out most pairs (issue 9).
    fn may_link(&self, s: &Schema, t: &Schema) -> bool {
        match self.readings.links {
            Links::Entail => true,
            Links::Enable | Links::Felt | Links::Along => {
                super::links::enables(&self.matcher, s, t)
            }
            Links::Experienced => self.successions.contains(&(s.id, t.id)),
        }
    }

    /// The `links` reading's extra condition on an edge `s → t` (entailment is checked by the
    /// caller).
    /// `after` is the state `s`'s postconditions describe; `None` for a bootstrap schema's
    /// prediction written over the present state, which says nothing of what will be felt.
    fn linkable(&self, s: &Schema, t: &Schema, after: Option<&[Observation]>) -> bool {
        match self.readings.links {
            Links::Entail => true,
            Links::Enable => super::links::enables(&self.matcher, s, t),
            Links::Felt | Links::Along => {
                super::links::enables(&self.matcher, s, t)
                    && after.is_none_or(|after| {
                        super::links::felt(&self.matcher, &self.location_props, t, after)
                            && (self.readings.links != Links::Along
                                || super::links::carried_along(
                                    &self.matcher,
                                    &self.location_props,
                                    t,
                                    after,
                                ))
                    })
            }
            Links::Experienced => self.successions.contains(&(s.id, t.id)),
        }
    }

    /// `links: experienced`: `b` ran (or was learned) right after `a`; link them if `a`'s
    /// postconditions entail `b`'s preconditions and `b` changes something from there.
    pub(crate) fn add_succession(&mut self, a: SchemaId, b: SchemaId) {
        if self.readings.links != Links::Experienced || a == b || !self.successions.insert((a, b)) {
            return;
        }
        let (s, t) = (&self.schemas[a.0 as usize], &self.schemas[b.0 as usize]);
        if s.generalised || t.generalised || t.pre.is_empty() {
            return;
        }
        let post: Vec<Observation> = s
            .post
            .iter()
            .filter_map(|p| p.instantiate(&Default::default()))
            .collect();
        if self.leads_to(&post, t) {
            let w = ChainStatics::of(&[s, t]);
            self.index.graph.add_edge(
                NodeIndex::new(a.0 as usize),
                NodeIndex::new(b.0 as usize),
                w,
            );
            self.index.links_version += 1;
        }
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
        let tolerant = self.matcher.tolerant();
        let constant = |v: &Value| !(tolerant && v.as_f64().is_some());
        for o in ws {
            let Some(sets) = self.index.filed_names.get(&o.sensor) else {
                continue;
            };
            // A key is some schema's filing pattern: its sensor and constant properties, so
            // only the property names some key was filed under can find a list. (Of an
            // observation with more than 16 constant properties, only the first 16 are
            // looked at, as when every subset of them was tried.)
            let first16: Option<Vec<&Name>> =
                (o.props.values().filter(|v| constant(v)).count() > 16).then(|| {
                    o.props
                        .iter()
                        .filter(|(_, v)| constant(v))
                        .map(|(k, _)| k)
                        .take(16)
                        .collect()
                });
            'sets: for names in sets {
                let mut h = hasher();
                o.sensor.hash(&mut h);
                for k in names {
                    let Some(v) = o.props.get(k).filter(|v| constant(v)) else {
                        continue 'sets;
                    };
                    if first16.as_ref().is_some_and(|f| !f.contains(&k)) {
                        continue 'sets;
                    }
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

    /// Whether the pre/post graph has an edge from `id`, without building its link list as
    /// [`Memory::links`] does (most bootstrap reaches have none: the chain search skips them).
    pub(crate) fn has_links(&self, id: SchemaId) -> bool {
        let n = NodeIndex::new(id.0 as usize);
        n.index() < self.index.graph.node_count() && self.index.graph.edges(n).next().is_some()
    }

    /// The chain with these members, registering it (Alg. 2, line 17) if it is new. Chains
    /// found in this step are never forgotten in it; when the never-run chains outgrow
    /// `readings.chain_store`, those found longest ago are forgotten (docs/model.md).
    pub(crate) fn chain_for(&mut self, members: &[SchemaId]) -> ChainId {
        let now = self.time + 1;
        if let Some(&c) = self.index.chain_by_members.get(members) {
            self.chains.see(c, now);
            return c;
        }
        self.new_chain(members, now)
    }

    /// Registers a chain with these members (not yet held), found in step `now`.
    pub(crate) fn new_chain(&mut self, members: &[SchemaId], now: u64) -> ChainId {
        if self.chains.len() >= self.chains.high_water {
            self.forget_chains(now);
        }
        let id = ChainId(self.chains.next);
        self.chains.next += 1;
        self.chains.push(
            Chain {
                id,
                members: members.to_vec(),
                activations: 0,
                successes: 0,
                last_run: 0,
                motor: false,
                failed_at: None,
            },
            now,
        );
        self.index.chain_by_members.insert(members.to_vec(), id);
        id
    }

    /// Forget never-run chains not found in step `now`, those found longest ago first, down to
    /// nine tenths of the store's limit; the next sweep comes a tenth of the limit later, so
    /// the sorting is paid once per many new chains.
    fn forget_chains(&mut self, now: u64) {
        let limit = self.readings.chain_store.max(1) as usize;
        let chains = &self.chains;
        let mut unrun: Vec<(u64, ChainId)> = self
            .index
            .chain_by_members
            .values()
            .filter_map(|&c| {
                let seen = chains.seen(c)?;
                let never_run = chains.get(c).is_some_and(|c| c.activations == 0);
                (seen < now && never_run).then_some((seen, c))
            })
            .collect();
        let keep = limit - limit / 10;
        if unrun.len() > keep {
            unrun.sort_unstable();
            let ids: BTreeSet<ChainId> = unrun[..unrun.len() - keep]
                .iter()
                .map(|&(_, id)| id)
                .collect();
            for c in self.chains.remove_all(&ids) {
                self.index.chain_by_members.remove(&c.members);
            }
            self.chains.forgotten += 1;
        }
        self.chains.high_water = self.chains.len() + limit / 10 + 1;
        self.chains.high_water = self.chains.high_water.max(limit);
    }

    /// The action of an object–action pair as the `pair_action` reading names it: the
    /// action's name, and under `choices` its symbolic and yes/no arguments after it
    /// (`push left`). A variable the binding leaves open is left out.
    pub(crate) fn pair_action<'a>(
        &self,
        action: &'a ActionTemplate,
        binding: &Binding,
    ) -> std::borrow::Cow<'a, str> {
        if self.readings.pair_action == PairAction::Name {
            return std::borrow::Cow::Borrowed(&action.name);
        }
        with_choices(
            &action.name,
            action.args.iter().filter_map(|t| binding.value(t)),
        )
    }

    /// [`Memory::pair_action`] of an action as it was sent.
    pub(crate) fn pair_action_of<'a>(&self, call: &'a ActionCall) -> std::borrow::Cow<'a, str> {
        if self.readings.pair_action == PairAction::Name {
            return std::borrow::Cow::Borrowed(&call.name);
        }
        with_choices(&call.name, call.args.iter().cloned())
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
            Keys::Pair | Keys::PairKind | Keys::PairBody => {
                let object = if self.readings.keys != Keys::PairKind {
                    self.whole_key(o)
                } else {
                    self.pair_object_key(o)
                };
                let (StatKey::Whole { sensor, props } | StatKey::Object { sensor, props }) =
                    object.clone()
                else {
                    return Vec::new();
                };
                let action = if self.readings.keys == Keys::PairBody {
                    format!("{action} {}", self.context)
                } else {
                    action.to_string()
                };
                vec![(
                    StatKey::Pair {
                        action,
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
            Keys::Object | Keys::Pair | Keys::PairBody => vec![self.whole_key(o)],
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
                .filter(|(k, _)| !self.location_props.contains(k.as_str()))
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
                .filter(|(k, _)| !self.location_props.contains(k.as_str()))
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

    /// Set the body state the next statistics are keyed by (`keys: pair_body`): the body's
    /// properties other than location.
    pub(crate) fn set_context(&mut self, ws: &[Observation]) {
        if self.readings.keys != Keys::PairBody {
            return;
        }
        let mut c = String::new();
        for o in ws.iter().filter(|o| o.body) {
            for (k, v) in o
                .props
                .iter()
                .filter(|(k, _)| !self.location_props.contains(k.as_str()))
            {
                c.push_str(&format!(
                    "{}.{k}={} ",
                    o.sensor,
                    self.matcher.quantise(&o.sensor, k, v)
                ));
            }
        }
        self.context = c;
    }

    /// Count a perceived world state (`C(O_e)`, eq. 3), once per time step.
    pub(crate) fn count_perceived(&mut self, ws: &[Observation]) {
        // Each key once, however many observations give it: equal observations give equal
        // keys, so each distinct one is keyed once, and the keys are told apart by hash (the
        // counts do not depend on the order they are added in).
        let distinct: super::step_hash::StepSet<&Observation> =
            ws.iter().filter(|o| !o.body).collect();
        let mut keys: super::step_hash::StepSet<StatKey> = Default::default();
        for o in distinct {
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
    /// `generalised_stats: bound`: a generalised schema ran at step `t` bound to these
    /// perceptions; habituate them as the concrete schema it stands for would have been (its
    /// runs and last run are counted per perception).
    pub(crate) fn record_bound_run(
        &mut self,
        id: SchemaId,
        action: &str,
        objects: &[Observation],
        t: u64,
    ) {
        let mut keys = BTreeSet::new();
        for o in objects.iter().filter(|o| !o.body) {
            keys.extend(self.stat_keys(o, action).into_iter().map(|(n, _)| n));
        }
        let eq4 = self.readings.habituation == Habituation::Eq4;
        for k in keys {
            let run = self.bound_runs.entry((id, k.clone())).or_default();
            if run.1 == t {
                continue;
            }
            run.0 = run.0.saturating_add(1);
            let (acts, old_last) = (run.0, run.1);
            run.1 = t;
            self.stats
                .entry(k)
                .or_default()
                .habituate(eq4, acts, old_last, t);
        }
    }

    pub(crate) fn record_run(&mut self, id: SchemaId, t: u64) {
        let old_last = self.schemas[id.0 as usize].last_run;
        self.schemas[id.0 as usize].record_run(t);
        let s = &self.schemas[id.0 as usize];
        if s.generalised {
            return;
        }
        let acts = s.activations;
        let action = self.pair_action(&s.action, &Binding::default());
        let action = action.as_ref();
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
            self.stats
                .entry(k)
                .or_default()
                .habituate(eq4, acts, old_last, t);
        }
    }
}

/// `name`, followed by those of `args` that are a choice (a symbol or yes/no), not a number.
fn with_choices<'a>(name: &'a str, args: impl Iterator<Item = Value>) -> std::borrow::Cow<'a, str> {
    let mut label: Option<String> = None;
    for v in args.filter(|v| matches!(v, Value::Sym(_) | Value::Bool(_))) {
        let l = label.get_or_insert_with(|| name.to_string());
        l.push(' ');
        l.push_str(&v.to_string());
    }
    label.map_or(std::borrow::Cow::Borrowed(name), std::borrow::Cow::Owned)
}

/// The keys one schema is filed under, which depend on it alone (and on how values compare):
/// worked out before the schema is filed, for every schema at once on a rebuild.
struct Filing {
    /// [`content_key`].
    content: u64,
    /// Each precondition's [`pattern_key`], in order.
    pre: Vec<(PatternKey, usize)>,
    /// A concrete schema's postcondition features, sorted, each once.
    post: Vec<Feature>,
    /// The shape key of a generalised schema, or of a concrete one that is not bootstrap.
    shape: Option<String>,
}

impl Filing {
    fn of(s: &Schema, m: &Matcher, location: &BTreeSet<String>) -> Filing {
        Filing {
            shape: Filing::shape(s, location),
            ..Filing::unshaped(s, m)
        }
    }

    /// The keys but the shape (which needs the memory's location properties).
    fn unshaped(s: &Schema, m: &Matcher) -> Filing {
        let post = if s.generalised {
            Vec::new()
        } else {
            let mut pf: Vec<Feature> = s.post.iter().flat_map(|p| features(p, m)).collect();
            pf.sort_unstable();
            pf.dedup();
            pf
        };
        Filing {
            content: content_key(s),
            pre: s.pre.iter().map(|p| pattern_key(p, m)).collect(),
            post,
            shape: None,
        }
    }

    fn shape(s: &Schema, location: &BTreeSet<String>) -> Option<String> {
        (s.generalised || !s.bootstrap).then(|| shape_key(s, location))
    }
}

/// The value of a property that an index key holds: a constant, unless it is a number
/// compared with a tolerance (variables and such numbers match many values).
fn constant<'a>(t: &'a Term, m: &Matcher) -> Option<&'a Value> {
    match t {
        Term::Val(v) if m.tolerant() && v.as_f64().is_some() => None,
        Term::Val(v) => Some(v),
        Term::Var { .. } => None,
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
        if let Some(v) = constant(t, m) {
            k.hash(&mut h);
            v.hash(&mut h);
            n += 1;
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
    use std::fmt::Write;
    // Written straight into the strings (no `format!` per property: this was a tenth of a
    // large memory's load); the key is the same text.
    let mut k = String::with_capacity(256);
    let _ = write!(k, "{}/{}|", s.action.name, s.action.args.len());
    // Each pattern's part is written into one buffer and sorted as a slice of it.
    let mut buf = String::with_capacity(256);
    let mut parts: Vec<std::ops::Range<usize>> = Vec::new();
    for (name, pats) in [("pre", &s.pre), ("post", &s.post)] {
        k.push_str(name);
        buf.clear();
        parts.clear();
        for p in pats {
            let start = buf.len();
            buf.push_str(&p.sensor);
            buf.push('{');
            for (prop, t) in &p.props {
                buf.push_str(prop);
                if location.contains(prop.as_str()) {
                    buf.push_str(":_,");
                } else {
                    buf.push(':');
                    match t {
                        Term::Val(Value::Sym(v)) => buf.push_str(v),
                        _ => {
                            let _ = write!(buf, "{t}");
                        }
                    }
                    buf.push(',');
                }
            }
            buf.push('}');
            parts.push(start..buf.len());
        }
        parts.sort_by(|a, b| buf[a.clone()].cmp(&buf[b.clone()]));
        for (i, part) in parts.iter().enumerate() {
            if i > 0 {
                k.push(';');
            }
            k.push_str(&buf[part.clone()]);
        }
        k.push('|');
    }
    k
}

/// Reading a memory's schemas: they are parsed on this thread and handed, as they come, to a
/// second thread that works out their filing keys (content, preconditions, features, shape),
/// so that the two run side by side. The schemas, and what is accepted or refused, are those
/// of `Schema`'s own `Deserialize`; the keys are those [`Filing::of`] gives.
mod load {
    use std::cell::RefCell;
    use std::collections::BTreeSet;
    use std::fmt;

    use serde::Deserialize;
    use serde::de::{self, SeqAccess, Visitor};

    use super::Filing;
    use crate::agent::schema::{Matcher, Schema};

    /// The schemas of a memory, with their filing keys under the default [`Matcher`] (the
    /// one a memory is first indexed with) and the location properties their shapes were
    /// worked out with; `None` when they were not worked out.
    pub(super) struct Schemas {
        pub(super) list: Vec<Schema>,
        pub(super) filings: Option<(Vec<Filing>, BTreeSet<String>)>,
    }

    thread_local! {
        /// The location properties of the memory being read, when the file gives them before
        /// its schemas (as dps writes it), for the schemas' shapes.
        static LOCATION: RefCell<Option<BTreeSet<String>>> = const { RefCell::new(None) };
    }

    /// Reads `location_props`, and keeps a copy for the shapes of the schemas that follow.
    pub(super) fn location_props<'de, D: de::Deserializer<'de>>(
        d: D,
    ) -> Result<BTreeSet<String>, D::Error> {
        let l = BTreeSet::<String>::deserialize(d)?;
        LOCATION.with(|c| *c.borrow_mut() = Some(l.clone()));
        Ok(l)
    }

    /// Schemas are handed to the filing thread in batches of this many.
    const BATCH: usize = 256;
    /// Below this many schemas, a second thread is not worth starting.
    pub(super) const SPLIT: usize = 4096;

    impl<'de> Deserialize<'de> for Schemas {
        fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Schemas, D::Error> {
            d.deserialize_seq(SchemasVisitor)
        }
    }

    struct SchemasVisitor;

    impl<'de> Visitor<'de> for SchemasVisitor {
        type Value = Schemas;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a sequence")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Schemas, A::Error> {
            let mut list: Vec<Schema> = Vec::new();
            // A small memory is read here alone (its keys are worked out when it is indexed).
            while list.len() < SPLIT {
                match seq.next_element::<Schema>()? {
                    Some(s) => list.push(s),
                    None => {
                        return Ok(Schemas {
                            list,
                            filings: None,
                        });
                    }
                }
            }
            let m = Matcher::default();
            let location = LOCATION.with(|c| c.borrow_mut().take()).unwrap_or_default();
            std::thread::scope(|scope| {
                let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<Schema>>(16);
                let worker = std::thread::Builder::new().spawn_scoped(scope, move || {
                    let mut list = Vec::new();
                    let mut filings = Vec::new();
                    for batch in rx {
                        for s in batch {
                            filings.push(Filing::of(&s, &m, &location));
                            list.push(s);
                        }
                    }
                    (list, filings, location)
                });
                let Ok(worker) = worker else {
                    // No second thread: read on here.
                    while let Some(s) = seq.next_element::<Schema>()? {
                        list.push(s);
                    }
                    return Ok(Schemas {
                        list,
                        filings: None,
                    });
                };
                let mut sent = tx.send(std::mem::take(&mut list)).is_ok();
                let mut batch = Vec::with_capacity(BATCH);
                let read: Result<(), A::Error> = (|| {
                    while let Some(s) = seq.next_element::<Schema>()? {
                        batch.push(s);
                        if batch.len() == BATCH {
                            let full = std::mem::replace(&mut batch, Vec::with_capacity(BATCH));
                            sent &= tx.send(full).is_ok();
                        }
                    }
                    Ok(())
                })();
                if !batch.is_empty() {
                    sent &= tx.send(batch).is_ok();
                }
                drop(tx);
                let out = worker.join();
                read?;
                match out {
                    Ok((list, filings, location)) if sent => Ok(Schemas {
                        list,
                        filings: Some((filings, location)),
                    }),
                    _ => Err(de::Error::custom("the schemas could not be read")),
                }
            })
        }
    }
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

    fn cube(x: i64) -> Observation {
        Observation {
            sensor: "visual".into(),
            body: false,
            props: [
                ("colour".into(), Value::Sym("red".into())),
                ("x".into(), Value::Int(x)),
            ]
            .into_iter()
            .collect(),
        }
    }

    fn hand(grip: f64) -> Observation {
        Observation {
            sensor: "hand".into(),
            body: true,
            props: [
                ("grip".into(), Value::Float(grip)),
                ("x".into(), Value::Int(0)),
            ]
            .into_iter()
            .collect(),
        }
    }

    /// `pair_action`: `name` keeps the action's name; `choices` adds its symbolic and yes/no
    /// arguments (bound ones too) and never a number (a place the action aims at).
    #[test]
    fn pair_action_names_choices_not_places() {
        use super::super::schema::ActionTemplate;
        let t = |args: Vec<Term>| ActionTemplate {
            name: "push".into(),
            args,
        };
        let sym = |s: &str| Term::Val(Value::Sym(s.into()));
        let mut m = Memory::default();
        let b = Binding::default();
        let left = t(vec![sym("left"), Term::Val(Value::Int(3))]);
        assert_eq!(m.pair_action(&left, &b), "push");
        m.readings.pair_action = PairAction::Choices;
        assert_eq!(m.pair_action(&left, &b), "push left");
        assert_eq!(
            m.pair_action(&t(vec![Term::Val(Value::Bool(true)), sym("up")]), &b),
            "push true up"
        );
        assert_eq!(
            m.pair_action(&t(vec![Term::Val(Value::Int(1))]), &b),
            "push"
        );
        let var = t(vec![Term::Var {
            var: "d".into(),
            offset: 0,
        }]);
        assert_eq!(m.pair_action(&var, &b), "push");
        let mut bound = Binding::default();
        bound.0.insert("d".into(), Value::Sym("down".into()));
        assert_eq!(m.pair_action(&var, &bound), "push down");
    }

    fn generalised_grasp() -> Schema {
        Schema {
            id: SchemaId(0),
            action: super::super::schema::ActionTemplate {
                name: "grasp".into(),
                args: vec![],
            },
            pre: vec![],
            post: vec![],
            activations: 0,
            successes: 0,
            last_run: 0,
            generalised: true,
            bootstrap: false,
            sources: vec![],
            focus: vec![],
            effects: vec![],
        }
    }

    #[test]
    fn a_bound_generalised_schema_habituates_per_perception_as_eq_4_counts() {
        let mut m = Memory::default();
        m.readings.keys = Keys::Pair;
        m.readings.habituation = Habituation::Eq4;
        let id = m.add(generalised_grasp());
        let key = m.stat_keys(&cube(1), "grasp")[0].0.clone();
        // Eq. 4 counts a schema once it has run twice, with the time of its last run.
        m.record_bound_run(id, "grasp", &[cube(1)], 3);
        let st = m.stat(&key).cloned().unwrap_or_default();
        assert_eq!((st.hab_n, st.hab_sum), (0, 0));
        m.record_bound_run(id, "grasp", &[cube(1)], 5);
        let st = m.stat(&key).cloned().unwrap_or_default();
        assert_eq!((st.hab_n, st.hab_sum), (1, 5));
        // Bound elsewhere, it is a first run for that perception; here the last run moves.
        m.record_bound_run(id, "grasp", &[cube(2)], 6);
        m.record_bound_run(id, "grasp", &[cube(1)], 9);
        let st = m.stat(&key).cloned().unwrap_or_default();
        assert_eq!((st.hab_n, st.hab_sum), (1, 9));
        let other = m.stat_keys(&cube(2), "grasp")[0].0.clone();
        let st = m.stat(&other).cloned().unwrap_or_default();
        assert_eq!((st.hab_n, st.hab_sum), (0, 0));
        // Twice in one step counts once.
        m.record_bound_run(id, "grasp", &[cube(1)], 9);
        assert_eq!(m.bound_runs[&(id, key)], (3, 9));
    }

    /// `shape_key` as it was written with `format!` (the keys must stay the same text).
    fn shape_key_by_format(s: &Schema, location: &BTreeSet<String>) -> String {
        let mut k = format!("{}/{}|", s.action.name, s.action.args.len());
        for (name, pats) in [("pre", &s.pre), ("post", &s.post)] {
            k.push_str(name);
            let mut parts: Vec<String> = pats
                .iter()
                .map(|p| {
                    let mut q = format!("{}{{", p.sensor);
                    for (prop, t) in &p.props {
                        if location.contains(prop.as_str()) {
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

    #[test]
    fn shape_keys_are_the_text_they_were() {
        let location: BTreeSet<String> = ["x".to_string()].into_iter().collect();
        let var = |v: &str, offset| Term::Var {
            var: v.into(),
            offset,
        };
        let pat = |sensor: &str, props: Vec<(&str, Term)>| Pattern {
            sensor: sensor.into(),
            body: false,
            props: props
                .into_iter()
                .map(|(k, t)| (k.to_string().into(), t))
                .collect(),
        };
        let s = Schema {
            action: super::super::schema::ActionTemplate {
                name: "reach".into(),
                args: vec![var("x", 0), Term::Val(Value::Int(3))],
            },
            pre: vec![
                pat(
                    "visual",
                    vec![
                        ("x", var("x", 1)),
                        ("colour", Term::Val(Value::Sym("red".into()))),
                    ],
                ),
                pat(
                    "hand",
                    vec![("grip", Term::Val(Value::Float(1.0))), ("y", var("y", -2))],
                ),
                pat("b", vec![]),
            ],
            post: vec![
                pat(
                    "touch",
                    vec![
                        ("held", Term::Val(Value::Bool(true))),
                        ("w", Term::Val(Value::Float(0.25))),
                    ],
                ),
                pat("hand", vec![("grip", Term::Val(Value::Int(0)))]),
            ],
            generalised: false,
            ..generalised_grasp()
        };
        assert_eq!(shape_key(&s, &location), shape_key_by_format(&s, &location));
        assert_eq!(
            shape_key(&s, &BTreeSet::new()),
            shape_key_by_format(&s, &BTreeSet::new())
        );
        assert_eq!(
            shape_key(&generalised_grasp(), &location),
            shape_key_by_format(&generalised_grasp(), &location)
        );
    }

    #[test]
    fn pair_body_keys_tell_the_body_states_apart() {
        let mut m = Memory::default();
        m.readings.keys = Keys::PairBody;
        m.location_props = ["x".to_string()].into_iter().collect();
        m.set_context(&[hand(0.0), cube(1)]);
        let open = m.stat_keys(&cube(1), "reach");
        m.set_context(&[hand(1.0), cube(1)]);
        let holding = m.stat_keys(&cube(1), "reach");
        assert_ne!(open[0].0, holding[0].0, "the grip is part of the pair");
        // The denominator is the object alone (C(O_e) is counted per perception).
        assert_eq!(open[0].1, holding[0].1);
        // The hand's own location is not part of it.
        let mut moved = hand(0.0);
        moved.props.insert("x".into(), Value::Int(4));
        m.set_context(&[moved, cube(1)]);
        assert_eq!(m.stat_keys(&cube(1), "reach")[0].0, open[0].0);
    }

    #[test]
    fn experienced_links_are_only_successions_that_entail() {
        let mut m = Memory::default();
        m.readings.links = Links::Experienced;
        let schema = |action: &str, pre: Vec<Observation>, post: Vec<Observation>| Schema {
            action: super::super::schema::ActionTemplate {
                name: action.into(),
                args: vec![],
            },
            pre: pre.iter().map(Pattern::of).collect(),
            post: post.iter().map(Pattern::of).collect(),
            generalised: false,
            ..generalised_grasp()
        };
        // reach: the hand ends open at the cube; grasp needs that and closes the hand.
        let reach = m.add(schema("reach", vec![cube(1)], vec![cube(1), hand(0.0)]));
        let grasp = m.add(schema(
            "grasp",
            vec![cube(1), hand(0.0)],
            vec![cube(1), hand(1.0)],
        ));
        // `entail` would link them now; `experienced` waits until one followed the other.
        assert!(m.successors(reach).is_empty());
        m.add_succession(grasp, reach);
        assert_eq!(m.successors(grasp), vec![reach]);
        assert!(
            m.successors(reach).is_empty(),
            "the other way was not experienced"
        );
        // A succession whose first outcome does not entail the next preconditions: no edge.
        let push = m.add(schema("push", vec![cube(2)], vec![cube(3)]));
        m.add_succession(reach, push);
        assert!(m.successors(reach).is_empty());
        m.add_succession(reach, grasp);
        assert_eq!(m.successors(reach), vec![grasp]);
        // Recorded once.
        m.add_succession(reach, grasp);
        assert_eq!(m.successors(reach), vec![grasp]);
    }

    /// A memory of `n` schemas as dps saves it (reach a cell, grasp there; every 500th
    /// bootstrap, every 700th generalised), with `location_props` before the schemas or, as a
    /// hand-edited file may have it, after them; `bad`: schema `bad` is malformed.
    fn many_schemas(n: usize, location_first: bool, bad: Option<usize>) -> String {
        let cell = |i: usize| ((i / 2) % 70, (i / 2) / 70);
        let schemas: Vec<String> = (0..n)
            .map(|i| {
                let (x, y) = cell(i);
                let cube = format!(r#"{{"sensor": "visual", "props": {{"colour": "red", "x": {x}, "y": {y}}}}}"#);
                let hand = |g: f64| {
                    format!(r#"{{"sensor": "hand", "body": true, "props": {{"grip": {g:.1}, "x": {x}, "y": {y}}}}}"#)
                };
                let flags = if i % 700 == 699 {
                    r#", "generalised": true"#
                } else if i % 500 == 0 {
                    r#", "bootstrap": true"#
                } else {
                    ""
                };
                let (action, pre, post) = if i % 2 == 0 {
                    (format!(r#"{{"name": "reach", "args": [{x}, {y}]}}"#), format!("[{cube}]"), format!("[{cube}, {}]", hand(0.0)))
                } else if i % 700 == 699 {
                    let var = r#"{"var": "x", "offset": 1}"#;
                    (r#"{"name": "grasp"}"#.to_string(), format!(r#"[{{"sensor": "visual", "props": {{"colour": "red", "x": {var}}}}}]"#), format!("[{}]", hand(1.0)))
                } else {
                    (r#"{"name": "grasp"}"#.to_string(), format!("[{cube}, {}]", hand(0.0)), format!("[{cube}, {}]", hand(1.0)))
                };
                let pre = if bad == Some(i) { "3".to_string() } else { pre };
                // What a reach brings about: the open hand there (`links: enable`).
                let effects = if i % 2 == 0 { format!(r#", "effects": [{}]"#, hand(0.0)) } else { String::new() };
                format!(
                    r#"{{"id": {i}, "action": {action}, "pre": {pre}, "post": {post}, "activations": 1, "successes": 1, "last_run": 2{flags}{effects}}}"#
                )
            })
            .collect();
        let schemas = format!(r#""schemas": [{}]"#, schemas.join(",\n"));
        let location = r#""location_props": ["x", "y"]"#;
        let (a, b) = if location_first {
            (location, schemas.as_str())
        } else {
            (schemas.as_str(), location)
        };
        format!(r#"{{"version": 1, "time": 3, {a}, {b}, "chains": [], "stats": []}}"#)
    }

    /// Everything the indexes hold, comparable (the graph as its edges, sorted).
    fn index_parts(m: &Memory) -> impl PartialEq + std::fmt::Debug {
        let i = &m.index;
        let mut edges: Vec<(usize, usize, ChainStatics)> = i
            .graph
            .raw_edges()
            .iter()
            .map(|e| (e.source().index(), e.target().index(), e.weight))
            .collect();
        edges.sort_by_key(|e| (e.0, e.1));
        (
            (i.pre_key.clone(), i.filed_names.clone(), i.no_pre.clone()),
            (i.post.clone(), i.by_content.clone()),
            (i.by_shape.clone(), i.general_by_shape.clone()),
            i.shape_of.clone(),
            format!("{edges:?}"),
        )
    }

    /// What `memory_file::parse` does with a memory's text: split and read on every core, or,
    /// where that does not go, read as one (for the error and where it is).
    fn read_as_memory_file(text: &str) -> serde_json::Result<Memory> {
        match SplitJson::of(text).and_then(SplitJson::read) {
            Some(m) => Ok(m),
            None => serde_json::from_str(text),
        }
    }

    /// A memory saved without location properties, resumed with a body whose actions name the
    /// places: its schemas are filed again under the shapes those properties give (as schemas
    /// learned from then on are), so generalisation's keys do not count a place as a value.
    #[test]
    fn a_memory_without_location_properties_is_filed_again_under_the_bodys()
    -> Result<(), serde_json::Error> {
        use crate::body::{ActionSpec, BodySpec, ParamKind, ParamSpec};
        let text = many_schemas(40, true, None).replace(r#"["x", "y"]"#, "[]");
        let read: Memory = serde_json::from_str(&text)?;
        assert!(read.location_props.is_empty());
        let place = |name: &str| ParamSpec {
            name: name.into(),
            kind: ParamKind::Int { min: 0, max: 4 },
        };
        let spec = BodySpec {
            actions: vec![ActionSpec {
                name: "reach".into(),
                params: vec![place("x"), place("y")],
            }],
            ..BodySpec::default()
        };
        let agent = crate::agent::Agent::with_memory(Default::default(), spec, read);
        let m = agent.memory();
        assert_eq!(m.location_props, BTreeSet::from(["x".into(), "y".into()]));
        let mut differ = 0;
        for s in m.schemas() {
            let key = (s.generalised || !s.bootstrap).then(|| shape_key(s, &m.location_props));
            assert_eq!(m.shape_of(s.id), key.as_deref(), "schema {}", s.id.0);
            let unplaced = (s.generalised || !s.bootstrap).then(|| shape_key(s, &BTreeSet::new()));
            differ += usize::from(key != unplaced);
        }
        // The places were in the keys before: filing again changed them.
        assert!(differ > 10, "{differ}");
        Ok(())
    }

    #[test]
    fn a_large_memory_read_on_two_threads_is_indexed_as_one_schema_after_another()
    -> Result<(), serde_json::Error> {
        let n = load::SPLIT + 904;
        let text = many_schemas(n, true, None);
        // Read on two threads (the keys worked out while reading), and rebuilt afterwards.
        let read: Memory = serde_json::from_str(&text)?;
        assert_eq!(read.schemas().len(), n);
        let mut rebuilt = read.clone();
        rebuilt.reindex(Matcher::default());
        // Filed and linked one schema at a time, as a learning agent does.
        let mut added = Memory::new(read.location_props.clone());
        for s in read.schemas() {
            added.add(s.clone());
        }
        assert!(
            read.index.graph.edge_count() > n / 3,
            "{}",
            read.index.graph.edge_count()
        );
        assert!(!read.index.by_shape.is_empty() && !read.index.general_by_shape.is_empty());
        // The shape each schema is filed under is the one its conditions give.
        for s in read.schemas() {
            let key = (s.generalised || !s.bootstrap).then(|| shape_key(s, &read.location_props));
            assert_eq!(read.shape_of(s.id), key.as_deref(), "schema {}", s.id.0);
        }
        assert_eq!(index_parts(&read), index_parts(&rebuilt));
        assert_eq!(index_parts(&read), index_parts(&added));
        // The location properties after the schemas: the shapes are worked out again.
        let late: Memory = serde_json::from_str(&many_schemas(n, false, None))?;
        assert_eq!(index_parts(&late), index_parts(&read));
        // Through a JSON value (as `memory_file` reads a file).
        let value: serde_json::Value = serde_json::from_str(&text)?;
        let via: Memory = serde_json::from_value(value)?;
        assert_eq!(index_parts(&via), index_parts(&read));
        assert_eq!(via.schemas(), read.schemas());
        // Split into its schemas, read on every core (and the location properties late).
        let split = SplitJson::of(&text)
            .and_then(SplitJson::read)
            .expect("split");
        assert_eq!(split.schemas(), read.schemas());
        assert_eq!(index_parts(&split), index_parts(&read));
        assert_eq!(
            serde_json::to_string(&split)?,
            serde_json::to_string(&read)?
        );
        let late = SplitJson::of(&many_schemas(n, false, None))
            .and_then(SplitJson::read)
            .expect("split");
        assert_eq!(index_parts(&late), index_parts(&read));
        // A small memory is read as one.
        assert!(SplitJson::of(&many_schemas(10, true, None)).is_none());
        assert_eq!(
            read_as_memory_file(&many_schemas(10, true, None))?
                .schemas()
                .len(),
            10
        );
        Ok(())
    }

    #[test]
    fn a_large_memory_with_a_malformed_schema_is_an_error() {
        for bad in [10, load::SPLIT + 300] {
            let text = many_schemas(load::SPLIT + 904, true, Some(bad));
            let e = serde_json::from_str::<Memory>(&text)
                .err()
                .map(|e| e.to_string());
            assert!(
                e.as_deref().is_some_and(|e| e.contains("invalid type")),
                "schema {bad}: {e:?}"
            );
            // Read on every core, the error is the one reading it as one gives, position too.
            assert!(SplitJson::of(&text).and_then(SplitJson::read).is_none());
            let split = read_as_memory_file(&text).err().map(|e| e.to_string());
            assert_eq!(split, e);
            // Brackets that do not balance, and an escaped quote: wherever the scan cuts such
            // a text, the error is the whole text's.
            for odd in [r#""pre": [3},"#, r#""pre": [{3],"#, r#""pre": "\"}","#] {
                let text = text.replacen(r#""pre": 3,"#, odd, 1);
                let e = serde_json::from_str::<Memory>(&text)
                    .err()
                    .map(|e| e.to_string());
                assert!(e.is_some(), "{odd}");
                assert_eq!(read_as_memory_file(&text).err().map(|e| e.to_string()), e);
            }
        }
    }
}
