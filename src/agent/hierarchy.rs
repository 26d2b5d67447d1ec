//! Chains of chains (`chain_depth: 2`; docs/model.md, "Chains of chains").
//!
//! The paper's conclusion plans to "exploit the chains as a high level action in different
//! chains creating chains of chains". A motor program (section 2.2.1: a chain run without
//! looking, once it is reliable) is such a high-level action. A *chain of chains* is a sequence
//! of at most `chain_limit` steps, each a schema or a motor program, with at least one motor
//! program, that is longer in actions than a chain of schemas may be (so it reaches states no
//! chain reaches in one execution). Its steps link as its schemas do: the last schema of a step
//! links to the first of the next in the pre/post graph.
//!
//! It is stored as a chain of its actions' schemas (so it is scored and run as a chain, with
//! its own statistics) together with the member ranges that are motor programs: a chain
//! reflex checks the world after each step, so inside a program's range only its last schema
//! is checked, as the program itself would be. A motor program that is itself a chain of
//! chains is not a step of another: the hierarchy is two levels deep.

use std::collections::{BTreeMap, BTreeSet};

use super::Agent;
use super::config::ChainDepth;
use super::excitation::ChainStatics;
use super::memory::Memory;
use super::schema::{ChainId, Schema, SchemaId};

/// The most chains of chains found and scored in one step (the search is depth-first from the
/// applicable schemas in id order, as Alg. 2's is).
pub const CHAIN_OF_CHAINS_BUDGET: usize = 500;

/// The motor programs by their first schema, and the program ranges of every chain of chains.
#[derive(Clone, Debug, Default)]
pub(crate) struct Programs {
    /// Whether `by_first` reflects the chain store (it is rebuilt once after a load).
    built: bool,
    /// Motor programs (that are not chains of chains) by their first member.
    by_first: BTreeMap<SchemaId, BTreeSet<ChainId>>,
    /// Each chain of chains: the `(start, length)` member ranges that are motor programs.
    /// Saved with the memory.
    pub(crate) spans: BTreeMap<ChainId, Vec<(u32, u32)>>,
}

impl Programs {
    pub(crate) fn from_spans(spans: BTreeMap<ChainId, Vec<(u32, u32)>>) -> Programs {
        Programs {
            spans,
            ..Programs::default()
        }
    }

    /// Whether member `i` of chain `id` lies inside a motor program's range, before its last
    /// schema (it is not checked in a chain reflex).
    pub(crate) fn inner(&self, id: ChainId, i: usize) -> bool {
        self.spans.get(&id).is_some_and(|v| {
            v.iter()
                .any(|&(s, l)| i >= s as usize && (i as u64) + 1 < u64::from(s) + u64::from(l))
        })
    }
}

impl Memory {
    /// Keep the motor programs by first member up to date after chain `id` ran (`motor`: it
    /// is a motor program now).
    pub(crate) fn note_program(&mut self, id: ChainId, motor: bool) {
        self.build_programs();
        let Some(c) = self.get_chain(id) else { return };
        let Some(&first) = c.members.first() else {
            return;
        };
        let nested = self.programs.spans.contains_key(&id);
        let set = self.programs.by_first.entry(first).or_default();
        if motor && !nested {
            set.insert(id);
        } else {
            set.remove(&id);
        }
    }

    fn build_programs(&mut self) {
        if self.programs.built {
            return;
        }
        let mut by_first: BTreeMap<SchemaId, BTreeSet<ChainId>> = BTreeMap::new();
        for c in self.chains.iter() {
            if c.motor
                && !self.programs.spans.contains_key(&c.id)
                && let Some(&f) = c.members.first()
            {
                by_first.entry(f).or_default().insert(c.id);
            }
        }
        self.programs.by_first = by_first;
        self.programs.built = true;
    }
}

/// A chain of chains found: its schemas and its program ranges `(start, length)`.
type Found = (Vec<SchemaId>, Vec<(u32, u32)>);

/// A path being extended: its schemas, its program ranges, and how many steps it has.
struct Path {
    flat: Vec<SchemaId>,
    spans: Vec<(u32, u32)>,
    steps: usize,
}

