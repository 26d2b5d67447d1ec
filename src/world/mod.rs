//! The rules world: simulates a checked scenario and is a [`Body`] for the agent.
//!
//! The engine knows nothing of hands, cubes or holes: entities have the properties the
//! scenario declares, sensors say what is observed, and rules say what actions do.
//!
//! One action is one step: every rule of that action is matched against the world as it was
//! *before* the step (rules in declaration order, matches in entity order), all their effects
//! are collected, two different values for the same property are a conflict (an error, not a
//! silent last-wins), the emitted observations are read (from the world before the step) and
//! kept for the next `perceive()` only, then the sets are applied, then the removals.

// Problems carry their source text so that they render on their own; they are built rarely.
#![allow(clippy::result_large_err)]

mod call;
mod index;

use std::collections::{BTreeMap, HashMap};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::body::{self, ActionCall, Body, BodyError, BodySpec, Observation, Performed, PropRange};
use crate::model::{
    BinOp, Clause, Condition, Effect, EntityDef, EntityKind, Expr, ExprKind, FieldDef, Func,
    Scenario, StageOp, Val, WorldModel,
};
use crate::syntax::{Problem, Sources, Span};

pub use call::{check_call, parse_action};
use index::{Entities, plan};

/// One entity in the running world.
#[derive(Clone, Debug)]
struct Entity {
    def: EntityDef,
    props: BTreeMap<String, Val>,
    present: bool,
    /// When it last arrived at its cell: the top of a stack is the latest.
    arrived: u64,
}

/// The simulated world of one scenario.
#[derive(Clone, Debug)]
pub struct World {
    model: WorldModel,
    sources: Sources,
    spec: BodySpec,
    entities: Vec<Entity>,
    /// The entities by name, kind and cell, rebuilt after every change, so that a binder reads
    /// only the entities it can bind.
    lookup: Entities,
    /// Observations emitted by the last action, perceived once.
    emitted: Vec<Observation>,
    clock: u64,
    rng: ChaCha8Rng,
}

/// Why the world could not do what it was asked.
pub type WorldError = Box<Problem>;

/// What became of one action the world was asked to do.
#[derive(Clone, Debug)]
pub enum Outcome {
    /// The rules' effects were applied.
    Done,
    /// An effect would have moved something off the grid: the action is blocked, as a push
    /// against a wall is, and nothing changed. The problem (`dps::world::blocked`) says which
    /// rule and where; the agent perceives the unchanged world and learns from it.
    Blocked(Box<Problem>),
}

impl World {
    /// The world in its initial state; `seed` drives sensor noise (same seed, same readings).
    pub fn new(scenario: &Scenario, seed: u64) -> World {
        let model = scenario.world.clone();
        let mut spec = BodySpec {
            actions: model.actions.iter().map(|a| a.spec.clone()).collect(),
            ranges: Vec::new(),
        };
        for s in &model.sensors {
            for f in &s.fields {
                if let Some((min, max)) = f.range {
                    spec.ranges.push(PropRange {
                        sensor: s.name.clone(),
                        prop: f.name.clone(),
                        min,
                        max,
                    });
                }
            }
        }
        for r in &model.rules {
            for e in &r.effects {
                if let Effect::Emit { sensor, fields, .. } = e {
                    for f in fields {
                        if let Some((min, max)) = f.range
                            && spec.range(sensor, &f.name).is_none()
                        {
                            spec.ranges.push(PropRange {
                                sensor: sensor.clone(),
                                prop: f.name.clone(),
                                min,
                                max,
                            });
                        }
                    }
                }
            }
        }
        let mut w = World {
            entities: Vec::new(),
            lookup: Entities::default(),
            model,
            sources: scenario.sources.clone(),
            spec,
            emitted: Vec::new(),
            clock: 0,
            rng: ChaCha8Rng::seed_from_u64(seed),
        };
        w.reset_all();
        w
    }

    /// The checked model this world runs.
    pub fn model(&self) -> &WorldModel {
        &self.model
    }

    fn reset_all(&mut self) {
        self.entities.clear();
        self.emitted.clear();
        for d in self.model.entities.clone() {
            self.clock += 1;
            self.entities.push(Entity {
                props: d.props.clone(),
                def: d,
                present: true,
                arrived: self.clock,
            });
        }
        self.reindex();
    }

