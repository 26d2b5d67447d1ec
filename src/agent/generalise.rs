//! Generalisation: schemas with the same action and the same shape (sensors, property names and
//! non-location values of their pre- and postconditions) that differ only in location values
//! become one schema with variables (`$x`, `$x+1`), applicable in new situations
//! (docs/model.md, "Generalisation").
//!
//! A location value that varies across the schemas must vary in step with others: the values
//! that always differ by the same constant share a variable (an action argument is the
//! preferred reference, so `reach $x $y` aims at the object seen at `$x`, `$y`). Every variable
//! must occur in the preconditions, where it is bound when the schema is applied.

use std::collections::BTreeMap;

use super::memory::Memory;
use super::schema::{ActionTemplate, Pattern, Schema, SchemaId, Term};
use crate::body::{Name, Value};

/// How many concrete schemas of one shape it takes to generalise (the authors: two).
pub(crate) const MIN_INSTANCES: usize = 2;

/// Where a location value sits in a schema: an action argument, or a property of a pre or
/// post pattern (by its position in the canonical order).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Slot {
    Arg(usize),
    Pre(usize, Name),
    Post(usize, Name),
}

/// The canonical order of a condition: by sensor and non-location properties, so that the
/// patterns of schemas of one shape line up. `None` if two patterns would tie (ambiguous).
fn canonical(pats: &[Pattern], mem: &Memory) -> Option<Vec<Pattern>> {
    let key = |p: &Pattern| -> String {
        let mut k = format!("{}{}{{", p.body, p.sensor);
        for (prop, t) in &p.props {
            if mem.location_props.contains(prop.as_str()) {
                k.push_str(&format!("{prop}:_,"));
            } else {
                k.push_str(&format!("{prop}:{t},"));
            }
        }
        k
    };
    let mut v: Vec<(String, Pattern)> = pats.iter().map(|p| (key(p), p.clone())).collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    if v.windows(2).any(|w| w[0].0 == w[1].0) {
        return None;
    }
    Some(v.into_iter().map(|(_, p)| p).collect())
}

fn int_of(t: &Term) -> Option<i64> {
    match t {
        Term::Val(Value::Int(i)) => Some(*i),
        _ => None,
    }
}

/// Try to form a generalised schema from `new` and the stored schemas of its shape. Returns
/// the new generalised schema's id, or `None` when there is nothing (new) to generalise.
pub(crate) fn generalise(mem: &mut Memory, new: SchemaId) -> Option<SchemaId> {
    let s = mem.schema(new);
    if s.bootstrap || s.generalised {
        return None;
    }
    let shape = mem.shape_of(new)?;
    // An existing generalisation that does not cover the new experience is widened: rebuilt
    // from all the schemas of the shape (a new schema; the narrower one stays).
    if let Some(&g) = mem.index.general_by_shape.get(shape)
        && covers(mem, mem.schema(g), s)
    {
        return None;
    }
    let members: Vec<SchemaId> = mem.index.by_shape.get(shape)?.clone();
    if members.len() < MIN_INSTANCES {
        return None;
    }
    let g = build(mem, &members)?;
    if mem.find(&g).is_some() {
        return None;
    }
    Some(mem.add(g))
}

