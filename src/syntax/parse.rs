//! pest parse tree → AST.

use pest::Parser;
use pest::iterators::Pair;

use super::ast::*;
use super::problem::Problem;
use super::source::{FileId, Span};

#[derive(pest_derive::Parser)]
#[grammar = "grammar/dps.pest"]
struct DpsParser;

/// Brackets nested deeper than this are refused before pest runs, so that no input can
/// exhaust the stack of the recursive-descent parser.
pub const MAX_NESTING: usize = 64;

/// The most nodes one expression may have, and the most clauses one condition may have: the
/// checker and the world walk them recursively, so their depth must stay bounded (no rule of
/// any world needs more).
pub const MAX_EXPR_NODES: usize = 1000;
pub const MAX_CLAUSES: usize = 200;

type P<'i> = Pair<'i, Rule>;

struct Cx {
    file: FileId,
    /// Nodes built so far in the current top-level expression.
    nodes: std::cell::Cell<usize>,
    over_budget: std::cell::Cell<bool>,
    /// Problems found while building the AST (too complex expressions and conditions).
    problems: std::cell::RefCell<Vec<Problem>>,
}

impl Cx {
    /// The current expression is over its node budget: say so, once.
    fn exceeded(&self, span: Span) {
        if !self.over_budget.replace(true) {
            self.problems.borrow_mut().push(
                Problem::at(
                    "dps::parse::too_complex",
                    format!("this expression has more than {MAX_EXPR_NODES} parts"),
                    span,
                    "the expression goes on past here",
                )
                .help("split it over several rules or clauses"),
            );
        }
    }

    fn new(file: FileId) -> Cx {
        Cx {
            file,
            nodes: std::cell::Cell::new(0),
            over_budget: std::cell::Cell::new(false),
            problems: std::cell::RefCell::new(Vec::new()),
        }
    }
}

impl Cx {
    fn span(&self, p: &P) -> Span {
        let s = p.as_span();
        Span::new(self.file, s.start(), s.end())
    }
    fn ident(&self, p: P) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(&p),
        }
    }
    fn text(&self, p: P) -> (String, Span) {
        (p.as_str().to_string(), self.span(&p))
    }
}

/// Parse one file; all syntax problems come back together (today pest stops at the first
/// syntax error, so that is at most one, plus a nesting problem).
pub fn parse_file(file: FileId, source: &str) -> Result<File, Vec<Problem>> {
    if let Some(p) = nesting_problem(file, source) {
        return Err(vec![p]);
    }
    pest::set_error_detail(true);
    let mut pairs = match DpsParser::parse(Rule::file, source) {
        Ok(p) => p,
        Err(e) => return Err(vec![syntax_problem(file, source, e)]),
    };
    let cx = Cx::new(file);
    let mut out = File::default();
    let Some(root) = pairs.next() else {
        return Ok(out);
    };
    for p in root.into_inner() {
        match p.as_rule() {
            Rule::header => {
                if let Some(v) = p.into_inner().nth(1) {
                    out.version = Some(cx.text(v));
                }
            }
            Rule::EOI => {}
            _ => out.items.push(item(&cx, p)),
        }
    }
    let problems = cx.problems.into_inner();
    if problems.is_empty() {
        Ok(out)
    } else {
        Err(problems)
    }
}

/// Parse a lone expression (the `{…}` holes of hardware command templates); `offset` is where
/// the text starts in its file, so spans point into the file.
pub fn parse_expr(file: FileId, text: &str, offset: usize) -> Result<Expr, Problem> {
    let shift = |mut p: Problem| {
        for (s, _) in p.labels.iter_mut() {
            s.start += offset;
            s.end += offset;
        }
        p
    };
    if let Some(p) = nesting_problem(file, text) {
        return Err(shift(p));
    }
    pest::set_error_detail(true);
    // A lone expression must use the whole text.
    let padded = text.to_string();
    match DpsParser::parse(Rule::expr, &padded) {
        Ok(mut pairs) => {
            let Some(p) = pairs.next() else {
                return Err(shift(Problem::at(
                    "dps::parse::syntax",
                    "expected an expression",
                    Span::new(file, 0, text.len()),
                    "here",
                )));
            };
            if p.as_span().end() != text.trim_end().len() {
                let at = p.as_span().end();
                return Err(shift(Problem::at(
                    "dps::parse::syntax",
                    "unexpected text after the expression",
                    Span::new(file, at, text.len()),
                    "not part of the expression",
                )));
            }
            let cx = Cx::new(file);
            let mut e = expr(&cx, p);
            if let Some(p) = cx.problems.into_inner().into_iter().next() {
                return Err(shift(p));
            }
            shift_expr(&mut e, offset);
            Ok(e)
        }
        Err(e) => Err(shift(syntax_problem(file, text, e))),
    }
}

/// Parse a lone condition (`dps plan --goal "gone(cube)"`): the clauses of a `cond`, which
/// must use the whole text; `file` is the text's own entry in the sources.
pub fn parse_condition(file: FileId, text: &str) -> Result<Vec<Clause>, Problem> {
    if let Some(p) = nesting_problem(file, text) {
        return Err(p);
    }
    pest::set_error_detail(true);
    match DpsParser::parse(Rule::cond, text) {
        Ok(mut pairs) => {
            let Some(p) = pairs.next() else {
                return Err(Problem::at(
                    "dps::parse::syntax",
                    "expected a condition",
                    Span::new(file, 0, text.len()),
                    "here",
                ));
            };
            let end = p.as_span().end();
            if end != text.trim_end().len() {
                return Err(Problem::at(
                    "dps::parse::syntax",
                    "unexpected text after the condition",
                    Span::new(file, end, text.len()),
                    "not part of the condition",
                ));
            }
            let cx = Cx::new(file);
            let c = clauses(&cx, p);
            match cx.problems.into_inner().into_iter().next() {
                Some(p) => Err(p),
                None => Ok(c),
            }
        }
        Err(e) => Err(syntax_problem(file, text, e)),
    }
}