    /// Rebuild the entity lookup after the entities changed.
    fn reindex(&mut self) {
        self.lookup = Entities::new(self.entities.iter().map(|e| {
            (
                e.def.name.as_str(),
                e.present,
                e.def.kind,
                e.props.get("at"),
            )
        }));
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.lookup.named(name)
    }

    /// Carry out one stage operation.
    pub fn apply(&mut self, op: &StageOp) -> Result<(), WorldError> {
        match op {
            StageOp::ResetWorld => self.reset_all(),
            StageOp::ResetEntity(n) => {
                let Some(i) = self.index(n) else {
                    return Err(Box::new(
                        Problem::new(
                            "dps::world::unknown_entity",
                            format!("there is no `{n}` to reset"),
                        )
                        .help("reset only entities that are in the world or were added"),
                    ));
                };
                self.clock += 1;
                let e = &mut self.entities[i];
                let moved = e.props.get("at") != e.def.props.get("at");
                e.props = e.def.props.clone();
                e.present = true;
                if moved {
                    e.arrived = self.clock;
                }
            }
            StageOp::Add(d) => {
                self.clock += 1;
                match self.index(&d.name) {
                    Some(i) => {
                        let e = &mut self.entities[i];
                        e.def = d.clone();
                        e.props = d.props.clone();
                        e.present = true;
                        e.arrived = self.clock;
                    }
                    None => self.entities.push(Entity {
                        def: d.clone(),
                        props: d.props.clone(),
                        present: true,
                        arrived: self.clock,
                    }),
                }
            }
            StageOp::Remove(n) => {
                if let Some(i) = self.index(n) {
                    self.entities[i].present = false;
                }
            }
        }
        self.reindex();
        Ok(())
    }

    /// Does the condition hold now (e.g. a stage's `until`)?
    pub fn holds(&self, cond: &Condition) -> bool {
        let mut found = false;
        self.matches(cond, &[], &mut |_| {
            found = true;
            false
        });
        found
    }

    /// Entity name → properties (a position as `"at": [x, y]`), for traces; removed entities
    /// are left out.
    pub fn state(&self) -> BTreeMap<String, BTreeMap<String, serde_json::Value>> {
        let mut out = BTreeMap::new();
        for e in self.entities.iter().filter(|e| e.present) {
            let props = e.props.iter().map(|(k, v)| (k.clone(), json(v))).collect();
            out.insert(e.def.name.clone(), props);
        }
        out
    }

