//! The `hardware` block: ports, replies, command templates, observation maps.

use super::*;

use ast::HwItem as HwItemRef;

impl Checker<'_> {
    pub(super) fn hardware(
        &mut self,
        h: &ast::HardwareBlock,
        world: &WorldModel,
    ) -> Option<HardwareProfile> {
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

    pub(super) fn port_name(&mut self, (p, s): &(String, Span)) {
        if !p.starts_with('/') || p.len() < 2 || p.chars().any(|c| c.is_whitespace()) {
            self.problems.push(Problem::at("dps::check::port_name", format!("`{p}` is not a YARP port name"), *s, "port name").help("port names start with `/` and have no spaces, e.g. `/sandbox/ActionsCommand:i`"));
        }
    }

    /// Tokenise a command template into Bottle items; `{expr}` holes are checked in `scope`.
    pub(super) fn template(
        &mut self,
        text: &str,
        span: Span,
        scope: &Scope,
    ) -> Option<Vec<BottleItem>> {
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
                    // The same limit as the scenario's own brackets: the Bottle is built, sent
                    // and matched recursively, so its depth must stay bounded.
                    if stack.len() > crate::syntax::MAX_NESTING {
                        self.problems.push(
                            Problem::at(
                                "dps::check::template_depth",
                                format!(
                                    "the command's lists are nested more than {} deep",
                                    crate::syntax::MAX_NESTING
                                ),
                                at(i, i + 1),
                                "this `(` is too deep",
                            )
                            .help("a robot command needs a few levels of lists at most"),
                        );
                        return None;
                    }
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
                    // Non-ASCII whitespace separates too; skip it whole.
                    let here = text[i..].chars().next().unwrap_or(' ');
                    if here.is_whitespace() {
                        i += here.len_utf8();
                        continue;
                    }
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
