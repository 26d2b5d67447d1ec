//! The contract between the agent and whatever it inhabits.
//!
//! The agent never sees the simulator's or the robot's own types: it perceives a list of
//! [`Observation`]s and sends [`ActionCall`]s
//! through the [`Body`] trait. The rules world
//! (`crate::world`) and the YARP hardware bodies (`crate::hardware`) both implement it, so the
//! same agent plays in either without a change (the paper, sections 2 and 2.8.1).

use std::fmt;

use serde::{Deserialize, Serialize};

pub use crate::props::Props;

/// A sensor, property or symbol name: shared, so that copying a perception (the agent copies
/// whole-world states into every schema it learns) copies no string (issue 9). It compares,
/// orders and hashes exactly as the string it holds.
#[derive(Clone, Default)]
pub struct Name(std::sync::Arc<str>);

impl Name {
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::ops::Deref for Name {
    type Target = str;
    fn deref(&self) -> &str {
        &self.0
    }
}
impl std::borrow::Borrow<str> for Name {
    fn borrow(&self) -> &str {
        &self.0
    }
}
impl AsRef<str> for Name {
    fn as_ref(&self) -> &str {
        &self.0
    }
}
impl PartialEq for Name {
    fn eq(&self, other: &Name) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0) || *self.0 == *other.0
    }
}
impl Eq for Name {}
impl PartialEq<str> for Name {
    fn eq(&self, other: &str) -> bool {
        &*self.0 == other
    }
}
impl PartialEq<&str> for Name {
    fn eq(&self, other: &&str) -> bool {
        &*self.0 == *other
    }
}
impl PartialEq<String> for Name {
    fn eq(&self, other: &String) -> bool {
        &*self.0 == other.as_str()
    }
}
impl PartialEq<Name> for str {
    fn eq(&self, other: &Name) -> bool {
        self == &*other.0
    }
}
impl PartialEq<Name> for &str {
    fn eq(&self, other: &Name) -> bool {
        *self == &*other.0
    }
}
impl PartialEq<Name> for String {
    fn eq(&self, other: &Name) -> bool {
        self.as_str() == &*other.0
    }
}
impl PartialOrd for Name {
    fn partial_cmp(&self, other: &Name) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Name {
    fn cmp(&self, other: &Name) -> std::cmp::Ordering {
        if std::sync::Arc::ptr_eq(&self.0, &other.0) {
            return std::cmp::Ordering::Equal;
        }
        self.0.cmp(&other.0)
    }
}
impl std::hash::Hash for Name {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        // As `str` (and so `String`) hashes: the same keys as before the names were shared.
        (*self.0).hash(state)
    }
}
impl fmt::Debug for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&*self.0, f)
    }
}
impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&*self.0, f)
    }
}
/// The names made on one thread: every one (so that a name perceived or read again is shared,
/// not allocated again: a world of many objects reports the same few names for each), and in
/// front of them a small direct-mapped cache of the last ones seen, looked up without hashing
/// (reading a large memory interns about a hundred names a schema, issue 9).
struct Interner {
    recent: [Option<std::sync::Arc<str>>; RECENT],
    all: std::collections::HashSet<std::sync::Arc<str>>,
}

/// Slots of [`Interner::recent`]: a power of two, well above the few dozen names a world has.
const RECENT: usize = 64;

impl Default for Interner {
    fn default() -> Self {
        Interner {
            recent: std::array::from_fn(|_| None),
            all: Default::default(),
        }
    }
}

impl Interner {
    /// A slot for `s` from its length and three of its bytes (a collision only costs a miss).
    fn slot(s: &[u8]) -> usize {
        let (n, first, mid, last) = match s {
            [] => (0, 0, 0, 0),
            _ => (s.len(), s[0], s[s.len() / 2], s[s.len() - 1]),
        };
        (n.wrapping_mul(31)
            ^ usize::from(first).wrapping_mul(7)
            ^ usize::from(mid) << 3
            ^ usize::from(last).wrapping_mul(13))
            & (RECENT - 1)
    }

    fn intern(&mut self, s: &str) -> std::sync::Arc<str> {
        let slot = Interner::slot(s.as_bytes());
        if let Some(n) = &self.recent[slot]
            && **n == *s
        {
            return n.clone();
        }
        let n = match self.all.get(s) {
            Some(n) => n.clone(),
            None => {
                let n: std::sync::Arc<str> = s.into();
                self.all.insert(n.clone());
                n
            }
        };
        self.recent[slot] = Some(n.clone());
        n
    }
}

thread_local! {
    static NAMES: std::cell::RefCell<Interner> = Default::default();
}