    /// The world as text: the grid with the top entity of each cell (a body above objects),
    /// a legend of the letters, then every entity with the properties it has.
    ///
    /// An entity "has" a property when its declaration gives it, when it is no longer at its
    /// default (a rule set it), or, for the body, when the rules or sensors read or set it on
    /// a body: the hand of `std::grid` has a grip, not a colour or a lid.
    pub fn render(&self) -> String {
        let letters = self.letters();
        let used = used_properties(&self.model);
        let mut s = String::new();
        let w = self.model.width.min(40);
        let h = self.model.height.min(40);
        for y in 0..h {
            for x in 0..w {
                let top = self
                    .entities
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| e.present && e.props.get("at") == Some(&Val::Position(x, y)))
                    .max_by_key(|(_, e)| (e.def.kind == EntityKind::Body, e.arrived));
                s.push(top.map(|(i, _)| letters[i]).unwrap_or('.'));
                s.push(' ');
            }
            s.pop();
            s.push('\n');
        }
        if self.model.width > w || self.model.height > h {
            s.push_str(&format!(
                "(the first {w} x {h} cells of {} x {})\n",
                self.model.width, self.model.height
            ));
        }
        let legend: Vec<String> = self
            .entities
            .iter()
            .enumerate()
            .filter(|(_, e)| e.present)
            .map(|(i, e)| {
                let body = if e.def.kind == EntityKind::Body {
                    " (body)"
                } else {
                    ""
                };
                format!("{} {}{body}", letters[i], e.def.name)
            })
            .collect();
        if !legend.is_empty() {
            s.push_str(&format!("legend: {}\n", legend.join(", ")));
        }
        for e in self.entities.iter().filter(|e| e.present) {
            // Every object shares the object properties the rules use, so only a body (there
            // is one) is shown with what the rules use of it.
            let has = |k: &str, v: &Val| {
                k == "at"
                    || e.def.given.iter().any(|g| g == k)
                    || (e.def.kind == EntityKind::Body
                        && used.contains(&(EntityKind::Body, k.to_string())))
                    || self
                        .model
                        .properties
                        .get(k)
                        .is_none_or(|p| p.default.as_ref() != Some(v))
            };
            let props: Vec<String> = e
                .props
                .iter()
                .filter(|(k, v)| has(k, v))
                .map(|(k, v)| format!("{k}: {v}"))
                .collect();
            let kind = if e.def.kind == EntityKind::Body {
                "body"
            } else {
                "object"
            };
            s.push_str(&format!(
                "{kind} {} {{ {} }}\n",
                e.def.name,
                props.join(", ")
            ));
        }
        s
    }

    /// One letter per entity for the map, distinct: the first letter of its name (a capital
    /// for a body), else the next letter of its name not yet taken, else any free letter.
    fn letters(&self) -> Vec<char> {
        let mut taken: Vec<char> = Vec::new();
        let mut out = Vec::new();
        for e in &self.entities {
            let body = e.def.kind == EntityKind::Body;
            let case = |c: char| {
                if body {
                    c.to_ascii_uppercase()
                } else {
                    c.to_ascii_lowercase()
                }
            };
            let free = |c: &char| !taken.contains(c);
            let pick = e
                .def
                .name
                .chars()
                .filter(|c| c.is_ascii_alphabetic())
                .map(case)
                .find(free)
                .or_else(|| ('a'..='z').map(case).find(free))
                .or_else(|| ('0'..='9').find(free))
                .unwrap_or('?');
            taken.push(pick);
            out.push(pick);
        }
        out
    }

    // ---- evaluation ------------------------------------------------------------------------

    fn eval(&self, e: &Expr, env: &Env) -> Option<Val> {
        Some(match &e.kind {
            ExprKind::Lit(v) => v.clone(),
            ExprKind::Var(s) => Val::Entity(*env.slots.get(*s)?.as_ref()?),
            ExprKind::Param(i) => model_value(env.params.get(*i)?),
            ExprKind::Entity(n) => Val::Entity(self.index(n)?),
            ExprKind::Prop(b, p) => match self.eval(b, env)? {
                Val::Entity(i) => self.entities.get(i)?.props.get(p)?.clone(),
                _ => return None,
            },
            ExprKind::PosX(b) => match self.eval(b, env)? {
                Val::Position(x, _) => Val::Int(x),
                _ => return None,
            },
            ExprKind::PosY(b) => match self.eval(b, env)? {
                Val::Position(_, y) => Val::Int(y),
                _ => return None,
            },
            ExprKind::MakePos(a, b) => match (self.eval(a, env)?, self.eval(b, env)?) {
                (Val::Int(x), Val::Int(y)) => Val::Position(x, y),
                _ => return None,
            },
            ExprKind::Call(Func::Gone, args) => {
                let present = match &args.first()?.kind {
                    ExprKind::Entity(n) => self
                        .index(n)
                        .map(|i| self.entities[i].present)
                        .unwrap_or(false),
                    ExprKind::Var(s) => env
                        .slots
                        .get(*s)?
                        .map(|i| self.entities[i].present)
                        .unwrap_or(false),
                    _ => return None,
                };
                Val::Bool(!present)
            }
            _ => return pure(e, &|x| self.eval(x, env)),
        })
    }

    /// Call `f` with every environment that satisfies the condition, in order, until it
    /// returns false.
    fn matches(&self, cond: &Condition, params: &[body::Value], f: &mut dyn FnMut(&Env) -> bool) {
        let mut env = Env {
            slots: vec![None; cond.slots],
            params: params.to_vec(),
        };
        // Tests run as soon as the entities they read are bound (same matches, same order).
        let clauses = plan(&cond.clauses);
        self.walk(&clauses, &mut env, f);
    }

    /// The present entities of `kind` (in the cell `at`, if given), in entity order.
    fn candidates(&self, kind: EntityKind, at: &Option<Expr>, env: &Env) -> Vec<usize> {
        let cell = match at {
            Some(e) => match self.eval(e, env) {
                Some(v) => Some(v),
                None => return Vec::new(),
            },
            None => None,
        };
        match &cell {
            None => self.lookup.of_kind(kind).to_vec(),
            Some(Val::Position(x, y)) => self.lookup.in_cell(kind, *x, *y).to_vec(),
            // Not a cell: no entity stands there, unless a scenario stores other values in
            // `at`; compare as written.
            Some(c) => self
                .lookup
                .of_kind(kind)
                .iter()
                .copied()
                .filter(|&i| self.entities[i].props.get("at") == Some(c))
                .collect(),
        }
    }

    fn walk(&self, clauses: &[&Clause], env: &mut Env, f: &mut dyn FnMut(&Env) -> bool) -> bool {
        let Some((first, rest)) = clauses.split_first() else {
            return f(env);
        };
        match *first {
            Clause::Bind {
                top,
                kind,
                slot,
                at,
            } => {
                let mut cands = self.candidates(*kind, at, env);
                if *top {
                    let best = cands
                        .iter()
                        .copied()
                        .max_by_key(|i| (self.entities[*i].arrived, *i));
                    cands = best.into_iter().collect();
                }
                for i in cands {
                    env.slots[*slot] = Some(i);
                    if !self.walk(rest, env, f) {
                        env.slots[*slot] = None;
                        return false;
                    }
                }
                env.slots[*slot] = None;
                true
            }
            Clause::Absent {
                kind,
                slot,
                at,
                filter,
            } => {
                let cands = self.candidates(*kind, at, env);
                let any = cands.into_iter().any(|i| {
                    env.slots[*slot] = Some(i);
                    let ok = match filter {
                        Some(x) => matches!(self.eval(x, env), Some(Val::Bool(true))),
                        None => true,
                    };
                    env.slots[*slot] = None;
                    ok
                });
                if any { true } else { self.walk(rest, env, f) }
            }
            Clause::Test(x) => {
                if matches!(self.eval(x, env), Some(Val::Bool(true))) {
                    self.walk(rest, env, f)
                } else {
                    true
                }
            }
        }
    }

    /// One observation of a sensor: `names` holds the sensor's name, then its fields'.
    fn observe(
        &mut self,
        names: &[body::Name],
        body: bool,
        fields: &[FieldDef],
        env: &Env,
    ) -> Observation {
        let mut props = body::Props::new();
        for (f, name) in fields.iter().zip(names.iter().skip(1)) {
            let Some(v) = self.eval(&f.value, env) else {
                continue;
            };
            let v = match (f.noise, v.as_f64()) {
                (Some(sd), Some(x)) if sd > 0.0 => {
                    let mut y = x + sd * gaussian(&mut self.rng);
                    if let Some((lo, hi)) = f.range {
                        y = y.clamp(lo, hi);
                    }
                    Val::Float(y)
                }
                _ => v,
            };
            if let Some(o) = to_observed(&v) {
                props.insert(name.clone(), o);
            }
        }
        Observation {
            sensor: names
                .first()
                .cloned()
                .unwrap_or_else(|| body::Name::from("")),
            body,
            props,
        }
    }
}

