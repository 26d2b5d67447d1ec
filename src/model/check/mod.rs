//! AST → checked model. Every problem is collected; nothing stops at the first.
//!
//! `mod.rs` checks the world's declarations (grid, properties, entities, actions, sensors,
//! rules) in dependency order; `expr.rs` checks conditions, expressions and effects;
//! `agent.rs`, `experiment.rs` and `hardware.rs` check the blocks of those names.

mod adapt;
mod agent;
mod experiment;
mod expr;
mod hardware;

use std::collections::BTreeMap;

use crate::agent::config::{AgentConfig, BootstrapSchema, ExcitationModel, Readings};
use crate::body::{self, ActionCall, ActionSpec, Observation, ParamKind, ParamSpec};
use crate::syntax::{FileId, Problem, Sources, Span, ast};

use super::hardware::*;
use super::types::*;

type Checked = (WorldModel, AgentConfig, Vec<Stage>, Vec<HardwareProfile>);

/// The closest of `names` to `name`, if one is close enough to be a typo.
pub fn closest<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    names
        .map(|n| (strsim::normalized_damerau_levenshtein(name, n), n))
        .filter(|(s, _)| *s >= 0.6)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n)| n)
}

fn did_you_mean<'a>(p: Problem, name: &str, names: impl Iterator<Item = &'a str>) -> Problem {
    match closest(name, names) {
        Some(s) => p.help(format!("did you mean `{s}`?")),
        None => p,
    }
}

/// The grid when no module declares one: the paper's 5 × 5.
const DEFAULT_GRID: (i64, i64) = (5, 5);
/// The largest grid side: the bootstrap expands one reach per cell.
const MAX_GRID_SIDE: i64 = 1000;

struct Checker<'a> {
    problems: Vec<Problem>,
    sources: &'a Sources,
    width: i64,
    height: i64,
    properties: BTreeMap<String, PropertyDef>,
    entity_names: BTreeMap<String, (EntityKind, Span)>,
}

/// Names in scope while checking an expression.
#[derive(Default, Clone)]
struct Scope {
    /// Binder variables: name → slot.
    vars: Vec<(String, usize, EntityKind)>,
    /// Action parameters or generator variables: name → (index, type).
    params: Vec<(String, Ty)>,
    slots: usize,
}

impl Scope {
    fn var(&self, n: &str) -> Option<usize> {
        self.vars
            .iter()
            .rev()
            .find(|(v, _, _)| v == n)
            .map(|(_, s, _)| *s)
    }
    fn param(&self, n: &str) -> Option<(usize, Ty)> {
        self.params
            .iter()
            .position(|(p, _)| p == n)
            .map(|i| (i, self.params[i].1))
    }
}

fn num(text: &str) -> Option<f64> {
    text.parse::<f64>().ok().filter(|f| f.is_finite())
}