impl From<&str> for Name {
    fn from(s: &str) -> Name {
        Name(NAMES.with_borrow_mut(|names| names.intern(s)))
    }
}
impl From<String> for Name {
    fn from(s: String) -> Name {
        Name::from(s.as_str())
    }
}
impl From<&String> for Name {
    fn from(s: &String) -> Name {
        Name::from(s.as_str())
    }
}
impl From<Name> for String {
    fn from(n: Name) -> String {
        n.0.to_string()
    }
}
impl Serialize for Name {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}
impl<'de> Deserialize<'de> for Name {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Name, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Name;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a name")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Name, E> {
                Ok(Name::from(s))
            }
        }
        d.deserialize_str(V)
    }
}

/// One property value as a sensor reports it.
///
/// Positions are reported as separate integer properties (`x`, `y`) so that similarity
/// (eq. 1) can match them one by one, as the paper's Table 1 does ("at x = 2, y = 2").
///
/// Saved and read as the bare JSON value (`true`, `3`, `0.5`, `"red"`): a whole number is an
/// `Int` (a float when it does not fit), any other number a `Float`.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Float(f64),
    Sym(Name),
}

/// Reads a [`Value`] from the token's own type. (serde's `untagged` would buffer each value
/// and try every variant in turn, building an error message for each miss: most of the time
/// of loading a large memory.) The result is the one `untagged` gives.
pub(crate) struct ValueVisitor;

impl<'de> serde::de::Visitor<'de> for ValueVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a boolean, a number or a symbol")
    }
    fn visit_bool<E: serde::de::Error>(self, b: bool) -> Result<Value, E> {
        Ok(Value::Bool(b))
    }
    fn visit_i64<E: serde::de::Error>(self, i: i64) -> Result<Value, E> {
        Ok(Value::Int(i))
    }
    fn visit_u64<E: serde::de::Error>(self, u: u64) -> Result<Value, E> {
        Ok(i64::try_from(u).map_or(Value::Float(u as f64), Value::Int))
    }
    fn visit_f64<E: serde::de::Error>(self, f: f64) -> Result<Value, E> {
        Ok(Value::Float(f))
    }
    fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Value, E> {
        Ok(Value::Sym(Name::from(s)))
    }
    fn visit_string<E: serde::de::Error>(self, s: String) -> Result<Value, E> {
        Ok(Value::Sym(Name::from(s)))
    }
}

impl<'de> Deserialize<'de> for Value {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Value, D::Error> {
        d.deserialize_any(ValueVisitor)
    }
}

impl Value {
    /// The value as a number, for numeric comparison; symbols and booleans have none.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }
}

// Floats compare by total order so that values can be hashed and sorted in indexes.
impl PartialEq for Value {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}
impl Eq for Value {}
impl PartialOrd for Value {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Value {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        use Value::*;
        fn rank(v: &Value) -> u8 {
            match v {
                Bool(_) => 0,
                Int(_) => 1,
                Float(_) => 2,
                Sym(_) => 3,
            }
        }
        match (self, other) {
            (Bool(a), Bool(b)) => a.cmp(b),
            (Int(a), Int(b)) => a.cmp(b),
            (Float(a), Float(b)) => a.total_cmp(b),
            (Sym(a), Sym(b)) => a.cmp(b),
            _ => rank(self).cmp(&rank(other)),
        }
    }
}
impl std::hash::Hash for Value {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        match self {
            Value::Bool(b) => (0u8, b).hash(state),
            Value::Int(i) => (1u8, i).hash(state),
            Value::Float(f) => (2u8, f.to_bits()).hash(state),
            Value::Sym(s) => (3u8, s).hash(state),
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            // Keep the decimal point: `1.0` is a float, `1` an integer.
            Value::Float(x) if x.is_finite() && x.fract() == 0.0 => write!(f, "{x:.1}"),
            Value::Float(x) => write!(f, "{x}"),
            Value::Sym(s) => write!(f, "{s}"),
        }
    }
}

/// One perception: what one sensor reports about one thing, as property → value.
///
/// The world state (WS) of the paper is the list of observations perceived at one moment.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Observation {
    /// The sensor that produced it, as declared (`visual`, `touch`, `proprioception`, ...).
    pub sensor: Name,
    /// True when it reports the agent's own body (proprioception) rather than an object in the
    /// scene: object excitation (eqs. 6 and 8) counts only the others.
    #[serde(default)]
    pub body: bool,
    /// The properties, in a stable order so that identical perceptions compare equal.
    pub props: Props<Value>,
}

impl Observation {
    pub fn get(&self, prop: &str) -> Option<&Value> {
        self.props.get(prop)
    }