/// A sensor's name, then its fields' names, as observations carry them.
fn sensor_names(sensor: &str, fields: &[FieldDef]) -> Vec<body::Name> {
    std::iter::once(sensor)
        .chain(fields.iter().map(|f| f.name.as_str()))
        .map(body::Name::from)
        .collect()
}

/// The kind of entity an expression refers to, given the kinds of the binder slots.
type KindOf<'a> = dyn Fn(&Expr, &[Option<EntityKind>]) -> Option<EntityKind> + 'a;

/// (kind, property) for every property the rules and sensors read or set on an entity of
/// that kind (through a binder, or by naming the entity).
fn used_properties(model: &WorldModel) -> std::collections::BTreeSet<(EntityKind, String)> {
    let mut out = std::collections::BTreeSet::new();
    let named = |n: &str| {
        model
            .entities
            .iter()
            .find(|e| e.name == n)
            .map(|e| e.kind)
            .unwrap_or(EntityKind::Object)
    };
    let kind_of = |e: &Expr, slots: &[Option<EntityKind>]| match &e.kind {
        ExprKind::Var(s) => slots.get(*s).copied().flatten(),
        ExprKind::Entity(n) => Some(named(n)),
        _ => None,
    };
    fn walk(
        e: &Expr,
        slots: &[Option<EntityKind>],
        kind_of: &KindOf,
        out: &mut std::collections::BTreeSet<(EntityKind, String)>,
    ) {
        match &e.kind {
            ExprKind::Prop(b, p) => {
                if let Some(k) = kind_of(b, slots) {
                    out.insert((k, p.clone()));
                }
                walk(b, slots, kind_of, out);
            }
            ExprKind::PosX(a) | ExprKind::PosY(a) | ExprKind::Not(a) | ExprKind::Neg(a) => {
                walk(a, slots, kind_of, out)
            }
            ExprKind::MakePos(a, b) | ExprKind::Binary(_, a, b) => {
                walk(a, slots, kind_of, out);
                walk(b, slots, kind_of, out);
            }
            ExprKind::Call(_, args) => args.iter().for_each(|a| walk(a, slots, kind_of, out)),
            _ => {}
        }
    }
    // Each condition with what is computed under it: a rule's effects, a sensor's fields.
    let scopes = model
        .rules
        .iter()
        .map(|r| (&r.cond, &r.effects[..], &[][..]))
        .chain(
            model
                .sensors
                .iter()
                .map(|s| (&s.cond, &[][..], &s.fields[..])),
        );
    for (cond, effects, fields) in scopes {
        let mut slots = vec![None; cond.slots];
        for c in &cond.clauses {
            match c {
                Clause::Bind { kind, slot, .. } | Clause::Absent { kind, slot, .. } => {
                    if let Some(x) = slots.get_mut(*slot) {
                        *x = Some(*kind);
                    }
                }
                Clause::Test(_) => {}
            }
        }
        let mut exprs: Vec<&Expr> = Vec::new();
        for c in &cond.clauses {
            match c {
                Clause::Bind { at, .. } => exprs.extend(at.iter()),
                Clause::Absent { at, filter, .. } => {
                    exprs.extend(at.iter());
                    exprs.extend(filter.iter());
                }
                Clause::Test(e) => exprs.push(e),
            }
        }
        exprs.extend(fields.iter().map(|f| &f.value));
        for e in effects {
            match e {
                Effect::Set {
                    target,
                    prop,
                    value,
                    ..
                } => {
                    if let Some(k) = kind_of(target, &slots) {
                        out.insert((k, prop.clone()));
                    }
                    exprs.push(value);
                }
                Effect::Emit { fields, .. } => exprs.extend(fields.iter().map(|f| &f.value)),
                Effect::Remove { .. } => {}
            }
        }
        for e in exprs {
            walk(e, &slots, &kind_of, &mut out);
        }
    }
    out
}