pub fn check(files: &[(FileId, ast::File)], sources: &Sources) -> Result<Checked, Vec<Problem>> {
    let mut c = Checker {
        problems: Vec::new(),
        sources,
        width: DEFAULT_GRID.0,
        height: DEFAULT_GRID.1,
        properties: BTreeMap::new(),
        entity_names: BTreeMap::new(),
    };
    let items: Vec<&ast::Item> = files.iter().flat_map(|(_, f)| f.items.iter()).collect();

    // The grid first: positions everywhere are checked against it.
    let mut grid_span: Option<Span> = None;
    for it in &items {
        if let ast::Item::Grid(g) = it {
            if let Some(prev) = grid_span {
                c.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        "the grid is declared twice",
                        g.span,
                        "second grid",
                    )
                    .label(prev, "first grid")
                    .help("keep one `grid W x H`"),
                );
                continue;
            }
            grid_span = Some(g.span);
            let side = |c: &mut Checker, (t, s): &(String, Span)| -> i64 {
                match t.parse::<i64>() {
                    Ok(v) if (1..=MAX_GRID_SIDE).contains(&v) => v,
                    _ => {
                        c.problems.push(
                            Problem::at(
                                "dps::check::range",
                                format!("a grid side of `{t}` is not allowed"),
                                *s,
                                "grid side",
                            )
                            .help(format!(
                                "a grid side is a whole number from 1 to {MAX_GRID_SIDE}"
                            )),
                        );
                        1
                    }
                }
            };
            c.width = side(&mut c, &g.width);
            c.height = side(&mut c, &g.height);
        }
    }

    // Properties. `at` is built in.
    c.properties.insert(
        "at".into(),
        PropertyDef {
            name: "at".into(),
            ty: Ty::Position,
            range: None,
            default: None,
            span: Span::default(),
        },
    );
    for it in &items {
        if let ast::Item::Property(p) = it {
            c.property(p);
        }
    }

    // Entity names (world and stage adds) so that conditions can name them.
    let mut entities = Vec::new();
    for it in &items {
        if let ast::Item::Entity(e) = it
            && let Some(def) = c.entity(e, true)
        {
            entities.push(def);
        }
    }
    for it in &items {
        if let ast::Item::Experiment(x) = it {
            for en in &x.entries {
                if let ast::ExperimentEntry::Stage(s) = en {
                    for si in &s.items {
                        let ops: Vec<&ast::StageOpDecl> = match si {
                            ast::StageItem::Op(o) => vec![o],
                            ast::StageItem::AfterEach(os, _) => os.iter().collect(),
                            _ => vec![],
                        };
                        for o in ops {
                            if let ast::StageOpDecl::Add(e) = o
                                && !c.entity_names.contains_key(&e.name.name)
                            {
                                c.entity_names
                                    .insert(e.name.name.clone(), (EntityKind::Object, e.name.span));
                            }
                        }
                    }
                }
            }
        }
    }
    // A body declared with a bad property is still declared: only its own problem is reported.
    let declares_body = items
        .iter()
        .any(|it| matches!(it, ast::Item::Entity(e) if e.kind == ast::EntityKind::Body));
    if !declares_body && entities.iter().any(|e| e.kind == EntityKind::Object) {
        let span = entities.first().map(|e| e.span).unwrap_or_default();
        c.problems.push(
            Problem::at(
                "dps::check::no_body",
                "the world has objects but no body",
                span,
                "first object",
            )
            .help("declare the agent's hand, e.g. `body hand { at: (0, 0) }`"),
        );
    }

    // One body: rules bind `body b` and sensors report "the body", so a second one would move
    // and grip in lockstep with the first, and no observation could say whose it is.
    let bodies: Vec<&EntityDef> = entities
        .iter()
        .filter(|e| e.kind == EntityKind::Body)
        .collect();
    if let [first, rest @ ..] = bodies.as_slice() {
        for b in rest {
            let name_span = |e: &EntityDef| {
                c.entity_names
                    .get(&e.name)
                    .map(|(_, s)| *s)
                    .unwrap_or(e.span)
            };
            c.problems.push(
                Problem::at(
                    "dps::check::two_bodies",
                    format!(
                        "`{}` is a second body; the agent has one, `{}`",
                        b.name, first.name
                    ),
                    name_span(b),
                    "a second body",
                )
                .label(name_span(first), "the agent's body")
                .help(format!(
                    "rules such as std::grid's act on every `body b` at once and sensors cannot say whose body they report; declare `{}` as an `object`",
                    b.name
                )),
            );
        }
    }

    // Actions.
    let mut actions: Vec<ActionDef> = Vec::new();
    for it in &items {
        if let ast::Item::Action(a) = it {
            if let Some(prev) = actions.iter().find(|x| x.spec.name == a.name.name) {
                c.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("action `{}` is declared twice", a.name.name),
                        a.name.span,
                        "second declaration",
                    )
                    .label(prev.span, "first declaration")
                    .help("rename one of them or remove one"),
                );
                continue;
            }
            let mut params: Vec<ParamSpec> = Vec::new();
            for p in &a.params {
                if params.iter().any(|q| q.name == p.name.name) {
                    c.problems.push(
                        Problem::at(
                            "dps::check::duplicate",
                            format!("parameter `{}` is declared twice", p.name.name),
                            p.name.span,
                            "repeated",
                        )
                        .help("give each parameter its own name"),
                    );
                    continue;
                }
                if let Some(kind) = c.param_kind(&p.ty, p.ty_span) {
                    params.push(ParamSpec {
                        name: p.name.name.clone(),
                        kind,
                    });
                }
            }
            actions.push(ActionDef {
                spec: ActionSpec {
                    name: a.name.name.clone(),
                    params,
                },
                span: a.name.span,
            });
        }
    }

    // Sensors.
    let mut sensors: Vec<SensorDef> = Vec::new();
    for it in &items {
        if let ast::Item::Sensor(s) = it {
            if let Some(prev) = sensors.iter().find(|x| x.name == s.name.name) {
                c.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("sensor `{}` is declared twice", s.name.name),
                        s.name.span,
                        "second declaration",
                    )
                    .label(prev.span, "first declaration")
                    .help("rename one of them or remove one"),
                );
                continue;
            }
            let mut scope = Scope::default();
            let cond = c.condition(&s.cond, &mut scope, s.span);
            // An observation is of the body when it involves only bodies (proprioception);
            // one that involves an object (touch) is of the scene.
            let binders: Vec<ast::EntityKind> = s
                .cond
                .iter()
                .filter_map(|c| match c {
                    ast::Clause::Bind { kind, .. } => Some(*kind),
                    _ => None,
                })
                .collect();
            let body = match s.cond.first() {
                Some(ast::Clause::Bind { .. }) => {
                    binders.iter().all(|k| *k == ast::EntityKind::Body)
                }
                _ => {
                    c.problems.push(
                        Problem::at("dps::check::sensor_binder", format!("sensor `{}` does not say what it observes", s.name.name), s.name.span, "sensor")
                            .help("start its condition with a binder, e.g. `sensor visual for object o { … }`"),
                    );
                    false
                }
            };
            let fields = c.fields(&s.fields, &scope);
            sensors.push(SensorDef {
                name: s.name.name.clone(),
                body,
                cond,
                fields,
                span: s.name.span,
            });
        }
    }

    // Rules.
    let mut rules: Vec<RuleDef> = Vec::new();
    for it in &items {
        if let ast::Item::Rule(r) = it {
            if let Some(prev) = rules.iter().find(|x| x.name == r.name.name) {
                c.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("rule `{}` is declared twice", r.name.name),
                        r.name.span,
                        "second declaration",
                    )
                    .label(prev.span, "first declaration")
                    .help("give each rule its own name: diagnostics and traces name rules"),
                );
                continue;
            }
            let action = actions.iter().find(|a| a.spec.name == r.action.name);
            if action.is_none() {
                let p = Problem::at(
                    "dps::check::unknown_action",
                    format!("unknown action `{}`", r.action.name),
                    r.action.span,
                    "not declared",
                );
                let p = did_you_mean(
                    p,
                    &r.action.name,
                    actions.iter().map(|a| a.spec.name.as_str()),
                );
                c.problems
                    .push(p.help_or("declare it with `action name(…)`"));
                // The rest of the rule is still checked, without parameters.
            }
            let mut scope = Scope {
                params: action
                    .map(|a| {
                        a.spec
                            .params
                            .iter()
                            .map(|p| (p.name.clone(), param_ty(&p.kind)))
                            .collect()
                    })
                    .unwrap_or_default(),
                ..Scope::default()
            };
            let cond = c.condition(&r.cond, &mut scope, r.span);
            let effects = r
                .effects
                .iter()
                .filter_map(|e| c.effect(e, &scope, &sensors))
                .collect();
            rules.push(RuleDef {
                name: r.name.name.clone(),
                action: r.action.name.clone(),
                cond,
                effects,
                span: r.name.span,
            });
        }
    }

    certain_conflicts(&rules, &mut c.problems);

    let world = WorldModel {
        width: c.width,
        height: c.height,
        properties: c.properties.clone(),
        entities,
        sensors,
        actions,
        rules,
    };

    // Agent.
    let mut agent = AgentConfig::default();
    let mut agent_span: Option<Span> = None;
    for it in &items {
        if let ast::Item::Agent(a) = it {
            if let Some(prev) = agent_span {
                c.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        "the agent block is given twice",
                        a.span,
                        "second agent block",
                    )
                    .label(prev, "first agent block")
                    .help("merge them into one `agent { … }`"),
                );
                continue;
            }
            agent_span = Some(a.span);
            c.agent(a, &world, &mut agent);
        }
    }

    // Experiment.
    let mut stages = Vec::new();
    let mut exp_span: Option<Span> = None;
    for it in &items {
        if let ast::Item::Experiment(x) = it {
            if let Some(prev) = exp_span {
                c.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        "the experiment is given twice",
                        x.span,
                        "second experiment",
                    )
                    .label(prev, "first experiment")
                    .help("merge the stages into one `experiment { … }`"),
                );
                continue;
            }
            exp_span = Some(x.span);
            stages = c.experiment(x);
        }
    }

    // Hardware.
    let mut hardware: Vec<HardwareProfile> = Vec::new();
    for it in &items {
        if let ast::Item::Hardware(h) = it {
            if let Some(prev) = hardware.iter().find(|x| x.name == h.name.name) {
                c.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("hardware profile `{}` is declared twice", h.name.name),
                        h.name.span,
                        "second declaration",
                    )
                    .label(prev.span, "first declaration")
                    .help("rename one of them"),
                );
                continue;
            }
            if let Some(p) = c.hardware(h, &world) {
                hardware.push(p);
            }
        }
    }

    if c.problems.is_empty() {
        Ok((world, agent, stages, hardware))
    } else {
        Err(c.problems)
    }
}

