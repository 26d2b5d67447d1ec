//! The AST of one `.dps` file: what the user wrote, with spans, before names are resolved.

use super::source::Span;

/// A name as written, with where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// One parsed file.
#[derive(Clone, Debug, Default)]
pub struct File {
    /// The `dps 1` header, if present.
    pub version: Option<(String, Span)>,
    pub items: Vec<Item>,
}

#[derive(Clone, Debug)]
pub enum Item {
    Use(Use),
    Grid(Grid),
    Property(PropertyDecl),
    Entity(EntityDecl),
    Sensor(SensorDecl),
    Action(ActionDecl),
    Rule(RuleDecl),
    Agent(AgentBlock),
    Experiment(ExperimentBlock),
    Hardware(HardwareBlock),
}

#[derive(Clone, Debug)]
pub enum UseTarget {
    /// `use std::grid`
    Std(String),
    /// `use "walls.dps"`, relative to the importing file.
    Path(String),
}

#[derive(Clone, Debug)]
pub struct Use {
    pub target: UseTarget,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct Grid {
    pub width: (String, Span),
    pub height: (String, Span),
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum TypeExpr {
    Symbol,
    Bool,
    Position,
    Int(Option<RangeLit>),
    Float(Option<RangeLit>),
    /// Action parameters only: an x coordinate of the grid.
    Column,
    /// Action parameters only: a y coordinate of the grid.
    Row,
    /// Action parameters only: one of these symbols.
    Choice(Vec<Ident>),
}

#[derive(Clone, Debug)]
pub struct RangeLit {
    pub min: (String, Span),
    pub max: (String, Span),
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct PropertyDecl {
    pub name: Ident,
    pub ty: TypeExpr,
    pub ty_span: Span,
    pub default: Option<Literal>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LiteralKind {
    Number(String),
    Bool(bool),
    Symbol(String),
    Position((String, Span), (String, Span)),
}

#[derive(Clone, Debug, PartialEq)]
pub struct Literal {
    pub kind: LiteralKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct PropInit {
    pub name: Ident,
    pub value: Literal,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntityKind {
    Body,
    Object,
}

#[derive(Clone, Debug)]
pub struct EntityDecl {
    pub kind: EntityKind,
    pub name: Ident,
    pub props: Vec<PropInit>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct SensorDecl {
    pub name: Ident,
    pub cond: Vec<Clause>,
    pub fields: Vec<Field>,
    pub span: Span,
}

/// `name: expr [in a..b] [noise s]`: one reported property.
#[derive(Clone, Debug)]
pub struct Field {
    pub name: Ident,
    pub value: Expr,
    pub range: Option<RangeLit>,
    pub noise: Option<(String, Span)>,
}

#[derive(Clone, Debug)]
pub struct Param {
    pub name: Ident,
    pub ty: TypeExpr,
    pub ty_span: Span,
}

#[derive(Clone, Debug)]
pub struct ActionDecl {
    pub name: Ident,
    pub params: Vec<Param>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct RuleDecl {
    pub name: Ident,
    pub action: Ident,
    pub cond: Vec<Clause>,
    pub effects: Vec<Effect>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum Effect {
    Set {
        target: Ident,
        prop: Ident,
        value: Expr,
        span: Span,
    },
    Remove {
        target: Ident,
        span: Span,
    },
    Emit {
        sensor: Ident,
        fields: Vec<Field>,
        span: Span,
    },
}

/// One clause of a condition.
#[derive(Clone, Debug)]
pub enum Clause {
    /// `[top] object o [at e]`: for every (or the topmost) entity of that kind.
    Bind {
        top: bool,
        kind: EntityKind,
        var: Ident,
        at: Option<Expr>,
        span: Span,
    },
    /// `no object o [at e] [where e]`: no such entity exists.
    Absent {
        kind: EntityKind,
        var: Ident,
        at: Option<Expr>,
        filter: Option<Expr>,
        span: Span,
    },
    Test(Expr),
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

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Or => "or",
            BinOp::And => "and",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }
}

#[derive(Clone, Debug)]
pub enum ExprKind {
    Number(String),
    Bool(bool),
    /// A bare name: a variable or parameter if one is in scope, else a symbol.
    Name(String),
    /// `e.prop` (`o.at.x` is two of them).
    Field(Box<Expr>, Ident),
    Call(Ident, Vec<Expr>),
    /// `grid`: the world's grid, whose `width` and `height` rules may read.
    Grid,
    Tuple(Vec<Expr>),
    Not(Box<Expr>),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
}

#[derive(Clone, Debug)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct AgentBlock {
    pub items: Vec<AgentItem>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum AgentItem {
    Weights(Vec<(Ident, (String, Span))>, Span),
    Excitation(Ident),
    /// `model { name: value, ... }`: switches of the readings (`docs/model.md`).
    Readings(Vec<(Ident, (String, Span))>),
    /// `adapt { novelty: decay 0.01 toward 0.2 }`: weights that change with experience.
    Adapt(Vec<AdaptDecl>),
    ChainLimit((String, Span)),
    MotorProgram {
        successes: (String, Span),
        percent: (String, Span),
        span: Span,
    },
    Tolerance {
        value: (String, Span),
        percent: bool,
    },
    Bootstrap(BootstrapDecl),
}

/// One rule of an `adapt { }` block, each word with its span (checked by `model`).
#[derive(Clone, Debug)]
pub struct AdaptDecl {
    pub weight: Ident,
    pub verb: Ident,
    pub rate: (String, Span),
    /// The word after `per`, if any.
    pub event: Option<Ident>,
    pub bound: Ident,
    pub limit: (String, Span),
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum Generator {
    Cell(Ident, Ident, Span),
    Range(Ident, RangeLit),
    /// `v in {a, b, c}`: the listed values, in order.
    Set(Ident, Vec<Literal>, Span),
}

#[derive(Clone, Debug)]
pub struct Pattern {
    pub sensor: Ident,
    pub fields: Vec<(Ident, Expr)>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct BootstrapDecl {
    pub action: Ident,
    pub args: Vec<Expr>,
    pub generators: Vec<Generator>,
    pub expect: Vec<Pattern>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub struct ExperimentBlock {
    pub entries: Vec<ExperimentEntry>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum ExperimentEntry {
    Stage(StageDecl),
    /// A `reset` between stages: the world returns to its initial state.
    Reset(Span),
}

#[derive(Clone, Debug)]
pub struct StageDecl {
    pub name: Ident,
    pub items: Vec<StageItem>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum StageItem {
    Run((String, Span), Span),
    AtMost((String, Span), Span),
    /// `until` a condition (binders allowed: `until no object o where o.held`).
    Until(Vec<Clause>, Span),
    /// `goal` a condition: the agent plans to make it hold (it also ends the stage).
    Goal(Vec<Clause>, Span),
    AfterEach(Vec<StageOpDecl>, Span),
    Op(StageOpDecl),
}

#[derive(Clone, Debug)]
pub enum StageOpDecl {
    Add(EntityDecl),
    Remove(Ident, Span),
    /// `reset` alone (the world) or `reset name` (one entity).
    Reset(Option<Ident>, Span),
}

#[derive(Clone, Debug)]
pub struct HardwareBlock {
    pub name: Ident,
    pub items: Vec<HwItem>,
    pub span: Span,
}

#[derive(Clone, Debug)]
pub enum HwItem {
    Port {
        role: Ident,
        port: (String, Span),
        span: Span,
    },
    Reply {
        kind: Ident,
        text: (String, Span),
        span: Span,
    },
    Timeout((String, Span), Span),
    Action {
        action: Ident,
        template: (String, Span),
        span: Span,
    },
    /// `home sends "…"`: the command that puts the robot in its start pose.
    Home((String, Span), Span),
    PerceiveRead((String, Span), Span),
    PerceiveSend((String, Span), Span),
    Observe {
        name: Ident,
        sensor: Ident,
        fields: Vec<HwField>,
        span: Span,
    },
}

#[derive(Clone, Debug)]
pub struct HwField {
    pub prop: Ident,
    pub source: Ident,
    pub from: Option<RangeLit>,
}
