//! The `experiment` block: stages and their operations.

use super::*;

impl Checker<'_> {
    pub(super) fn experiment(&mut self, x: &ast::ExperimentBlock) -> Vec<Stage> {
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
                        goal: None,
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
                            ast::StageItem::Goal(e, sp) => {
                                if st.goal.is_some() {
                                    self.problems.push(
                                        Problem::at(
                                            "dps::check::duplicate",
                                            "the stage has two `goal`s",
                                            *sp,
                                            "second `goal`",
                                        )
                                        .help(
                                            "give one `goal`; join conditions with `,` (all hold)",
                                        ),
                                    );
                                    continue;
                                }
                                let mut scope = Scope::default();
                                let c = self.condition(e, &mut scope, *sp);
                                st.goal = Some(c);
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
                        let p = if st.until.is_some() || st.goal.is_some() {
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

    pub(super) fn stage_op(&mut self, o: &ast::StageOpDecl) -> Option<StageOp> {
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
                if let (ast::StageOpDecl::Remove(_, span), Some((EntityKind::Body, decl))) =
                    (o, self.entity_names.get(&n.name))
                {
                    self.problems.push(
                        Problem::at(
                            "dps::check::remove_body",
                            format!("a stage removes `{}`, the agent's body", n.name),
                            *span,
                            "removes the body",
                        )
                        .label(*decl, "the body")
                        .help("the agent acts through its body and cannot play without it; remove objects, or `reset` the body to its start"),
                    );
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
}
