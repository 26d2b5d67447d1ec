//! The checked model: what a scenario means once names, types and ranges are checked.
//!
//! Nothing here can refer to a name that does not exist or hold a value of the wrong type:
//! the checker (`check.rs`) builds these only from problem-free input, so the world
//! (`crate::world`) evaluates them without checking again.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::syntax::Span;

/// The type of a property, parameter or expression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Ty {
    Symbol,
    Int,
    Float,
    Bool,
    /// A grid cell `(x, y)`.
    Position,
    /// An entity (what a binder such as `object o` stands for).
    Entity,
}

impl fmt::Display for Ty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Worded so that "a {ty}" reads right in every message.
        f.write_str(match self {
            Ty::Symbol => "symbol",
            Ty::Int => "whole number",
            Ty::Float => "number",
            Ty::Bool => "bool",
            Ty::Position => "position",
            Ty::Entity => "reference to an entity",
        })
    }
}

/// A value in the world: a property value, or what an expression evaluates to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Val {
    Symbol(String),
    Int(i64),
    Float(f64),
    Bool(bool),
    Position(i64, i64),
    /// An entity, by its index in the world.
    Entity(usize),
}

impl Val {
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Val::Int(i) => Some(*i as f64),
            Val::Float(f) => Some(*f),
            _ => None,
        }
    }
    pub fn ty(&self) -> Ty {
        match self {
            Val::Symbol(_) => Ty::Symbol,
            Val::Int(_) => Ty::Int,
            Val::Float(_) => Ty::Float,
            Val::Bool(_) => Ty::Bool,
            Val::Position(..) => Ty::Position,
            Val::Entity(_) => Ty::Entity,
        }
    }
}

impl fmt::Display for Val {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Val::Symbol(s) => f.write_str(s),
            Val::Int(i) => write!(f, "{i}"),
            Val::Float(x) => write!(f, "{x:?}"),
            Val::Bool(b) => write!(f, "{b}"),
            Val::Position(x, y) => write!(f, "({x}, {y})"),
            Val::Entity(e) => write!(f, "entity #{e}"),
        }
    }
}

/// A declared property: its type, the range of a number, and the value an entity gets when it
/// does not say.
#[derive(Clone, Debug, PartialEq)]
pub struct PropertyDef {
    pub name: String,
    pub ty: Ty,
    pub range: Option<(f64, f64)>,
    pub default: Option<Val>,
    pub span: Span,
}

/// `body` (the agent's own hand: reported with `body: true`) or `object`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum EntityKind {
    Body,
    Object,
}

/// An entity as declared: every declared property has a value (defaults filled in); `at`
/// is always present and inside the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct EntityDef {
    pub name: String,
    pub kind: EntityKind,
    pub props: BTreeMap<String, Val>,
    /// The properties its declaration gives (the others have their defaults), so that
    /// `dps simulate` shows what the entity has, not every property of the scenario.
    pub given: Vec<String>,
    pub span: Span,
}

/// A built-in function of expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// `gone(name)`: the entity was removed (or has not been added yet).
    Gone,
    Round,
    Abs,
    Min,
    Max,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Or,
    And,
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Add,
    Sub,
    Mul,
    Div,
}

/// A checked expression; `ty` is its type.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub ty: Ty,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Lit(Val),
    /// The entity bound to binder slot `n` of the condition.
    Var(usize),
    /// Action parameter `n` (rules), or generator variable `n` (bootstrap).
    Param(usize),
    /// A named entity (`gone(cube)`, `cube.at`).
    Entity(String),
    /// A property of an entity.
    Prop(Box<Expr>, String),
    /// `p.x` / `p.y` of a position.
    PosX(Box<Expr>),
    PosY(Box<Expr>),
    /// `(x, y)`.
    MakePos(Box<Expr>, Box<Expr>),
    Not(Box<Expr>),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
}