fn shift_expr(e: &mut Expr, by: usize) {
    e.span.start += by;
    e.span.end += by;
    match &mut e.kind {
        ExprKind::Field(a, id) => {
            shift_expr(a, by);
            id.span.start += by;
            id.span.end += by;
        }
        ExprKind::Call(id, args) => {
            id.span.start += by;
            id.span.end += by;
            args.iter_mut().for_each(|a| shift_expr(a, by));
        }
        ExprKind::Tuple(args) => args.iter_mut().for_each(|a| shift_expr(a, by)),
        ExprKind::Not(a) | ExprKind::Neg(a) => shift_expr(a, by),
        ExprKind::Binary(_, a, b) => {
            shift_expr(a, by);
            shift_expr(b, by);
        }
        _ => {}
    }
}

/// Brackets nested deeper than [`MAX_NESTING`] (comments and strings are skipped).
fn nesting_problem(file: FileId, source: &str) -> Option<Problem> {
    let bytes = source.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < bytes.len() && !(bytes[i] == b'*' && bytes[i + 1] == b'/') {
                    i += 1;
                }
                i += 1;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
            }
            b'(' | b'{' | b'[' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(
                        Problem::at(
                            "dps::parse::too_deep",
                            format!("brackets are nested more than {MAX_NESTING} deep"),
                            Span::new(file, i, i + 1),
                            "this bracket is too deep",
                        )
                        .help("split the expression up; no scenario needs this much nesting"),
                    );
                }
            }
            b')' | b'}' | b']' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

/// The reserved words (the `keyword` rule of the grammar): they cannot be names.
pub const KEYWORDS: &[&str] = &[
    "use",
    "grid",
    "property",
    "body",
    "object",
    "sensor",
    "action",
    "rule",
    "agent",
    "experiment",
    "hardware",
    "stage",
    "on",
    "when",
    "set",
    "remove",
    "emit",
    "top",
    "no",
    "at",
    "and",
    "or",
    "not",
    "true",
    "false",
    "for",
    "where",
    "in",
    "reset",
    "add",
    "until",
    "run",
    "after",
    "each",
    "bootstrap",
    "expect",
    "cell",
    "noise",
    "sends",
    "observe",
    "as",
    "from",
    "most",
];

/// The grammar rule of the top-level item the error is in: the last line before `pos` that
/// starts (unindented) with an item keyword.
fn enclosing_item(source: &str, pos: usize) -> Option<&'static str> {
    let before = source.get(..pos)?;
    for line in before.lines().rev() {
        let word = line
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .next()
            .unwrap_or("");
        let rule = match word {
            "use" => "use_decl",
            "grid" => "grid_decl",
            "property" => "property_decl",
            "body" | "object" => "object_decl",
            "sensor" => "sensor_decl",
            "action" => "action_decl",
            "rule" => "rule_decl",
            "agent" => "agent_block",
            "experiment" => "experiment_block",
            "hardware" => "hardware_block",
            _ => continue,
        };
        return Some(rule);
    }
    None
}

/// The word starting at `pos`, if any.
fn word_at(source: &str, pos: usize) -> Option<&str> {
    let rest = source.get(pos..)?;
    let end = rest
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    Some(&rest[..end])
}

/// Words after which a new name is declared.
const DECLARERS: &[&str] = &[
    "object", "body", "rule", "sensor", "action", "property", "stage", "hardware", "top", "no",
];

fn keyword_before(file: FileId, source: &str, pos: usize) -> Option<Problem> {
    let before = source.get(..pos)?.trim_end();
    let is_word = |c: char| c.is_alphanumeric() || c == '_';
    // Where the last word starts (after the last non-word character, which may be wide).
    let word_start = |t: &str| {
        t.char_indices()
            .rev()
            .find(|(_, c)| !is_word(*c))
            .map(|(i, c)| i + c.len_utf8())
            .unwrap_or(0)
    };
    let start = word_start(before);
    let word = &before[start..];
    if !KEYWORDS.contains(&word) || word.is_empty() {
        return None;
    }
    let prev_text = before[..start].trim_end();
    let pstart = word_start(prev_text);
    let prev = &prev_text[pstart..];
    if !DECLARERS.contains(&prev) {
        return None;
    }
    Some(
        Problem::at(
            "dps::parse::keyword_as_name",
            format!("`{word}` is a keyword and cannot be a name"),
            Span::new(file, start, start + word.len()),
            "keyword",
        )
        .help(format!("choose another name, e.g. `{word}_`")),
    )
}

/// What a grammar rule is called in a message.
fn rule_words(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::ident => "a name",
        Rule::word => "a name",
        Rule::name => "a name",
        Rule::number => "a number",
        Rule::signed => "a number",
        Rule::string => "a string",
        Rule::boolean => "`true` or `false`",
        Rule::expr
        | Rule::or_expr
        | Rule::and_expr
        | Rule::not_expr
        | Rule::cmp_expr
        | Rule::sum
        | Rule::product
        | Rule::unary
        | Rule::postfix => "an expression",
        Rule::literal => "a value",
        Rule::EOI => "end of file",
        Rule::cmp_op => "a comparison",
        Rule::add_op | Rule::mul_op => "an operator",
        Rule::prop_type | Rule::param_type => "a type",
        Rule::std_module => "`std::` and a module name",
        Rule::range => "a range like `0..4`",
        Rule::position_lit => "a position like `(1, 3)`",
        _ => return None,
    })
}

