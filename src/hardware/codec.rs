//! Between the agent's terms and the robot's Bottles, both ways: commands from action calls
//! (and back, for `dps serve`), observations from perception tokens (and back), replies read as
//! success or refusal.

use std::collections::BTreeMap;

use crate::body::{self, ActionCall, ActionSpec, BodySpec, Observation, ParamKind};
use crate::model::{BottleItem, CommandTemplate, Expr, HardwareProfile, Val};
use crate::yarp::{Bottle, Value};

/// A checked template item as a Bottle value (holes must have been filled in).
pub fn item_value(item: &BottleItem) -> Value {
    match item {
        BottleItem::Word(w) | BottleItem::Str(w) => Value::str(w.clone()),
        BottleItem::Int(i) => match i32::try_from(*i) {
            Ok(i) => Value::Int(i),
            Err(_) => Value::Int64(*i),
        },
        BottleItem::Float(f) => Value::Float(*f),
        BottleItem::Vocab(v) => Value::vocab(v),
        BottleItem::List(items) => Value::List(items.iter().map(item_value).collect()),
        // an unfilled hole cannot be sent; `instantiate` never leaves one
        BottleItem::Hole(_) => Value::str("?"),
    }
}

/// The Bottle `call` becomes under `template`, or `None` when the call does not fit the action.
pub fn command(template: &CommandTemplate, spec: &ActionSpec, call: &ActionCall) -> Option<Bottle> {
    let items = template.instantiate(spec, call)?;
    Some(Bottle(items.iter().map(item_value).collect()))
}

/// A reply pattern of a profile (`[ack]`, `SUCCESS`) read as the Bottle value it stands for.
fn pattern_value(pattern: &str) -> Option<Value> {
    Bottle::parse(pattern)
        .ok()
        .and_then(|b| b.0.into_iter().next())
}

/// Whether `reply` starts with what `pattern` says (`[ack]` matches the vocab `ack`, and the
/// word `ack` from a port that sends strings; `SUCCESS` matches the string or the vocab).
pub fn reply_matches(reply: &Bottle, pattern: &str) -> bool {
    let (Some(first), Some(want)) = (reply.get(0), pattern_value(pattern)) else {
        return false;
    };
    if *first == want {
        return true;
    }
    let word = pattern.trim().trim_start_matches('[').trim_end_matches(']');
    match first {
        Value::Str(s) => s == word,
        Value::Vocab(v) => *v == crate::yarp::bottle::vocab_code(word),
        _ => false,
    }
}

/// What one reply or status says about an action.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    Success,
    Failure,
    Pending,
    /// Something the profile does not name.
    Unknown,
}

pub fn verdict(profile: &HardwareProfile, reply: &Bottle) -> Verdict {
    if profile.success.iter().any(|p| reply_matches(reply, p)) {
        Verdict::Success
    } else if profile.failure.iter().any(|p| reply_matches(reply, p)) {
        Verdict::Failure
    } else if profile.pending.iter().any(|p| reply_matches(reply, p)) {
        Verdict::Pending
    } else {
        Verdict::Unknown
    }
}

/// A Bottle value as an observed property value.
pub fn observed(v: &Value) -> Option<body::Value> {
    Some(match v {
        Value::Int(i) => body::Value::Int(*i as i64),
        Value::Int64(i) => body::Value::Int(*i),
        Value::Float(f) => body::Value::Float(*f),
        Value::Str(s) => body::Value::Sym(s.as_str().into()),
        Value::Vocab(49) => body::Value::Bool(true),
        Value::Vocab(0) => body::Value::Bool(false),
        Value::Vocab(_) => body::Value::Sym(v.as_word()?.into()),
        Value::Blob(_) | Value::List(_) => return None,
    })
}

/// An observed property value as a Bottle value.
pub fn bottle_value(v: &body::Value) -> Value {
    match v {
        body::Value::Bool(b) => Value::Vocab(if *b { 49 } else { 0 }),
        body::Value::Int(i) => match i32::try_from(*i) {
            Ok(i) => Value::Int(i),
            Err(_) => Value::Int64(*i),
        },
        body::Value::Float(f) => Value::Float(*f),
        body::Value::Sym(s) => Value::str(s.clone()),
    }
}

/// One observation as the robot reports it: its `name`, `Self_flag` and raw fields.
#[derive(Clone, Debug, PartialEq)]
pub struct RawObservation {
    pub name: String,
    pub self_flag: bool,
    pub fields: BTreeMap<String, body::Value>,
}

/// The most observations one perception may hold: no scene has more than a few dozen
/// objects, and the agent's work per step grows with them (a robot flooding it would hang it).
pub const MAX_OBSERVATIONS: usize = 1000;