/// The binder slots and parameters of one match.
#[derive(Clone, Debug)]
struct Env {
    slots: Vec<Option<usize>>,
    params: Vec<body::Value>,
}

/// A standard normal sample (Box–Muller) from the seeded generator.
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    use rand::RngExt;
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn model_value(v: &body::Value) -> Val {
    match v {
        body::Value::Bool(b) => Val::Bool(*b),
        body::Value::Int(i) => Val::Int(*i),
        body::Value::Float(f) => Val::Float(*f),
        body::Value::Sym(s) => Val::Symbol(s.to_string()),
    }
}

/// A model value as an observed property (positions and entities are not observable).
pub fn to_observed(v: &Val) -> Option<body::Value> {
    Some(match v {
        Val::Bool(b) => body::Value::Bool(*b),
        Val::Int(i) => body::Value::Int(*i),
        Val::Float(f) => body::Value::Float(*f),
        Val::Symbol(s) => body::Value::Sym(body::Name::from(s.as_str())),
        _ => return None,
    })
}

fn json(v: &Val) -> serde_json::Value {
    match v {
        Val::Bool(b) => serde_json::Value::Bool(*b),
        Val::Int(i) => serde_json::Value::from(*i),
        Val::Float(f) => serde_json::Number::from_f64(*f)
            .map(serde_json::Value::Number)
            .unwrap_or(serde_json::Value::Null),
        Val::Symbol(s) => serde_json::Value::String(s.clone()),
        Val::Position(x, y) => serde_json::json!([x, y]),
        Val::Entity(i) => serde_json::Value::from(*i),
    }
}