fn syntax_problem(file: FileId, source: &str, e: pest::error::Error<Rule>) -> Problem {
    use pest::error::{ErrorVariant, InputLocation};
    let mut pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<String> = Vec::new();
    let mut construct: Option<&'static str> = None;
    if let Some(attempts) = e.parse_attempts() {
        // The deepest rule that failed names the construct (pest does not export its type,
        // so it is read from the debug form `Rule(name)`).
        for cs in attempts.call_stacks() {
            if construct.is_none() {
                let d = format!("{:?}", cs.deepest);
                let name = d.trim_start_matches("Rule(").trim_end_matches(')');
                construct = construct_help(name);
            }
        }
        pos = attempts.max_position.max(pos).min(source.len());
        if construct.is_none() {
            construct = enclosing_item(source, pos).and_then(construct_help);
        }
        for t in attempts.expected_tokens() {
            let token = t.to_string();
            match token.as_str() {
                "_" | "a..z" | "A..Z" => {
                    expected.push("a name".into());
                    continue;
                }
                "0..9" => {
                    expected.push("a number".into());
                    continue;
                }
                // Comments may go anywhere; listing them helps nobody.
                "//" | "/*" => continue,
                _ => {}
            }
            // Character ranges and built-in rules say nothing a user can act on.
            let spelled = !token.is_empty()
                && token != "BUILTIN_RULE"
                && !(token.len() > 2 && token.contains(".."))
                && token.trim() == token;
            if spelled {
                expected.push(format!("`{token}`"));
            }
        }
    }
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(w) = rule_words(*r) {
                expected.push(w.to_string());
            }
        }
    }
    if let ErrorVariant::CustomError { message } = &e.variant {
        return Problem::at(
            "dps::parse::syntax",
            format!("the parser gave up: {message}"),
            Span::new(file, pos, pos),
            "here",
        )
        .help("simplify this part of the file");
    }
    expected.sort();
    expected.dedup();
    while pos > 0 && !source.is_char_boundary(pos) {
        pos -= 1;
    }
    // What was found: the word at the error, at most 20 characters; at the end of the file,
    // the label goes on the last character so that it shows.
    let mut found: String = source[pos..]
        .chars()
        .take_while(|c| !c.is_whitespace())
        .take(20)
        .collect();
    // pest may stop before the whitespace in front of the offending word: show the word.
    if found.is_empty() {
        let skipped = source[pos..].len() - source[pos..].trim_start().len();
        if pos + skipped < source.len() {
            pos += skipped;
            found = source[pos..]
                .chars()
                .take_while(|c| !c.is_whitespace())
                .take(20)
                .collect();
        }
    }
    // A keyword where a declaration wants a name (`object top { … }`): pest then fails just
    // after the keyword, so look back one word.
    if let Some(p) = keyword_before(file, source, pos) {
        return p;
    }
    let word: String = found
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    if KEYWORDS.contains(&word.as_str()) && expected.iter().any(|e| e == "a name") {
        return Problem::at(
            "dps::parse::keyword_as_name",
            format!("`{word}` is a keyword and cannot be a name"),
            Span::new(file, pos, pos + word.len()),
            "keyword",
        )
        .help(format!("choose another name, e.g. `{word}_`"));
    }
    let (what, start, end) = if pos >= source.len() {
        let last = source.char_indices().last().map(|(i, _)| i).unwrap_or(0);
        ("end of file".to_string(), last, source.len())
    } else if found.is_empty() {
        let c = source[pos..].chars().next().unwrap_or(' ');
        ("whitespace".to_string(), pos, pos + c.len_utf8())
    } else {
        (format!("`{found}`"), pos, pos + found.len())
    };
    let list = match expected.len() {
        0 => "something else".to_string(),
        1 => expected[0].clone(),
        n => format!("{} or {}", expected[..n - 1].join(", "), expected[n - 1]),
    };
    // A misspelt keyword: suggest the expected word it is closest to.
    let words: Vec<&str> = expected
        .iter()
        .filter_map(|e| e.strip_prefix('`').and_then(|e| e.strip_suffix('`')))
        .filter(|e| e.chars().all(|c| c.is_ascii_alphabetic()))
        .collect();
    let suggestion = word_at(source, start)
        .filter(|w| !w.is_empty())
        .and_then(|w| crate::model::closest_name(w, words.iter().copied()).filter(|s| *s != w));
    let help = match (suggestion, construct) {
        (Some(s), _) => format!("did you mean `{s}`?"),
        (None, Some(h)) => h.to_string(),
        (None, None) => format!("write {list} here"),
    };
    Problem::at(
        "dps::parse::syntax",
        format!("unexpected {what}"),
        Span::new(file, start, end),
        format!("expected {list}"),
    )
    .help(help)
}

