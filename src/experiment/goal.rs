//! Reading a stage's goal in the agent's predictions (docs/model.md, "Goals and plans").
//!
//! A goal is a condition on the world (`gone(cube)`), but the agent plans over what it
//! predicts it will *perceive*. A [`GoalReader`] carries a predicted perception back into the
//! world's terms through the sensors that report one entity each (a sensor `for object o` or
//! `for body b` with no other clause): each such entity is matched to the predicted
//! observation with its unchanging properties (those no rule sets: `colour`, `shape`), takes
//! the changing ones from it (`at` from `x`/`y`, `grip`), and is gone when no observation of
//! such a sensor is its. Properties no such sensor reports keep their present values. The goal
//! is then evaluated by the world engine on that world, exactly as `until` is.

use std::collections::{BTreeMap, BTreeSet};

use crate::body::{Observation, Value};
use crate::model::{Clause, Condition, Effect, EntityDef, EntityKind, ExprKind, StageOp, Val};
use crate::world::World;

/// What one observed property of a one-entity sensor reads of its entity.
#[derive(Clone, Debug)]
enum Read {
    /// `o.colour`
    Prop(String),
    /// `o.at.x`
    X(String),
    /// `o.at.y`
    Y(String),
}

impl Read {
    fn prop(&self) -> &str {
        match self {
            Read::Prop(p) | Read::X(p) | Read::Y(p) => p,
        }
    }
}

/// A sensor that reports one observation per entity of a kind, and what its fields read.
#[derive(Clone, Debug)]
struct OneEntitySensor {
    name: String,
    kind: EntityKind,
    fields: Vec<(String, Read)>,
}

/// A goal and a snapshot of the world it is read against.
#[derive(Clone)]
pub struct GoalReader {
    world: World,
    goal: Condition,
    sensors: Vec<OneEntitySensor>,
    /// Properties some rule sets: they may differ in a prediction, so they identify nothing.
    changing: BTreeSet<String>,
}

impl GoalReader {
    /// Read `goal` against `world` as it is now.
    pub fn new(world: &World, goal: &Condition) -> GoalReader {
        let model = world.model();
        let mut changing: BTreeSet<String> = BTreeSet::new();
        for r in &model.rules {
            for e in &r.effects {
                if let Effect::Set { prop, .. } = e {
                    changing.insert(prop.clone());
                }
            }
        }
        let sensors = model
            .sensors
            .iter()
            .filter_map(|s| {
                let [
                    Clause::Bind {
                        top: false,
                        kind,
                        slot: 0,
                        at: None,
                    },
                ] = s.cond.clauses.as_slice()
                else {
                    return None;
                };
                let fields = s
                    .fields
                    .iter()
                    .filter(|f| f.noise.is_none())
                    .filter_map(|f| Some((f.name.clone(), read_of(&f.value.kind)?)))
                    .collect();
                Some(OneEntitySensor {
                    name: s.name.clone(),
                    kind: *kind,
                    fields,
                })
            })
            .collect();
        GoalReader {
            world: world.clone(),
            goal: goal.clone(),
            sensors,
            changing,
        }
    }

    /// Whether the goal holds now, in the world itself.
    pub fn holds_now(&self) -> bool {
        self.world.holds(&self.goal)
    }

    /// Whether the goal holds in the world the predicted perception describes.
    pub fn holds_in(&self, predicted: &[Observation]) -> bool {
        self.world_of(predicted).holds(&self.goal)
    }

    /// The entities of the world the predicted perception describes (as in traces).
    pub fn state_of(
        &self,
        predicted: &[Observation],
    ) -> BTreeMap<String, BTreeMap<String, serde_json::Value>> {
        self.world_of(predicted).state()
    }

