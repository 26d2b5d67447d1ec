//! Action calls written by hand (`dps simulate --do "reach 2 2"`), checked against the spec.

use crate::body::{ActionCall, BodySpec, ParamKind, Value};
use crate::syntax::{FileId, Problem, Sources, Span};

/// Point a problem at part of the action text, shown as the source `action`.
fn point(p: Problem, text: &str, range: (usize, usize), label: &str) -> Problem {
    let mut sources = Sources::default();
    let id: FileId = sources.add("action", text);
    p.label(Span::new(id, range.0, range.1), label)
        .resolve(&sources)
}

/// The words of an action text with their byte ranges (brackets and commas separate too).
fn words(text: &str) -> Vec<(&str, (usize, usize))> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        let sep = c.is_whitespace() || "(),".contains(c);
        match (sep, start) {
            (true, Some(s)) => {
                out.push((&text[s..i], (s, i)));
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((&text[s..], (s, text.len())));
    }
    out
}

fn signature(spec: &crate::body::ActionSpec) -> String {
    let mut s = spec.name.clone();
    for p in &spec.params {
        s.push(' ');
        s.push_str(&p.name);
    }
    s
}

/// Parse `reach 2 2` (or `reach(2, 2)`) into a call checked against the body's actions.
pub fn parse_action(spec: &BodySpec, text: &str) -> Result<ActionCall, Problem> {
    let ws = words(text);
    let Some((name, name_range)) = ws.first().copied() else {
        return Err(
            Problem::new("dps::simulate::empty_action", "an empty action")
                .help("write an action, e.g. `--do \"reach 2 2\"`"),
        );
    };
    let Some(action) = spec.action(name) else {
        let e = check_call(spec, &ActionCall::new(name, vec![])).err();
        let p = e.unwrap_or_else(|| {
            Problem::new(
                "dps::simulate::unknown_action",
                format!("unknown action `{name}`"),
            )
        });
        return Err(point(p, text, name_range, "not an action of this world"));
    };
    let args = &ws[1..];
    if args.len() != action.params.len() {
        let n = action.params.len();
        let p = Problem::new(
            "dps::simulate::arity",
            format!(
                "`{}` takes {n} argument{}, not {}",
                action.name,
                if n == 1 { "" } else { "s" },
                args.len()
            ),
        )
        .help(format!("write `{}`", signature(action)));
        let range = match args.get(n) {
            Some((_, r)) => (r.0, text.len()),
            None => (name_range.0, text.len()),
        };
        return Err(point(
            p,
            text,
            range,
            if args.len() > n {
                "too many"
            } else {
                "too few"
            },
        ));
    }
    let mut values = Vec::new();
    for ((w, range), p) in args.iter().zip(&action.params) {
        let v = match &p.kind {
            ParamKind::Int { .. } => w.parse::<i64>().ok().map(Value::Int),
            ParamKind::Float { .. } => w
                .parse::<f64>()
                .ok()
                .filter(|f| f.is_finite())
                .map(Value::Float),
            ParamKind::Bool => match *w {
                "true" => Some(Value::Bool(true)),
                "false" => Some(Value::Bool(false)),
                _ => None,
            },
            ParamKind::Sym { .. } => Some(Value::Sym((*w).into())),
        };
        let Some(v) = v else {
            let pr = Problem::new(
                "dps::simulate::bad_argument",
                format!("`{w}` is not a value for `{}` of `{}`", p.name, action.name),
            )
            .help(format!("`{}` is {}", p.name, &p.kind.describe()));
            return Err(point(
                pr,
                text,
                *range,
                &format!("not {}", &p.kind.describe()),
            ));
        };
        let one = ActionCall::new(action.name.clone(), vec![v.clone()]);
        let single = BodySpec {
            actions: vec![crate::body::ActionSpec {
                name: action.name.clone(),
                params: vec![p.clone()],
            }],
            ranges: vec![],
        };
        if let Err(pr) = check_call(&single, &one) {
            return Err(point(pr, text, *range, "out of range"));
        }
        values.push(v);
    }
    let call = ActionCall::new(name, values);
    check_call(spec, &call)?;
    Ok(call)
}

/// Is this call one the body can do: a known action, the right number of arguments, each of
/// the right type and in range?
pub fn check_call(spec: &BodySpec, call: &ActionCall) -> Result<(), Problem> {
    let Some(action) = spec.action(&call.name) else {
        let names: Vec<&str> = spec.actions.iter().map(|a| a.name.as_str()).collect();
        let p = Problem::new(
            "dps::simulate::unknown_action",
            format!("unknown action `{}`", call.name),
        );
        return Err(
            match crate::model::closest_name(&call.name, names.iter().copied()) {
                Some(s) => p.help(format!("did you mean `{s}`?")),
                None => p.help(format!(
                    "the actions are {}",
                    names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            },
        );
    };
    if call.args.len() != action.params.len() {
        let n = action.params.len();
        return Err(Problem::new(
            "dps::simulate::arity",
            format!(
                "`{}` takes {n} argument{}, not {}",
                action.name,
                if n == 1 { "" } else { "s" },
                call.args.len()
            ),
        )
        .help(format!("write `{}`", signature(action))));
    }
    for (v, p) in call.args.iter().zip(&action.params) {
        let ok = match (&p.kind, v) {
            (ParamKind::Int { min, max }, Value::Int(i)) => i >= min && i <= max,
            (ParamKind::Float { min, max }, v) => {
                v.as_f64().is_some_and(|f| f >= *min && f <= *max)
            }
            (ParamKind::Sym { choices }, Value::Sym(s)) => choices.iter().any(|c| *c == **s),
            (ParamKind::Bool, Value::Bool(_)) => true,
            _ => false,
        };
        if !ok {
            return Err(Problem::new(
                "dps::simulate::out_of_range",
                format!("`{v}` is not a value for `{}` of `{}`", p.name, action.name),
            )
            .help(format!("`{}` is {}", p.name, &p.kind.describe())));
        }
    }
    Ok(())
}