/// The constant value a rule surely sets on "the body" whatever the world, for rules whose
/// condition only binds bodies: (property, value, span of the effect).
fn sure_body_sets(r: &RuleDef) -> Vec<(String, Val, Span)> {
    let mut body_slots = Vec::new();
    for c in &r.cond.clauses {
        match c {
            Clause::Bind {
                top: false,
                kind: EntityKind::Body,
                slot,
                at: None,
            } => body_slots.push(*slot),
            _ => return Vec::new(),
        }
    }
    r.effects
        .iter()
        .filter_map(|e| match e {
            Effect::Set {
                target,
                prop,
                value,
                span,
            } => match (&target.kind, &value.kind) {
                (ExprKind::Var(s), ExprKind::Lit(v)) if body_slots.contains(s) => {
                    Some((prop.clone(), v.clone(), *span))
                }
                _ => None,
            },
            _ => None,
        })
        .collect()
}

/// Two rules of one action that always fire and always set a property of the body to
/// different constants are a conflict that can be seen before anything runs (the world
/// reports every other conflict when it happens: `dps::world::rule_conflict`).
fn certain_conflicts(rules: &[RuleDef], problems: &mut Vec<Problem>) {
    for (i, a) in rules.iter().enumerate() {
        for b in &rules[i + 1..] {
            if a.action != b.action {
                continue;
            }
            for (pa, va, sa) in sure_body_sets(a) {
                for (pb, vb, sb) in sure_body_sets(b) {
                    let same = match (va.as_f64(), vb.as_f64()) {
                        (Some(x), Some(y)) => x == y,
                        _ => va == vb,
                    };
                    if pa == pb && !same {
                        // The later rule is most often the user's: point at it first.
                        problems.push(
                            Problem::at(
                                "dps::check::rule_conflict",
                                format!(
                                    "rule `{}` sets `{pa}` of the body to `{vb}` on `{}`, but rule `{}` sets it to `{va}`",
                                    b.name, a.action, a.name
                                ),
                                sb,
                                format!("sets it to `{vb}`"),
                            )
                            .label(sa, format!("sets it to `{va}`"))
                            .help("rules fire together on the world as it was; give them conditions that exclude each other, or remove one"),
                        );
                    }
                }
            }
        }
    }
}

