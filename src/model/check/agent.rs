//! The `agent` block: weights, excitation, thresholds, and the bootstrap schemas expanded.

use super::*;

impl Checker<'_> {
    pub(super) fn agent(&mut self, a: &ast::AgentBlock, world: &WorldModel, out: &mut AgentConfig) {
        // The preset first, then the switches that refine it, wherever they are written.
        let mut switches: Vec<&(ast::Ident, (String, Span))> = Vec::new();
        let mut adapts: Vec<&ast::AdaptDecl> = Vec::new();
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
                    Some(m) => out.set_excitation(m),
                    None => {
                        let p = Problem::at(
                            "dps::check::unknown_excitation",
                            format!("unknown excitation model `{}`", id.name),
                            id.span,
                            "not a model",
                        );
                        let p = did_you_mean(p, &id.name, ExcitationModel::NAMES.iter().copied());
                        self.problems.push(p.help_or(
                            "the presets are `paper`, `authors` and `play` (the default)",
                        ));
                    }
                },
                ast::AgentItem::Readings(items) => switches.extend(items),
                ast::AgentItem::Adapt(rules) => adapts.extend(rules),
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
        self.adapt(&adapts, out);
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        for (name, (value, vspan)) in switches {
            if seen.insert(name.name.as_str(), name.span).is_some() {
                self.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("reading `{}` is given twice", name.name),
                        name.span,
                        "given again",
                    )
                    .help("give each reading once"),
                );
                continue;
            }
            if let Err(e) = out.readings.set(&name.name, value) {
                let unknown_name = Readings::values(&name.name).is_none();
                let (code, span, label) = if unknown_name {
                    ("dps::check::unknown_reading", name.span, "not a reading")
                } else {
                    (
                        "dps::check::reading_value",
                        *vspan,
                        "not a value of this reading",
                    )
                };
                let p = Problem::at(code, e.message.clone(), span, label);
                let word = if unknown_name { &name.name } else { value };
                let p = did_you_mean(p, word, e.expected.iter().copied());
                self.problems.push(p.help_or(if unknown_name {
                    "the readings are listed in docs/model.md (`dps run --set NAME=VALUE` sets one too)"
                } else {
                    "docs/model.md says what each value means"
                }));
            }
        }
    }

    pub(super) fn bootstrap(
        &mut self,
        b: &ast::BootstrapDecl,
        world: &WorldModel,
        out: &mut AgentConfig,
    ) {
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
        // Generator variables (name, type) and the tuples of their values, in expansion order.
        let mut vars: Vec<(String, Ty)> = Vec::new();
        let mut tuples: Vec<Vec<body::Value>> = vec![vec![]];
        for g in &b.generators {
            // The values of this generator, one or two variables each.
            let values: Vec<Vec<body::Value>> = match g {
                ast::Generator::Cell(x, y, _) => {
                    vars.push((x.name.clone(), Ty::Int));
                    vars.push((y.name.clone(), Ty::Int));
                    // Column by column (x outer): the order is the bootstrap schemas' age, which
                    // breaks excitation ties (docs/model.md, docs/language.md).
                    (0..self.width)
                        .flat_map(|xx| {
                            (0..self.height)
                                .map(move |yy| vec![body::Value::Int(xx), body::Value::Int(yy)])
                        })
                        .collect()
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
                            .help("write e.g. `x in 0..4`, or list values: `h in {left, right}`"),
                        );
                        return;
                    }
                    vars.push((v.name.clone(), Ty::Int));
                    (lo as i64..=hi as i64)
                        .map(|i| vec![body::Value::Int(i)])
                        .collect()
                }
                ast::Generator::Set(v, items, _) => {
                    let Some((ty, values)) = self.generator_set(items) else {
                        return;
                    };
                    vars.push((v.name.clone(), ty));
                    values.into_iter().map(|x| vec![x]).collect()
                }
            };
            if tuples.len().saturating_mul(values.len()) > 100_000 {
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
            let mut next = Vec::with_capacity(tuples.len() * values.len());
            for t in &tuples {
                for v in &values {
                    let mut t2 = t.clone();
                    t2.extend(v.iter().cloned());
                    next.push(t2);
                }
            }
            tuples = next;
        }
        let scope = Scope {
            params: vars.clone(),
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
        let mut mistyped = false;
        for ((a, src), p) in args.iter().zip(&b.args).zip(&spec.params) {
            let fits = match &p.kind {
                ParamKind::Int { .. } => a.ty == Ty::Int,
                ParamKind::Float { .. } => numeric(a.ty),
                ParamKind::Sym { .. } => a.ty == Ty::Symbol,
                ParamKind::Bool => a.ty == Ty::Bool,
            };
            if fits {
                continue;
            }
            mistyped = true;
            let text = self.sources.text(src.span).to_string();
            let want = param_ty(&p.kind);
            let help = match &p.kind {
                ParamKind::Sym { choices } => format!(
                    "`{}` is {}: list the values, e.g. `for {} in {{{}}}`",
                    p.name,
                    p.kind.describe(),
                    generator_of(a, &vars).unwrap_or("v"),
                    choices.join(", ")
                ),
                k => format!("`{}` is {}", p.name, k.describe()),
            };
            self.problems.push(
                Problem::at(
                    "dps::check::type",
                    format!(
                        "bootstrap argument `{text}` is a {}, but parameter `{}` of `{}` takes a {want}",
                        a.ty, p.name, spec.name
                    ),
                    src.span,
                    format!("a {}", a.ty),
                )
                .help(help),
            );
        }
        if mistyped {
            return;
        }
        let mut reported = false;
        for t in &tuples {
            let env: &[body::Value] = t;
            let mut call_args = Vec::new();
            for (a, p) in args.iter().zip(&spec.params) {
                let value = crate::world::eval_param_expr(a, env);
                match value.as_ref().and_then(|v| to_body_value(v, &p.kind)) {
                    Some(v) => call_args.push(v),
                    None => {
                        if !reported {
                            let when: Vec<String> = vars
                                .iter()
                                .zip(env)
                                .map(|((n, _), v)| format!("{n} = {v}"))
                                .collect();
                            let when = if when.is_empty() || generator_of(a, &vars).is_some() {
                                String::new()
                            } else {
                                format!(" when {}", when.join(", "))
                            };
                            let gives = match &value {
                                Some(v) => format!("is `{v}`{when}"),
                                None => format!("cannot be computed{when}"),
                            };
                            self.problems.push(
                                Problem::at(
                                    "dps::check::range",
                                    format!(
                                        "bootstrap argument `{}` {gives}, which does not fit parameter `{}` of `{}`",
                                        self.sources.text(a.span),
                                        p.name,
                                        spec.name
                                    ),
                                    a.span,
                                    format!("must be {}", p.kind.describe()),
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
                let mut props = crate::body::Props::new();
                for (n, e, as_float) in fields {
                    let v = crate::world::eval_param_expr(e, env).map(|v| match v {
                        Val::Int(i) if *as_float => Val::Float(i as f64),
                        v => v,
                    });
                    if let Some(v) = v.and_then(|v| crate::world::to_observed(&v)) {
                        props.insert(crate::body::Name::from(n.as_str()), v);
                    }
                }
                post.push(Observation {
                    sensor: crate::body::Name::from(sensor.as_str()),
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
}

fn round9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// The generator variable an argument is, if it is one (for the help of a mistyped argument).
fn generator_of<'a>(a: &Expr, vars: &'a [(String, Ty)]) -> Option<&'a str> {
    match &a.kind {
        ExprKind::Param(i) => vars.get(*i).map(|(n, _)| n.as_str()),
        _ => None,
    }
}

impl Checker<'_> {
    /// The values of `v in {a, b, c}`: all of one type, none twice.
    fn generator_set(&mut self, items: &[ast::Literal]) -> Option<(Ty, Vec<body::Value>)> {
        let mut ty: Option<(Ty, Span)> = None;
        let mut values: Vec<body::Value> = Vec::new();
        let mut ok = true;
        for it in items {
            let (t, v) = match &it.kind {
                ast::LiteralKind::Symbol(s) => {
                    (Ty::Symbol, body::Value::Sym(body::Name::from(s.as_str())))
                }
                ast::LiteralKind::Bool(b) => (Ty::Bool, body::Value::Bool(*b)),
                ast::LiteralKind::Number(n) => match n.parse::<i64>() {
                    Ok(i) => (Ty::Int, body::Value::Int(i)),
                    Err(_) => match num(n) {
                        Some(f) => (Ty::Float, body::Value::Float(f)),
                        None => {
                            self.problems.push(
                                Problem::at(
                                    "dps::check::number",
                                    format!("`{n}` is not a usable number"),
                                    it.span,
                                    "out of range",
                                )
                                .help("use a finite number that fits in 64 bits"),
                            );
                            ok = false;
                            continue;
                        }
                    },
                },
                ast::LiteralKind::Position(..) => {
                    self.problems.push(
                        Problem::at(
                            "dps::check::type",
                            "a generator cannot list positions",
                            it.span,
                            "a position",
                        )
                        .help("use `for cell(x, y)`, or list the coordinates separately"),
                    );
                    ok = false;
                    continue;
                }
            };
            match ty {
                Some((first, fspan)) if first != t => {
                    self.problems.push(
                        Problem::at(
                            "dps::check::type",
                            format!(
                                "a generator lists values of one type, not a {first} and a {t}"
                            ),
                            it.span,
                            format!("a {t}"),
                        )
                        .label(fspan, format!("a {first}"))
                        .help("list values of one type, e.g. `{left, right}` or `{-1, 1}`"),
                    );
                    ok = false;
                    continue;
                }
                None => ty = Some((t, it.span)),
                _ => {}
            }
            if values.contains(&v) {
                self.problems.push(
                    Problem::at(
                        "dps::check::duplicate",
                        format!("`{v}` is listed twice"),
                        it.span,
                        "listed again",
                    )
                    .help("list each value once"),
                );
                ok = false;
                continue;
            }
            values.push(v);
        }
        match ty {
            Some((t, _)) if ok => Some((t, values)),
            _ => None,
        }
    }
}
