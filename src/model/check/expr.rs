//! Conditions, expressions, sensor fields and rule effects.

use super::*;

impl Checker<'_> {
    pub(super) fn condition(
        &mut self,
        clauses: &[ast::Clause],
        scope: &mut Scope,
        span: Span,
    ) -> Condition {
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

    pub(super) fn shadow_check(&mut self, var: &ast::Ident, scope: &Scope) {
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
    pub(super) fn expr_of(&mut self, e: &ast::Expr, scope: &Scope, want: Ty) -> Option<Expr> {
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

    pub(super) fn expr(&mut self, e: &ast::Expr, scope: &Scope) -> Option<Expr> {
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
            ast::ExprKind::Grid => {
                self.problems.push(
                    Problem::at(
                        "dps::check::type",
                        "`grid` is not a value",
                        span,
                        "the grid",
                    )
                    .help("read its size: `grid.width`, `grid.height`; test a cell with `inside(x, y)`"),
                );
                None
            }
            ast::ExprKind::Field(base, field) if matches!(base.kind, ast::ExprKind::Grid) => {
                match field.name.as_str() {
                    "width" => mk(ExprKind::Lit(Val::Int(self.width)), Ty::Int),
                    "height" => mk(ExprKind::Lit(Val::Int(self.height)), Ty::Int),
                    other => {
                        let p = Problem::at(
                            "dps::check::unknown_property",
                            format!("the grid has no `{other}`"),
                            field.span,
                            "not a side of the grid",
                        );
                        let p = did_you_mean(p, other, ["width", "height"].into_iter());
                        self.problems
                            .push(p.help_or("the grid has `width` and `height`"));
                        None
                    }
                }
            }
            ast::ExprKind::Call(f, args) if f.name == "inside" => self.inside(args, scope, span),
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
                const FUNCS: [&str; 6] = ["gone", "round", "abs", "min", "max", "inside"];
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
                        self.problems.push(p.help_or(
                            "the functions are `gone`, `round`, `abs`, `min`, `max` and `inside`",
                        ));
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

    /// `inside(x, y)` or `inside(p)`: the cell is on the grid. The grid is fixed when a scenario
    /// is checked, so the test is written out as comparisons with its sides.
    fn inside(&mut self, args: &[ast::Expr], scope: &Scope, span: Span) -> Option<Expr> {
        let (x, y) = match args {
            [p] => {
                let p = self.expr_of(p, scope, Ty::Position)?;
                (
                    Expr {
                        kind: ExprKind::PosX(Box::new(p.clone())),
                        ty: Ty::Int,
                        span: p.span,
                    },
                    Expr {
                        kind: ExprKind::PosY(Box::new(p.clone())),
                        ty: Ty::Int,
                        span: p.span,
                    },
                )
            }
            [a, b] => {
                let x = self.expr_of(a, scope, Ty::Int);
                let y = self.expr_of(b, scope, Ty::Int);
                (x?, y?)
            }
            _ => {
                self.problems.push(
                    Problem::at(
                        "dps::check::arity",
                        format!(
                            "`inside` takes a cell or two coordinates, not {} arguments",
                            args.len()
                        ),
                        span,
                        "wrong number of arguments",
                    )
                    .help("write `inside(x, y)` or `inside(o.at)`"),
                );
                return None;
            }
        };
        let lit = |v: i64| Expr {
            kind: ExprKind::Lit(Val::Int(v)),
            ty: Ty::Int,
            span,
        };
        let bin = |op, a: Expr, b: Expr| Expr {
            kind: ExprKind::Binary(op, Box::new(a), Box::new(b)),
            ty: Ty::Bool,
            span,
        };
        let within = |c: Expr, side: i64| {
            bin(
                BinOp::And,
                bin(BinOp::Ge, c.clone(), lit(0)),
                bin(BinOp::Lt, c, lit(side)),
            )
        };
        Some(bin(
            BinOp::And,
            within(x, self.width),
            within(y, self.height),
        ))
    }

    pub(super) fn fields(&mut self, fields: &[ast::Field], scope: &Scope) -> Vec<FieldDef> {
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
    pub(super) fn range_of(&self, e: &Expr) -> Option<(f64, f64)> {
        match &e.kind {
            ExprKind::Prop(_, p) => self.properties.get(p).and_then(|d| d.range),
            ExprKind::PosX(_) => Some((0.0, (self.width - 1) as f64)),
            ExprKind::PosY(_) => Some((0.0, (self.height - 1) as f64)),
            _ => None,
        }
    }

    pub(super) fn target(&mut self, t: &ast::Ident, scope: &Scope) -> Option<Expr> {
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

    pub(super) fn effect(
        &mut self,
        e: &ast::Effect,
        scope: &Scope,
        sensors: &[SensorDef],
    ) -> Option<Effect> {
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
}
