//! Chains of generalised schemas (`chain_members: generalised`; docs/model.md, "Chains of
//! generalised schemas").
//!
//! The paper's conclusion plans "chains with generalized schemas, so that the chains can be
//! utilized with novel objects and in different situations". A chain is made of concrete
//! schemas and so runs only where it was learned. Once a chain has succeeded, its *generalised
//! form* replaces each member that a generalised schema covers by that schema (`reach 1 3 →
//! grasp → reach 3 1 → release` becomes `reach $x $y → grasp → reach 3 1 → release` once the
//! reach and the grasp have generalised over where the cube is). A generalised form is bound
//! member by member: the first member against the perceived state, each next one against the
//! state the one before predicts (as a plan is, `plan.rs`). Bound, it is scored and run as any
//! chain is, so a chain learned with the cube at one place runs with the cube at another on the
//! first try.

use std::collections::BTreeSet;

use super::Agent;
use super::config::ChainMembers;
use super::memory::Memory;
use super::schema::{ActionTemplate, Binding, ChainId, Pattern, Schema, SchemaId};
use crate::body::{ActionCall, Observation};

/// The most bindings of a generalised form's first member tried in one step (one per object
/// it could be aimed at).
const MAX_FIRST_BINDINGS: usize = 64;

/// The generalised forms the agent knows (not saved: derived again from the chains that
/// succeeded, which are).
#[derive(Clone, Debug, Default)]
pub(crate) struct GeneralChains {
    /// Chains of concrete schemas that have succeeded at least once.
    succeeded: BTreeSet<ChainId>,
    /// How many generalised schemas there were when the forms were last derived (`None`: not
    /// yet derived in this process, e.g. after loading a memory).
    derived_with: Option<usize>,
    /// The generalised forms, as member lists.
    forms: BTreeSet<Vec<SchemaId>>,
}

/// A generalised form bound to the present: its chain, each member's binding, and each member
/// instantiated (the concrete schema it stands for here).
pub(crate) struct BoundChain {
    pub id: ChainId,
    pub bindings: Vec<Binding>,
    pub members: Vec<Schema>,
}

impl Memory {
    /// The generalised form of a chain: each member a generalised schema covers replaced by
    /// it; `None` if no member is covered.
    fn general_form(&self, members: &[SchemaId]) -> Option<Vec<SchemaId>> {
        let mut changed = false;
        let form = members
            .iter()
            .map(|&m| {
                let s = self.schema(m);
                if s.bootstrap || s.generalised {
                    return m;
                }
                match self.covering_stored(m) {
                    Some(g) => {
                        changed = true;
                        g
                    }
                    None => m,
                }
            })
            .collect();
        changed.then_some(form)
    }

    /// Keep the generalised forms up to date: a chain that just succeeded adds its own, and a
    /// new generalised schema derives them all again.
    fn derive_general_forms(&mut self, succeeded: Option<ChainId>) {
        let mut gc = std::mem::take(&mut self.general_chains);
        if gc.derived_with.is_none() {
            gc.succeeded = self
                .chains
                .iter()
                .filter(|c| c.successes > 0)
                .filter(|c| c.members.iter().all(|m| !self.schema(*m).generalised))
                .map(|c| c.id)
                .collect();
        }
        let generalised = self.index.general_by_shape.len();
        if gc.derived_with != Some(generalised) {
            gc.forms = gc
                .succeeded
                .iter()
                .filter_map(|c| self.get_chain(*c))
                .filter_map(|c| self.general_form(&c.members))
                .collect();
            gc.derived_with = Some(generalised);
        }
        if let Some(c) = succeeded.and_then(|c| self.get_chain(c))
            && c.members.iter().all(|m| !self.schema(*m).generalised)
        {
            let (id, members) = (c.id, c.members.clone());
            gc.succeeded.insert(id);
            if let Some(form) = self.general_form(&members) {
                gc.forms.insert(form);
            }
        }
        self.general_chains = gc;
    }
}

/// `s` with its conditions and action instantiated by `b`: what it predicts here. `None` if a
/// variable is unbound.
fn instantiate(s: &Schema, b: &Binding, call: &ActionCall) -> Option<Schema> {
    let inst = |pats: &[Pattern]| -> Option<Vec<Pattern>> {
        pats.iter()
            .map(|p| p.instantiate(b).map(|o| Pattern::of(&o)))
            .collect()
    };
    Some(Schema {
        action: ActionTemplate::of(call),
        pre: inst(&s.pre)?,
        post: inst(&s.post)?,
        focus: s
            .focus
            .iter()
            .filter_map(|p| p.instantiate(b).map(|o| Pattern::of(&o)))
            .collect(),
        generalised: false,
        ..s.clone()
    })
}

