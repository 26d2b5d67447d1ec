//! The checked `hardware` block: how a robot interface carries out each action and reports
//! what it perceives. Carried out over YARP by `crate::hardware`; nothing here talks to a port.

use std::collections::BTreeMap;

use crate::body::{ActionCall, ActionSpec, Name, Observation, Value};
use crate::syntax::Span;

use super::types::Expr;

/// One item of a YARP Bottle as a command template writes it.
#[derive(Clone, Debug, PartialEq)]
pub enum BottleItem {
    /// A bare word, sent as a string (`reach`, `above`).
    Word(String),
    /// A quoted string.
    Str(String),
    Int(i64),
    Float(f64),
    /// A vocab such as `[ack]` (sent as a vocab, not a string).
    Vocab(String),
    /// A nested list `( … )`, e.g. an ARE target `(x y z)`.
    List(Vec<BottleItem>),
    /// A hole `{expr}`: an arithmetic expression of the action's parameters (unit conversion),
    /// sent as a float (or as a word when it is a symbol parameter).
    Hole(Expr),
}

/// How one action becomes a command.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandTemplate {
    /// The template as written, for messages.
    pub text: String,
    pub items: Vec<BottleItem>,
    pub span: Span,
}

impl CommandTemplate {
    /// The concrete Bottle for one call (holes evaluated with the call's arguments, in the
    /// order of the action's parameters); `None` if the call does not fit the action.
    pub fn instantiate(&self, spec: &ActionSpec, call: &ActionCall) -> Option<Vec<BottleItem>> {
        if spec.params.len() != call.args.len() {
            return None;
        }
        fn go(items: &[BottleItem], args: &[Value]) -> Option<Vec<BottleItem>> {
            items
                .iter()
                .map(|i| {
                    Some(match i {
                        BottleItem::List(l) => BottleItem::List(go(l, args)?),
                        BottleItem::Hole(e) => match crate::world::eval_param_expr(e, args)? {
                            super::Val::Symbol(s) => BottleItem::Word(s),
                            super::Val::Bool(b) => BottleItem::Int(b as i64),
                            v => BottleItem::Float(v.as_f64()?),
                        },
                        other => other.clone(),
                    })
                })
                .collect()
        }
        go(&self.items, &call.args)
    }
}

/// Where perceptions come from.
#[derive(Clone, Debug, PartialEq)]
pub enum PerceptionSource {
    /// Read the next Bottle from this port (e.g. `/sandbox/Sensors:o`).
    Read { port: String },
    /// Send this command on the command port; the reply holds the perceptions.
    Send { command: Vec<BottleItem> },
}

/// How a reply field becomes an observation property.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldMap {
    /// The observation property.
    pub prop: String,
    /// The field name in the reply.
    pub source: String,
    /// `from a..b`: the raw value is mapped linearly from `[a, b]` to `[0, 100]` (clamped);
    /// without it, the value is taken as it is.
    pub from: Option<(f64, f64)>,
}

impl FieldMap {
    /// Normalise a raw value as the profile says.
    pub fn normalise(&self, raw: f64) -> f64 {
        match self.from {
            Some((a, b)) if b != a => ((raw - a) / (b - a) * 100.0).clamp(0.0, 100.0),
            _ => raw,
        }
    }
}

/// `observe colour as visual { … }`: replies named `colour` become `visual` observations.
#[derive(Clone, Debug, PartialEq)]
pub struct ObservationMap {
    /// The `name` token of the reply (the sandbox's `observation name <n>`).
    pub reply_name: String,
    /// The sensor name the agent sees.
    pub sensor: String,
    /// Only these fields are kept, under these names.
    pub fields: Vec<FieldMap>,
    pub span: Span,
}

impl ObservationMap {
    /// Turn the fields of one reply observation into an [`Observation`]; numeric fields are
    /// normalised, other fields are kept as symbols. Missing fields are left out.
    pub fn observe(&self, body: bool, reply: &BTreeMap<String, Value>) -> Observation {
        let mut props = crate::body::Props::new();
        for f in &self.fields {
            if let Some(v) = reply.get(&f.source) {
                let v = match v.as_f64() {
                    Some(x) if f.from.is_some() => Value::Float(f.normalise(x)),
                    _ => v.clone(),
                };
                props.insert(Name::from(f.prop.as_str()), v);
            }
        }
        Observation {
            sensor: Name::from(self.sensor.as_str()),
            body,
            props,
        }
    }
}

/// A robot interface profile (`hardware sandbox { … }`).
#[derive(Clone, Debug, PartialEq)]
pub struct HardwareProfile {
    pub name: String,
    /// Where commands are sent (RPC): `port commands "…"`.
    pub command_port: String,
    /// Where the action status is read, if not in the RPC reply: `port status "…"`.
    pub status_port: Option<String>,
    /// Replies that count as success (`[ack]`, `SUCCESS`).
    pub success: Vec<String>,
    /// Replies that count as a refusal (`[nack]`, `Failed`).
    pub failure: Vec<String>,
    /// Replies that mean "still moving, wait" (`In_Progress`).
    pub pending: Vec<String>,
    /// How long to wait for one action, in seconds.
    pub timeout_s: f64,
    /// The command for each action (every action of the scenario has one).
    pub actions: BTreeMap<String, CommandTemplate>,
    /// Where perceptions come from. Both shipped profiles read them in the sandbox's token
    /// format: `observation name <n> Self_flag <0|1> <prop> <value> …`, one `observation`
    /// group per observation; `Self_flag 1` is an observation of the body.
    pub perception: PerceptionSource,
    /// How reply observations become the scenario's observations; a reply observation whose
    /// name has no map is ignored.
    pub observations: Vec<ObservationMap>,
    /// The command that puts the robot in its start pose (`home`, `home all`), sent when a
    /// run starts and when a stage resets the world; `None` if the profile has none.
    pub home: Option<Vec<BottleItem>>,
    pub span: Span,
}