/// How the construct being parsed is written, for the help of a syntax error.
fn construct_help(rule: &str) -> Option<&'static str> {
    Some(match rule {
        "use_decl" | "std_module" => "an import is written `use std::grid` or `use \"file.dps\"`",
        "grid_decl" => "the grid is written `grid 5 x 5`",
        "property_decl" | "prop_type" | "type_int" | "type_float" => {
            "a property is written `property name: symbol | int a..b | float a..b | bool | position [= default]`"
        }
        "body_decl" | "object_decl" | "props" | "prop_init" | "literal" | "position_lit" => {
            "an entity is written `object name { property: value, at: (x, y) }` (a hand: `body name { at: (x, y) }`)"
        }
        "sensor_decl" | "field" => {
            "a sensor is written `sensor name for object o { property: expression, … }`"
        }
        "action_decl" | "param" | "param_type" => {
            "an action is written `action name(x: column, y: row)`; parameter types are `column`, `row`, `int a..b`, `float a..b`, `bool`, `{a, b}`"
        }
        "rule_decl" | "effect" | "set_effect" | "remove_effect" | "emit_effect" | "kw_set"
        | "kw_remove" | "kw_emit" | "kw_on" => {
            "a rule is written `rule name: on action when condition => set o.property = value, remove o, emit name { … }`"
        }
        "cond" | "binder" | "absence" => {
            "a condition is a comma-separated list of binders (`object o`, `top object o at b.at`, `no object p where p.held`) and tests (`o.held`)"
        }
        "kw_not" | "not_op" | "neg" | "expr" | "or_expr" | "and_expr" | "not_expr" | "cmp_expr"
        | "sum" | "product" | "unary" | "postfix" | "call" | "tuple" => {
            "an expression is made of names, numbers, `o.property`, `(x, y)`, `f(…)`, operators and `not`"
        }
        "adapt" | "adapt_rule" | "adapt_per" | "kw_per" => {
            "an adapt rule is written `adapt { novelty: decay 0.01 toward 0.2, schema: grow 0.02 per success until 0.7 }`"
        }
        "agent_block" | "weights" | "weight" | "excitation" | "readings" | "reading"
        | "chain_limit" | "motor_program" | "tolerance" | "bootstrap" | "generator" | "pattern" => {
            "the agent block holds `weights { … }`, `excitation paper`, `model { keys: pair }`, `adapt { novelty: decay 0.01 toward 0.2 }`, `chain limit 5`, `motor program after 4 successes at 80%`, `tolerance 10%` and `bootstrap …` lines"
        }
        "kw_each" | "kw_most" | "kw_stage" | "experiment_block" | "stage" | "run_for" | "until"
        | "at_most" | "after_each" | "add_op_stage" | "remove_op" | "reset_op" => {
            "an experiment is written `experiment { stage name { run 4; after each { reset hand } } reset stage … }`"
        }
        "hardware_block" | "hw_port" | "hw_reply" | "hw_timeout" | "hw_action" | "hw_perceive"
        | "hw_observe" | "hw_field" => {
            "a hardware block holds `port commands \"/port\"`, `success \"[ack]\"`, `action name sends \"…\"`, `perceive read \"/port\"` and `observe name as sensor { … }` lines"
        }
        _ => return None,
    })
}

fn item(cx: &Cx, p: P) -> Item {
    let span = cx.span(&p);
    match p.as_rule() {
        Rule::use_decl => {
            let target = p.into_inner().nth(1).map(|t| match t.as_rule() {
                Rule::std_module => UseTarget::Std(
                    t.into_inner()
                        .next()
                        .map(|n| n.as_str().to_string())
                        .unwrap_or_default(),
                ),
                _ => UseTarget::Path(string(t).0),
            });
            Item::Use(Use {
                target: target.unwrap_or(UseTarget::Std(String::new())),
                span,
            })
        }
        Rule::grid_decl => {
            let mut it = p.into_inner().skip(1);
            let w = it.next().map(|x| cx.text(x)).unwrap_or_default();
            let h = it.next().map(|x| cx.text(x)).unwrap_or_default();
            Item::Grid(Grid {
                width: w,
                height: h,
                span,
            })
        }
        Rule::property_decl => {
            let mut it = p.into_inner().skip(1);
            let name = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let tp = it.next();
            let ty_span = tp.as_ref().map(|t| cx.span(t)).unwrap_or(span);
            let ty = tp.map(|t| type_expr(cx, t)).unwrap_or(TypeExpr::Symbol);
            let default = it.next().map(|l| literal(cx, l));
            Item::Property(PropertyDecl {
                name,
                ty,
                ty_span,
                default,
                span,
            })
        }
        Rule::body_decl | Rule::object_decl => Item::Entity(entity(cx, p)),
        Rule::sensor_decl => {
            let mut it = p.into_inner().skip(1);
            let name = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let mut cond = Vec::new();
            let mut fields = Vec::new();
            for q in it {
                match q.as_rule() {
                    Rule::cond => cond = clauses(cx, q),
                    Rule::field => fields.push(field(cx, q)),
                    _ => {}
                }
            }
            Item::Sensor(SensorDecl {
                name,
                cond,
                fields,
                span,
            })
        }
        Rule::action_decl => {
            let mut it = p.into_inner().skip(1);
            let name = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let params = it
                .filter(|q| q.as_rule() == Rule::param)
                .map(|q| {
                    let mut pi = q.into_inner();
                    let name = pi
                        .next()
                        .map(|x| cx.ident(x))
                        .unwrap_or_else(|| empty_ident(span));
                    let t = pi.next();
                    let ty_span = t.as_ref().map(|t| cx.span(t)).unwrap_or(span);
                    let ty = t.map(|t| type_expr(cx, t)).unwrap_or(TypeExpr::Symbol);
                    Param { name, ty, ty_span }
                })
                .collect();
            Item::Action(ActionDecl { name, params, span })
        }
        Rule::rule_decl => {
            let mut name = None;
            let mut action = None;
            let mut cond = Vec::new();
            let mut effects = Vec::new();
            for q in p.into_inner() {
                match q.as_rule() {
                    Rule::ident if name.is_none() => name = Some(cx.ident(q)),
                    Rule::ident => action = Some(cx.ident(q)),
                    Rule::cond => cond = clauses(cx, q),
                    Rule::effect => {
                        if let Some(e) = q.into_inner().next() {
                            effects.push(effect(cx, e));
                        }
                    }
                    _ => {}
                }
            }
            Item::Rule(RuleDecl {
                name: name.unwrap_or_else(|| empty_ident(span)),
                action: action.unwrap_or_else(|| empty_ident(span)),
                cond,
                effects,
                span,
            })
        }
        Rule::agent_block => Item::Agent(AgentBlock {
            items: p
                .into_inner()
                .skip(1)
                .filter_map(|q| agent_item(cx, q))
                .collect(),
            span,
        }),
        Rule::experiment_block => {
            let mut entries = Vec::new();
            for q in p.into_inner().skip(1) {
                match q.as_rule() {
                    Rule::world_reset => entries.push(ExperimentEntry::Reset(cx.span(&q))),
                    Rule::stage => entries.push(ExperimentEntry::Stage(stage(cx, q))),
                    _ => {}
                }
            }
            Item::Experiment(ExperimentBlock { entries, span })
        }
        Rule::hardware_block => {
            let mut it = p.into_inner().skip(1);
            let name = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let items = it.filter_map(|q| hw_item(cx, q)).collect();
            Item::Hardware(HardwareBlock { name, items, span })
        }
        _ => Item::Use(Use {
            target: UseTarget::Std(String::new()),
            span,
        }),
    }
}