/// Evaluate the operators of an expression; `sub` evaluates the operands.
fn pure(e: &Expr, sub: &dyn Fn(&Expr) -> Option<Val>) -> Option<Val> {
    Some(match &e.kind {
        ExprKind::Lit(v) => v.clone(),
        ExprKind::Not(a) => match sub(a)? {
            Val::Bool(b) => Val::Bool(!b),
            _ => return None,
        },
        ExprKind::Neg(a) => match sub(a)? {
            Val::Int(i) => Val::Int(i.checked_neg()?),
            Val::Float(f) => Val::Float(-f),
            _ => return None,
        },
        ExprKind::Binary(op, a, b) => {
            let x = sub(a)?;
            if *op == BinOp::And {
                return Some(Val::Bool(
                    matches!(x, Val::Bool(true)) && matches!(sub(b)?, Val::Bool(true)),
                ));
            }
            if *op == BinOp::Or {
                return Some(Val::Bool(
                    matches!(x, Val::Bool(true)) || matches!(sub(b)?, Val::Bool(true)),
                ));
            }
            let y = sub(b)?;
            match op {
                BinOp::Eq | BinOp::Ne => {
                    let eq = match (x.as_f64(), y.as_f64()) {
                        (Some(p), Some(q)) => p == q,
                        _ => x == y,
                    };
                    Val::Bool(eq == (*op == BinOp::Eq))
                }
                BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
                    let (p, q) = (x.as_f64()?, y.as_f64()?);
                    Val::Bool(match op {
                        BinOp::Lt => p < q,
                        BinOp::Le => p <= q,
                        BinOp::Gt => p > q,
                        _ => p >= q,
                    })
                }
                _ => match (&x, &y) {
                    (Val::Int(p), Val::Int(q)) if *op != BinOp::Div => Val::Int(match op {
                        BinOp::Add => p.checked_add(*q)?,
                        BinOp::Sub => p.checked_sub(*q)?,
                        _ => p.checked_mul(*q)?,
                    }),
                    _ => {
                        let (p, q) = (x.as_f64()?, y.as_f64()?);
                        let r = match op {
                            BinOp::Add => p + q,
                            BinOp::Sub => p - q,
                            BinOp::Mul => p * q,
                            _ => p / q,
                        };
                        if !r.is_finite() {
                            return None;
                        }
                        Val::Float(r)
                    }
                },
            }
        }
        ExprKind::Call(f, args) => {
            let vs: Option<Vec<Val>> = args.iter().map(sub).collect();
            let vs = vs?;
            match f {
                Func::Round => {
                    let x = vs.first()?.as_f64()?.round();
                    if x.abs() > 9.0e15 {
                        return None;
                    }
                    Val::Int(x as i64)
                }
                Func::Abs => match vs.first()? {
                    Val::Int(i) => Val::Int(i.checked_abs()?),
                    v => Val::Float(v.as_f64()?.abs()),
                },
                Func::Min | Func::Max => {
                    let (a, b) = (vs.first()?, vs.get(1)?);
                    let pick_a = if *f == Func::Min {
                        a.as_f64()? <= b.as_f64()?
                    } else {
                        a.as_f64()? >= b.as_f64()?
                    };
                    if matches!((a, b), (Val::Int(_), Val::Int(_))) {
                        if pick_a { a.clone() } else { b.clone() }
                    } else {
                        Val::Float(if pick_a { a.as_f64()? } else { b.as_f64()? })
                    }
                }
                Func::Gone => return None,
            }
        }
        _ => return None,
    })
}

/// Evaluate an expression of parameters only (bootstrap arguments, hardware command holes).
pub fn eval_param_expr(e: &Expr, params: &[body::Value]) -> Option<Val> {
    match &e.kind {
        ExprKind::Param(i) => Some(model_value(params.get(*i)?)),
        ExprKind::Var(_) | ExprKind::Entity(_) | ExprKind::Prop(..) => None,
        ExprKind::PosX(_) | ExprKind::PosY(_) | ExprKind::MakePos(..) => None,
        _ => pure(e, &|x| eval_param_expr(x, params)),
    }
}

