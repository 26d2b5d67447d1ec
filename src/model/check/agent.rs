//! The `agent` block: weights, excitation, thresholds, and the bootstrap schemas expanded.

use super::*;

impl Checker<'_> {
    pub(super) fn agent(&mut self, a: &ast::AgentBlock, world: &WorldModel, out: &mut AgentConfig) {
        // The preset first, then the switches that refine it, wherever they are written.
        let mut switches: Vec<&(ast::Ident, (String, Span))> = Vec::new();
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
        // Generator variables and their values.
        let mut vars: Vec<(String, Vec<i64>)> = Vec::new();
        let mut tuples: Vec<Vec<i64>> = vec![vec![]];
        for g in &b.generators {
            match g {
                ast::Generator::Cell(x, y, _) => {
                    vars.push((x.name.clone(), vec![]));
                    vars.push((y.name.clone(), vec![]));
                    // Column by column (x outer): the order is the bootstrap schemas' age, which
                    // breaks excitation ties (docs/model.md, docs/language.md).
                    let mut next = Vec::new();
                    for t in &tuples {
                        for xx in 0..self.width {
                            for yy in 0..self.height {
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
}

fn round9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

fn a_text(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Lit(v) => v.to_string(),
        _ => "this".into(),
    }
}