trait HelpOr {
    fn help_or(self, h: &str) -> Self;
}
impl HelpOr for Problem {
    fn help_or(self, h: &str) -> Self {
        if self.help.is_none() {
            self.help(h)
        } else {
            self
        }
    }
}

fn param_ty(k: &ParamKind) -> Ty {
    match k {
        ParamKind::Int { .. } => Ty::Int,
        ParamKind::Float { .. } => Ty::Float,
        ParamKind::Sym { .. } => Ty::Symbol,
        ParamKind::Bool => Ty::Bool,
    }
}

fn numeric(t: Ty) -> bool {
    matches!(t, Ty::Int | Ty::Float)
}

impl Checker<'_> {
    fn range(&mut self, r: &ast::RangeLit) -> Option<(f64, f64)> {
        let lo = num(&r.min.0);
        let hi = num(&r.max.0);
        match (lo, hi) {
            (Some(a), Some(b)) if a <= b => Some((a, b)),
            (Some(_), Some(_)) => {
                self.problems.push(
                    Problem::at(
                        "dps::check::range",
                        format!("the range `{}..{}` is empty", r.min.0, r.max.0),
                        r.span,
                        "minimum above maximum",
                    )
                    .help("write the smaller bound first"),
                );
                None
            }
            _ => {
                self.problems.push(
                    Problem::at(
                        "dps::check::number",
                        "a bound of this range is not a usable number",
                        r.span,
                        "range",
                    )
                    .help("use finite numbers, e.g. `0..100`"),
                );
                None
            }
        }
    }

    fn property(&mut self, p: &ast::PropertyDecl) {
        if let Some(prev) = self.properties.get(&p.name.name) {
            let msg = if p.name.name == "at" {
                Problem::at(
                    "dps::check::duplicate",
                    "property `at` is built in",
                    p.name.span,
                    "declared again",
                )
                .help("every entity has `at`, its grid position; remove this declaration")
            } else {
                Problem::at(
                    "dps::check::duplicate",
                    format!("property `{}` is declared twice", p.name.name),
                    p.name.span,
                    "second declaration",
                )
                .label(prev.span, "first declaration")
                .help("declare each property once")
            };
            self.problems.push(msg);
            return;
        }
        let (ty, range) = match &p.ty {
            ast::TypeExpr::Symbol => (Ty::Symbol, None),
            ast::TypeExpr::Bool => (Ty::Bool, None),
            ast::TypeExpr::Position => (Ty::Position, None),
            ast::TypeExpr::Int(r) => (Ty::Int, r.as_ref().and_then(|r| self.range(r))),
            ast::TypeExpr::Float(r) => (Ty::Float, r.as_ref().and_then(|r| self.range(r))),
            _ => {
                self.problems.push(
                    Problem::at(
                        "dps::check::type",
                        "this type is for action parameters only",
                        p.ty_span,
                        "not a property type",
                    )
                    .help("use `symbol`, `int`, `float`, `bool` or `position`"),
                );
                return;
            }
        };
        let mut def = PropertyDef {
            name: p.name.name.clone(),
            ty,
            range,
            default: None,
            span: p.name.span,
        };
        if let Some(d) = &p.default {
            def.default = self.literal_for(&def, d);
        }
        self.properties.insert(def.name.clone(), def);
    }

    /// A literal as a value of a property, with type and range checked.
    fn literal_for(&mut self, prop: &PropertyDef, lit: &ast::Literal) -> Option<Val> {
        let v = match (&lit.kind, prop.ty) {
            (ast::LiteralKind::Symbol(s), Ty::Symbol) => Val::Symbol(s.clone()),
            (ast::LiteralKind::Bool(b), Ty::Bool) => Val::Bool(*b),
            (ast::LiteralKind::Number(n), Ty::Int) => match n.parse::<i64>() {
                Ok(i) => Val::Int(i),
                Err(_) if n.contains('.') || n.contains('e') || n.contains('E') => {
                    self.problems.push(
                        Problem::at(
                            "dps::check::type",
                            format!(
                                "property `{}` is an int, but `{n}` is not a whole number",
                                prop.name
                            ),
                            lit.span,
                            "not an int",
                        )
                        .help("write a whole number"),
                    );
                    return None;
                }
                Err(_) => {
                    self.problems.push(
                        Problem::at(
                            "dps::check::number",
                            format!("`{n}` is too big"),
                            lit.span,
                            "out of range",
                        )
                        .help("integers must fit in 64 bits"),
                    );
                    return None;
                }
            },
            (ast::LiteralKind::Number(n), Ty::Float) => match num(n) {
                Some(f) => Val::Float(f),
                None => {
                    self.problems.push(
                        Problem::at(
                            "dps::check::number",
                            format!("`{n}` is not a usable number"),
                            lit.span,
                            "too big",
                        )
                        .help("use a finite number"),
                    );
                    return None;
                }
            },
            (ast::LiteralKind::Position((xs, xsp), (ys, ysp)), Ty::Position) => {
                let x = xs.parse::<i64>();
                let y = ys.parse::<i64>();
                let bad_x = x.is_err();
                let (Ok(x), Ok(y)) = (x, y) else {
                    let sp = if bad_x { *xsp } else { *ysp };
                    self.problems.push(
                        Problem::at(
                            "dps::check::type",
                            "a position is two whole numbers",
                            sp,
                            "not a whole number",
                        )
                        .help("write a cell like `(1, 3)`"),
                    );
                    return None;
                };
                if !(0..self.width).contains(&x) || !(0..self.height).contains(&y) {
                    self.problems.push(
                        Problem::at(
                            "dps::check::outside_grid",
                            format!(
                                "`({x}, {y})` is outside the {} x {} grid",
                                self.width, self.height
                            ),
                            lit.span,
                            "outside the grid",
                        )
                        .help(format!(
                            "x goes from 0 to {} and y from 0 to {}",
                            self.width - 1,
                            self.height - 1
                        )),
                    );
                    return None;
                }
                Val::Position(x, y)
            }
            (k, t) => {
                let what = match k {
                    ast::LiteralKind::Symbol(_) => "a symbol",
                    ast::LiteralKind::Bool(_) => "a bool",
                    ast::LiteralKind::Number(_) => "a number",
                    ast::LiteralKind::Position(..) => "a position",
                };
                self.problems.push(
                    Problem::at(
                        "dps::check::type",
                        format!("property `{}` is a {t}, but this is {what}", prop.name),
                        lit.span,
                        format!("expected a {t}"),
                    )
                    .help(format!("give `{}` a {t} value", prop.name)),
                );
                return None;
            }
        };
        if let (Some((lo, hi)), Some(x)) = (prop.range, v.as_f64())
            && (x < lo || x > hi)
        {
            self.problems.push(
                Problem::at(
                    "dps::check::range",
                    format!("`{x}` is outside the range of `{}`", prop.name),
                    lit.span,
                    format!("not in {lo}..{hi}"),
                )
                .help(format!("`{}` goes from {lo} to {hi}", prop.name)),
            );
            return None;
        }
        Some(v)
    }

    fn entity(&mut self, e: &ast::EntityDecl, register: bool) -> Option<EntityDef> {
        let kind = match e.kind {
            ast::EntityKind::Body => EntityKind::Body,
            ast::EntityKind::Object => EntityKind::Object,
        };
        if register {
            if let Some((_, prev)) = self.entity_names.get(&e.name.name) {
                self.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("`{}` is declared twice", e.name.name),
                        e.name.span,
                        "second declaration",
                    )
                    .label(*prev, "first declaration")
                    .help("every entity needs its own name"),
                );
                return None;
            }
            self.entity_names
                .insert(e.name.name.clone(), (kind, e.name.span));
        }
        let mut props = BTreeMap::new();
        let mut ok = true;
        let mut unknown_given = false;
        for pi in &e.props {
            if props.contains_key(&pi.name.name) {
                self.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("`{}` is given twice", pi.name.name),
                        pi.name.span,
                        "given again",
                    )
                    .help("give each property once"),
                );
                ok = false;
                continue;
            }
            let Some(def) = self.properties.get(&pi.name.name).cloned() else {
                let p = Problem::at(
                    "dps::check::unknown_property",
                    format!("unknown property `{}`", pi.name.name),
                    pi.name.span,
                    "not declared",
                );
                let p = did_you_mean(p, &pi.name.name, self.properties.keys().map(|s| s.as_str()));
                self.problems.push(p.help_or(&format!(
                    "declare it, e.g. `property {}: symbol`",
                    pi.name.name
                )));
                ok = false;
                unknown_given = true;
                continue;
            };
            match self.literal_for(&def, &pi.value) {
                Some(v) => {
                    props.insert(pi.name.name.clone(), v);
                }
                None => {
                    // Reported already; do not report it missing as well.
                    ok = false;
                    if let Some(d) = def.default.clone().or(Some(Val::Position(0, 0))) {
                        props.insert(pi.name.name.clone(), d);
                    }
                }
            }
        }
        for (name, def) in &self.properties {
            if props.contains_key(name) {
                continue;
            }
            match &def.default {
                Some(d) => {
                    props.insert(name.clone(), d.clone());
                }
                None if name == "at" => {
                    self.problems.push(
                        Problem::at(
                            "dps::check::missing_property",
                            format!("`{}` has no position", e.name.name),
                            e.name.span,
                            "where is it?",
                        )
                        .help("give it `at: (x, y)`"),
                    );
                    ok = false;
                }
                // Properties without a default must be given by every object; a body need not
                // have object properties such as colour.
                // After a misspelt property, the missing one is most likely that one.
                None if kind == EntityKind::Object && !unknown_given => {
                    self.problems.push(Problem::at("dps::check::missing_property", format!("`{}` has no `{name}`", e.name.name), e.name.span, format!("`{name}` is missing")).help(format!("give it `{name}: …`, or declare a default with `property {name}: … = …`")));
                    ok = false;
                }
                None => {}
            }
        }
        ok.then(|| EntityDef {
            name: e.name.name.clone(),
            kind,
            props,
            given: e.props.iter().map(|p| p.name.name.clone()).collect(),
            span: e.name.span,
        })
    }

    fn param_kind(&mut self, t: &ast::TypeExpr, span: Span) -> Option<ParamKind> {
        Some(match t {
            ast::TypeExpr::Column => ParamKind::Int {
                min: 0,
                max: self.width - 1,
            },
            ast::TypeExpr::Row => ParamKind::Int {
                min: 0,
                max: self.height - 1,
            },
            ast::TypeExpr::Bool => ParamKind::Bool,
            ast::TypeExpr::Choice(ids) => ParamKind::Sym {
                choices: ids.iter().map(|i| i.name.clone()).collect(),
            },
            ast::TypeExpr::Int(Some(r)) => {
                let (a, b) = self.range(r)?;
                if a.fract() != 0.0 || b.fract() != 0.0 || a.abs() > 1e15 || b.abs() > 1e15 {
                    self.problems.push(
                        Problem::at(
                            "dps::check::range",
                            "an int range needs whole bounds",
                            r.span,
                            "not whole numbers",
                        )
                        .help("write e.g. `int 0..10`"),
                    );
                    return None;
                }
                ParamKind::Int {
                    min: a as i64,
                    max: b as i64,
                }
            }
            ast::TypeExpr::Float(Some(r)) => {
                let (a, b) = self.range(r)?;
                ParamKind::Float { min: a, max: b }
            }
            ast::TypeExpr::Int(None) | ast::TypeExpr::Float(None) => {
                self.problems.push(Problem::at("dps::check::unranged_param", "an action parameter needs a range", span, "no range").help("write e.g. `int 0..4` or `float 0..100`; the agent only tries values in range"));
                return None;
            }
            ast::TypeExpr::Symbol | ast::TypeExpr::Position => {
                self.problems.push(
                    Problem::at(
                        "dps::check::type",
                        "this type cannot be an action parameter",
                        span,
                        "not a parameter type",
                    )
                    .help("use `column`, `row`, `int a..b`, `float a..b`, `bool` or `{a, b, …}`"),
                );
                return None;
            }
        })
    }

    fn number(&mut self, (t, s): &(String, Span), what: &str) -> Option<f64> {
        match num(t) {
            Some(x) => Some(x),
            None => {
                self.problems.push(
                    Problem::at(
                        "dps::check::number",
                        format!("`{t}` is not a usable number"),
                        *s,
                        what.to_string(),
                    )
                    .help("use a finite number"),
                );
                None
            }
        }
    }
}