/// One clause of a checked condition.
#[derive(Clone, Debug, PartialEq)]
pub enum Clause {
    /// Bind slot `slot` to each present entity of `kind` (at `at`, if given); with `top`,
    /// only to the last one to arrive at that cell.
    Bind {
        top: bool,
        kind: EntityKind,
        slot: usize,
        at: Option<Expr>,
    },
    /// No present entity of `kind` (at `at`) satisfies `filter` (with the entity in `slot`).
    Absent {
        kind: EntityKind,
        slot: usize,
        at: Option<Expr>,
        filter: Option<Expr>,
    },
    Test(Expr),
}

/// A condition: the clauses in order, and how many binder slots they use.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Condition {
    pub clauses: Vec<Clause>,
    pub slots: usize,
    pub span: Span,
}

/// One reported property of a sensor (or of an emitted observation).
#[derive(Clone, Debug, PartialEq)]
pub struct FieldDef {
    pub name: String,
    pub value: Expr,
    /// The numeric range the agent is told (`in a..b`, or the property's own range).
    pub range: Option<(f64, f64)>,
    /// Standard deviation of seeded Gaussian noise added to the value (numbers only).
    pub noise: Option<f64>,
}

/// A sensor: one observation per match of its condition, reporting its fields.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorDef {
    pub name: String,
    /// True when every binder is a `body`: the observation reports the agent itself.
    pub body: bool,
    pub cond: Condition,
    pub fields: Vec<FieldDef>,
    pub span: Span,
}

/// What a rule does when it fires.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    Set {
        target: Expr,
        prop: String,
        value: Expr,
        span: Span,
    },
    Remove {
        target: Expr,
        span: Span,
    },
    Emit {
        sensor: String,
        fields: Vec<FieldDef>,
        span: Span,
    },
}

/// `rule name: on action when cond => effects`.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleDef {
    pub name: String,
    pub action: String,
    pub cond: Condition,
    pub effects: Vec<Effect>,
    pub span: Span,
}

/// A declared action (its parameters are the rule's `Param` slots, in order).
#[derive(Clone, Debug, PartialEq)]
pub struct ActionDef {
    pub spec: crate::body::ActionSpec,
    pub span: Span,
}

/// The world part of a scenario: grid, properties, entities, sensors, actions and rules.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldModel {
    pub width: i64,
    pub height: i64,
    pub properties: BTreeMap<String, PropertyDef>,
    /// The initial entities, in declaration order.
    pub entities: Vec<EntityDef>,
    pub sensors: Vec<SensorDef>,
    pub actions: Vec<ActionDef>,
    /// In firing order: import order, then file order.
    pub rules: Vec<RuleDef>,
}

impl WorldModel {
    pub fn action(&self, name: &str) -> Option<&ActionDef> {
        self.actions.iter().find(|a| a.spec.name == name)
    }
}

/// What a stage does to the world, at its start or after each execution.
#[derive(Clone, Debug, PartialEq)]
pub enum StageOp {
    /// Every entity back to its initial state (removed ones return, added ones leave); the
    /// agent's memory is not the world's and stays.
    ResetWorld,
    /// One entity back to its initial state (e.g. the hand to its start, open).
    ResetEntity(String),
    /// Put a new object in the world.
    Add(EntityDef),
    /// Take an entity out of the world.
    Remove(String),
}

/// One stage of the experiment.
///
/// A stage runs `on_start`, then executions until `until` holds (checked before each
/// execution) or `limit` executions have run; after each execution it runs `after_each`.
/// A top-level `reset` between stages is the `ResetWorld` op at the start of the next stage.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage {
    pub name: String,
    pub on_start: Vec<StageOp>,
    pub after_each: Vec<StageOp>,
    pub limit: Option<u32>,
    pub until: Option<Condition>,
    /// `goal …`: the agent plans over what it learned to make this hold; the stage also ends
    /// when it holds (docs/model.md, "Goals and plans").
    pub goal: Option<Condition>,
    pub span: Span,
}