fn empty_ident(span: Span) -> Ident {
    Ident {
        name: String::new(),
        span,
    }
}

fn string(p: P) -> (String, Span) {
    let body = p.clone().into_inner().next();
    let raw = body.as_ref().map(|b| b.as_str()).unwrap_or("");
    let mut out = String::new();
    let mut chars = raw.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => out.push('\n'),
                Some('t') => out.push('\t'),
                Some(o) => out.push(o),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    let s = body.map(|b| b.as_span()).unwrap_or(p.as_span());
    (out, Span::new(FileId(0), s.start(), s.end()))
}

fn string_in(cx: &Cx, p: P) -> (String, Span) {
    let (s, mut sp) = string(p);
    sp.file = cx.file;
    (s, sp)
}

fn type_expr(cx: &Cx, p: P) -> TypeExpr {
    let Some(t) = p.into_inner().next() else {
        return TypeExpr::Symbol;
    };
    match t.as_rule() {
        Rule::type_symbol => TypeExpr::Symbol,
        Rule::type_bool => TypeExpr::Bool,
        Rule::type_position => TypeExpr::Position,
        Rule::type_column => TypeExpr::Column,
        Rule::type_row => TypeExpr::Row,
        Rule::type_int => TypeExpr::Int(t.into_inner().next().map(|r| range(cx, r))),
        Rule::type_float => TypeExpr::Float(t.into_inner().next().map(|r| range(cx, r))),
        Rule::type_symbol_choice => TypeExpr::Choice(t.into_inner().map(|i| cx.ident(i)).collect()),
        _ => TypeExpr::Symbol,
    }
}

fn range(cx: &Cx, p: P) -> RangeLit {
    let span = cx.span(&p);
    let mut it = p.into_inner();
    let min = it.next().map(|x| cx.text(x)).unwrap_or_default();
    let max = it.next().map(|x| cx.text(x)).unwrap_or_default();
    RangeLit { min, max, span }
}

fn literal(cx: &Cx, p: P) -> Literal {
    let span = cx.span(&p);
    let Some(v) = p.into_inner().next() else {
        return Literal {
            kind: LiteralKind::Symbol(String::new()),
            span,
        };
    };
    let kind = match v.as_rule() {
        Rule::position_lit => {
            let mut it = v.into_inner();
            let x = it.next().map(|x| cx.text(x)).unwrap_or_default();
            let y = it.next().map(|x| cx.text(x)).unwrap_or_default();
            LiteralKind::Position(x, y)
        }
        Rule::boolean => LiteralKind::Bool(v.as_str() == "true"),
        Rule::signed => LiteralKind::Number(v.as_str().to_string()),
        _ => LiteralKind::Symbol(v.as_str().to_string()),
    };
    Literal { kind, span }
}

fn entity(cx: &Cx, p: P) -> EntityDecl {
    let span = cx.span(&p);
    let kind = if p.as_rule() == Rule::body_decl {
        EntityKind::Body
    } else {
        EntityKind::Object
    };
    let mut name = empty_ident(span);
    let mut props = Vec::new();
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::ident => name = cx.ident(q),
            Rule::props => {
                for pi in q.into_inner() {
                    let mut it = pi.into_inner();
                    let n = it
                        .next()
                        .map(|x| cx.ident(x))
                        .unwrap_or_else(|| empty_ident(span));
                    if let Some(l) = it.next() {
                        props.push(PropInit {
                            name: n,
                            value: literal(cx, l),
                        });
                    }
                }
            }
            _ => {}
        }
    }
    EntityDecl {
        kind,
        name,
        props,
        span,
    }
}

fn field(cx: &Cx, p: P) -> Field {
    let span = cx.span(&p);
    let mut name = empty_ident(span);
    let mut value = None;
    let mut rng = None;
    let mut noise = None;
    for q in p.into_inner() {
        match q.as_rule() {
            Rule::word => name = cx.ident(q),
            Rule::expr => value = Some(expr(cx, q)),
            Rule::range => rng = Some(range(cx, q)),
            Rule::number => noise = Some(cx.text(q)),
            _ => {}
        }
    }
    Field {
        name,
        value: value.unwrap_or(Expr {
            kind: ExprKind::Bool(false),
            span,
        }),
        range: rng,
        noise,
    }
}

fn entity_kind(p: &P) -> EntityKind {
    if p.as_str().starts_with("body") {
        EntityKind::Body
    } else {
        EntityKind::Object
    }
}