/// A pending change of one step, with the rule that asked for it.
struct Change {
    entity: usize,
    prop: String,
    value: Val,
    rule: String,
    span: Span,
}

impl World {
    /// Run one checked call: match the rules, detect conflicts, apply.
    fn step(&mut self, call: &ActionCall) -> Result<Outcome, WorldError> {
        let mut sets: Vec<Change> = Vec::new();
        // The first effect that would leave the grid: the whole action is then blocked.
        let mut blocked: Option<Box<Problem>> = None;
        // (entity, property) → the first change of it: every later one agrees with it.
        let mut first_set: HashMap<(usize, String), usize> = HashMap::new();
        let mut removes: Vec<usize> = Vec::new();
        let mut emits: Vec<(String, Vec<FieldDef>, Env)> = Vec::new();
        let mut failure: Option<WorldError> = None;
        for r in self.model.rules.iter().filter(|r| r.action == call.name) {
            let mut found: Vec<Env> = Vec::new();
            self.matches(&r.cond, &call.args, &mut |env| {
                found.push(env.clone());
                true
            });
            for env in found {
                for e in &r.effects {
                    match e {
                        Effect::Set {
                            target,
                            prop,
                            value,
                            span,
                        } => {
                            let (Some(Val::Entity(t)), Some(v)) =
                                (self.eval(target, &env), self.eval(value, &env))
                            else {
                                failure.get_or_insert_with(|| Box::new(Problem::at("dps::world::eval", format!("rule `{}` could not compute its effect", r.name), *span, "this effect").help("an arithmetic overflow or a division by zero; check the rule")
                                        .resolve(&self.sources)));
                                continue;
                            };
                            let v = coerce(v, self.model.properties.get(prop).map(|p| p.ty));
                            if blocked.is_none()
                                && let Some(b) =
                                    self.off_grid(&v, t, &r.name, &call.to_string(), *span)
                            {
                                blocked = Some(b);
                            }
                            if let Some(err) = self.check_value(prop, &v, t, &r.name, *span) {
                                failure.get_or_insert(err);
                                continue;
                            }
                            if let Some(prev) = first_set
                                .get(&(t, prop.clone()))
                                .map(|&i| &sets[i])
                                .filter(|c| c.value != v)
                            {
                                let ename = &self.entities[t].def.name;
                                let p = Problem::at(
                                    "dps::world::rule_conflict",
                                    format!(
                                        "rule `{}` sets `{ename}.{prop}` to `{v}`, but rule `{}` sets it to `{}` in the same step",
                                        r.name, prev.rule, prev.value
                                    ),
                                    *span,
                                    format!("sets it to `{v}`"),
                                )
                                .label(prev.span, format!("sets it to `{}`", prev.value))
                                .help("make the rules' conditions exclude each other, so that at most one of them fires")
                                .resolve(&self.sources);
                                failure.get_or_insert(Box::new(p));
                                continue;
                            }
                            first_set.entry((t, prop.clone())).or_insert(sets.len());
                            sets.push(Change {
                                entity: t,
                                prop: prop.clone(),
                                value: v,
                                rule: r.name.clone(),
                                span: *span,
                            });
                        }
                        Effect::Remove { target, .. } => {
                            if let Some(Val::Entity(t)) = self.eval(target, &env) {
                                removes.push(t);
                            }
                        }
                        Effect::Emit { sensor, fields, .. } => {
                            emits.push((sensor.clone(), fields.clone(), env.clone()))
                        }
                    }
                }
            }
        }
        if let Some(f) = failure {
            return Err(f);
        }
        self.emitted.clear();
        if let Some(b) = blocked {
            return Ok(Outcome::Blocked(b));
        }
        // Emitted observations report the world as the rules saw it: before the step.
        for (sensor, fields, env) in emits {
            let o = self.observe(&sensor_names(&sensor, &fields), false, &fields, &env);
            self.emitted.push(o);
        }
        self.clock += 1;
        for c in sets {
            let e = &mut self.entities[c.entity];
            if c.prop == "at" && e.props.get("at") != Some(&c.value) {
                e.arrived = self.clock;
            }
            e.props.insert(c.prop, c.value);
        }
        for t in removes {
            self.entities[t].present = false;
        }
        self.reindex();
        Ok(Outcome::Done)
    }