    /// How many of this observation's property values `other` has too: which observation
    /// of a sensor is "the same thing" before and after an action, or under a prediction.
    pub fn shared_values(&self, other: &Observation) -> usize {
        self.props
            .iter()
            .filter(|(k, v)| other.props.get(*k) == Some(*v))
            .count()
    }
}

impl fmt::Display for Observation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.sensor)?;
        let mut first = true;
        f.write_str(" {")?;
        for (k, v) in &self.props {
            if !first {
                f.write_str(",")?;
            }
            first = false;
            write!(f, " {k}: {v}")?;
        }
        f.write_str(" }")
    }
}

/// An action with concrete arguments, e.g. `reach 2 3`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ActionCall {
    pub name: String,
    #[serde(default)]
    pub args: Vec<Value>,
}

impl ActionCall {
    pub fn new(name: impl Into<String>, args: Vec<Value>) -> Self {
        ActionCall {
            name: name.into(),
            args,
        }
    }
}

impl fmt::Display for ActionCall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        Ok(())
    }
}

/// The type and range of one action parameter, so that calls can be checked before they are
/// sent to a body.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ParamKind {
    Int { min: i64, max: i64 },
    Float { min: f64, max: f64 },
    Sym { choices: Vec<String> },
    Bool,
}

impl ParamKind {
    /// What a value of this kind is, in words, for diagnostics ("a whole number from 0 to 4").
    pub fn describe(&self) -> String {
        match self {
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
}

/// One named parameter of an action (`x` of `reach x y`).
///
/// A parameter whose name is also an observed property (`x`, `y`) tells the agent which object
/// an action is aimed at: the one observed with those values (see `docs/model.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamSpec {
    pub name: String,
    pub kind: ParamKind,
}

/// What a body can do: an action name and its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionSpec {
    pub name: String,
    pub params: Vec<ParamSpec>,
}

/// The known range of a numeric property, for graded similarity (eq. 1, footnote 2) and the
/// numeric tolerance of the agent block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PropRange {
    pub sensor: String,
    pub prop: String,
    pub min: f64,
    pub max: f64,
}

/// Everything the agent may know about its body before it perceives anything.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodySpec {
    pub actions: Vec<ActionSpec>,
    pub ranges: Vec<PropRange>,
}

impl BodySpec {
    pub fn action(&self, name: &str) -> Option<&ActionSpec> {
        self.actions.iter().find(|a| a.name == name)
    }

    pub fn range(&self, sensor: &str, prop: &str) -> Option<(f64, f64)> {
        self.ranges
            .iter()
            .find(|r| r.sensor == sensor && r.prop == prop)
            .map(|r| (r.min, r.max))
    }
}

/// How a body answered an action it was sent.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Performed {
    /// The body carried the action out (its effects are then perceived).
    Done,
    /// The body could not carry it out (a robot's `Failed`/`[nack]`); the agent still perceives
    /// the world afterwards and learns from what it sees.
    Refused(String),
}

/// A failure of the body itself (a lost connection, a reply that makes no sense, two rules
/// that disagree): the agent stops, and the caller saves its memory.
///
/// A body with a richer diagnostic (a span in the scenario, say) puts it in `source`, so the
/// user sees it whole.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct BodyError {
    pub message: String,
    pub help: Option<String>,
    pub source: Option<Box<dyn miette::Diagnostic + Send + Sync + 'static>>,
}

impl miette::Diagnostic for BodyError {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new("dps::body"))
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }
    fn diagnostic_source(&self) -> Option<&dyn miette::Diagnostic> {
        self.source.as_deref().map(|d| d as &dyn miette::Diagnostic)
    }
}

impl BodyError {
    pub fn new(message: impl Into<String>) -> Self {
        BodyError {
            message: message.into(),
            help: None,
            source: None,
        }
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// Wrap a diagnostic that says more (with spans) than a message can.
    pub fn from_diagnostic(
        message: impl Into<String>,
        diag: impl miette::Diagnostic + Send + Sync + 'static,
    ) -> Self {
        BodyError {
            message: message.into(),
            help: None,
            source: Some(Box::new(diag)),
        }
    }
}

/// The body an agent plays with: the simulator or a robot.
///
/// Kept small on purpose (typst's `World` trait is the model): everything the agent does to and
/// learns from the world passes through these three calls.
pub trait Body {
    /// The actions and property ranges this body has.
    fn spec(&self) -> &BodySpec;
    /// The current world state as the sensors report it.
    fn perceive(&mut self) -> Result<Vec<Observation>, BodyError>;
    /// Carry out one action.
    fn act(&mut self, call: &ActionCall) -> Result<Performed, BodyError>;
}