fn clauses(cx: &Cx, p: P) -> Vec<Clause> {
    if let Some(extra) = p.clone().into_inner().nth(MAX_CLAUSES) {
        cx.problems.borrow_mut().push(
            Problem::at(
                "dps::parse::too_complex",
                format!("this condition has more than {MAX_CLAUSES} clauses"),
                cx.span(&extra),
                format!("clause {}", MAX_CLAUSES + 1),
            )
            .help("split it over several rules"),
        );
        return Vec::new();
    }
    p.into_inner()
        .map(|c| {
            let span = cx.span(&c);
            match c.as_rule() {
                Rule::binder => {
                    let mut top = false;
                    let mut kind = EntityKind::Object;
                    let mut var = empty_ident(span);
                    let mut at = None;
                    for q in c.into_inner() {
                        match q.as_rule() {
                            Rule::kw_top => top = true,
                            Rule::entity_kind => kind = entity_kind(&q),
                            Rule::ident => var = cx.ident(q),
                            Rule::expr => at = Some(expr(cx, q)),
                            _ => {}
                        }
                    }
                    Clause::Bind {
                        top,
                        kind,
                        var,
                        at,
                        span,
                    }
                }
                Rule::absence => {
                    let mut kind = EntityKind::Object;
                    let mut var = empty_ident(span);
                    let mut at = None;
                    let mut filter = None;
                    let mut after_where = false;
                    for q in c.into_inner() {
                        match q.as_rule() {
                            Rule::entity_kind => kind = entity_kind(&q),
                            Rule::ident => var = cx.ident(q),
                            Rule::kw_where => after_where = true,
                            Rule::expr if after_where => filter = Some(expr(cx, q)),
                            Rule::expr => at = Some(expr(cx, q)),
                            _ => {}
                        }
                    }
                    Clause::Absent {
                        kind,
                        var,
                        at,
                        filter,
                        span,
                    }
                }
                _ => Clause::Test(expr(cx, c)),
            }
        })
        .collect()
}

fn effect(cx: &Cx, p: P) -> Effect {
    let span = cx.span(&p);
    match p.as_rule() {
        Rule::set_effect => {
            let mut it = p.into_inner().skip(1);
            let target = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let prop = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let value = it.next().map(|x| expr(cx, x)).unwrap_or(Expr {
                kind: ExprKind::Bool(false),
                span,
            });
            Effect::Set {
                target,
                prop,
                value,
                span,
            }
        }
        Rule::remove_effect => Effect::Remove {
            target: p
                .into_inner()
                .nth(1)
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span)),
            span,
        },
        _ => {
            let mut it = p.into_inner().skip(1);
            let sensor = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let fields = it.map(|f| field(cx, f)).collect();
            Effect::Emit {
                sensor,
                fields,
                span,
            }
        }
    }
}

fn binop(s: &str) -> BinOp {
    match s {
        "or" => BinOp::Or,
        "and" => BinOp::And,
        "==" => BinOp::Eq,
        "!=" => BinOp::Ne,
        "<" => BinOp::Lt,
        "<=" => BinOp::Le,
        ">" => BinOp::Gt,
        ">=" => BinOp::Ge,
        "+" => BinOp::Add,
        "-" => BinOp::Sub,
        "*" => BinOp::Mul,
        _ => BinOp::Div,
    }
}

/// A top-level expression: the node budget starts afresh.
fn expr(cx: &Cx, p: P) -> Expr {
    cx.nodes.set(0);
    cx.over_budget.set(false);
    expr_node(cx, p)
}

/// An operand under a run of prefix operators (`not`, unary `-`), folded by parity.
fn prefixed(cx: &Cx, p: P, span: Span, op: Rule, wrap: fn(Box<Expr>) -> ExprKind) -> Expr {
    let parts: Vec<P> = p.into_inner().collect();
    let ops = parts.iter().filter(|q| q.as_rule() == op).count();
    let inner = match parts.into_iter().find(|q| q.as_rule() != op) {
        Some(q) => expr_node(cx, q),
        None => Expr {
            kind: ExprKind::Bool(false),
            span,
        },
    };
    if ops % 2 == 1 {
        Expr {
            kind: wrap(Box::new(inner)),
            span,
        }
    } else {
        inner
    }
}

/// Build one expression node (and its children), within the node budget of the top-level
/// expression it belongs to.
fn expr_node(cx: &Cx, p: P) -> Expr {
    // Leaves count here, operators in the chain loops below; the precedence layers of the
    // grammar build no nodes of their own.
    let leaf = matches!(
        p.as_rule(),
        Rule::number | Rule::boolean | Rule::ident | Rule::call | Rule::tuple | Rule::grid_ref
    );
    let n = cx.nodes.get() + usize::from(leaf);
    cx.nodes.set(n);
    if n > MAX_EXPR_NODES || cx.over_budget.get() {
        let span = cx.span(&p);
        cx.exceeded(span);
        return Expr {
            kind: ExprKind::Bool(false),
            span,
        };
    }
    let span = cx.span(&p);
    match p.as_rule() {
        Rule::expr => match p.into_inner().next() {
            Some(q) => expr_node(cx, q),
            None => Expr {
                kind: ExprKind::Bool(false),
                span,
            },
        },
        Rule::or_expr | Rule::and_expr | Rule::cmp_expr | Rule::sum | Rule::product => {
            let mut it = p.into_inner();
            let Some(first) = it.next() else {
                return Expr {
                    kind: ExprKind::Bool(false),
                    span,
                };
            };
            let mut acc = expr_node(cx, first);
            let mut pending: Option<BinOp> = None;
            for q in it {
                match q.as_rule() {
                    Rule::kw_or | Rule::kw_and | Rule::cmp_op | Rule::add_op | Rule::mul_op => {
                        pending = Some(binop(q.as_str()))
                    }
                    _ => {
                        // The operator node counts too; past the budget, stop building.
                        cx.nodes.set(cx.nodes.get() + 1);
                        if cx.over_budget.get() || cx.nodes.get() > MAX_EXPR_NODES {
                            cx.exceeded(cx.span(&q));
                            break;
                        }
                        let rhs = expr_node(cx, q);
                        let op = pending.take().unwrap_or(BinOp::And);
                        let sp = acc.span.to(rhs.span);
                        acc = Expr {
                            kind: ExprKind::Binary(op, Box::new(acc), Box::new(rhs)),
                            span: sp,
                        };
                    }
                }
            }
            acc
        }
        // `not not e` is `e` and `--e` is `e`: only the parity matters, so no deep nesting is
        // built.
        Rule::not_expr => prefixed(cx, p, span, Rule::not_op, ExprKind::Not),
        Rule::unary => prefixed(cx, p, span, Rule::neg, ExprKind::Neg),
        Rule::postfix => {
            let mut it = p.into_inner();
            let Some(first) = it.next() else {
                return Expr {
                    kind: ExprKind::Bool(false),
                    span,
                };
            };
            let mut acc = expr_node(cx, first);
            for w in it {
                let id = cx.ident(w);
                let sp = acc.span.to(id.span);
                acc = Expr {
                    kind: ExprKind::Field(Box::new(acc), id),
                    span: sp,
                };
            }
            acc
        }
        Rule::number => Expr {
            kind: ExprKind::Number(p.as_str().to_string()),
            span,
        },
        Rule::boolean => Expr {
            kind: ExprKind::Bool(p.as_str() == "true"),
            span,
        },
        Rule::ident => Expr {
            kind: ExprKind::Name(p.as_str().to_string()),
            span,
        },
        Rule::grid_ref => Expr {
            kind: ExprKind::Grid,
            span,
        },
        Rule::call => {
            let mut it = p.into_inner();
            let name = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let args = it.map(|a| expr_node(cx, a)).collect();
            Expr {
                kind: ExprKind::Call(name, args),
                span,
            }
        }
        Rule::tuple => {
            let mut args: Vec<Expr> = p.into_inner().map(|a| expr_node(cx, a)).collect();
            if args.len() == 1 {
                let mut e = args.remove(0);
                e.span = span;
                e
            } else {
                Expr {
                    kind: ExprKind::Tuple(args),
                    span,
                }
            }
        }
        _ => Expr {
            kind: ExprKind::Bool(false),
            span,
        },
    }
}