    /// A position off the grid blocks the action (`dps::world::blocked`): what a push against
    /// the edge of the table does.
    fn off_grid(
        &self,
        v: &Val,
        entity: usize,
        rule: &str,
        action: &str,
        span: Span,
    ) -> Option<Box<Problem>> {
        let Val::Position(x, y) = v else {
            return None;
        };
        if (0..self.model.width).contains(x) && (0..self.model.height).contains(y) {
            return None;
        }
        let name = &self.entities[entity].def.name;
        Some(Box::new(
            Problem::at(
                "dps::world::blocked",
                format!(
                    "`{action}` is blocked: rule `{rule}` would move `{name}` to `({x}, {y})`, outside the {} x {} grid",
                    self.model.width, self.model.height
                ),
                span,
                "this effect",
            )
            .help("nothing changed; the agent perceives the world as it was. To avoid the attempt, guard the rule with `inside(x, y)`")
            .resolve(&self.sources),
        ))
    }

    /// A number a rule is about to set must fit the property's range.
    fn check_value(
        &self,
        prop: &str,
        v: &Val,
        entity: usize,
        rule: &str,
        span: Span,
    ) -> Option<WorldError> {
        let name = &self.entities[entity].def.name;
        if let (Some((lo, hi)), Some(x)) = (
            self.model.properties.get(prop).and_then(|p| p.range),
            v.as_f64(),
        ) && (x < lo || x > hi)
        {
            return Some(Box::new(
                Problem::at(
                    "dps::world::range",
                    format!("rule `{rule}` sets `{name}.{prop}` to `{x}`, outside {lo}..{hi}"),
                    span,
                    "this effect",
                )
                .help(format!("`{prop}` goes from {lo} to {hi}"))
                .resolve(&self.sources),
            ));
        }
        None
    }
}

fn coerce(v: Val, ty: Option<crate::model::Ty>) -> Val {
    match (v, ty) {
        (Val::Int(i), Some(crate::model::Ty::Float)) => Val::Float(i as f64),
        (v, _) => v,
    }
}

impl World {
    /// Is this call one the world can do (known action, right arity, arguments in range)?
    pub fn check_call(&self, call: &ActionCall) -> Result<(), Problem> {
        check_call(&self.spec, call)
    }

    /// Parse an action written by hand (`reach 2 2`) and check it against this world.
    pub fn parse_action(&self, text: &str) -> Result<ActionCall, Problem> {
        parse_action(&self.spec, text)
    }

    /// Carry out one action, with the world's own diagnostic on failure (what `dps simulate`
    /// prints); [`Body::act`] wraps the same in a [`BodyError`].
    pub fn perform(&mut self, call: &ActionCall) -> Result<Outcome, WorldError> {
        check_call(&self.spec, call).map_err(Box::new)?;
        self.step(call)
    }
}

impl Body for World {
    fn spec(&self) -> &BodySpec {
        &self.spec
    }

    fn perceive(&mut self) -> Result<Vec<Observation>, BodyError> {
        let mut out = Vec::new();
        // Taken out for the loop so that noise can draw from the generator; put back below.
        let sensors = std::mem::take(&mut self.model.sensors);
        for s in &sensors {
            let mut envs = Vec::new();
            self.matches(&s.cond, &[], &mut |env| {
                envs.push(env.clone());
                true
            });
            // The sensor's and its fields' names, interned once for all its observations.
            let names = sensor_names(&s.name, &s.fields);
            for env in envs {
                out.push(self.observe(&names, s.body, &s.fields, &env));
            }
        }
        self.model.sensors = sensors;
        out.append(&mut self.emitted);
        Ok(out)
    }

    fn act(&mut self, call: &ActionCall) -> Result<Performed, BodyError> {
        if let Err(p) = check_call(&self.spec, call) {
            return Err(
                BodyError::new(p.message.clone()).with_help(p.help.clone().unwrap_or_default())
            );
        }
        let outcome = self.step(call).map_err(|p| {
            BodyError::from_diagnostic(format!("the world could not carry out `{call}`"), *p)
        })?;
        Ok(match outcome {
            Outcome::Done => Performed::Done,
            Outcome::Blocked(p) => Performed::Refused(p.message),
        })
    }
}
