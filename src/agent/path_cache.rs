//! The paths a chain search found from each start, kept from step to step (issue 9).
//!
//! Alg. 2 searches the pre/post graph from every applicable schema each step, and a step
//! at 1,000 schemas finds thousands of paths, each looked up in the chain store by its
//! members. What a search from one start finds depends only on the graph, the start's own
//! out-links (its graph links, joined under `bootstrap_links: predicted` with the links its
//! prediction gives in the present state) and the chain limit; the chains it names stay the
//! same while no chain is forgotten. So each start's paths and chains are kept, and a step
//! searches again only from starts whose out-links changed, or all of them once the graph
//! or the kept chains did. The paths, their order and the chains' ids are exactly those of
//! searching again; the budget cuts the same prefix.

use super::excitation::ChainStatics;
use super::schema::{ChainId, SchemaId};
use super::step_hash::StepMap;

/// The paths of one search, in order, in one buffer (a step finds up to `chain_budget` of
/// them: one allocation each was a tenth of the search).
#[derive(Clone, Debug, Default)]
pub(crate) struct Paths {
    pub(crate) flat: Vec<SchemaId>,
    /// Each path's range in `flat`, and the sum of its link weights.
    pub(crate) spans: Vec<(usize, usize, ChainStatics)>,
}

impl Paths {
    pub(crate) fn len(&self) -> usize {
        self.spans.len()
    }

    pub(crate) fn push(&mut self, path: &[SchemaId], sum: ChainStatics) {
        let from = self.flat.len();
        self.flat.extend_from_slice(path);
        self.spans.push((from, self.flat.len(), sum));
    }

    /// The `i`th path's members and link sum.
    pub(crate) fn get(&self, i: usize) -> (&[SchemaId], ChainStatics) {
        let (from, to, st) = self.spans[i];
        (&self.flat[from..to], st)
    }
}

/// What was found from one start.
#[derive(Clone, Debug)]
pub(crate) struct Found {
    /// The start's own out-links the search used, when they were not its graph links alone.
    pub(crate) own: Option<Vec<(SchemaId, ChainStatics)>>,
    /// The paths, in search order.
    pub(crate) paths: Paths,
    /// The chain of each of the first paths (those a step has looked up since the search).
    pub(crate) chains: Vec<ChainId>,
    /// The search ran to its end (the budget did not cut it).
    pub(crate) complete: bool,
    /// The last step that used it.
    pub(crate) used: u64,
}

impl Found {
    /// Whether this search stands for a new one with these out-links and `budget` paths
    /// left.
    pub(crate) fn fits(&self, own: &Option<Vec<(SchemaId, ChainStatics)>>, budget: usize) -> bool {
        self.own == *own && (self.complete || self.paths.len() >= budget)
    }
}

/// How many searches are kept per start (its own out-links change with the state it is
/// applicable in; play returns to a few such states), and for how many steps unused.
const PER_START: usize = 4;
const UNUSED_STEPS: u64 = 16;

/// The searches by start, valid for one graph, chain limit and set of kept chains.
#[derive(Clone, Debug, Default)]
pub(crate) struct PathCache {
    /// The graph's version (`Index::links_version`), the chain store's count of sweeps that
    /// forgot something, and the chain limit, when the searches were made.
    pub(crate) valid_for: (u64, u64, usize),
    /// Per start, its searches with different own out-links, the last used first.
    pub(crate) by_start: StepMap<SchemaId, Vec<Found>>,
}

impl PathCache {
    /// Drops every search unless they were made under `valid_for`.
    pub(crate) fn check(&mut self, valid_for: (u64, u64, usize)) {
        if self.valid_for != valid_for {
            self.by_start.clear();
            self.valid_for = valid_for;
        }
    }

    /// The search from `s` that stands for a new one with these out-links and `budget`
    /// paths left, moved to the front of the start's list (the front is then what
    /// [`PathCache::front`] reads).
    pub(crate) fn find(
        &mut self,
        s: SchemaId,
        own: &Option<Vec<(SchemaId, ChainStatics)>>,
        budget: usize,
    ) -> bool {
        let Some(list) = self.by_start.get_mut(&s) else {
            return false;
        };
        match list.iter().position(|f| f.fits(own, budget)) {
            Some(0) => true,
            Some(i) => {
                list[..=i].rotate_right(1);
                true
            }
            None => false,
        }
    }

    /// Files a new search from `s` at the front of its list, replacing one with the same
    /// out-links and dropping the least recently used beyond [`PER_START`].
    pub(crate) fn insert(&mut self, s: SchemaId, f: Found) {
        let list = self
            .by_start
            .entry(s)
            .or_insert_with(|| Vec::with_capacity(1));
        list.retain(|g| g.own != f.own);
        list.insert(0, f);
        list.truncate(PER_START);
    }

    /// The search [`PathCache::find`] or [`PathCache::insert`] last put first for `s`.
    pub(crate) fn front(&mut self, s: SchemaId) -> Option<&mut Found> {
        self.by_start.get_mut(&s)?.first_mut()
    }

    /// Drops the searches no step used in the last [`UNUSED_STEPS`] (this bounds the cache
    /// by what a few steps search).
    pub(crate) fn drop_unused(&mut self, now: u64) {
        for list in self.by_start.values_mut() {
            list.retain(|f| f.used + UNUSED_STEPS > now);
        }
        self.by_start.retain(|_, list| !list.is_empty());
    }
}