/// `name: value` pairs of a `weights { }` or `model { }` block, each with its spans.
fn named_values(cx: &Cx, p: P, span: Span) -> Vec<(Ident, (String, Span))> {
    p.into_inner()
        .map(|w| {
            let mut it = w.into_inner();
            let n = it
                .next()
                .map(|x| cx.ident(x))
                .unwrap_or_else(|| empty_ident(span));
            let v = it.next().map(|x| cx.text(x)).unwrap_or_default();
            (n, v)
        })
        .collect()
}

/// `novelty: decay 0.01 per success toward 0.2`: the words in order, `per` optional.
fn adapt_rule(cx: &Cx, p: P) -> Option<AdaptDecl> {
    let span = cx.span(&p);
    let mut event = None;
    let mut words = Vec::new();
    for q in p.into_inner() {
        if q.as_rule() == Rule::adapt_per {
            event = q.into_inner().nth(1).map(|w| cx.ident(w));
        } else {
            words.push(q);
        }
    }
    let mut it = words.into_iter();
    Some(AdaptDecl {
        weight: cx.ident(it.next()?),
        verb: cx.ident(it.next()?),
        rate: cx.text(it.next()?),
        event,
        bound: cx.ident(it.next()?),
        limit: cx.text(it.next()?),
        span,
    })
}

fn agent_item(cx: &Cx, p: P) -> Option<AgentItem> {
    let span = cx.span(&p);
    Some(match p.as_rule() {
        Rule::weights => AgentItem::Weights(named_values(cx, p, span), span),
        Rule::excitation => AgentItem::Excitation(p.into_inner().next().map(|x| cx.ident(x))?),
        Rule::readings => AgentItem::Readings(named_values(cx, p, span)),
        Rule::adapt => AgentItem::Adapt(p.into_inner().filter_map(|r| adapt_rule(cx, r)).collect()),
        Rule::chain_limit => AgentItem::ChainLimit(p.into_inner().next().map(|x| cx.text(x))?),
        Rule::motor_program => {
            let nums: Vec<_> = p
                .into_inner()
                .filter(|q| q.as_rule() == Rule::signed)
                .map(|x| cx.text(x))
                .collect();
            AgentItem::MotorProgram {
                successes: nums.first().cloned()?,
                percent: nums.get(1).cloned()?,
                span,
            }
        }
        Rule::tolerance => {
            let mut it = p.into_inner();
            let value = it.next().map(|x| cx.text(x))?;
            AgentItem::Tolerance {
                value,
                percent: it.next().is_some(),
            }
        }
        Rule::bootstrap => {
            let mut action = empty_ident(span);
            let mut args = Vec::new();
            let mut generators = Vec::new();
            let mut expect = Vec::new();
            for q in p.into_inner() {
                match q.as_rule() {
                    Rule::ident => action = cx.ident(q),
                    Rule::call_args => args = q.into_inner().map(|a| expr(cx, a)).collect(),
                    Rule::generator => {
                        if let Some(g) = q.into_inner().next() {
                            let gs = cx.span(&g);
                            if g.as_rule() == Rule::cell_gen {
                                let mut it = g.into_inner().skip(1);
                                let a = it
                                    .next()
                                    .map(|x| cx.ident(x))
                                    .unwrap_or_else(|| empty_ident(gs));
                                let b = it
                                    .next()
                                    .map(|x| cx.ident(x))
                                    .unwrap_or_else(|| empty_ident(gs));
                                generators.push(Generator::Cell(a, b, gs));
                            } else if g.as_rule() == Rule::set_gen {
                                let mut it = g.into_inner();
                                let a = it
                                    .next()
                                    .map(|x| cx.ident(x))
                                    .unwrap_or_else(|| empty_ident(gs));
                                let values = it
                                    .filter(|x| x.as_rule() == Rule::literal)
                                    .map(|x| literal(cx, x))
                                    .collect();
                                generators.push(Generator::Set(a, values, gs));
                            } else {
                                let mut it = g.into_inner();
                                let a = it
                                    .next()
                                    .map(|x| cx.ident(x))
                                    .unwrap_or_else(|| empty_ident(gs));
                                let r = it.nth(1).map(|r| range(cx, r));
                                if let Some(r) = r {
                                    generators.push(Generator::Range(a, r));
                                }
                            }
                        }
                    }
                    Rule::pattern => {
                        let ps = cx.span(&q);
                        let mut it = q.into_inner();
                        let sensor = it
                            .next()
                            .map(|x| cx.ident(x))
                            .unwrap_or_else(|| empty_ident(ps));
                        let fields = it
                            .map(|f| {
                                let mut fi = f.into_inner();
                                let n = fi
                                    .next()
                                    .map(|x| cx.ident(x))
                                    .unwrap_or_else(|| empty_ident(ps));
                                let e = fi.next().map(|x| expr(cx, x)).unwrap_or(Expr {
                                    kind: ExprKind::Bool(false),
                                    span: ps,
                                });
                                (n, e)
                            })
                            .collect();
                        expect.push(Pattern {
                            sensor,
                            fields,
                            span: ps,
                        });
                    }
                    _ => {}
                }
            }
            AgentItem::Bootstrap(BootstrapDecl {
                action,
                args,
                generators,
                expect,
                span,
            })
        }
        _ => return None,
    })
}