/// Read perception tokens: `observation name <n> Self_flag <0|1> <prop> <value> ...`,
/// repeated, either flat or one nested list per observation; at most [`MAX_OBSERVATIONS`].
pub fn parse_perceptions(b: &Bottle) -> Result<Vec<RawObservation>, String> {
    // flatten one level of lists that each hold one observation
    let mut tokens: Vec<Value> = Vec::new();
    for v in &b.0 {
        match v {
            Value::List(inner)
                if inner.first().and_then(Value::as_word).as_deref() == Some("observation") =>
            {
                tokens.extend(inner.iter().cloned())
            }
            other => tokens.push(other.clone()),
        }
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        if tokens[i].as_word().as_deref() != Some("observation") {
            return Err(format!("expected `observation`, found `{}`", tokens[i]));
        }
        if out.len() == MAX_OBSERVATIONS {
            let total = tokens
                .iter()
                .filter(|t| t.as_word().as_deref() == Some("observation"))
                .count();
            return Err(format!(
                "it holds {total} observations, more than the {MAX_OBSERVATIONS} a perception may have"
            ));
        }
        i += 1;
        let mut obs = RawObservation {
            name: String::new(),
            self_flag: false,
            fields: BTreeMap::new(),
        };
        while i < tokens.len() && tokens[i].as_word().as_deref() != Some("observation") {
            let key = tokens[i]
                .as_word()
                .ok_or_else(|| format!("expected a property name, found `{}`", tokens[i]))?;
            let value = tokens
                .get(i + 1)
                .ok_or_else(|| format!("property `{key}` has no value"))?;
            match key.as_str() {
                "name" => obs.name = value.as_word().unwrap_or_else(|| value.to_string()),
                "Self_flag" => {
                    obs.self_flag = value
                        .as_f64()
                        .map(|x| x != 0.0)
                        .unwrap_or(value == &Value::Vocab(49))
                }
                _ => {
                    let v = observed(value).ok_or_else(|| format!("property `{key}` has the value `{value}`, which is not a number or a word"))?;
                    obs.fields.insert(key, v);
                }
            }
            i += 2;
        }
        if obs.name.is_empty() {
            return Err("an observation has no `name`".into());
        }
        out.push(obs);
    }
    Ok(out)
}

/// The agent's observations from the robot's, as the profile maps them (unmapped names are
/// not perceived).
pub fn observations(profile: &HardwareProfile, raw: &[RawObservation]) -> Vec<Observation> {
    raw.iter()
        .filter_map(|r| {
            let map = profile
                .observations
                .iter()
                .find(|m| m.reply_name == r.name)?;
            Some(map.observe(r.self_flag, &r.fields))
        })
        .collect()
}

/// The inverse of a field's normalisation: the raw value the robot would report.
fn denormalise(from: Option<(f64, f64)>, v: &body::Value) -> body::Value {
    match (from, v.as_f64()) {
        (Some((a, b)), Some(x)) if a != b => body::Value::Float(a + x / 100.0 * (b - a)),
        _ => v.clone(),
    }
}

/// The perception tokens a robot would send for these observations (for `dps serve`).
pub fn perception_bottle(profile: &HardwareProfile, obs: &[Observation]) -> Bottle {
    let mut out = Vec::new();
    for o in obs {
        let Some(map) = profile.observations.iter().find(|m| m.sensor == o.sensor) else {
            continue;
        };
        out.extend([
            Value::str("observation"),
            Value::str("name"),
            Value::str(map.reply_name.clone()),
            Value::str("Self_flag"),
            Value::Int(o.body as i32),
        ]);
        for f in &map.fields {
            if let Some(v) = o.props.get(f.prop.as_str()) {
                out.push(Value::str(f.source.clone()));
                out.push(bottle_value(&denormalise(f.from, v)));
            }
        }
    }
    Bottle(out)
}

/// The ranges the agent should assume for what this profile perceives: `[0, 100]` for a
/// normalised field, else the simulated sensor's range.
pub fn body_spec(profile: &HardwareProfile, world: &BodySpec) -> BodySpec {
    let mut ranges = Vec::new();
    for m in &profile.observations {
        for f in &m.fields {
            let range = match f.from {
                Some(_) => Some((0.0, 100.0)),
                None => world.range(&m.sensor, &f.prop),
            };
            if let Some((min, max)) = range {
                ranges.push(body::PropRange {
                    sensor: m.sensor.clone(),
                    prop: f.prop.clone(),
                    min,
                    max,
                });
            }
        }
    }
    BodySpec {
        actions: world.actions.clone(),
        ranges,
    }
}

/// Rename a profile port under `prefix`: its first path element is replaced
/// (`/sandbox/Sensors:o` under `/sim` is `/sim/Sensors:o`).
pub fn under_prefix(prefix: Option<&str>, port: &str) -> String {
    let Some(prefix) = prefix else {
        return port.to_string();
    };
    let prefix = prefix.trim_end_matches('/');
    match port.trim_start_matches('/').split_once('/') {
        Some((_, rest)) => format!("{prefix}/{rest}"),
        None => format!("{prefix}{port}"),
    }
}

