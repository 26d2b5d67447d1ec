//! Lookups that keep rule matching from rescanning the world: entities by name, kind and
//! cell, and a clause order that runs each test as soon as the entities it reads are bound.

use std::collections::HashMap;

use crate::model::{Clause, EntityKind, Expr, ExprKind, Val};

/// The world's entities by name, and the present ones by kind and by cell, each list in entity
/// order (the order matches are made in).
#[derive(Clone, Debug, Default)]
pub(super) struct Entities {
    names: HashMap<String, usize>,
    kinds: [Vec<usize>; 2],
    cells: HashMap<(usize, i64, i64), Vec<usize>>,
}

fn slot(kind: EntityKind) -> usize {
    match kind {
        EntityKind::Body => 0,
        EntityKind::Object => 1,
    }
}

impl Entities {
    /// Index entities given as (name, present, kind, cell) in entity order.
    pub(super) fn new<'a>(
        entities: impl Iterator<Item = (&'a str, bool, EntityKind, Option<&'a Val>)>,
    ) -> Entities {
        let mut ix = Entities::default();
        for (i, (name, present, kind, at)) in entities.enumerate() {
            ix.names.entry(name.to_string()).or_insert(i);
            if !present {
                continue;
            }
            ix.kinds[slot(kind)].push(i);
            if let Some(Val::Position(x, y)) = at {
                ix.cells.entry((slot(kind), *x, *y)).or_default().push(i);
            }
        }
        ix
    }

    /// The first entity of this name, present or not.
    pub(super) fn named(&self, name: &str) -> Option<usize> {
        self.names.get(name).copied()
    }

    /// The present entities of a kind.
    pub(super) fn of_kind(&self, kind: EntityKind) -> &[usize] {
        &self.kinds[slot(kind)]
    }

    /// The present entities of a kind in one cell.
    pub(super) fn in_cell(&self, kind: EntityKind, x: i64, y: i64) -> &[usize] {
        self.cells
            .get(&(slot(kind), x, y))
            .map_or(&[][..], |v| v.as_slice())
    }
}

/// The clauses in the order they are walked: binders as written, each test (and `no …`
/// clause) moved up to just after the last binder whose entity it reads. Tests read the world
/// and the bound entities only, so a condition has the same matches in the same order; a
/// failing test just stops a branch before the binders it does not depend on multiply it.
pub(super) fn plan(clauses: &[Clause]) -> Vec<&Clause> {
    let mut out: Vec<&Clause> = Vec::with_capacity(clauses.len());
    for c in clauses {
        let reads = match c {
            Clause::Bind { .. } => {
                out.push(c);
                continue;
            }
            Clause::Test(x) => slots(x),
            Clause::Absent {
                slot, at, filter, ..
            } => {
                let mut r: Vec<usize> = at.iter().chain(filter).flat_map(slots).collect();
                r.retain(|s| s != slot);
                r
            }
        };
        let after = out
            .iter()
            .rposition(|b| matches!(b, Clause::Bind { slot, .. } if reads.contains(slot)))
            .map_or(0, |i| i + 1);
        // After the tests already placed there, so that tests keep their written order.
        let pos = out[after..]
            .iter()
            .position(|b| matches!(b, Clause::Bind { .. }))
            .map_or(out.len(), |i| after + i);
        out.insert(pos, c);
    }
    out
}

/// The binder slots an expression reads.
fn slots(e: &Expr) -> Vec<usize> {
    let mut out = Vec::new();
    collect(e, &mut out);
    out
}

fn collect(e: &Expr, out: &mut Vec<usize>) {
    match &e.kind {
        ExprKind::Var(s) => out.push(*s),
        ExprKind::Lit(_) | ExprKind::Param(_) | ExprKind::Entity(_) => {}
        ExprKind::Prop(a, _)
        | ExprKind::PosX(a)
        | ExprKind::PosY(a)
        | ExprKind::Not(a)
        | ExprKind::Neg(a) => collect(a, out),
        ExprKind::MakePos(a, b) | ExprKind::Binary(_, a, b) => {
            collect(a, out);
            collect(b, out);
        }
        ExprKind::Call(_, args) => args.iter().for_each(|a| collect(a, out)),
    }
}
