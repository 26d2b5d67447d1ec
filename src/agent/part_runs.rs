//! `recency: part` (docs/model.md, "Chains"): when each action sequence last ran as consecutive
//! members of a chain that ran.
//!
//! Alg. 2 finds every path through the pre/post graph, so once a few chains have run, the
//! graph offers an endless supply of never-run ones that re-group their steps or add one to
//! them ("reach the hole → grasp → release" after "grasp → release" ran), each as fresh as a
//! chain can be (eq. 7's recency is 1 for a chain never run). Under `part` such a chain is as
//! recent as the last run of its action sequence inside another chain; only chains' runs
//! count, so a sequence play did as single schemas is still new when first chained.

use std::collections::BTreeMap;

use super::schema::ActionTemplate;
use super::step_hash::StepMap;

/// The last step at which each action sequence (two or more actions) ran inside a chain.
/// Hashed: every never-run candidate chain is looked up in every step. Only
/// [`PartRuns::saved`] iterates, and it sorts.
#[derive(Clone, Debug, Default)]
pub struct PartRuns {
    /// Each action seen, by a small number, so sequences are keyed by numbers.
    ids: StepMap<ActionTemplate, u32>,
    last: StepMap<Vec<u32>, u64>,
}

impl PartRuns {
    /// A chain ran these actions (the members that ran, in order) at step `now`: every
    /// stretch of two or more of them ran then.
    pub fn record<'a>(&mut self, ran: impl IntoIterator<Item = &'a ActionTemplate>, now: u64) {
        let ids: Vec<u32> = ran.into_iter().map(|a| self.id(a)).collect();
        for start in 0..ids.len() {
            for end in start + 2..=ids.len() {
                let t = self.last.entry(ids[start..end].to_vec()).or_insert(0);
                *t = (*t).max(now);
            }
        }
    }

    /// When this action sequence last ran inside a chain; 0 if it never did.
    #[cfg(test)]
    pub fn last_run<'a>(&self, actions: impl IntoIterator<Item = &'a ActionTemplate>) -> u64 {
        self.last_run_of(actions.into_iter().map(|a| self.action_id(a)))
    }

    /// The number an action is keyed by, if it ever ran inside a chain (a caller looking up
    /// many chains of the same schemas keeps these, instead of hashing actions again).
    pub fn action_id(&self, a: &ActionTemplate) -> Option<u32> {
        self.ids.get(a).copied()
    }

    /// [`PartRuns::last_run`] by [`PartRuns::action_id`]s.
    pub fn last_run_of(&self, ids: impl IntoIterator<Item = Option<u32>>) -> u64 {
        // The key is built on the stack: chains are at most a few schemas long (a chain of
        // chains may be longer, and then takes the heap).
        let mut short = [0u32; 8];
        let mut long: Vec<u32> = Vec::new();
        let mut n = 0;
        for id in ids {
            let Some(id) = id else {
                return 0;
            };
            if n < short.len() {
                short[n] = id;
            } else {
                if long.is_empty() {
                    long.extend_from_slice(&short);
                }
                long.push(id);
            }
            n += 1;
        }
        let key = if n <= short.len() {
            &short[..n]
        } else {
            &long[..]
        };
        self.last.get(key).copied().unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.last.is_empty()
    }

    /// The saved form: each sequence with its last run, in a stable order.
    pub fn saved(&self) -> Vec<(Vec<&ActionTemplate>, u64)> {
        let names: BTreeMap<u32, &ActionTemplate> = self.ids.iter().map(|(a, &i)| (i, a)).collect();
        self.last
            .iter()
            .map(|(key, &t)| {
                (
                    key.iter().filter_map(|i| names.get(i).copied()).collect(),
                    t,
                )
            })
            .collect()
    }

    /// Rebuilt from [`PartRuns::saved`].
    pub fn from_saved(saved: Vec<(Vec<ActionTemplate>, u64)>) -> PartRuns {
        let mut runs = PartRuns::default();
        for (actions, t) in saved.into_iter().filter(|(a, _)| a.len() >= 2) {
            let key: Vec<u32> = actions.iter().map(|a| runs.id(a)).collect();
            let slot = runs.last.entry(key).or_insert(0);
            *slot = (*slot).max(t);
        }
        runs
    }

    fn id(&mut self, a: &ActionTemplate) -> u32 {
        let next = self.ids.len() as u32;
        *self.ids.entry(a.clone()).or_insert(next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn act(name: &str) -> ActionTemplate {
        ActionTemplate {
            name: name.into(),
            args: vec![],
        }
    }

    #[test]
    fn every_stretch_of_a_run_chain_ran_then() {
        let (g, r, o) = (act("grasp"), act("release"), act("open"));
        let mut runs = PartRuns::default();
        runs.record([&g, &r, &o], 7);
        assert_eq!(runs.last_run([&g, &r]), 7);
        assert_eq!(runs.last_run([&r, &o]), 7);
        assert_eq!(runs.last_run([&g, &r, &o]), 7);
        // Not consecutive in the chain, a different order, or one action alone: never ran.
        assert_eq!(runs.last_run([&g, &o]), 0);
        assert_eq!(runs.last_run([&r, &g]), 0);
        assert_eq!(runs.last_run([&g]), 0);
        // A later run of a stretch moves only that stretch on.
        runs.record([&r, &o], 9);
        assert_eq!(runs.last_run([&r, &o]), 9);
        assert_eq!(runs.last_run([&g, &r]), 7);
    }

    #[test]
    fn a_chain_of_chains_longer_than_the_stack_key_is_looked_up_too() {
        let acts: Vec<ActionTemplate> = (0..10).map(|i| act(&format!("a{i}"))).collect();
        let mut runs = PartRuns::default();
        runs.record(&acts, 4);
        assert_eq!(runs.last_run(&acts[1..10]), 4);
        assert_eq!(runs.last_run(&acts[..8]), 4);
        let mut other = acts[..9].to_vec();
        other.push(act("a0"));
        assert_eq!(runs.last_run(&other), 0);
    }

    #[test]
    fn the_saved_form_loads_back_the_same() {
        let (g, r, o) = (act("grasp"), act("release"), act("open"));
        let mut runs = PartRuns::default();
        runs.record([&g, &r, &o], 3);
        runs.record([&o, &g], 5);
        let saved: Vec<(Vec<ActionTemplate>, u64)> = runs
            .saved()
            .into_iter()
            .map(|(a, t)| (a.into_iter().cloned().collect(), t))
            .collect();
        let back = PartRuns::from_saved(saved);
        for seq in [vec![&g, &r], vec![&r, &o], vec![&g, &r, &o], vec![&o, &g]] {
            assert_eq!(back.last_run(seq.clone()), runs.last_run(seq));
        }
        assert_eq!(back.last_run([&g, &o]), 0);
    }
}