    fn world_of(&self, predicted: &[Observation]) -> World {
        let mut w = self.world.clone();
        let state = self.world.state();
        let defs: BTreeMap<&str, &EntityDef> = self
            .world
            .model()
            .entities
            .iter()
            .map(|e| (e.name.as_str(), e))
            .collect();
        let mut ops: Vec<StageOp> = Vec::new();
        let mut props: BTreeMap<String, BTreeMap<String, Val>> = BTreeMap::new();
        let mut kinds: BTreeMap<String, EntityKind> = BTreeMap::new();
        for (name, p) in &state {
            let kind = defs
                .get(name.as_str())
                .map_or(EntityKind::Object, |d| d.kind);
            kinds.insert(name.clone(), kind);
            props.insert(
                name.clone(),
                p.iter()
                    .filter_map(|(k, v)| Some((k.clone(), val_of(v)?)))
                    .collect(),
            );
        }
        let mut gone: BTreeSet<String> = BTreeSet::new();
        for s in &self.sensors {
            let body = s.kind == EntityKind::Body;
            let seen: Vec<&Observation> = predicted
                .iter()
                .filter(|o| o.sensor == s.name && o.body == body)
                .collect();
            let mut used = vec![false; seen.len()];
            // Entities in the world's order (the order sensors report them in).
            let order: Vec<&str> = self
                .world
                .model()
                .entities
                .iter()
                .map(|e| e.name.as_str())
                .filter(|n| state.contains_key(*n))
                .chain(
                    state
                        .keys()
                        .map(|k| k.as_str())
                        .filter(|k| !defs.contains_key(k)),
                )
                .collect();
            for name in order {
                if kinds.get(name) != Some(&s.kind) {
                    continue;
                }
                let Some(p) = props.get_mut(name) else {
                    continue;
                };
                // Its unchanging properties pick its observation.
                let mine = (0..seen.len()).find(|&i| {
                    !used[i]
                        && s.fields.iter().all(|(field, read)| {
                            if self.changing.contains(read.prop()) {
                                return true;
                            }
                            match (read_value(p, read), seen[i].props.get(field.as_str())) {
                                (Some(want), Some(got)) => same(&want, got),
                                _ => false,
                            }
                        })
                });
                let Some(i) = mine else {
                    gone.insert(name.to_string());
                    continue;
                };
                used[i] = true;
                for (field, read) in &s.fields {
                    if let Some(v) = seen[i].props.get(field.as_str()) {
                        write_value(p, read, v);
                    }
                }
            }
        }
        for (name, p) in props {
            if gone.contains(&name) {
                ops.push(StageOp::Remove(name));
                continue;
            }
            let Some(def) = defs.get(name.as_str()) else {
                continue;
            };
            let mut d = (*def).clone();
            d.props = p;
            ops.push(StageOp::Add(d));
        }
        for op in &ops {
            // Only known entities are changed: these operations cannot fail.
            let _ = w.apply(op);
        }
        w
    }
}

/// What a sensor field reads of the entity in slot 0, when it reads it directly.
fn read_of(e: &ExprKind) -> Option<Read> {
    match e {
        ExprKind::Prop(a, p) if matches!(a.kind, ExprKind::Var(0)) => Some(Read::Prop(p.clone())),
        ExprKind::PosX(a) => match &a.kind {
            ExprKind::Prop(b, p) if matches!(b.kind, ExprKind::Var(0)) => Some(Read::X(p.clone())),
            _ => None,
        },
        ExprKind::PosY(a) => match &a.kind {
            ExprKind::Prop(b, p) if matches!(b.kind, ExprKind::Var(0)) => Some(Read::Y(p.clone())),
            _ => None,
        },
        _ => None,
    }
}

fn read_value(props: &BTreeMap<String, Val>, read: &Read) -> Option<Value> {
    match (read, props.get(read.prop())?) {
        (Read::X(_), Val::Position(x, _)) => Some(Value::Int(*x)),
        (Read::Y(_), Val::Position(_, y)) => Some(Value::Int(*y)),
        (Read::Prop(_), v) => crate::world::to_observed(v),
        _ => None,
    }
}

fn write_value(props: &mut BTreeMap<String, Val>, read: &Read, v: &Value) {
    let entry = props.get(read.prop()).cloned();
    let new = match (read, entry, v) {
        (Read::X(_), Some(Val::Position(_, y)), Value::Int(x)) => Val::Position(*x, y),
        (Read::Y(_), Some(Val::Position(x, _)), Value::Int(y)) => Val::Position(x, *y),
        (Read::Prop(_), Some(Val::Float(_)), v) => match v.as_f64() {
            Some(f) => Val::Float(f),
            None => return,
        },
        (Read::Prop(_), _, Value::Int(i)) => Val::Int(*i),
        (Read::Prop(_), _, Value::Float(f)) => Val::Float(*f),
        (Read::Prop(_), _, Value::Bool(b)) => Val::Bool(*b),
        (Read::Prop(_), _, Value::Sym(s)) => Val::Symbol(s.to_string()),
        _ => return,
    };
    props.insert(read.prop().to_string(), new);
}

fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Sym(x), Value::Sym(y)) => x == y,
        (Value::Bool(x), Value::Bool(y)) => x == y,
        _ => match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => x == y,
            _ => false,
        },
    }
}

/// A trace value back as a model value (positions are `[x, y]`).
fn val_of(v: &serde_json::Value) -> Option<Val> {
    Some(match v {
        serde_json::Value::Bool(b) => Val::Bool(*b),
        serde_json::Value::Number(n) if n.is_i64() => Val::Int(n.as_i64()?),
        serde_json::Value::Number(n) => Val::Float(n.as_f64()?),
        serde_json::Value::String(s) => Val::Symbol(s.clone()),
        serde_json::Value::Array(a) if a.len() == 2 => {
            Val::Position(a[0].as_i64()?, a[1].as_i64()?)
        }
        _ => return None,
    })
}