/// The generalisation of `members` (all of one shape), if their differences are explained by
/// shared variables bound in the preconditions.
fn build(mem: &Memory, members: &[SchemaId]) -> Option<Schema> {
    // Canonical conditions of every member.
    let mut pres = Vec::new();
    let mut posts = Vec::new();
    for m in members {
        let s = mem.schema(*m);
        pres.push(canonical(&s.pre, mem)?);
        posts.push(canonical(&s.post, mem)?);
    }
    let first = mem.schema(members[0]);
    // Every location slot and its integer value in each member.
    let mut slots: BTreeMap<Slot, Vec<i64>> = BTreeMap::new();
    let mut fixed: BTreeMap<Slot, Term> = BTreeMap::new();
    let n_args = first.action.args.len();
    for i in 0..n_args {
        let vals: Vec<&Term> = members
            .iter()
            .map(|m| &mem.schema(*m).action.args[i])
            .collect();
        if vals.iter().all(|v| *v == vals[0]) {
            fixed.insert(Slot::Arg(i), vals[0].clone());
        } else {
            slots.insert(
                Slot::Arg(i),
                vals.iter().map(|v| int_of(v)).collect::<Option<_>>()?,
            );
        }
    }
    for (which, conds) in [(0, &pres), (1, &posts)] {
        for (pi, p) in conds[0].iter().enumerate() {
            for prop in p.props.keys() {
                if !mem.location_props.contains(prop.as_str()) {
                    continue;
                }
                let slot = if which == 0 {
                    Slot::Pre(pi, prop.clone())
                } else {
                    Slot::Post(pi, prop.clone())
                };
                // Schemas of one shape have the same properties; a member without this one
                // (a hand-edited memory) is nothing to generalise, not a panic.
                let vals: Vec<&Term> = conds
                    .iter()
                    .map(|c| c.get(pi).and_then(|q| q.props.get(prop)))
                    .collect::<Option<_>>()?;
                if vals.iter().all(|v| *v == vals[0]) {
                    fixed.insert(slot, vals[0].clone());
                } else {
                    slots.insert(slot, vals.iter().map(|v| int_of(v)).collect::<Option<_>>()?);
                }
            }
        }
    }
    if slots.is_empty() {
        return None;
    }
    // Group varying slots that move together (equal up to a constant offset); an action
    // argument, when in a group, is its reference.
    let mut terms: BTreeMap<Slot, Term> = BTreeMap::new();
    let mut refs: Vec<(String, Vec<i64>)> = Vec::new();
    let arg_names: Vec<String> = first_param_names(mem, first, n_args);
    let mut in_pre: BTreeMap<String, bool> = BTreeMap::new();
    for (slot, vals) in &slots {
        let found = refs.iter().find_map(|(name, r)| {
            let k = vals[0] - r[0];
            vals.iter()
                .zip(r)
                .all(|(v, rv)| v - rv == k)
                .then(|| (name.clone(), k))
        });
        let (name, offset) = match found {
            Some(f) => f,
            None => {
                let base = match slot {
                    Slot::Arg(i) => arg_names[*i].clone(),
                    Slot::Pre(_, p) | Slot::Post(_, p) => p.to_string(),
                };
                let mut name = base.clone();
                let mut k = 1;
                while refs.iter().any(|(n, _)| *n == name) {
                    name = format!("{base}{k}");
                    k += 1;
                }
                refs.push((name.clone(), vals.clone()));
                (name, 0)
            }
        };
        if matches!(slot, Slot::Pre(..)) {
            in_pre.insert(name.clone(), true);
        }
        terms.insert(slot.clone(), Term::Var { var: name, offset });
    }
    // Every variable must be bound by the preconditions.
    if refs.iter().any(|(n, _)| !in_pre.contains_key(n)) {
        return None;
    }
    let subst = |pats: &[Pattern], which: u8| -> Vec<Pattern> {
        pats.iter()
            .enumerate()
            .map(|(pi, p)| {
                let mut q = p.clone();
                for (prop, t) in q.props.iter_mut() {
                    let slot = if which == 0 {
                        Slot::Pre(pi, prop.clone())
                    } else {
                        Slot::Post(pi, prop.clone())
                    };
                    if let Some(v) = terms.get(&slot) {
                        *t = v.clone();
                    }
                }
                q
            })
            .collect()
    };
    let action = ActionTemplate {
        name: first.action.name.clone(),
        args: (0..n_args)
            .map(|i| {
                terms
                    .get(&Slot::Arg(i))
                    .or_else(|| fixed.get(&Slot::Arg(i)))
                    .cloned()
                    .unwrap_or_else(|| first.action.args[i].clone())
            })
            .collect(),
    };
    let focus_first = first.focus.clone();
    Some(Schema {
        id: SchemaId(0),
        action,
        pre: subst(&pres[0], 0),
        post: subst(&posts[0], 1),
        activations: 0,
        successes: 0,
        last_run: 0,
        generalised: true,
        bootstrap: false,
        sources: members.to_vec(),
        focus: focus_first,
        effects: Vec::new(),
    })
}

/// Parameter names for the action's arguments (`x`, `y` of `reach`), from the names the
/// location properties use; positional names when unknown.
fn first_param_names(mem: &Memory, s: &Schema, n: usize) -> Vec<String> {
    mem.param_names
        .get(&s.action.name)
        .cloned()
        .filter(|v| v.len() == n)
        .unwrap_or_else(|| (0..n).map(|i| format!("a{i}")).collect())
}

/// Whether `s` is an instance of the generalised schema `g` (same action, and some binding
/// makes `g`'s conditions equal to `s`'s).
pub(crate) fn covers(mem: &Memory, g: &Schema, s: &Schema) -> bool {
    if g.action.name != s.action.name || g.action.args.len() != s.action.args.len() {
        return false;
    }
    let matcher = &mem.matcher;
    let pre_obs: Vec<_> = s
        .pre
        .iter()
        .filter_map(|p| p.instantiate(&Default::default()))
        .collect();
    if pre_obs.len() != g.pre.len() {
        return false;
    }
    for b in matcher.bindings(&g.pre, &pre_obs, 16) {
        let Some(call) = g.action.instantiate(&b) else {
            continue;
        };
        if ActionTemplate::of(&call) != s.action {
            continue;
        }
        let post: Option<Vec<_>> = g.post.iter().map(|p| p.instantiate(&b)).collect();
        let Some(mut post) = post else { continue };
        let mut want: Vec<_> = s
            .post
            .iter()
            .filter_map(|p| p.instantiate(&Default::default()))
            .collect();
        post.sort();
        want.sort();
        if post == want {
            return true;
        }
    }
    false
}
