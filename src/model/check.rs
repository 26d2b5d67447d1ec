//! AST → checked model. Every problem is collected; nothing stops at the first.

use std::collections::BTreeMap;

use crate::agent::config::{AgentConfig, BootstrapSchema, ExcitationModel};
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
    #[allow(dead_code)]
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
    if !entities.iter().any(|e| e.kind == EntityKind::Body)
        && entities.iter().any(|e| e.kind == EntityKind::Object)
    {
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

    fn condition(&mut self, clauses: &[ast::Clause], scope: &mut Scope, span: Span) -> Condition {
        let mut out = Vec::new();
        for cl in clauses {
            match cl {
                ast::Clause::Bind {
                    top,
                    kind,
                    var,
                    at,
                    span,
                } => {
                    let at = at
                        .as_ref()
                        .and_then(|e| self.expr_of(e, scope, Ty::Position));
                    if *top && at.is_none() {
                        self.problems.push(Problem::at("dps::check::top_without_cell", format!("`top` needs a cell: `top object {} at …`", var.name), *span, "which cell?").help("the top of a stack is the last to arrive at one cell; say which with `at`"));
                    }
                    let slot = scope.slots;
                    scope.slots += 1;
                    let kind = if *kind == ast::EntityKind::Body {
                        EntityKind::Body
                    } else {
                        EntityKind::Object
                    };
                    self.shadow_check(var, scope);
                    scope.vars.push((var.name.clone(), slot, kind));
                    out.push(Clause::Bind {
                        top: *top,
                        kind,
                        slot,
                        at,
                    });
                }
                ast::Clause::Absent {
                    kind,
                    var,
                    at,
                    filter,
                    ..
                } => {
                    let at = at
                        .as_ref()
                        .and_then(|e| self.expr_of(e, scope, Ty::Position));
                    let slot = scope.slots;
                    scope.slots += 1;
                    let kind = if *kind == ast::EntityKind::Body {
                        EntityKind::Body
                    } else {
                        EntityKind::Object
                    };
                    let mut inner = scope.clone();
                    inner.vars.push((var.name.clone(), slot, kind));
                    let filter = filter
                        .as_ref()
                        .and_then(|e| self.expr_of(e, &inner, Ty::Bool));
                    scope.slots = inner.slots;
                    out.push(Clause::Absent {
                        kind,
                        slot,
                        at,
                        filter,
                    });
                }
                ast::Clause::Test(e) => {
                    if let Some(e) = self.expr_of(e, scope, Ty::Bool) {
                        out.push(Clause::Test(e));
                    }
                }
            }
        }
        Condition {
            clauses: out,
            slots: scope.slots,
            span,
        }
    }

    fn shadow_check(&mut self, var: &ast::Ident, scope: &Scope) {
        if scope.var(&var.name).is_some() || scope.param(&var.name).is_some() {
            self.problems.push(
                Problem::at(
                    "dps::check::duplicate",
                    format!("`{}` is already bound here", var.name),
                    var.span,
                    "bound again",
                )
                .help("give each binder its own name"),
            );
        }
    }

    /// Check an expression and require its type.
    fn expr_of(&mut self, e: &ast::Expr, scope: &Scope, want: Ty) -> Option<Expr> {
        let x = self.expr(e, scope)?;
        if x.ty == want || (want == Ty::Float && x.ty == Ty::Int) {
            Some(x)
        } else {
            self.problems.push(
                Problem::at(
                    "dps::check::type",
                    format!("expected a {want}, found a {}", x.ty),
                    e.span,
                    format!("this is a {}", x.ty),
                )
                .help(format!("write an expression that gives a {want}")),
            );
            None
        }
    }

    fn expr(&mut self, e: &ast::Expr, scope: &Scope) -> Option<Expr> {
        let span = e.span;
        let mk = |kind, ty| Some(Expr { kind, ty, span });
        match &e.kind {
            ast::ExprKind::Number(n) => {
                if !n.contains(['.', 'e', 'E']) {
                    match n.parse::<i64>() {
                        Ok(i) => return mk(ExprKind::Lit(Val::Int(i)), Ty::Int),
                        Err(_) => {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::number",
                                    format!("`{n}` is too big"),
                                    span,
                                    "out of range",
                                )
                                .help("integers must fit in 64 bits"),
                            );
                            return None;
                        }
                    }
                }
                match num(n) {
                    Some(f) => mk(ExprKind::Lit(Val::Float(f)), Ty::Float),
                    None => {
                        self.problems.push(
                            Problem::at(
                                "dps::check::number",
                                format!("`{n}` is not a usable number"),
                                span,
                                "too big",
                            )
                            .help("use a finite number"),
                        );
                        None
                    }
                }
            }
            ast::ExprKind::Bool(b) => mk(ExprKind::Lit(Val::Bool(*b)), Ty::Bool),
            ast::ExprKind::Name(n) => {
                if let Some(s) = scope.var(n) {
                    mk(ExprKind::Var(s), Ty::Entity)
                } else if let Some((i, t)) = scope.param(n) {
                    mk(ExprKind::Param(i), t)
                } else {
                    mk(ExprKind::Lit(Val::Symbol(n.clone())), Ty::Symbol)
                }
            }
            ast::ExprKind::Field(base, field) => {
                let b = match &base.kind {
                    ast::ExprKind::Name(n)
                        if scope.var(n).is_none() && scope.param(n).is_none() =>
                    {
                        if self.entity_names.contains_key(n) {
                            Expr {
                                kind: ExprKind::Entity(n.clone()),
                                ty: Ty::Entity,
                                span: base.span,
                            }
                        } else {
                            let names: Vec<String> = scope
                                .vars
                                .iter()
                                .map(|v| v.0.clone())
                                .chain(self.entity_names.keys().cloned())
                                .collect();
                            let p = Problem::at(
                                "dps::check::unknown_name",
                                format!("unknown name `{n}`"),
                                base.span,
                                "not bound here",
                            );
                            let p = did_you_mean(p, n, names.iter().map(|s| s.as_str()));
                            self.problems.push(
                                p.help_or("bind it first, e.g. `object o`, or name an entity"),
                            );
                            return None;
                        }
                    }
                    _ => self.expr(base, scope)?,
                };
                match b.ty {
                    Ty::Entity => {
                        let Some(def) = self.properties.get(&field.name) else {
                            let p = Problem::at(
                                "dps::check::unknown_property",
                                format!("unknown property `{}`", field.name),
                                field.span,
                                "not declared",
                            );
                            let p = did_you_mean(
                                p,
                                &field.name,
                                self.properties.keys().map(|s| s.as_str()),
                            );
                            self.problems
                                .push(p.help_or("declare it with `property name: type`"));
                            return None;
                        };
                        let ty = def.ty;
                        mk(ExprKind::Prop(Box::new(b), field.name.clone()), ty)
                    }
                    Ty::Position if field.name == "x" => mk(ExprKind::PosX(Box::new(b)), Ty::Int),
                    Ty::Position if field.name == "y" => mk(ExprKind::PosY(Box::new(b)), Ty::Int),
                    t => {
                        self.problems.push(
                            Problem::at(
                                "dps::check::type",
                                format!("a {t} has no `{}`", field.name),
                                field.span,
                                "no such field",
                            )
                            .help(if t == Ty::Position {
                                "a position has `x` and `y`"
                            } else {
                                "only entities have properties, and positions `x` and `y`"
                            }),
                        );
                        None
                    }
                }
            }
            ast::ExprKind::Tuple(items) => {
                if items.len() != 2 {
                    self.problems.push(
                        Problem::at(
                            "dps::check::type",
                            format!("a position has two parts, not {}", items.len()),
                            span,
                            "not a position",
                        )
                        .help("write `(x, y)`"),
                    );
                    return None;
                }
                let x = self.expr_of(&items[0], scope, Ty::Int);
                let y = self.expr_of(&items[1], scope, Ty::Int);
                mk(ExprKind::MakePos(Box::new(x?), Box::new(y?)), Ty::Position)
            }
            ast::ExprKind::Not(a) => {
                let a = self.expr_of(a, scope, Ty::Bool)?;
                mk(ExprKind::Not(Box::new(a)), Ty::Bool)
            }
            ast::ExprKind::Neg(a) => {
                let a = self.expr(a, scope)?;
                if !numeric(a.ty) {
                    self.problems.push(
                        Problem::at(
                            "dps::check::type",
                            format!("cannot negate a {}", a.ty),
                            span,
                            "not a number",
                        )
                        .help("`-` applies to numbers"),
                    );
                    return None;
                }
                let t = a.ty;
                mk(ExprKind::Neg(Box::new(a)), t)
            }
            ast::ExprKind::Binary(op, a, b) => {
                let a2 = self.expr(a, scope);
                let b2 = self.expr(b, scope);
                let (a2, b2) = (a2?, b2?);
                let op2 = match op {
                    ast::BinOp::Or => BinOp::Or,
                    ast::BinOp::And => BinOp::And,
                    ast::BinOp::Eq => BinOp::Eq,
                    ast::BinOp::Ne => BinOp::Ne,
                    ast::BinOp::Lt => BinOp::Lt,
                    ast::BinOp::Le => BinOp::Le,
                    ast::BinOp::Gt => BinOp::Gt,
                    ast::BinOp::Ge => BinOp::Ge,
                    ast::BinOp::Add => BinOp::Add,
                    ast::BinOp::Sub => BinOp::Sub,
                    ast::BinOp::Mul => BinOp::Mul,
                    ast::BinOp::Div => BinOp::Div,
                };
                let bad = |c: &mut Self, why: String| {
                    c.problems.push(
                        Problem::at(
                            "dps::check::type",
                            why,
                            span,
                            format!("`{}` here", op.symbol()),
                        )
                        .label(a.span, format!("a {}", a2.ty))
                        .label(b.span, format!("a {}", b2.ty))
                        .help("both sides must have types that fit the operator"),
                    );
                    None
                };
                let ty = match op2 {
                    BinOp::Or | BinOp::And => {
                        if a2.ty != Ty::Bool || b2.ty != Ty::Bool {
                            return bad(
                                self,
                                format!(
                                    "`{}` joins two bools, not a {} and a {}",
                                    op.symbol(),
                                    a2.ty,
                                    b2.ty
                                ),
                            );
                        }
                        Ty::Bool
                    }
                    BinOp::Eq | BinOp::Ne => {
                        if !(a2.ty == b2.ty || numeric(a2.ty) && numeric(b2.ty)) {
                            return bad(
                                self,
                                format!("cannot compare a {} with a {}", a2.ty, b2.ty),
                            );
                        }
                        Ty::Bool
                    }
                    BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge => {
                        if !(numeric(a2.ty) && numeric(b2.ty)) {
                            return bad(
                                self,
                                format!(
                                    "`{}` orders numbers, not a {} and a {}",
                                    op.symbol(),
                                    a2.ty,
                                    b2.ty
                                ),
                            );
                        }
                        Ty::Bool
                    }
                    _ => {
                        if !(numeric(a2.ty) && numeric(b2.ty)) {
                            return bad(
                                self,
                                format!(
                                    "`{}` needs numbers, not a {} and a {}",
                                    op.symbol(),
                                    a2.ty,
                                    b2.ty
                                ),
                            );
                        }
                        if a2.ty == Ty::Int && b2.ty == Ty::Int && op2 != BinOp::Div {
                            Ty::Int
                        } else {
                            Ty::Float
                        }
                    }
                };
                mk(ExprKind::Binary(op2, Box::new(a2), Box::new(b2)), ty)
            }
            ast::ExprKind::Call(f, args) => {
                const FUNCS: [&str; 5] = ["gone", "round", "abs", "min", "max"];
                let func = match f.name.as_str() {
                    "gone" => Func::Gone,
                    "round" => Func::Round,
                    "abs" => Func::Abs,
                    "min" => Func::Min,
                    "max" => Func::Max,
                    other => {
                        let p = Problem::at(
                            "dps::check::unknown_function",
                            format!("unknown function `{other}`"),
                            f.span,
                            "not a function",
                        );
                        let p = did_you_mean(p, other, FUNCS.iter().copied());
                        self.problems.push(
                            p.help_or("the functions are `gone`, `round`, `abs`, `min` and `max`"),
                        );
                        return None;
                    }
                };
                let arity = match func {
                    Func::Min | Func::Max => 2,
                    _ => 1,
                };
                if args.len() != arity {
                    self.problems.push(
                        Problem::at(
                            "dps::check::arity",
                            format!(
                                "`{}` takes {arity} argument{}, not {}",
                                f.name,
                                if arity == 1 { "" } else { "s" },
                                args.len()
                            ),
                            span,
                            "wrong number of arguments",
                        )
                        .help(format!(
                            "write `{}({})`",
                            f.name,
                            if arity == 1 { "…" } else { "…, …" }
                        )),
                    );
                    return None;
                }
                if func == Func::Gone {
                    let arg = &args[0];
                    let name = match &arg.kind {
                        ast::ExprKind::Name(n) => n.clone(),
                        _ => {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::type",
                                    "`gone` takes the name of an entity",
                                    arg.span,
                                    "not a name",
                                )
                                .help("write e.g. `gone(cube)`"),
                            );
                            return None;
                        }
                    };
                    if let Some(s) = scope.var(&name) {
                        return mk(
                            ExprKind::Call(
                                Func::Gone,
                                vec![Expr {
                                    kind: ExprKind::Var(s),
                                    ty: Ty::Entity,
                                    span: arg.span,
                                }],
                            ),
                            Ty::Bool,
                        );
                    }
                    if !self.entity_names.contains_key(&name) {
                        let p = Problem::at(
                            "dps::check::unknown_entity",
                            format!("unknown entity `{name}`"),
                            arg.span,
                            "not declared",
                        );
                        let p =
                            did_you_mean(p, &name, self.entity_names.keys().map(|s| s.as_str()));
                        self.problems.push(
                            p.help_or("name an object or body of the world, or one a stage adds"),
                        );
                        return None;
                    }
                    return mk(
                        ExprKind::Call(
                            Func::Gone,
                            vec![Expr {
                                kind: ExprKind::Entity(name),
                                ty: Ty::Entity,
                                span: arg.span,
                            }],
                        ),
                        Ty::Bool,
                    );
                }
                let mut out = Vec::new();
                for a in args {
                    let x = self.expr(a, scope)?;
                    if !numeric(x.ty) {
                        self.problems.push(
                            Problem::at(
                                "dps::check::type",
                                format!("`{}` takes numbers, not a {}", f.name, x.ty),
                                a.span,
                                format!("a {}", x.ty),
                            )
                            .help("pass a number"),
                        );
                        return None;
                    }
                    out.push(x);
                }
                let ty = match func {
                    Func::Round => Ty::Int,
                    _ if out.iter().all(|x| x.ty == Ty::Int) => Ty::Int,
                    _ => Ty::Float,
                };
                mk(ExprKind::Call(func, out), ty)
            }
        }
    }

    fn fields(&mut self, fields: &[ast::Field], scope: &Scope) -> Vec<FieldDef> {
        let mut out: Vec<FieldDef> = Vec::new();
        for f in fields {
            if out.iter().any(|o| o.name == f.name.name) {
                self.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("`{}` is reported twice", f.name.name),
                        f.name.span,
                        "reported again",
                    )
                    .help("report each property once"),
                );
                continue;
            }
            let Some(value) = self.expr(&f.value, scope) else {
                continue;
            };
            if matches!(value.ty, Ty::Entity | Ty::Position) {
                self.problems.push(
                    Problem::at(
                        "dps::check::type",
                        format!("a sensor cannot report a {}", value.ty),
                        f.value.span,
                        format!("a {}", value.ty),
                    )
                    .help(if value.ty == Ty::Position {
                        "report `x` and `y` separately, e.g. `x: o.at.x, y: o.at.y`"
                    } else {
                        "report one of its properties, e.g. `o.colour`"
                    }),
                );
                continue;
            }
            let mut range = match &f.range {
                Some(r) => self.range(r),
                None => self.range_of(&value),
            };
            if f.range.is_some() && !numeric(value.ty) {
                self.problems.push(
                    Problem::at(
                        "dps::check::type",
                        "only numbers have a range",
                        f.value.span,
                        format!("a {}", value.ty),
                    )
                    .help("remove `in …`"),
                );
                range = None;
            }
            let noise = match &f.noise {
                Some((n, sp)) => match num(n) {
                    Some(x) if numeric(value.ty) => Some(x),
                    Some(_) => {
                        self.problems.push(
                            Problem::at(
                                "dps::check::type",
                                format!("noise on a {} makes no sense", value.ty),
                                *sp,
                                "noise",
                            )
                            .help("noise applies to numbers only"),
                        );
                        None
                    }
                    None => {
                        self.problems.push(
                            Problem::at(
                                "dps::check::number",
                                format!("`{n}` is not a usable number"),
                                *sp,
                                "noise",
                            )
                            .help("use a finite standard deviation"),
                        );
                        None
                    }
                },
                None => None,
            };
            out.push(FieldDef {
                name: f.name.name.clone(),
                value,
                range,
                noise,
            });
        }
        out
    }

    /// The range of a reported value, when the expression says (a ranged property, a grid
    /// coordinate, a parameter).
    fn range_of(&self, e: &Expr) -> Option<(f64, f64)> {
        match &e.kind {
            ExprKind::Prop(_, p) => self.properties.get(p).and_then(|d| d.range),
            ExprKind::PosX(_) => Some((0.0, (self.width - 1) as f64)),
            ExprKind::PosY(_) => Some((0.0, (self.height - 1) as f64)),
            _ => None,
        }
    }

    fn target(&mut self, t: &ast::Ident, scope: &Scope) -> Option<Expr> {
        if let Some(s) = scope.var(&t.name) {
            return Some(Expr {
                kind: ExprKind::Var(s),
                ty: Ty::Entity,
                span: t.span,
            });
        }
        if self.entity_names.contains_key(&t.name) {
            return Some(Expr {
                kind: ExprKind::Entity(t.name.clone()),
                ty: Ty::Entity,
                span: t.span,
            });
        }
        let names: Vec<String> = scope
            .vars
            .iter()
            .map(|v| v.0.clone())
            .chain(self.entity_names.keys().cloned())
            .collect();
        let p = Problem::at(
            "dps::check::unknown_name",
            format!("unknown name `{}`", t.name),
            t.span,
            "not bound here",
        );
        let p = did_you_mean(p, &t.name, names.iter().map(|s| s.as_str()));
        self.problems
            .push(p.help_or("bind it in the condition, e.g. `when object o`"));
        None
    }

    fn effect(&mut self, e: &ast::Effect, scope: &Scope, sensors: &[SensorDef]) -> Option<Effect> {
        match e {
            ast::Effect::Set {
                target,
                prop,
                value,
                span,
            } => {
                let t = self.target(target, scope);
                let Some(def) = self.properties.get(&prop.name).cloned() else {
                    let p = Problem::at(
                        "dps::check::unknown_property",
                        format!("unknown property `{}`", prop.name),
                        prop.span,
                        "not declared",
                    );
                    let p = did_you_mean(p, &prop.name, self.properties.keys().map(|s| s.as_str()));
                    self.problems
                        .push(p.help_or("declare it with `property name: type`"));
                    return None;
                };
                let v = self.expr_of(value, scope, def.ty)?;
                if let (ExprKind::Lit(lit), Some((lo, hi))) = (&v.kind, def.range)
                    && let Some(x) = lit.as_f64()
                    && (x < lo || x > hi)
                {
                    self.problems.push(
                        Problem::at(
                            "dps::check::range",
                            format!("`{x}` is outside the range of `{}`", def.name),
                            value.span,
                            format!("not in {lo}..{hi}"),
                        )
                        .help(format!("`{}` goes from {lo} to {hi}", def.name)),
                    );
                }
                Some(Effect::Set {
                    target: t?,
                    prop: prop.name.clone(),
                    value: v,
                    span: *span,
                })
            }
            ast::Effect::Remove { target, span } => Some(Effect::Remove {
                target: self.target(target, scope)?,
                span: *span,
            }),
            ast::Effect::Emit {
                sensor,
                fields,
                span,
            } => {
                if let Some(s) = sensors.iter().find(|s| s.name == sensor.name) {
                    self.problems.push(Problem::at("dps::check::emit_sensor", format!("`{}` is a sensor; rules emit observations of their own", sensor.name), sensor.span, "a declared sensor").label(s.span, "declared here").help("give the emitted observation a name of its own, e.g. `emit press { … }`"));
                    return None;
                }
                let fields = self.fields(fields, scope);
                Some(Effect::Emit {
                    sensor: sensor.name.clone(),
                    fields,
                    span: *span,
                })
            }
        }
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

    fn agent(&mut self, a: &ast::AgentBlock, world: &WorldModel, out: &mut AgentConfig) {
        for it in &a.items {
            match it {
                ast::AgentItem::Weights(ws, span) => {
                    const NAMES: [&str; 4] = ["similarity", "novelty", "object", "schema"];
                    let mut got: BTreeMap<&str, (f64, Span)> = BTreeMap::new();
                    for (n, v) in ws {
                        let Some(key) = NAMES.iter().find(|k| **k == n.name) else {
                            let p = Problem::at(
                                "dps::check::unknown_weight",
                                format!("unknown weight `{}`", n.name),
                                n.span,
                                "not a weight",
                            );
                            let p = did_you_mean(p, &n.name, NAMES.iter().copied());
                            self.problems.push(p.help_or("the weights are `similarity`, `novelty`, `object` and `schema` (ω1..ω4)"));
                            continue;
                        };
                        if got.contains_key(key) {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::duplicate",
                                    format!("weight `{}` is given twice", n.name),
                                    n.span,
                                    "given again",
                                )
                                .help("give each weight once"),
                            );
                            continue;
                        }
                        let Some(x) = self.number(v, "weight") else {
                            continue;
                        };
                        if !(0.0..=1.0).contains(&x) {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::range",
                                    format!("weight `{}` is `{x}`, outside 0..1", n.name),
                                    v.1,
                                    "not in 0..1",
                                )
                                .help("weights go from 0 to 1"),
                            );
                            continue;
                        }
                        got.insert(key, (x, v.1));
                    }
                    // A weight left out is its partner's complement, so one of a pair suffices.
                    for (a_name, b_name) in [("similarity", "novelty"), ("object", "schema")] {
                        let (a, b) = match (got.get(a_name), got.get(b_name)) {
                            (Some(a), Some(b)) => {
                                if (a.0 + b.0 - 1.0).abs() > 1e-9 {
                                    self.problems.push(
                                        Problem::at("dps::check::weights_sum", format!("`{a_name}` and `{b_name}` add up to {}, not 1", a.0 + b.0), a.1, format!("{a_name}: {}", a.0))
                                            .label(b.1, format!("{b_name}: {}", b.0))
                                            .help(format!("the paper keeps {a_name} + {b_name} = 1; try `{b_name}: {}`", round9(1.0 - a.0))),
                                    );
                                }
                                (a.0, b.0)
                            }
                            (Some(a), None) => (a.0, 1.0 - a.0),
                            (None, Some(b)) => (1.0 - b.0, b.0),
                            (None, None) => match a_name {
                                "similarity" => (out.weights.similarity, out.weights.novelty),
                                _ => (out.weights.object, out.weights.schema),
                            },
                        };
                        if a_name == "similarity" {
                            out.weights.similarity = a;
                            out.weights.novelty = b;
                        } else {
                            out.weights.object = a;
                            out.weights.schema = b;
                        }
                    }
                    let _ = span;
                }
                ast::AgentItem::Excitation(id) => match ExcitationModel::from_name(&id.name) {
                    Some(m) => out.excitation = m,
                    None => {
                        let p = Problem::at(
                            "dps::check::unknown_excitation",
                            format!("unknown excitation model `{}`", id.name),
                            id.span,
                            "not a model",
                        );
                        let p = did_you_mean(p, &id.name, ExcitationModel::NAMES.iter().copied());
                        self.problems
                            .push(p.help_or("the models are `paper` and `authors`"));
                    }
                },
                ast::AgentItem::ChainLimit(v) => match v.0.parse::<usize>() {
                    Ok(n) if (1..=100).contains(&n) => out.chain_limit = n,
                    _ => self.problems.push(
                        Problem::at(
                            "dps::check::range",
                            format!("a chain limit of `{}` is not allowed", v.0),
                            v.1,
                            "chain limit",
                        )
                        .help("a chain has 1 to 100 schemas; the paper uses 5"),
                    ),
                },
                ast::AgentItem::MotorProgram {
                    successes, percent, ..
                } => {
                    match successes.0.parse::<u32>() {
                        Ok(n) => out.motor_program.min_successes = n,
                        Err(_) => self.problems.push(
                            Problem::at(
                                "dps::check::range",
                                format!("`{}` is not a count of successes", successes.0),
                                successes.1,
                                "not a count",
                            )
                            .help("write a whole number, e.g. `4`"),
                        ),
                    }
                    match num(&percent.0) {
                        Some(p) if (0.0..=100.0).contains(&p) => {
                            out.motor_program.min_rate = p / 100.0
                        }
                        _ => self.problems.push(
                            Problem::at(
                                "dps::check::range",
                                format!("`{}%` is not a rate", percent.0),
                                percent.1,
                                "not in 0..100 %",
                            )
                            .help("write a percentage, e.g. `80%`"),
                        ),
                    }
                }
                ast::AgentItem::Tolerance { value, percent } => {
                    if let Some(x) = self.number(value, "tolerance") {
                        let t = if *percent { x / 100.0 } else { x };
                        if (0.0..=1.0).contains(&t) {
                            out.tolerance = t;
                        } else {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::range",
                                    format!(
                                        "a tolerance of `{}{}` is outside 0..100 %",
                                        value.0,
                                        if *percent { "%" } else { "" }
                                    ),
                                    value.1,
                                    "tolerance",
                                )
                                .help("write a fraction of the range, e.g. `10%` or `0.1`"),
                            );
                        }
                    }
                }
                ast::AgentItem::Bootstrap(b) => self.bootstrap(b, world, out),
            }
        }
    }

    fn bootstrap(&mut self, b: &ast::BootstrapDecl, world: &WorldModel, out: &mut AgentConfig) {
        let Some(action) = world.action(&b.action.name) else {
            let p = Problem::at(
                "dps::check::unknown_action",
                format!("unknown action `{}`", b.action.name),
                b.action.span,
                "not declared",
            );
            let p = did_you_mean(
                p,
                &b.action.name,
                world.actions.iter().map(|a| a.spec.name.as_str()),
            );
            self.problems
                .push(p.help_or("bootstrap schemas use declared actions"));
            return;
        };
        let spec = action.spec.clone();
        if b.args.len() != spec.params.len() {
            self.problems.push(
                Problem::at(
                    "dps::check::arity",
                    format!(
                        "`{}` takes {} argument{}, not {}",
                        spec.name,
                        spec.params.len(),
                        if spec.params.len() == 1 { "" } else { "s" },
                        b.args.len()
                    ),
                    b.span,
                    "wrong number of arguments",
                )
                .help(format!("write `{}`", signature(&spec))),
            );
            return;
        }
        // Generator variables and their values.
        let mut vars: Vec<(String, Vec<i64>)> = Vec::new();
        let mut tuples: Vec<Vec<i64>> = vec![vec![]];
        for g in &b.generators {
            match g {
                ast::Generator::Cell(x, y, _) => {
                    vars.push((x.name.clone(), vec![]));
                    vars.push((y.name.clone(), vec![]));
                    let mut next = Vec::new();
                    for t in &tuples {
                        for yy in 0..self.height {
                            for xx in 0..self.width {
                                let mut t2 = t.clone();
                                t2.push(xx);
                                t2.push(yy);
                                next.push(t2);
                            }
                        }
                    }
                    tuples = next;
                }
                ast::Generator::Range(v, r) => {
                    let Some((lo, hi)) = self.range(r) else {
                        return;
                    };
                    if lo.fract() != 0.0 || hi.fract() != 0.0 || hi - lo > 10_000.0 {
                        self.problems.push(
                            Problem::at(
                                "dps::check::range",
                                "a generator range needs whole bounds, at most 10000 apart",
                                r.span,
                                "range",
                            )
                            .help("write e.g. `x in 0..4`"),
                        );
                        return;
                    }
                    vars.push((v.name.clone(), vec![]));
                    let mut next = Vec::new();
                    for t in &tuples {
                        for i in lo as i64..=hi as i64 {
                            let mut t2 = t.clone();
                            t2.push(i);
                            next.push(t2);
                        }
                    }
                    tuples = next;
                }
            }
            if tuples.len() > 100_000 {
                self.problems.push(
                    Problem::at(
                        "dps::check::range",
                        "this bootstrap expands to more than 100000 schemas",
                        b.span,
                        "too many",
                    )
                    .help("use fewer or smaller generators"),
                );
                return;
            }
        }
        let scope = Scope {
            params: vars.iter().map(|(n, _)| (n.clone(), Ty::Int)).collect(),
            ..Scope::default()
        };
        let args: Vec<Option<Expr>> = b.args.iter().map(|a| self.expr(a, &scope)).collect();
        let mut patterns = Vec::new();
        for p in &b.expect {
            let body = world
                .sensors
                .iter()
                .find(|s| s.name == p.sensor.name)
                .map(|s| s.body);
            if body.is_none() {
                let pr = Problem::at(
                    "dps::check::unknown_sensor",
                    format!("unknown sensor `{}`", p.sensor.name),
                    p.sensor.span,
                    "not declared",
                );
                let pr = did_you_mean(
                    pr,
                    &p.sensor.name,
                    world.sensors.iter().map(|s| s.name.as_str()),
                );
                self.problems
                    .push(pr.help_or("expect observations of a declared sensor"));
                continue;
            }
            let sensor = world.sensors.iter().find(|s| s.name == p.sensor.name);
            let mut fields = Vec::new();
            for (n, e) in &p.fields {
                if let Some(s) = sensor
                    && !s.fields.iter().any(|f| f.name == n.name)
                {
                    let pr = Problem::at(
                        "dps::check::unknown_property",
                        format!("sensor `{}` does not report `{}`", s.name, n.name),
                        n.span,
                        "not reported",
                    );
                    let pr = did_you_mean(pr, &n.name, s.fields.iter().map(|f| f.name.as_str()));
                    self.problems
                        .push(pr.help_or("expect only properties the sensor reports"));
                    continue;
                }
                let Some(x) = self.expr(e, &scope) else {
                    continue;
                };
                // The expected value must be of the type the sensor reports; a number the sensor
                // reports as a float (computed or noisy) is expected as a float.
                let reported = sensor.and_then(|s| s.fields.iter().find(|f| f.name == n.name));
                let as_float =
                    reported.is_some_and(|f| f.value.ty == Ty::Float || f.noise.is_some());
                if let Some(f) = reported {
                    let fits = f.value.ty == x.ty || (numeric(f.value.ty) && numeric(x.ty));
                    if !fits {
                        self.problems.push(
                            Problem::at(
                                "dps::check::type",
                                format!(
                                    "sensor `{}` reports `{}` as a {}, not a {}",
                                    p.sensor.name, n.name, f.value.ty, x.ty
                                ),
                                e.span,
                                format!("a {}", x.ty),
                            )
                            .help(format!("expect a {} here", f.value.ty)),
                        );
                        continue;
                    }
                }
                fields.push((n.name.clone(), x, as_float));
            }
            patterns.push((p.sensor.name.clone(), body.unwrap_or(false), fields));
        }
        if args.iter().any(|a| a.is_none()) {
            return;
        }
        let args: Vec<Expr> = args.into_iter().flatten().collect();
        let mut reported = false;
        for t in &tuples {
            let env: Vec<body::Value> = t.iter().map(|i| body::Value::Int(*i)).collect();
            let mut call_args = Vec::new();
            for (a, p) in args.iter().zip(&spec.params) {
                let v =
                    crate::world::eval_param_expr(a, &env).and_then(|v| to_body_value(&v, &p.kind));
                match v {
                    Some(v) => call_args.push(v),
                    None => {
                        if !reported {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::range",
                                    format!(
                                        "bootstrap argument `{}` does not fit parameter `{}`",
                                        a_text(a),
                                        p.name
                                    ),
                                    a.span,
                                    format!("must be {}", kind_words(&p.kind)),
                                )
                                .help(
                                    "keep bootstrap arguments inside the action's parameter ranges",
                                ),
                            );
                            reported = true;
                        }
                    }
                }
            }
            if call_args.len() != spec.params.len() {
                continue;
            }
            let mut post = Vec::new();
            for (sensor, body, fields) in &patterns {
                let mut props = BTreeMap::new();
                for (n, e, as_float) in fields {
                    let v = crate::world::eval_param_expr(e, &env).map(|v| match v {
                        Val::Int(i) if *as_float => Val::Float(i as f64),
                        v => v,
                    });
                    if let Some(v) = v.and_then(|v| crate::world::to_observed(&v)) {
                        props.insert(n.clone(), v);
                    }
                }
                post.push(Observation {
                    sensor: sensor.clone(),
                    body: *body,
                    props,
                });
            }
            out.bootstrap.push(BootstrapSchema {
                action: ActionCall::new(spec.name.clone(), call_args),
                post,
            });
        }
    }

    fn experiment(&mut self, x: &ast::ExperimentBlock) -> Vec<Stage> {
        let mut stages: Vec<Stage> = Vec::new();
        let mut pending_reset = false;
        for en in &x.entries {
            match en {
                ast::ExperimentEntry::Reset(_) => pending_reset = true,
                ast::ExperimentEntry::Stage(s) => {
                    if let Some(prev) = stages.iter().find(|p| p.name == s.name.name) {
                        self.problems.push(
                            Problem::at(
                                "dps::check::duplicate",
                                format!("stage `{}` is declared twice", s.name.name),
                                s.name.span,
                                "second stage",
                            )
                            .label(prev.span, "first stage")
                            .help("give each stage its own name"),
                        );
                        continue;
                    }
                    let mut st = Stage {
                        name: s.name.name.clone(),
                        on_start: Vec::new(),
                        after_each: Vec::new(),
                        limit: None,
                        until: None,
                        span: s.name.span,
                    };
                    if std::mem::take(&mut pending_reset) {
                        st.on_start.push(StageOp::ResetWorld);
                    }
                    let mut limit_span: Option<Span> = None;
                    for it in &s.items {
                        match it {
                            ast::StageItem::Run(n, sp) | ast::StageItem::AtMost(n, sp) => {
                                if let Some(prev) = limit_span {
                                    self.problems.push(
                                        Problem::at(
                                            "dps::check::duplicate",
                                            "the stage's length is given twice",
                                            *sp,
                                            "second length",
                                        )
                                        .label(prev, "first length")
                                        .help("give one `run N` or one `at most N`"),
                                    );
                                    continue;
                                }
                                limit_span = Some(*sp);
                                match n.0.parse::<u32>() {
                                    Ok(v) if v >= 1 => st.limit = Some(v),
                                    _ => self.problems.push(
                                        Problem::at(
                                            "dps::check::range",
                                            format!("`{}` is not a number of executions", n.0),
                                            n.1,
                                            "executions",
                                        )
                                        .help("write a whole number from 1 up"),
                                    ),
                                }
                            }
                            ast::StageItem::Until(e, sp) => {
                                if st.until.is_some() {
                                    self.problems.push(
                                        Problem::at(
                                            "dps::check::duplicate",
                                            "the stage has two `until`s",
                                            *sp,
                                            "second `until`",
                                        )
                                        .help("give one `until`; join conditions with `,` (all hold) or `or`"),
                                    );
                                    continue;
                                }
                                let mut scope = Scope::default();
                                let c = self.condition(e, &mut scope, *sp);
                                st.until = Some(c);
                            }
                            ast::StageItem::AfterEach(ops, _) => {
                                for o in ops {
                                    if let Some(op) = self.stage_op(o) {
                                        st.after_each.push(op);
                                    }
                                }
                            }
                            ast::StageItem::Op(o) => {
                                if let Some(op) = self.stage_op(o) {
                                    st.on_start.push(op);
                                }
                            }
                        }
                    }
                    if st.limit.is_none() && limit_span.is_none() {
                        let p = if st.until.is_some() {
                            Problem::at("dps::check::unbounded_stage", format!("stage `{}` may never end", st.name), s.name.span, "no limit").help("add `at most N` so that the stage stops even if its `until` never holds")
                        } else {
                            Problem::at(
                                "dps::check::unbounded_stage",
                                format!("stage `{}` does not say how long it runs", st.name),
                                s.name.span,
                                "no length",
                            )
                            .help("add `run N`, or `until …` with `at most N`")
                        };
                        self.problems.push(p);
                    }
                    stages.push(st);
                }
            }
        }
        if pending_reset && let Some(ast::ExperimentEntry::Reset(sp)) = x.entries.last() {
            self.problems.push(
                Problem::at(
                    "dps::check::dangling_reset",
                    "`reset` after the last stage does nothing",
                    *sp,
                    "nothing follows",
                )
                .help("remove it, or add the stage it should come before"),
            );
        }
        stages
    }

    fn stage_op(&mut self, o: &ast::StageOpDecl) -> Option<StageOp> {
        match o {
            ast::StageOpDecl::Add(e) => {
                let def = self.entity(e, false)?;
                Some(StageOp::Add(def))
            }
            ast::StageOpDecl::Remove(n, _) | ast::StageOpDecl::Reset(Some(n), _) => {
                if !self.entity_names.contains_key(&n.name) {
                    let p = Problem::at(
                        "dps::check::unknown_entity",
                        format!("unknown entity `{}`", n.name),
                        n.span,
                        "not declared",
                    );
                    let p = did_you_mean(p, &n.name, self.entity_names.keys().map(|s| s.as_str()));
                    self.problems
                        .push(p.help_or("name an object or body of the world"));
                    return None;
                }
                Some(match o {
                    ast::StageOpDecl::Remove(..) => StageOp::Remove(n.name.clone()),
                    _ => StageOp::ResetEntity(n.name.clone()),
                })
            }
            ast::StageOpDecl::Reset(None, _) => Some(StageOp::ResetWorld),
        }
    }

    fn hardware(&mut self, h: &ast::HardwareBlock, world: &WorldModel) -> Option<HardwareProfile> {
        let mut prof = HardwareProfile {
            name: h.name.name.clone(),
            command_port: String::new(),
            status_port: None,
            success: Vec::new(),
            failure: Vec::new(),
            pending: Vec::new(),
            timeout_s: 60.0,
            actions: BTreeMap::new(),
            perception: PerceptionSource::Read {
                port: String::new(),
            },
            observations: Vec::new(),
            home: None,
            span: h.name.span,
        };
        let before = self.problems.len();
        let mut has_perception = false;
        let mut has_commands = false;
        for it in &h.items {
            match it {
                HwItemRef::Port { role, port, .. } => {
                    self.port_name(port);
                    match role.name.as_str() {
                        "commands" => {
                            prof.command_port = port.0.clone();
                            has_commands = true;
                        }
                        "status" => prof.status_port = Some(port.0.clone()),
                        _ => {
                            prof.perception = PerceptionSource::Read {
                                port: port.0.clone(),
                            };
                            has_perception = true;
                        }
                    }
                }
                HwItemRef::Reply { kind, text, .. } => match kind.name.as_str() {
                    "success" => prof.success.push(text.0.clone()),
                    "failure" => prof.failure.push(text.0.clone()),
                    _ => prof.pending.push(text.0.clone()),
                },
                HwItemRef::Timeout(t, _) => {
                    if let Some(x) = self.number(t, "timeout") {
                        if x > 0.0 {
                            prof.timeout_s = x
                        } else {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::range",
                                    "a timeout must be positive",
                                    t.1,
                                    "timeout",
                                )
                                .help("write e.g. `timeout 60s`"),
                            );
                        }
                    }
                }
                HwItemRef::Action {
                    action,
                    template,
                    span,
                } => {
                    let Some(a) = world.action(&action.name) else {
                        let p = Problem::at(
                            "dps::check::unknown_action",
                            format!("unknown action `{}`", action.name),
                            action.span,
                            "not declared",
                        );
                        let p = did_you_mean(
                            p,
                            &action.name,
                            world.actions.iter().map(|a| a.spec.name.as_str()),
                        );
                        self.problems
                            .push(p.help_or("map only the scenario's actions"));
                        continue;
                    };
                    if prof.actions.contains_key(&action.name) {
                        self.problems.push(
                            Problem::at(
                                "dps::check::duplicate",
                                format!("action `{}` is mapped twice", action.name),
                                action.span,
                                "mapped again",
                            )
                            .help("map each action once"),
                        );
                        continue;
                    }
                    let scope = Scope {
                        params: a
                            .spec
                            .params
                            .iter()
                            .map(|p| (p.name.clone(), param_ty(&p.kind)))
                            .collect(),
                        ..Scope::default()
                    };
                    if let Some(items) = self.template(&template.0, template.1, &scope) {
                        prof.actions.insert(
                            action.name.clone(),
                            CommandTemplate {
                                text: template.0.clone(),
                                items,
                                span: *span,
                            },
                        );
                    }
                }
                HwItemRef::Home(c, sp) => {
                    if prof.home.is_some() {
                        self.problems.push(
                            Problem::at(
                                "dps::check::duplicate",
                                "the home command is given twice",
                                *sp,
                                "second `home`",
                            )
                            .help("give one `home sends \"…\"`"),
                        );
                    } else if let Some(items) = self.template(&c.0, c.1, &Scope::default()) {
                        prof.home = Some(items);
                    }
                }
                HwItemRef::PerceiveRead(p, _) => {
                    self.port_name(p);
                    prof.perception = PerceptionSource::Read { port: p.0.clone() };
                    has_perception = true;
                }
                HwItemRef::PerceiveSend(c, _) => {
                    if let Some(items) = self.template(&c.0, c.1, &Scope::default()) {
                        prof.perception = PerceptionSource::Send { command: items };
                        has_perception = true;
                    }
                }
                HwItemRef::Observe {
                    name,
                    sensor,
                    fields,
                    span,
                } => {
                    let s = world.sensors.iter().find(|s| s.name == sensor.name);
                    if s.is_none() {
                        let p = Problem::at(
                            "dps::check::unknown_sensor",
                            format!("unknown sensor `{}`", sensor.name),
                            sensor.span,
                            "not declared",
                        );
                        let p = did_you_mean(
                            p,
                            &sensor.name,
                            world.sensors.iter().map(|s| s.name.as_str()),
                        );
                        self.problems.push(p.help_or(
                            "observations from the robot become observations of a declared sensor",
                        ));
                        continue;
                    }
                    let mut fms = Vec::new();
                    for f in fields {
                        if let Some(s) = s
                            && !s.fields.iter().any(|x| x.name == f.prop.name)
                        {
                            let p = Problem::at(
                                "dps::check::unknown_property",
                                format!("sensor `{}` does not report `{}`", s.name, f.prop.name),
                                f.prop.span,
                                "not reported",
                            );
                            let p = did_you_mean(
                                p,
                                &f.prop.name,
                                s.fields.iter().map(|x| x.name.as_str()),
                            );
                            self.problems.push(p.help_or("map only properties the sensor reports, so the robot and the simulator agree"));
                            continue;
                        }
                        let from = f.from.as_ref().and_then(|r| self.range(r));
                        fms.push(FieldMap {
                            prop: f.prop.name.clone(),
                            source: f.source.name.clone(),
                            from,
                        });
                    }
                    prof.observations.push(ObservationMap {
                        reply_name: name.name.clone(),
                        sensor: sensor.name.clone(),
                        fields: fms,
                        span: *span,
                    });
                }
            }
        }
        if !has_commands {
            self.problems.push(
                Problem::at(
                    "dps::check::hardware_incomplete",
                    format!("hardware profile `{}` has no command port", h.name.name),
                    h.name.span,
                    "where do commands go?",
                )
                .help("add `port commands \"/robot/cmd:io\"`"),
            );
        }
        if !has_perception {
            self.problems.push(
                Problem::at(
                    "dps::check::hardware_incomplete",
                    format!(
                        "hardware profile `{}` does not say where perceptions come from",
                        h.name.name
                    ),
                    h.name.span,
                    "no perceptions",
                )
                .help("add `perceive read \"/port\"` or `perceive send \"command\"`"),
            );
        }
        if prof.success.is_empty() {
            self.problems.push(
                Problem::at(
                    "dps::check::hardware_incomplete",
                    format!(
                        "hardware profile `{}` does not say which reply is a success",
                        h.name.name
                    ),
                    h.name.span,
                    "no success reply",
                )
                .help("add e.g. `success \"[ack]\"`"),
            );
        }
        let attempted: Vec<&str> = h
            .items
            .iter()
            .filter_map(|i| match i {
                HwItemRef::Action { action, .. } => Some(action.name.as_str()),
                _ => None,
            })
            .collect();
        for a in &world.actions {
            // A mapping that failed to check was reported already.
            if !prof.actions.contains_key(&a.spec.name)
                && !attempted.contains(&a.spec.name.as_str())
            {
                self.problems.push(
                    Problem::at(
                        "dps::check::unmapped_action",
                        format!(
                            "hardware profile `{}` does not map action `{}`",
                            h.name.name, a.spec.name
                        ),
                        h.name.span,
                        "incomplete profile",
                    )
                    .label(a.span, "action declared here")
                    .help(format!("add `action {} sends \"…\"`", a.spec.name)),
                );
            }
        }
        (self.problems.len() == before).then_some(prof)
    }

    fn port_name(&mut self, (p, s): &(String, Span)) {
        if !p.starts_with('/') || p.len() < 2 || p.chars().any(|c| c.is_whitespace()) {
            self.problems.push(Problem::at("dps::check::port_name", format!("`{p}` is not a YARP port name"), *s, "port name").help("port names start with `/` and have no spaces, e.g. `/sandbox/ActionsCommand:i`"));
        }
    }

    /// Tokenise a command template into Bottle items; `{expr}` holes are checked in `scope`.
    fn template(&mut self, text: &str, span: Span, scope: &Scope) -> Option<Vec<BottleItem>> {
        let mut stack: Vec<Vec<BottleItem>> = vec![Vec::new()];
        let bytes = text.as_bytes();
        let raw_start = span.start;
        let mut i = 0;
        let mut ok = true;
        // Offsets into the file are only exact when the string has no escapes.
        let exact = !self.sources.text(span).contains('\\');
        let at = |a: usize, b: usize| {
            if exact {
                Span::new(span.file, raw_start + a, raw_start + b)
            } else {
                span
            }
        };
        while i < bytes.len() {
            let c = bytes[i];
            if c.is_ascii_whitespace() {
                i += 1;
                continue;
            }
            match c {
                b'(' => {
                    stack.push(Vec::new());
                    i += 1;
                }
                b')' => {
                    if stack.len() < 2 {
                        self.problems.push(
                            Problem::at(
                                "dps::check::template",
                                "unmatched `)` in the command",
                                at(i, i + 1),
                                "no `(` before it",
                            )
                            .help("balance the brackets"),
                        );
                        return None;
                    }
                    let l = stack.pop().unwrap_or_default();
                    if let Some(top) = stack.last_mut() {
                        top.push(BottleItem::List(l));
                    }
                    i += 1;
                }
                b'[' => {
                    let end = text[i..].find(']').map(|e| i + e);
                    let Some(end) = end else {
                        self.problems.push(
                            Problem::at(
                                "dps::check::template",
                                "unclosed `[` in the command",
                                at(i, i + 1),
                                "no `]`",
                            )
                            .help("a vocab is written `[name]`"),
                        );
                        return None;
                    };
                    if let Some(top) = stack.last_mut() {
                        top.push(BottleItem::Vocab(text[i + 1..end].to_string()));
                    }
                    i = end + 1;
                }
                b'{' => {
                    let end = text[i..].find('}').map(|e| i + e);
                    let Some(end) = end else {
                        self.problems.push(
                            Problem::at(
                                "dps::check::template",
                                "unclosed `{` in the command",
                                at(i, i + 1),
                                "no `}`",
                            )
                            .help("a hole is written `{expression}`"),
                        );
                        return None;
                    };
                    let inner = &text[i + 1..end];
                    let off = if exact { raw_start + i + 1 } else { span.start };
                    match crate::syntax::parse_expr(span.file, inner, off) {
                        Ok(e) => match self.expr(&e, scope) {
                            Some(x)
                                if matches!(x.ty, Ty::Int | Ty::Float | Ty::Symbol | Ty::Bool) =>
                            {
                                if let Some(top) = stack.last_mut() {
                                    top.push(BottleItem::Hole(x));
                                }
                            }
                            Some(x) => {
                                self.problems.push(
                                    Problem::at(
                                        "dps::check::type",
                                        format!("a command cannot send a {}", x.ty),
                                        at(i, end + 1),
                                        "hole",
                                    )
                                    .help("send numbers or symbols"),
                                );
                                ok = false;
                            }
                            None => ok = false,
                        },
                        Err(p) => {
                            self.problems.push(p);
                            ok = false;
                        }
                    }
                    i = end + 1;
                }
                b'"' => {
                    let end = text[i + 1..].find('"').map(|e| i + 1 + e);
                    let Some(end) = end else {
                        self.problems.push(
                            Problem::at(
                                "dps::check::template",
                                "unclosed string in the command",
                                at(i, i + 1),
                                "no closing quote",
                            )
                            .help("close the string"),
                        );
                        return None;
                    };
                    if let Some(top) = stack.last_mut() {
                        top.push(BottleItem::Str(text[i + 1..end].to_string()));
                    }
                    i = end + 1;
                }
                _ => {
                    let end = text[i..]
                        .find(|ch: char| ch.is_whitespace() || "()[]{}\"".contains(ch))
                        .map(|e| i + e)
                        .unwrap_or(text.len());
                    let tok = &text[i..end];
                    let item = if let Ok(n) = tok.parse::<i64>() {
                        BottleItem::Int(n)
                    } else if let Some(f) = num(tok).filter(|_| {
                        tok.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '.')
                    }) {
                        BottleItem::Float(f)
                    } else {
                        BottleItem::Word(tok.to_string())
                    };
                    if let Some(top) = stack.last_mut() {
                        top.push(item);
                    }
                    i = end.max(i + 1);
                }
            }
        }
        if stack.len() != 1 {
            self.problems.push(
                Problem::at(
                    "dps::check::template",
                    "unclosed `(` in the command",
                    span,
                    "unbalanced",
                )
                .help("balance the brackets"),
            );
            return None;
        }
        if ok { stack.pop() } else { None }
    }
}

use ast::HwItem as HwItemRef;

fn round9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

fn a_text(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Lit(v) => v.to_string(),
        _ => "this".into(),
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

pub fn kind_words(k: &ParamKind) -> String {
    match k {
        ParamKind::Int { min, max } => format!("a whole number from {min} to {max}"),
        ParamKind::Float { min, max } => format!("a number from {min} to {max}"),
        ParamKind::Sym { choices } => format!(
            "one of {}",
            choices
                .iter()
                .map(|c| format!("`{c}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        ParamKind::Bool => "`true` or `false`".into(),
    }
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
            Some(body::Value::Sym(s.clone()))
        }
        (Val::Bool(b), ParamKind::Bool) => Some(body::Value::Bool(*b)),
        _ => None,
    }
}