/// An action's signature as a user writes it.
pub fn signature(spec: &ActionSpec) -> String {
    let mut s = spec.name.clone();
    if !spec.params.is_empty() {
        s.push('(');
        s.push_str(
            &spec
                .params
                .iter()
                .map(|p| p.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
        );
        s.push(')');
    }
    s
}

/// A model value as an action argument of this kind, if it fits.
pub fn to_body_value(v: &Val, k: &ParamKind) -> Option<body::Value> {
    match (v, k) {
        (Val::Int(i), ParamKind::Int { min, max }) if i >= min && i <= max => {
            Some(body::Value::Int(*i))
        }
        (Val::Float(f), ParamKind::Int { min, max })
            if f.fract() == 0.0 && *f >= *min as f64 && *f <= *max as f64 =>
        {
            Some(body::Value::Int(*f as i64))
        }
        (v, ParamKind::Float { min, max }) => {
            let f = v.as_f64()?;
            (f >= *min && f <= *max).then_some(body::Value::Float(f))
        }
        (Val::Symbol(s), ParamKind::Sym { choices }) if choices.contains(s) => {
            Some(body::Value::Sym(body::Name::from(s.as_str())))
        }
        (Val::Bool(b), ParamKind::Bool) => Some(body::Value::Bool(*b)),
        _ => None,
    }
}

/// Check a condition given apart from the scenario (`dps plan --goal`) against the scenario's
/// world: its entities (those stages add too) and properties.
pub fn check_condition(
    scenario: &crate::model::Scenario,
    clauses: &[ast::Clause],
    span: Span,
) -> Result<Condition, Vec<Problem>> {
    let mut entity_names: BTreeMap<String, (EntityKind, Span)> = scenario
        .world
        .entities
        .iter()
        .map(|e| (e.name.clone(), (e.kind, e.span)))
        .collect();
    for st in &scenario.stages {
        for op in st.on_start.iter().chain(&st.after_each) {
            if let StageOp::Add(e) = op {
                entity_names
                    .entry(e.name.clone())
                    .or_insert((e.kind, e.span));
            }
        }
    }
    let mut c = Checker {
        problems: Vec::new(),
        sources: &scenario.sources,
        width: scenario.world.width,
        height: scenario.world.height,
        properties: scenario.world.properties.clone(),
        entity_names,
    };
    let cond = c.condition(clauses, &mut Scope::default(), span);
    if c.problems.is_empty() {
        Ok(cond)
    } else {
        Err(c.problems)
    }
}