// ---- the other way: a received command back to the action call (for `dps serve`) ----

/// The action call a received command stands for under the profile, if any.
pub fn call_from_command(
    profile: &HardwareProfile,
    actions: &[ActionSpec],
    msg: &Bottle,
) -> Option<ActionCall> {
    for (name, template) in &profile.actions {
        let Some(spec) = actions.iter().find(|a| &a.name == name) else {
            continue;
        };
        let mut holes = Vec::new();
        if !match_items(&template.items, &msg.0, &mut holes) {
            continue;
        }
        if let Some(args) = solve(spec, &holes) {
            return Some(ActionCall::new(name.clone(), args));
        }
    }
    None
}

fn same_number(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

fn match_items<'a>(
    items: &'a [BottleItem],
    values: &[Value],
    holes: &mut Vec<(&'a Expr, Value)>,
) -> bool {
    if items.len() != values.len() {
        return false;
    }
    items.iter().zip(values).all(|(item, v)| match item {
        BottleItem::Hole(e) => {
            holes.push((e, v.clone()));
            true
        }
        BottleItem::List(inner) => match v {
            Value::List(vs) => match_items(inner, vs, holes),
            _ => false,
        },
        BottleItem::Float(f) => v.as_f64().is_some_and(|x| same_number(x, *f)),
        BottleItem::Int(i) => v.as_f64().is_some_and(|x| same_number(x, *i as f64)),
        other => {
            item_value(other) == *v
                || (v.as_word().is_some() && v.as_word() == item_value(other).as_word())
        }
    })
}

fn probe_value(kind: &ParamKind, x: f64) -> body::Value {
    match kind {
        ParamKind::Int { .. } => body::Value::Int(x as i64),
        ParamKind::Float { .. } => body::Value::Float(x),
        ParamKind::Bool => body::Value::Bool(x != 0.0),
        ParamKind::Sym { choices } => {
            body::Value::Sym(choices.first().cloned().unwrap_or_default().into())
        }
    }
}

fn eval(e: &Expr, args: &[body::Value]) -> Option<Val> {
    crate::world::eval_param_expr(e, args)
}

/// Find the parameters from the filled holes: a hole that depends on one parameter alone
/// gives it (a symbol directly, a number by inverting the hole's affine expression).
fn solve(spec: &ActionSpec, holes: &[(&Expr, Value)]) -> Option<Vec<body::Value>> {
    let n = spec.params.len();
    let base: Vec<body::Value> = spec
        .params
        .iter()
        .map(|p| probe_value(&p.kind, 0.0))
        .collect();
    let mut args: Vec<Option<body::Value>> = vec![None; n];
    for (expr, got) in holes {
        let at = |i: usize, x: f64| {
            let mut a = base.clone();
            a[i] = probe_value(&spec.params[i].kind, x);
            eval(expr, &a)
        };
        let f0 = eval(expr, &base)?;
        let deps: Vec<usize> = (0..n)
            .filter(|&i| at(i, 1.0).as_ref() != Some(&f0) || at(i, 2.0).as_ref() != Some(&f0))
            .collect();
        let &[i] = deps.as_slice() else {
            if deps.is_empty() {
                // a constant hole: it must hold its value
                if !val_matches(&f0, got) {
                    return None;
                }
            }
            continue;
        };
        let value = match (&spec.params[i].kind, got) {
            (ParamKind::Sym { .. }, v) => body::Value::Sym(v.as_word()?.into()),
            (ParamKind::Bool, v) => body::Value::Bool(v.as_f64()? != 0.0),
            (kind, v) => {
                let y = v.as_f64()?;
                let b = f0.as_f64()?;
                let a = at(i, 1.0)?.as_f64()? - b;
                if a == 0.0 {
                    return None;
                }
                let x = (y - b) / a;
                match kind {
                    ParamKind::Int { .. } => body::Value::Int(x.round() as i64),
                    _ => body::Value::Float(x),
                }
            }
        };
        args[i] = Some(value);
    }
    let args: Vec<body::Value> = args.into_iter().collect::<Option<_>>()?;
    // every hole must give back what was received
    for (expr, got) in holes {
        if !val_matches(&eval(expr, &args)?, got) {
            return None;
        }
    }
    Some(args)
}

fn val_matches(v: &Val, got: &Value) -> bool {
    match (v, got) {
        (Val::Symbol(s), g) => g.as_word().as_deref() == Some(s.as_str()),
        (v, g) => match (v.as_f64(), g.as_f64()) {
            (Some(a), Some(b)) => (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1.0),
            _ => false,
        },
    }
}