fn stage(cx: &Cx, p: P) -> StageDecl {
    let span = cx.span(&p);
    let mut it = p.into_inner().skip(1);
    let name = it
        .next()
        .map(|x| cx.ident(x))
        .unwrap_or_else(|| empty_ident(span));
    let mut items = Vec::new();
    for q in it {
        let qs = cx.span(&q);
        match q.as_rule() {
            Rule::run_for => {
                if let Some(n) = q.into_inner().nth(1) {
                    items.push(StageItem::Run(cx.text(n), qs));
                }
            }
            Rule::at_most => {
                if let Some(n) = q.into_inner().nth(2) {
                    items.push(StageItem::AtMost(cx.text(n), qs));
                }
            }
            Rule::until => {
                if let Some(c) = q.into_inner().nth(1) {
                    items.push(StageItem::Until(clauses(cx, c), qs));
                }
            }
            Rule::goal => {
                if let Some(c) = q.into_inner().nth(1) {
                    items.push(StageItem::Goal(clauses(cx, c), qs));
                }
            }
            Rule::after_each => {
                let ops = q.into_inner().filter_map(|o| stage_op(cx, o)).collect();
                items.push(StageItem::AfterEach(ops, qs));
            }
            _ => {
                if let Some(op) = stage_op(cx, q) {
                    items.push(StageItem::Op(op));
                }
            }
        }
    }
    StageDecl { name, items, span }
}

fn stage_op(cx: &Cx, p: P) -> Option<StageOpDecl> {
    let span = cx.span(&p);
    Some(match p.as_rule() {
        Rule::add_op_stage => {
            let mut name = empty_ident(span);
            let mut props = Vec::new();
            for q in p.into_inner() {
                match q.as_rule() {
                    Rule::ident => name = cx.ident(q),
                    Rule::props => {
                        for pi in q.into_inner() {
                            let mut it = pi.into_inner();
                            let n = it
                                .next()
                                .map(|x| cx.ident(x))
                                .unwrap_or_else(|| empty_ident(span));
                            if let Some(l) = it.next() {
                                props.push(PropInit {
                                    name: n,
                                    value: literal(cx, l),
                                });
                            }
                        }
                    }
                    _ => {}
                }
            }
            StageOpDecl::Add(EntityDecl {
                kind: EntityKind::Object,
                name,
                props,
                span,
            })
        }
        Rule::remove_op => StageOpDecl::Remove(p.into_inner().nth(1).map(|x| cx.ident(x))?, span),
        Rule::reset_op => StageOpDecl::Reset(p.into_inner().nth(1).map(|x| cx.ident(x)), span),
        _ => return None,
    })
}

fn hw_item(cx: &Cx, p: P) -> Option<HwItem> {
    let span = cx.span(&p);
    Some(match p.as_rule() {
        Rule::hw_port => {
            let mut it = p.into_inner();
            let role = it.next().map(|x| cx.ident(x))?;
            let port = it.next().map(|x| string_in(cx, x))?;
            HwItem::Port { role, port, span }
        }
        Rule::hw_reply => {
            let mut it = p.into_inner();
            let kind = it.next().map(|x| cx.ident(x))?;
            let text = it.next().map(|x| string_in(cx, x))?;
            HwItem::Reply { kind, text, span }
        }
        Rule::hw_timeout => HwItem::Timeout(p.into_inner().next().map(|x| cx.text(x))?, span),
        Rule::hw_action => {
            let mut it = p.into_inner().skip(1);
            let action = it.next().map(|x| cx.ident(x))?;
            let template = it.nth(1).map(|x| string_in(cx, x))?;
            HwItem::Action {
                action,
                template,
                span,
            }
        }
        Rule::hw_home => HwItem::Home(p.into_inner().nth(1).map(|x| string_in(cx, x))?, span),
        Rule::hw_perceive => {
            let q = p.into_inner().next()?;
            let is_read = q.as_rule() == Rule::perceive_read;
            let s = q.into_inner().next().map(|x| string_in(cx, x))?;
            if is_read {
                HwItem::PerceiveRead(s, span)
            } else {
                HwItem::PerceiveSend(s, span)
            }
        }
        Rule::hw_observe => {
            let mut it = p.into_inner().skip(1);
            let name = it.next().map(|x| cx.ident(x))?;
            let sensor = it.nth(1).map(|x| cx.ident(x))?;
            let fields = it
                .map(|f| {
                    let mut fi = f.into_inner();
                    let prop = fi
                        .next()
                        .map(|x| cx.ident(x))
                        .unwrap_or_else(|| empty_ident(span));
                    let source = fi
                        .next()
                        .map(|x| cx.ident(x))
                        .unwrap_or_else(|| empty_ident(span));
                    let from = fi.nth(1).map(|r| range(cx, r));
                    HwField { prop, source, from }
                })
                .collect();
            HwItem::Observe {
                name,
                sensor,
                fields,
                span,
            }
        }
        _ => return None,
    })
}
