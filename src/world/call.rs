//! Action calls written by hand (`dps simulate --do "reach 2 2"`), checked against the spec.

use crate::body::{ActionCall, BodySpec, ParamKind, Value};
use crate::syntax::Problem;

fn signature(spec: &crate::body::ActionSpec) -> String {
    let mut s = spec.name.clone();
    for p in &spec.params {
        s.push(' ');
        s.push_str(&p.name);
    }
    s
}

fn kind_words(k: &ParamKind) -> String {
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

/// Parse `reach 2 2` (or `reach(2, 2)`) into a call checked against the body's actions.
pub fn parse_action(spec: &BodySpec, text: &str) -> Result<ActionCall, Problem> {
    let cleaned: String = text
        .chars()
        .map(|c| if "(),".contains(c) { ' ' } else { c })
        .collect();
    let mut words = cleaned.split_whitespace();
    let Some(name) = words.next() else {
        return Err(
            Problem::new("dps::simulate::empty_action", "an empty action")
                .help("write an action, e.g. `--do \"reach 2 2\"`"),
        );
    };
    let Some(action) = spec.action(name) else {
        let names: Vec<&str> = spec.actions.iter().map(|a| a.name.as_str()).collect();
        let p = Problem::new(
            "dps::simulate::unknown_action",
            format!("unknown action `{name}`"),
        );
        let help = match crate::model::closest_name(name, names.iter().copied()) {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!(
                "the actions are {}",
                names
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        return Err(p.help(help));
    };
    let words: Vec<&str> = words.collect();
    let mut args = Vec::new();
    for (w, p) in words.iter().zip(&action.params) {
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
            ParamKind::Sym { .. } => Some(Value::Sym(w.to_string())),
        };
        match v {
            Some(v) => args.push(v),
            None => {
                return Err(Problem::new(
                    "dps::simulate::bad_argument",
                    format!("`{w}` is not a value for `{}` of `{}`", p.name, action.name),
                )
                .help(format!("`{}` is {}", p.name, kind_words(&p.kind))));
            }
        }
    }
    if words.len() != action.params.len() {
        args.clear();
        for w in &words {
            args.push(Value::Sym(w.to_string()));
        }
    }
    let call = ActionCall::new(name, args);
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
            (ParamKind::Sym { choices }, Value::Sym(s)) => choices.contains(s),
            (ParamKind::Bool, Value::Bool(_)) => true,
            _ => false,
        };
        if !ok {
            return Err(Problem::new(
                "dps::simulate::out_of_range",
                format!("`{v}` is not a value for `{}` of `{}`", p.name, action.name),
            )
            .help(format!("`{}` is {}", p.name, kind_words(&p.kind))));
        }
    }
    Ok(())
}