impl Agent {
    /// The chains of chains that start with a schema applicable now (module docs), registered
    /// as chains, without those that failed within `sit_out` steps. Empty unless
    /// `chain_depth: 2`.
    pub(crate) fn find_chains_of_chains(
        &mut self,
        applicable: &[SchemaId],
        now: u64,
    ) -> Vec<(ChainId, ChainStatics)> {
        if self.config.readings.chain_depth != ChainDepth::Two {
            return Vec::new();
        }
        self.memory.build_programs();
        if self.memory.programs.by_first.is_empty() {
            return Vec::new();
        }
        let starts: BTreeSet<SchemaId> = applicable
            .iter()
            .filter(|id| !self.memory.schema(**id).generalised)
            .copied()
            .collect();
        let mut found: Vec<Found> = Vec::new();
        for s in starts {
            if found.len() >= CHAIN_OF_CHAINS_BUDGET {
                break;
            }
            for step in self.steps_from(s) {
                let mut path = Path {
                    flat: Vec::new(),
                    spans: Vec::new(),
                    steps: 0,
                };
                if self.push_step(&mut path, &step) {
                    self.extend(&mut path, &mut found);
                }
            }
        }
        let sit_out = u64::from(self.config.readings.sit_out);
        let mut out = Vec::new();
        for (flat, spans) in found {
            let id = self.memory.chain_for(&flat);
            self.memory.programs.spans.insert(id, spans);
            let c = self.memory.chain(id);
            if c.failed_at.is_some_and(|f| f < now && now - f <= sit_out) {
                continue;
            }
            let members: Vec<&Schema> = flat.iter().map(|m| self.memory.schema(*m)).collect();
            out.push((id, ChainStatics::of(&members)));
        }
        out
    }

    /// The steps that can start at schema `first`: the schema itself, and every motor program
    /// that starts with it.
    fn steps_from(&self, first: SchemaId) -> Vec<Vec<SchemaId>> {
        let mut out = vec![vec![first]];
        if let Some(ps) = self.memory.programs.by_first.get(&first) {
            for p in ps {
                if let Some(c) = self.memory.get_chain(*p) {
                    out.push(c.members.clone());
                }
            }
        }
        out
    }

    /// Append a step (one schema, or a program's schemas) unless it repeats a schema.
    fn push_step(&self, path: &mut Path, step: &[SchemaId]) -> bool {
        if step.iter().any(|m| path.flat.contains(m)) {
            return false;
        }
        if step.len() > 1 {
            path.spans.push((path.flat.len() as u32, step.len() as u32));
        }
        path.flat.extend_from_slice(step);
        path.steps += 1;
        true
    }

    fn pop_step(path: &mut Path, step: &[SchemaId]) {
        path.flat.truncate(path.flat.len() - step.len());
        if step.len() > 1 {
            path.spans.pop();
        }
        path.steps -= 1;
    }

    /// Depth-first: record the path if it is a chain of chains, then extend it by every step
    /// its last schema links to.
    fn extend(&self, path: &mut Path, found: &mut Vec<Found>) {
        let limit = self.config.chain_limit;
        if found.len() >= CHAIN_OF_CHAINS_BUDGET {
            return;
        }
        if !path.spans.is_empty() && path.flat.len() > limit {
            found.push((path.flat.clone(), path.spans.clone()));
        }
        if path.steps >= limit {
            return;
        }
        let Some(&last) = path.flat.last() else {
            return;
        };
        for next in self.memory.successors(last) {
            for step in self.steps_from(next) {
                if self.push_step(path, &step) {
                    self.extend(path, found);
                    Self::pop_step(path, &step);
                }
                if found.len() >= CHAIN_OF_CHAINS_BUDGET {
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_programs_inner_members_go_unchecked() {
        let mut p = Programs::default();
        // Members 0..=1 a plain step and its program [1, 2, 3], then member 4.
        p.spans.insert(ChainId(7), vec![(1, 3)]);
        let inner: Vec<bool> = (0..5).map(|i| p.inner(ChainId(7), i)).collect();
        assert_eq!(inner, [false, true, true, false, false]);
        assert!(
            !p.inner(ChainId(8), 1),
            "a chain without programs checks every member"
        );
    }
}