impl Agent {
    /// A chain succeeded: with `chain_members: generalised`, its generalised form joins the
    /// candidates of later steps.
    pub(crate) fn chain_succeeded(&mut self, id: ChainId) {
        if self.config.readings.chain_members == ChainMembers::Generalised {
            self.memory.derive_general_forms(Some(id));
        }
    }

    /// Every generalised form that applies to `ws`, bound member by member (module docs), its
    /// chain registered. Empty unless `chain_members: generalised`.
    pub(crate) fn bound_general_chains(&mut self, ws: &[Observation]) -> Vec<BoundChain> {
        if self.config.readings.chain_members != ChainMembers::Generalised {
            return Vec::new();
        }
        self.memory.derive_general_forms(None);
        let forms: Vec<Vec<SchemaId>> = self.memory.general_chains.forms.iter().cloned().collect();
        let mut out = Vec::new();
        for form in forms {
            let bound = self.bind_form(&form, ws);
            if bound.is_empty() {
                continue;
            }
            let id = self.memory.chain_for(&form);
            for (bindings, members) in bound {
                out.push(BoundChain {
                    id,
                    bindings,
                    members,
                });
            }
        }
        out
    }

    /// The ways a generalised form applies to `ws`: one per binding of its first member (the
    /// later members take the first binding their predicted state allows).
    fn bind_form(&self, form: &[SchemaId], ws: &[Observation]) -> Vec<(Vec<Binding>, Vec<Schema>)> {
        let Some((&first, rest)) = form.split_first() else {
            return Vec::new();
        };
        let s = self.memory.schema(first);
        let firsts = if s.generalised {
            self.matcher.bindings(&s.pre, ws, MAX_FIRST_BINDINGS)
        } else if self.matcher.satisfied(&s.pre, ws, &Binding::default()) {
            vec![Binding::default()]
        } else {
            Vec::new()
        };
        let mut out = Vec::new();
        'binding: for b in firsts {
            let mut state = ws.to_vec();
            let mut bindings = Vec::with_capacity(form.len());
            let mut members = Vec::with_capacity(form.len());
            for (i, &m) in std::iter::once(&first).chain(rest).enumerate() {
                let s = self.memory.schema(m);
                let b = if i == 0 {
                    b.clone()
                } else if s.generalised {
                    match self.matcher.bindings(&s.pre, &state, 1).into_iter().next() {
                        Some(b) => b,
                        None => continue 'binding,
                    }
                } else if self.matcher.satisfied(&s.pre, &state, &Binding::default()) {
                    Binding::default()
                } else {
                    continue 'binding;
                };
                let Some(call) = s.action.instantiate(&b).filter(|c| self.callable(c)) else {
                    continue 'binding;
                };
                let Some(next) = self.predict(s, &b, &state) else {
                    continue 'binding;
                };
                let Some(inst) = instantiate(s, &b, &call) else {
                    continue 'binding;
                };
                state = next;
                bindings.push(b);
                members.push(inst);
            }
            out.push((bindings, members));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Value;

    #[test]
    fn instantiating_binds_every_condition_and_the_action() {
        let mut b = Binding::default();
        b.0.insert("x".into(), Value::Int(4));
        b.0.insert("y".into(), Value::Int(2));
        let call = ActionCall {
            name: "reach".into(),
            args: vec![Value::Int(4), Value::Int(2)],
        };
        let s = Schema {
            id: SchemaId(3),
            action: ActionTemplate {
                name: "reach".into(),
                args: vec![],
            },
            pre: vec![],
            post: vec![],
            activations: 5,
            successes: 4,
            last_run: 9,
            generalised: true,
            bootstrap: false,
            sources: vec![],
            focus: vec![],
            effects: vec![],
        };
        let i = instantiate(&s, &b, &call).expect("nothing to bind");
        assert!(!i.generalised);
        assert_eq!(i.action, ActionTemplate::of(&call));
        // The statistics are the generalised schema's: the instance is how it reads here.
        assert_eq!((i.activations, i.successes, i.last_run), (5, 4, 9));
    }
}
