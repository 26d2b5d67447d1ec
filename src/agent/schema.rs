//! Schemas and chains as the agent stores them, and how their conditions match a world state.
//!
//! A condition is a list of [`Pattern`]s. A pattern matches a perceived [`Observation`] of the
//! same sensor whose properties include the pattern's (a pattern may list a subset of the
//! properties, as the bootstrap reach does with the hand position). Generalised schemas use
//! [`Term::Var`] (`$x`, `$x+1`), bound from the world state when the schema is applied.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use super::step_hash::{StepMap, StepSet};
use crate::body::{ActionCall, BodySpec, Name, Observation, Props, Value};

/// A schema's stable id (`s7` is `SchemaId(7)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct SchemaId(pub u32);

impl fmt::Display for SchemaId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "s{}", self.0)
    }
}

/// A chain's stable id (`c3` is `ChainId(3)`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ChainId(pub u32);

impl fmt::Display for ChainId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "c{}", self.0)
    }
}

/// One property value in a condition: a constant, or a variable of a generalised schema
/// (`$x`, or `$x+1` for a value that moves with `$x`).
///
/// Saved as the bare value, or as `{"var": "x", "offset": 1}`.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(untagged)]
pub enum Term {
    Val(Value),
    Var { var: String, offset: i64 },
}

/// Reads a [`Term`] by the token's type, without `untagged`'s buffering and trial errors
/// (see `body::ValueVisitor`); accepts exactly what `untagged` accepted.
struct TermVisitor;

impl<'de> serde::de::Visitor<'de> for TermVisitor {
    type Value = Term;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a value or a variable {\"var\": NAME, \"offset\": N}")
    }
    fn visit_bool<E: serde::de::Error>(self, b: bool) -> Result<Term, E> {
        crate::body::ValueVisitor.visit_bool(b).map(Term::Val)
    }
    fn visit_i64<E: serde::de::Error>(self, i: i64) -> Result<Term, E> {
        crate::body::ValueVisitor.visit_i64(i).map(Term::Val)
    }
    fn visit_u64<E: serde::de::Error>(self, u: u64) -> Result<Term, E> {
        crate::body::ValueVisitor.visit_u64(u).map(Term::Val)
    }
    fn visit_f64<E: serde::de::Error>(self, f: f64) -> Result<Term, E> {
        crate::body::ValueVisitor.visit_f64(f).map(Term::Val)
    }
    fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Term, E> {
        crate::body::ValueVisitor.visit_str(s).map(Term::Val)
    }
    fn visit_string<E: serde::de::Error>(self, s: String) -> Result<Term, E> {
        crate::body::ValueVisitor.visit_string(s).map(Term::Val)
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Term, A::Error> {
        use serde::de::Error;
        let (mut var, mut offset) = (None, None);
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "var" if var.is_none() => var = Some(map.next_value::<String>()?),
                "offset" if offset.is_none() => offset = Some(map.next_value::<i64>()?),
                "var" | "offset" => return Err(A::Error::duplicate_field("var or offset")),
                _ => {
                    map.next_value::<serde::de::IgnoredAny>()?;
                }
            }
        }
        match (var, offset) {
            (Some(var), Some(offset)) => Ok(Term::Var { var, offset }),
            (None, _) => Err(A::Error::missing_field("var")),
            (_, None) => Err(A::Error::missing_field("offset")),
        }
    }
}

impl<'de> Deserialize<'de> for Term {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Term, D::Error> {
        d.deserialize_any(TermVisitor)
    }
}

impl fmt::Display for Term {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Term::Val(v) => write!(f, "{v}"),
            Term::Var { var, offset: 0 } => write!(f, "${var}"),
            Term::Var { var, offset } if *offset > 0 => write!(f, "${var}+{offset}"),
            Term::Var { var, offset } => write!(f, "${var}{offset}"),
        }
    }
}

/// One expected observation: a sensor and some of its properties.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Pattern {
    pub sensor: Name,
    #[serde(default)]
    pub body: bool,
    pub props: Props<Term>,
}

impl Pattern {
    /// The pattern that matches exactly this observation.
    pub fn of(obs: &Observation) -> Pattern {
        Pattern {
            sensor: obs.sensor.clone(),
            body: obs.body,
            props: obs
                .props
                .iter()
                .map(|(k, v)| (k.clone(), Term::Val(v.clone())))
                .collect(),
        }
    }

    pub fn is_concrete(&self) -> bool {
        self.props.values().all(|t| matches!(t, Term::Val(_)))
    }

    /// The observation this pattern stands for under a binding (`None` if a variable is unbound).
    pub fn instantiate(&self, b: &Binding) -> Option<Observation> {
        Some(Observation {
            sensor: self.sensor.clone(),
            body: self.body,
            props: self.props.try_map(|t| b.value(t))?,
        })
    }
}

impl fmt::Display for Pattern {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {{", self.sensor)?;
        let mut first = true;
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

/// An action with its arguments, which may be variables in a generalised schema.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct ActionTemplate {
    pub name: String,
    #[serde(default)]
    pub args: Vec<Term>,
}

impl ActionTemplate {
    pub fn of(call: &ActionCall) -> ActionTemplate {
        ActionTemplate {
            name: call.name.clone(),
            args: call.args.iter().cloned().map(Term::Val).collect(),
        }
    }

    pub fn instantiate(&self, b: &Binding) -> Option<ActionCall> {
        let mut args = Vec::with_capacity(self.args.len());
        for a in &self.args {
            args.push(b.value(a)?);
        }
        Some(ActionCall::new(self.name.clone(), args))
    }
}

impl fmt::Display for ActionTemplate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        Ok(())
    }
}

/// Values of the variables of a generalised schema.
#[derive(Clone, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Binding(pub BTreeMap<String, Value>);

impl Binding {
    pub fn value(&self, t: &Term) -> Option<Value> {
        match t {
            Term::Val(v) => Some(v.clone()),
            Term::Var { var, offset } => {
                let v = self.0.get(var)?;
                shift(v, *offset)
            }
        }
    }
}

/// `v + offset` for integers; any value with offset 0.
fn shift(v: &Value, offset: i64) -> Option<Value> {
    if offset == 0 {
        return Some(v.clone());
    }
    match v {
        Value::Int(i) => i.checked_add(offset).map(Value::Int),
        _ => None,
    }
}

/// What one schema knows (the paper, section 2 and Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Schema {
    pub id: SchemaId,
    pub action: ActionTemplate,
    /// What held before the action (empty for bootstrap schemas).
    pub pre: Vec<Pattern>,
    /// What it predicts after the action.
    pub post: Vec<Pattern>,
    pub activations: u32,
    pub successes: u32,
    /// The time step of the last execution; 0 = never executed.
    pub last_run: u64,
    /// True for a schema with variables formed by generalisation.
    #[serde(default)]
    pub generalised: bool,
    /// True for the schemas of the agent block.
    #[serde(default)]
    pub bootstrap: bool,
    /// For a generalised schema: the concrete schemas it was formed from.
    #[serde(default)]
    pub sources: Vec<SchemaId>,
    /// The object perceptions the schema is about: those its action was aimed at and those its
    /// action changed. Novelty and habituation (eqs. 2–5) count these, not bystanders.
    #[serde(default)]
    pub focus: Vec<Pattern>,
    /// What the action brought about: the property values that were new afterwards, one
    /// pattern per changed observation (`links: enable`). Empty for bootstrap schemas, whose
    /// predictions are their effects.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub effects: Vec<Pattern>,
}

impl Schema {
    /// Success rate `S_r` (eq. 7). A schema never executed has no evidence of failing; it counts
    /// as fully reliable (docs/model.md, "S_r before the first execution").
    pub fn success_rate(&self) -> f64 {
        if self.activations == 0 {
            1.0
        } else {
            f64::from(self.successes) / f64::from(self.activations)
        }
    }

    pub(crate) fn record_run(&mut self, t: u64) {
        self.activations += 1;
        self.last_run = t;
    }
}

/// A chain of schemas found by path search (section 2.2), with its own statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chain {
    pub id: ChainId,
    pub members: Vec<SchemaId>,
    pub activations: u32,
    pub successes: u32,
    pub last_run: u64,
    /// Runs as a motor program (only the final postconditions are checked).
    pub motor: bool,
    /// The step at which it last failed: it sits out the step after (section 2.2.1).
    #[serde(default)]
    pub failed_at: Option<u64>,
}

impl Chain {
    /// `C_r`: the chain's success rate; 1 before its first run (as for schemas).
    pub fn success_rate(&self) -> f64 {
        self.record().success_rate()
    }

    /// What a chain's excitation reads of its history (eq. 7's `T_last`, `C_r`).
    pub fn record(&self) -> ChainRecord {
        ChainRecord {
            activations: self.activations,
            successes: self.successes,
            last_run: self.last_run,
        }
    }
}

/// A chain's history as its excitation reads it: a copy, so that a reading which scores a
/// chain by another history (its action sequence's, `recency: part`) changes three numbers
/// instead of cloning the chain and its members for every candidate in every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainRecord {
    pub activations: u32,
    pub successes: u32,
    pub last_run: u64,
}

impl ChainRecord {
    /// `C_r`: the success rate; 1 before the first run (as for schemas).
    pub fn success_rate(&self) -> f64 {
        if self.activations == 0 {
            1.0
        } else {
            f64::from(self.successes) / f64::from(self.activations)
        }
    }
}

/// Ranges by sensor, then by property, each level sorted by name; the names interned
/// ([`Name`]), so that a name looked up from the same thread's observations is usually found
/// by its address.
type RangesBySensor = Vec<(Name, Vec<(Name, (f64, f64))>)>;

/// How property values are compared: exactly, within the agent block's numeric tolerance, or
/// partially (eq. 1 and its footnote 2).
#[derive(Clone, Debug, Default)]
pub struct Matcher {
    ranges: BTreeMap<(String, String), (f64, f64)>,
    /// The same ranges by sensor, then property, each level in name order: looked up on the
    /// hot path (eq. 1, every inexact `same`) without building a key, by comparing names for
    /// equality (lengths first) while there are few, by binary search beyond.
    by_sensor: RangesBySensor,
    tolerance: f64,
}

impl Matcher {
    pub fn new(spec: &BodySpec, tolerance: f64) -> Matcher {
        let ranges: BTreeMap<(String, String), (f64, f64)> = spec
            .ranges
            .iter()
            .map(|r| ((r.sensor.clone(), r.prop.clone()), (r.min, r.max)))
            .collect();
        let mut by_sensor: RangesBySensor = Vec::new();
        // `ranges` is in (sensor, property) order, so each level comes out sorted and unique.
        for ((sensor, prop), r) in &ranges {
            match by_sensor.last_mut() {
                Some((s, props)) if s.as_str() == sensor => {
                    props.push((Name::from(prop.as_str()), *r))
                }
                _ => by_sensor.push((
                    Name::from(sensor.as_str()),
                    vec![(Name::from(prop.as_str()), *r)],
                )),
            }
        }
        Matcher {
            ranges,
            by_sensor,
            tolerance,
        }
    }

    /// Whether two matchers decide ≅ alike (then indexes built with one serve the other).
    pub fn agrees_with(&self, other: &Matcher) -> bool {
        self.tolerance == other.tolerance && (self.tolerance <= 0.0 || self.ranges == other.ranges)
    }

    /// Whether numbers within a tolerance count as the same.
    pub fn tolerant(&self) -> bool {
        self.tolerance > 0.0
    }

    pub fn range(&self, sensor: &str, prop: &str) -> Option<(f64, f64)> {
        let props = &find(&self.by_sensor, sensor)?.1;
        find(props, prop).map(|(_, r)| *r)
    }

    /// How far apart two numbers of a ranged property may be and still be the same
    /// ([`Matcher::same`]: the tolerance of the range, and its 10^-12); `None` without a
    /// tolerance, for a property without a range (there the reach depends on the numbers) or
    /// when it is not finite.
    pub(crate) fn reach(&self, sensor: &str, prop: &str) -> Option<f64> {
        if self.tolerance <= 0.0 {
            return None;
        }
        let (lo, hi) = self.range(sensor, prop).filter(|(lo, hi)| hi > lo)?;
        let reach = self.tolerance * (hi - lo) + 1e-12;
        reach.is_finite().then_some(reach)
    }

    /// Whether the values count as the same (≅): equal, or numbers within the tolerance.
    pub fn same(&self, sensor: &str, prop: &str, a: &Value, b: &Value) -> bool {
        if a == b {
            return true;
        }
        if self.tolerance <= 0.0 {
            return false;
        }
        match (a.as_f64(), b.as_f64()) {
            (Some(x), Some(y)) => {
                let span = match self.range(sensor, prop) {
                    Some((lo, hi)) if hi > lo => hi - lo,
                    _ => x.abs().max(y.abs()).max(1.0),
                };
                (x - y).abs() <= self.tolerance * span + 1e-12
            }
            _ => false,
        }
    }

    /// Whether two observations are the same thing unchanged (≅ property by property, the
    /// same properties): in a noisy world a re-perception within the tolerance is no change.
    pub fn alike(&self, a: &Observation, b: &Observation) -> bool {
        a.sensor == b.sensor
            && a.body == b.body
            && a.props.len() == b.props.len()
            && a.props.iter().all(|(k, v)| {
                b.props
                    .get(k)
                    .is_some_and(|w| self.same(&a.sensor, k, v, w))
            })
    }

    /// The observations of `these` with no counterpart alike ([`Matcher::alike`]) among
    /// `those`, in order. Only observations that can be alike are compared: `those` are filed
    /// as an assignment files a state ([`Index`]: by sensor and non-numeric values, each
    /// ranged number in order of value), and each of `these` is looked up as the pattern of
    /// exactly itself. The noisy re-perceptions of n distinct objects then cost about n
    /// comparisons, not n² (issue 9).
    pub fn without_alike<'a>(
        &self,
        these: &[&'a Observation],
        those: &[&Observation],
    ) -> Vec<&'a Observation> {
        if these.is_empty() || those.is_empty() {
            return these.to_vec();
        }
        // `alike(o, t)` is `t` admitting the pattern of exactly `o` and having no property
        // more, so `those` are filed as an assignment files a state.
        let index = Index::new(self, those);
        let none = Binding::default();
        these
            .iter()
            .copied()
            .filter(|o| {
                // One alike counterpart will do (the nearest first), not all of them.
                (index.first_admitted(self, &Pattern::of(o), &none, |i| {
                    those[i].props.len() == o.props.len()
                }))
                .is_none()
            })
            .collect()
    }

    /// [`Matcher::without_alike`] by a scan of every pair: the plain definition the index is
    /// held to.
    #[cfg(test)]
    fn without_alike_scanned<'a>(
        &self,
        these: &[&'a Observation],
        those: &[&Observation],
    ) -> Vec<&'a Observation> {
        these
            .iter()
            .copied()
            .filter(|o| !those.iter().any(|t| self.alike(o, t)))
            .collect()
    }

    /// A number taken to the tolerance's grid (`tolerance × range` wide cells), so that noisy
    /// re-perceptions of one thing share a statistics key; other values unchanged.
    pub fn quantise(&self, sensor: &str, prop: &str, v: &Value) -> Value {
        let Some(x) = v.as_f64().filter(|_| self.tolerant()) else {
            return v.clone();
        };
        let (lo, span) = match self.range(sensor, prop) {
            Some((lo, hi)) if hi > lo => (lo, hi - lo),
            _ => (0.0, 1.0),
        };
        let cell = self.tolerance * span;
        Value::Int(((x - lo) / cell).round() as i64)
    }

    /// `Sim(ρ_i, ζ_j)` for the same property (eq. 1): 1 when the same, otherwise 0.5; for numbers
    /// with a known range between 0.5 and 1.0 by distance (footnote 2).
    pub fn prop_sim(&self, sensor: &str, prop: &str, a: &Value, b: &Value) -> f64 {
        if self.same(sensor, prop, a, b) {
            return 1.0;
        }
        if let (Some(x), Some(y), Some((lo, hi))) =
            (a.as_f64(), b.as_f64(), self.range(sensor, prop))
            && hi > lo
        {
            let d = ((x - y).abs() / (hi - lo)).min(1.0);
            return 0.5 + 0.5 * (1.0 - d);
        }
        0.5
    }

    /// Does `obs` satisfy `pat`, extending `b` with the variables it binds?
    pub fn matches(&self, pat: &Pattern, obs: &Observation, b: &mut Binding) -> bool {
        if pat.sensor != obs.sensor || pat.body != obs.body {
            return false;
        }
        let mut added: Vec<String> = Vec::new();
        for (k, t) in &pat.props {
            let Some(v) = obs.props.get(k) else {
                undo(b, &added);
                return false;
            };
            let ok = match t {
                Term::Val(c) => self.same(&obs.sensor, k, c, v),
                Term::Var { var, offset } => match b.0.get(var) {
                    Some(bound) => match shift(bound, *offset) {
                        Some(want) => self.same(&obs.sensor, k, &want, v),
                        None => false,
                    },
                    None => match shift(v, -*offset) {
                        Some(base) => {
                            b.0.insert(var.clone(), base);
                            added.push(var.clone());
                            true
                        }
                        None => false,
                    },
                },
            };
            if !ok {
                undo(b, &added);
                return false;
            }
        }
        true
    }

    /// Every binding under which each pattern matches a distinct observation of `ws`
    /// (for concrete patterns: at most one, the empty binding). Stops after `limit` bindings.
    ///
    /// Polynomial: the patterns are assigned to observations as a bipartite matching, and the
    /// search over variable bindings only enters a branch whose remaining patterns can still be
    /// given distinct observations, so it never backtracks through permutations of look-alike
    /// observations. The bindings (and which of them a `limit` keeps) are those of a plain
    /// depth-first search in pattern and observation order: pruning skips only branches that
    /// would find nothing.
    pub fn bindings(&self, pats: &[Pattern], ws: &[Observation], limit: usize) -> Vec<Binding> {
        let b = Binding::default();
        if limit == 0 {
            return Vec::new();
        }
        if let Some(found) = self.quick(pats, ws, &b) {
            return if found { vec![b] } else { Vec::new() };
        }
        let a = Assignment::new(self, pats, ws, &b);
        if a.hopeless || !a.feasible(0, &vec![false; ws.len()]) {
            return Vec::new();
        }
        if a.fixed {
            return vec![b];
        }
        let mut out = Vec::new();
        let mut used = vec![false; ws.len()];
        let mut b = b;
        self.search(&a, 0, &mut used, &mut b, &mut out, limit);
        out.sort();
        out.dedup();
        out
    }

    /// The answer without building an assignment, where it is plain: for patterns whose every
    /// variable `b` binds, placing each on the first free observation it matches succeeds (then
    /// they are satisfied), or a pattern matches no observation at all (then they are not).
    /// `None` when only a full assignment can tell.
    fn quick(&self, pats: &[Pattern], ws: &[Observation], b: &Binding) -> Option<bool> {
        let fixed = all_bound(pats, b);
        // Large states go through the indexed assignment instead of this scan.
        if !fixed || pats.len() * ws.len() > 4096 {
            return None;
        }
        self.place_first_free(pats, ws, b, |_| 0..ws.len())
    }

    /// [`Matcher::quick`]'s placement: each pattern on the first free observation (of those
    /// `among` gives the pattern at that position, ascending) that admits it, else whether a
    /// used one does (then only a full assignment can tell: `None`).
    fn place_first_free<I: Iterator<Item = usize>>(
        &self,
        pats: &[Pattern],
        ws: &[Observation],
        b: &Binding,
        among: impl Fn(usize) -> I,
    ) -> Option<bool> {
        let mut used = vec![false; ws.len()];
        for (k, p) in pats.iter().enumerate() {
            let mut taken = false;
            let free = among(k).find(|&i| {
                if !self.admits(p, &ws[i], b) {
                    return false;
                }
                taken |= used[i];
                !used[i]
            });
            match free {
                Some(i) => used[i] = true,
                None if taken => return None,
                None => return Some(false),
            }
        }
        Some(true)
    }

    /// Whether every property of `pat` can hold in `obs` under some extension of `b`: constants
    /// and bound variables as [`Matcher::matches`] checks them, unbound variables only present.
    /// Necessary for a match under any binding that extends `b`; exact when no variable of
    /// `pat` is unbound.
    fn admits(&self, pat: &Pattern, obs: &Observation, b: &Binding) -> bool {
        if pat.sensor != obs.sensor || pat.body != obs.body {
            return false;
        }
        pat.props.iter().all(|(k, t)| {
            let Some(v) = obs.props.get(k) else {
                return false;
            };
            match t {
                Term::Val(c) => self.same(&obs.sensor, k, c, v),
                Term::Var { var, offset } => match b.0.get(var) {
                    Some(bound) => match shift(bound, *offset) {
                        Some(want) => self.same(&obs.sensor, k, &want, v),
                        None => false,
                    },
                    None => true,
                },
            }
        })
    }

    fn search(
        &self,
        a: &Assignment,
        k: usize,
        used: &mut [bool],
        b: &mut Binding,
        out: &mut Vec<Binding>,
        limit: usize,
    ) {
        if out.len() >= limit {
            return;
        }
        let Some(first) = a.pats.get(k) else {
            out.push(b.clone());
            return;
        };
        // A branch whose remaining patterns cannot all be placed finds nothing: skip it.
        if k > 0 && !a.feasible(k, used) {
            return;
        }
        for &i in &a.cands[a.class[k]] {
            if used[i] {
                continue;
            }
            let saved = b.clone();
            if self.matches(first, &a.ws[i], b) {
                used[i] = true;
                self.search(a, k + 1, used, b, out, limit);
                used[i] = false;
                // A concrete pattern needs only one witness.
                if first.is_concrete() && !out.is_empty() {
                    *b = saved;
                    return;
                }
            }
            *b = saved;
        }
    }

    /// For each observation of `ws`, whether some pattern of `pats` matches it under `b`
    /// (each pattern on its own, as [`Matcher::matches`] checks one). A whole-world schema
    /// against a whole world is every pattern against every observation, n² for n objects
    /// (issue 9); above a small size the observations each pattern admits are looked up in an
    /// index of `ws` instead, and only those are matched.
    pub fn matched_by_any(&self, pats: &[Pattern], ws: &[Observation], b: &Binding) -> Vec<bool> {
        let mut hit = vec![false; ws.len()];
        if pats.len() * ws.len() <= 4096 {
            for (h, o) in hit.iter_mut().zip(ws) {
                *h = pats.iter().any(|p| self.matches(p, o, &mut b.clone()));
            }
            return hit;
        }
        let index = Index::new(self, ws);
        // Equal patterns mark the same observations (a thousand look-alike cubes are one).
        let mut seen: StepSet<&Pattern> = StepSet::default();
        for p in pats {
            if !seen.insert(p) {
                continue;
            }
            // `candidates` holds every observation `p` admits, and admitting is necessary
            // for a match.
            for i in index.candidates(self, p, b) {
                if !hit[i] && self.matches(p, &ws[i], &mut b.clone()) {
                    hit[i] = true;
                }
            }
        }
        hit
    }

    /// Whether the world state satisfies all the patterns (≅, section 2.2.1's "match").
    pub fn satisfied(&self, pats: &[Pattern], ws: &[Observation], b: &Binding) -> bool {
        if let Some(found) = self.quick(pats, ws, b) {
            return found;
        }
        // Many noisy patterns without open variables (a whole-world postcondition): placed one
        // by one on an index of the state, where the assignment would index it and list every
        // pattern's candidates.
        if self.tolerant() && pats.len() > Assignment::SCAN_CLASSES && all_bound(pats, b) {
            return Placing::placed(self, &Index::new(self, ws), pats, b);
        }
        self.assigned(Assignment::new(self, pats, ws, b), ws, b)
    }

    /// A state to be checked against many conditions (every candidate's in a step), indexed
    /// once when it is large enough for the index to pay: [`State::satisfies`] answers as
    /// [`Matcher::satisfied`] does.
    pub fn state<'w>(&'w self, ws: &'w [Observation]) -> State<'w> {
        State {
            m: self,
            ws,
            index: std::cell::OnceCell::new(),
            asked: std::cell::Cell::new(0),
        }
    }

    /// The rest of [`Matcher::satisfied`], once the assignment is built.
    fn assigned(&self, a: Assignment<'_>, ws: &[Observation], b: &Binding) -> bool {
        if a.hopeless || !a.feasible(0, &vec![false; ws.len()]) {
            return false;
        }
        if a.fixed {
            return true;
        }
        let mut b = b.clone();
        let mut used = vec![false; ws.len()];
        let mut out = Vec::new();
        self.search(&a, 0, &mut used, &mut b, &mut out, 1);
        !out.is_empty()
    }
}

/// No pattern has a variable `b` leaves unbound: admitting is matching.
fn all_bound(pats: &[Pattern], b: &Binding) -> bool {
    pats.iter().all(|p| {
        p.props.values().all(|t| match t {
            Term::Val(_) => true,
            Term::Var { var, .. } => b.0.contains_key(var),
        })
    })
}

/// A world state indexed once for many [`Matcher::satisfied`] checks (issue 9: in a noisy world
/// of 1,000 blobs, every applicable schema's check scanned or indexed the whole state again).
pub struct State<'w> {
    m: &'w Matcher,
    ws: &'w [Observation],
    /// Built at the second question (a state asked once is cheaper to scan), and only with a
    /// numeric tolerance.
    index: std::cell::OnceCell<Index<'w, Observation>>,
    asked: std::cell::Cell<u32>,
}

impl State<'_> {
    /// From this many observations on the state is indexed (below, scanning is cheaper).
    const INDEXED: usize = 64;

    /// The observations of the state.
    pub fn observations(&self) -> &[Observation] {
        self.ws
    }

    /// Whether the state satisfies all the patterns under `b`: [`Matcher::satisfied`]'s answer.
    pub fn satisfies(&self, pats: &[Pattern], b: &Binding) -> bool {
        self.asked.set(self.asked.get().saturating_add(1));
        // Without a tolerance, equal patterns are found by content (`Exact`, the
        // assignment's own index) and building this index for a step costs more than it
        // saves (measured on 1,000 cubes); with one, every blob is a range search.
        if !self.m.tolerant() || self.ws.len() < State::INDEXED || self.asked.get() == 1 {
            return self.m.satisfied(pats, self.ws, b);
        }
        let index = self.index.get_or_init(|| Index::new(self.m, self.ws));
        if let Some(found) = self.quick(index, pats, b) {
            return found;
        }
        if all_bound(pats, b) {
            return Placing::placed(self.m, index, pats, b);
        }
        let a = Assignment::with_index(self.m, pats, self.ws, Some(index), b);
        self.m.assigned(a, self.ws, b)
    }

    /// [`Matcher::quick`] over the observations of each pattern's sensor only (the others
    /// admit nothing, and the lists are in state order, so the first free one admitting a
    /// pattern is the one `quick` would place it on): the same answers. It stops at the first
    /// observation that will do, where an assignment lists every candidate first (a thousand
    /// look-alike cubes).
    fn quick(&self, index: &Index<'_, Observation>, pats: &[Pattern], b: &Binding) -> Option<bool> {
        let fixed = all_bound(pats, b);
        let work: usize = pats.iter().map(|p| index.of_sensor(p)).sum();
        if !fixed || work > 4096 {
            return None;
        }
        let lists: Vec<&[usize]> = pats
            .iter()
            .map(|p| {
                index
                    .by_sensor
                    .get(&(p.sensor.as_str(), p.body))
                    .map_or(&[][..], |v| v.as_slice())
            })
            .collect();
        self.m
            .place_first_free(pats, self.ws, b, |k| lists[k].iter().copied())
    }
}

/// Patterns to be given distinct observations: equal patterns grouped into classes, each class
/// with the observations it admits (ascending), so that placing them is a bipartite matching.
struct Assignment<'a> {
    pats: &'a [Pattern],
    ws: &'a [Observation],
    /// Pattern position → its class.
    class: Vec<usize>,
    /// Class → the observations it admits under the starting binding, ascending.
    cands: Vec<Vec<usize>>,
    /// No pattern has a variable the starting binding leaves open: admitting is matching, and
    /// the only binding there can be is the starting one.
    fixed: bool,
    /// A class admits no observation: there is no assignment, and the classes after the first
    /// such one were left without candidates.
    hopeless: bool,
}

impl<'a> Assignment<'a> {
    /// Above this many pattern classes, observations are looked up by property value instead
    /// of scanned once per class.
    const SCAN_CLASSES: usize = 8;

    fn new(m: &Matcher, pats: &'a [Pattern], ws: &'a [Observation], b: &Binding) -> Self {
        Self::with_index(m, pats, ws, None, b)
    }

    /// As [`Assignment::new`], with an index of `ws` already built (a state checked many
    /// times), which then finds every class's candidates.
    fn with_index(
        m: &Matcher,
        pats: &'a [Pattern],
        ws: &'a [Observation],
        built: Option<&Index<'_, Observation>>,
        b: &Binding,
    ) -> Self {
        let mut ids: StepMap<&Pattern, usize> = StepMap::default();
        let mut reps: Vec<&Pattern> = Vec::new();
        let class: Vec<usize> = pats
            .iter()
            .map(|p| {
                *ids.entry(p).or_insert_with(|| {
                    reps.push(p);
                    reps.len() - 1
                })
            })
            .collect();
        let fixed = all_bound(pats, b);
        // One class that admits nothing means there is no assignment: the classes after it
        // are not looked at (`hopeless`).
        let mut hopeless = false;
        let cands: Vec<Vec<usize>> = if let Some(index) = built {
            // The classes of the rarest sensors first (the body's position, a touch): where
            // the state differs, one of them usually admits nothing, and then the thousand
            // look-alike blobs of the rest are never looked up.
            let mut order: Vec<usize> = (0..reps.len()).collect();
            order.sort_by_key(|&i| index.of_sensor(reps[i]));
            let mut cands = vec![Vec::new(); reps.len()];
            for i in order {
                let found = index.candidates(m, reps[i], b);
                hopeless = found.is_empty();
                cands[i] = found;
                if hopeless {
                    break;
                }
            }
            cands
        } else if reps.len() <= Self::SCAN_CLASSES {
            reps.iter()
                .map(|p| {
                    if hopeless {
                        return Vec::new();
                    }
                    let found: Vec<usize> =
                        (0..ws.len()).filter(|&i| m.admits(p, &ws[i], b)).collect();
                    hopeless = found.is_empty();
                    found
                })
                .collect()
        } else {
            let index = Index::new(m, ws);
            reps.iter()
                .map(|p| {
                    if hopeless {
                        return Vec::new();
                    }
                    let found = index.candidates(m, p, b);
                    hopeless = found.is_empty();
                    found
                })
                .collect()
        };
        Assignment {
            pats,
            ws,
            class,
            cands,
            fixed,
            hopeless,
        }
    }

    /// Can the patterns from position `k` on be given distinct observations not `used`?
    /// A maximum bipartite matching (greedy, then augmenting paths), with look-alike patterns
    /// as one class that needs as many observations as it has members.
    fn feasible(&self, k: usize, used: &[bool]) -> bool {
        let n = self.cands.len();
        let mut unmet = vec![0usize; n];
        for &c in &self.class[k.min(self.class.len())..] {
            unmet[c] += 1;
        }
        let mut owner: Vec<Option<usize>> = vec![None; used.len()];
        for (c, (cands, left)) in self.cands.iter().zip(unmet.iter_mut()).enumerate() {
            for &o in cands {
                if *left == 0 {
                    break;
                }
                if !used[o] && owner[o].is_none() {
                    owner[o] = Some(c);
                    *left -= 1;
                }
            }
        }
        for (start, left) in unmet.into_iter().enumerate() {
            for _ in 0..left {
                if !self.augment(start, used, &mut owner) {
                    return false;
                }
            }
        }
        true
    }

    /// Give class `start` one more observation, moving others along an alternating path
    /// (breadth first); false if there is none.
    fn augment(&self, start: usize, used: &[bool], owner: &mut [Option<usize>]) -> bool {
        let mut lists = self.cands.as_slice();
        alternating_path(start, self.cands.len(), &mut lists, |o| used[o], owner)
    }
}

/// The candidate lists of a bipartite matching's left side (pattern classes, or patterns),
/// by position: worked out before (`Assignment`) or when first asked for (`Placing`).
trait CandidateLists {
    fn list(&mut self, left: usize) -> &[usize];
}

impl CandidateLists for &[Vec<usize>] {
    fn list(&mut self, left: usize) -> &[usize] {
        &self[left]
    }
}

/// Give left vertex `start` (of `lefts`) one more observation, moving the owners of others
/// along an alternating path found breadth first; observations `blocked` are never taken.
/// False if there is no such path. The one augmenting step of [`Assignment`]'s and
/// [`Placing`]'s matchings.
fn alternating_path(
    start: usize,
    lefts: usize,
    lists: &mut impl CandidateLists,
    blocked: impl Fn(usize) -> bool,
    owner: &mut [Option<usize>],
) -> bool {
    // How each left vertex was reached: through which observation it owns, from which one.
    let mut reached: Vec<Option<(usize, usize)>> = vec![None; lefts];
    let mut seen = vec![false; owner.len()];
    let mut queue = std::collections::VecDeque::from([start]);
    let mut visited = vec![false; lefts];
    visited[start] = true;
    while let Some(c) = queue.pop_front() {
        for &o in lists.list(c) {
            if blocked(o) || seen[o] {
                continue;
            }
            seen[o] = true;
            match owner[o] {
                None => {
                    // Flip the path: o goes to c, c's entry observation to its parent, …
                    let (mut c, mut o) = (c, o);
                    loop {
                        owner[o] = Some(c);
                        match reached[c] {
                            Some((via, from)) => {
                                o = via;
                                c = from;
                            }
                            None => return true,
                        }
                    }
                }
                Some(d) if !visited[d] => {
                    visited[d] = true;
                    reached[d] = Some((o, c));
                    queue.push_back(d);
                }
                Some(_) => {}
            }
        }
    }
    false
}

/// The observations of a state filed so that a pattern is compared (`admits`) only with those
/// that could admit it: by sensor and body flag, by each value compared exactly, without a
/// tolerance by whole content, and with one by each ranged number in order of value.
struct Index<'w, O> {
    ws: &'w [O],
    by_sensor: StepMap<(&'w str, bool), Vec<usize>>,
    by_value: StepMap<(&'w str, &'w str, &'w Value), Vec<usize>>,
    /// Without a tolerance, the observations by their whole content (hashed), and whether all
    /// the observations of a sensor have the same property names (which ones): a concrete
    /// pattern with those names admits exactly the observations equal to it, so one lookup
    /// finds them (a whole-world postcondition's patterns are such: issue 9).
    exact: bool,
    by_content: StepMap<u64, Vec<usize>>,
    names: StepMap<(&'w str, bool), Option<&'w Observation>>,
    /// With a tolerance, the numbers of each sensor's ranged property ([`Matcher::reach`]) in
    /// order of value: a pattern's number finds the observations within the tolerance of it
    /// by two binary searches (a noisy world's whole-world patterns: issue 9).
    numbers: StepMap<(&'w str, &'w str), Numbers>,
}

/// The observations with a number for one ranged property: the finite ones in order of value
/// (then position), and the others (infinite, NaN), always candidates; and each position's
/// number (`None` for an observation without one there), to test a candidate found otherwise.
struct Numbers {
    sorted: Vec<(f64, usize)>,
    odd: Vec<usize>,
    at: Vec<Option<f64>>,
    /// The tolerance's reach for this property ([`Matcher::reach`]), asked once.
    reach: f64,
}

/// Where a pattern's candidates are looked for: a list of positions (ascending), or the run of
/// an ordered list of numbers from `x - r` to `x + r`, and its odd ones.
enum Narrow<'i> {
    List(&'i [usize]),
    Run {
        numbers: &'i Numbers,
        run: std::ops::Range<usize>,
        x: f64,
        r: f64,
    },
}

impl Narrow<'_> {
    fn len(&self) -> usize {
        match self {
            Narrow::List(l) => l.len(),
            Narrow::Run { numbers, run, .. } => run.len() + numbers.odd.len(),
        }
    }

    /// Whether position `i` is among this narrowing's candidates (only asked of runs: a list
    /// answers yes).
    fn holds(&self, i: usize) -> bool {
        match self {
            Narrow::List(_) => true,
            Narrow::Run { numbers, x, r, .. } => match numbers.at.get(i).copied().flatten() {
                // The run's own bounds, as the binary searches draw them (neither side is NaN:
                // `y`, `x` and `r` are finite).
                Some(y) if y.is_finite() => y >= x - r && y <= x + r,
                Some(_) => true,
                None => false,
            },
        }
    }
}

impl<'w, O: std::borrow::Borrow<Observation>> Index<'w, O> {
    fn new(m: &Matcher, ws: &'w [O]) -> Self {
        let exact = !m.tolerant();
        let mut index = Index {
            ws,
            by_sensor: StepMap::default(),
            by_value: StepMap::default(),
            exact,
            by_content: StepMap::default(),
            names: StepMap::default(),
            numbers: StepMap::default(),
        };
        // Whether a sensor's property is ranged (the tolerance's reach), asked once each.
        let mut ranged: StepMap<(&str, &str), Option<f64>> = StepMap::default();
        for (i, o) in ws.iter().enumerate() {
            let o: &'w Observation = o.borrow();
            index
                .by_sensor
                .entry((&o.sensor, o.body))
                .or_default()
                .push(i);
            for (k, v) in &o.props {
                match v.as_f64() {
                    Some(x) if !exact => {
                        let reach = *ranged
                            .entry((&o.sensor, k))
                            .or_insert_with(|| m.reach(&o.sensor, k));
                        if let Some(reach) = reach {
                            let n =
                                index
                                    .numbers
                                    .entry((&o.sensor, k))
                                    .or_insert_with(|| Numbers {
                                        sorted: Vec::new(),
                                        odd: Vec::new(),
                                        at: vec![None; ws.len()],
                                        reach,
                                    });
                            n.at[i] = Some(x);
                            if x.is_finite() {
                                n.sorted.push((x, i));
                            } else {
                                n.odd.push(i);
                            }
                        }
                    }
                    _ => index.by_value.entry((&o.sensor, k, v)).or_default().push(i),
                }
            }
            if exact {
                index.by_content.entry(content_hash(o)).or_default().push(i);
                index
                    .names
                    .entry((&o.sensor, o.body))
                    .and_modify(|first| {
                        if first.is_some_and(|f| !f.props.keys().eq(o.props.keys())) {
                            *first = None;
                        }
                    })
                    .or_insert(Some(o));
            }
        }
        for n in index.numbers.values_mut() {
            n.sorted
                .sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        index
    }

    /// How many observations are of `p`'s sensor (and body or not): an upper bound on those
    /// it admits.
    fn of_sensor(&self, p: &Pattern) -> usize {
        self.by_sensor
            .get(&(p.sensor.as_str(), p.body))
            .map_or(0, |v| v.len())
    }

    /// The observations `p` admits under `b`, ascending: those of the narrowest list that
    /// holds them all, each checked with `admits`.
    fn candidates(&self, m: &Matcher, p: &Pattern, b: &Binding) -> Vec<usize> {
        let ws = self.ws;
        if self.exact
            && let Some(h) = concrete_hash(p)
            && self
                .names
                .get(&(p.sensor.as_str(), p.body))
                .is_some_and(|f| f.is_some_and(|f| f.props.keys().eq(p.props.keys())))
        {
            // `admits` on the few equal-content candidates: a collision is only a candidate
            // too many, never a match.
            return self.by_content.get(&h).map_or_else(Vec::new, |l| {
                l.iter()
                    .copied()
                    .filter(|&i| m.admits(p, ws[i].borrow(), b))
                    .collect()
            });
        }
        let Some((base, narrows)) = self.narrowed(m, p, true) else {
            return Vec::new();
        };
        let admitted =
            |i: &usize| narrows.iter().all(|n| n.holds(*i)) && m.admits(p, ws[*i].borrow(), b);
        match base {
            Narrow::List(l) => l.iter().copied().filter(admitted).collect(),
            Narrow::Run { numbers, run, .. } => {
                let mut found: Vec<usize> = numbers.sorted[run]
                    .iter()
                    .map(|&(_, i)| i)
                    .chain(numbers.odd.iter().copied())
                    .filter(admitted)
                    .collect();
                found.sort_unstable();
                found
            }
        }
    }

    /// Where `p`'s candidates lie (with a tolerance, or a pattern not found by content): the
    /// narrowest list or run to draw them from, and the runs each must also lie in (shortest
    /// first); `None` when one of them is empty, so that nothing admits `p`.
    /// With `every_run` false, only the first ranged number's run is measured (two binary
    /// searches) as a place to draw from; the others are only tested against, which needs
    /// no search (one candidate is wanted, not all: [`Index::first_admitted`]).
    fn narrowed<'s>(
        &'s self,
        m: &Matcher,
        p: &'s Pattern,
        every_run: bool,
    ) -> Option<(Narrow<'s>, Vec<Narrow<'s>>)> {
        // Every list the candidates must lie in; they are drawn from the shortest one and
        // tested against the runs of the others before `admits` (noisy numbers, each of which
        // leaves a fifth of a world as candidates, are together all but exact).
        let mut narrows = vec![Narrow::List(
            self.by_sensor
                .get(&(p.sensor.as_str(), p.body))
                .map_or(&[][..], |v| v.as_slice()),
        )];
        let mut measured = false;
        for (k, t) in &p.props {
            let Term::Val(v) = t else { continue };
            let here = match v.as_f64() {
                Some(x) if !self.exact => {
                    // Only a finite number within a finite reach is looked up by value.
                    if !x.is_finite() {
                        continue;
                    }
                    match self.numbers.get(&(p.sensor.as_str(), k.as_str())) {
                        Some(n) => {
                            // A little more than the reach, so that rounding never leaves
                            // one out.
                            let r = n.reach + n.reach * 1e-6 + x.abs() * 1e-12;
                            let run = if every_run || !measured {
                                measured = true;
                                let from = n.sorted.partition_point(|&(y, _)| y < x - r);
                                let to = n.sorted.partition_point(|&(y, _)| y <= x + r);
                                from..to.max(from)
                            } else {
                                // Not drawn from, only tested against (`holds`): its length
                                // is taken as the whole list's, so it is never the shortest.
                                0..n.sorted.len()
                            };
                            Narrow::Run {
                                numbers: n,
                                run,
                                x,
                                r,
                            }
                        }
                        // No observation has a number there: none can admit this one.
                        None if m.reach(&p.sensor, k).is_some() => Narrow::List(&[]),
                        None => continue,
                    }
                }
                _ => Narrow::List(
                    self.by_value
                        .get(&(p.sensor.as_str(), k.as_str(), v))
                        .map_or(&[][..], |v| v.as_slice()),
                ),
            };
            let empty = here.len() == 0;
            narrows.push(here);
            if empty {
                return None;
            }
        }
        let (shortest, _) = narrows.iter().enumerate().min_by_key(|(_, n)| n.len())?;
        let base = narrows.swap_remove(shortest);
        // Only runs test a candidate (the lists hold nothing `admits` would not refuse).
        narrows.retain(|n| matches!(n, Narrow::Run { .. }));
        narrows.sort_by_key(|n| n.len());
        Some((base, narrows))
    }

    /// The first observation `p` admits under `b` for which `take` says yes, asking `take` of
    /// each admitted one in turn: from a run of ranged numbers the nearest in value first (a
    /// noisy re-perception of the same object is usually there), otherwise in state order.
    fn first_admitted(
        &self,
        m: &Matcher,
        p: &Pattern,
        b: &Binding,
        mut take: impl FnMut(usize) -> bool,
    ) -> Option<usize> {
        let ws = self.ws;
        if self.exact {
            // Found by content where `candidates` would be: the few equal ones.
            return self.candidates(m, p, b).into_iter().find(|&i| take(i));
        }
        let (base, narrows) = self.narrowed(m, p, false)?;
        let mut admitted = |i: usize| {
            narrows.iter().all(|n| n.holds(i)) && m.admits(p, ws[i].borrow(), b) && take(i)
        };
        match base {
            Narrow::List(l) => l.iter().copied().find(|&i| admitted(i)),
            Narrow::Run {
                numbers, run, x, ..
            } => {
                let run = &numbers.sorted[run];
                let (below, above) = run.split_at(run.partition_point(|&(y, _)| y < x));
                // Outwards from `x`, the nearer of the next below and the next above first.
                let (mut lo, mut hi) = (below.iter().rev().peekable(), above.iter().peekable());
                loop {
                    let next = match (lo.peek(), hi.peek()) {
                        (Some(&&(a, _)), Some(&&(c, _))) if x - a <= c - x => lo.next(),
                        (_, Some(_)) => hi.next(),
                        (Some(_), None) => lo.next(),
                        (None, None) => break,
                    };
                    if let Some(&(_, i)) = next
                        && admitted(i)
                    {
                        return Some(i);
                    }
                }
                numbers.odd.iter().copied().find(|&i| admitted(i))
            }
        }
    }
}

/// Patterns without open variables given distinct observations of an indexed state, one
/// pattern after another (Kuhn's augmenting paths): each first on the free observation
/// [`Index::first_admitted`] finds nearest, and only where every observation admitting it is
/// taken are the candidate lists of the patterns along an alternating path worked out. The
/// answer is whether a distinct observation exists for every pattern, which is
/// [`Assignment`]'s (the same bipartite matching, found another way); a state's whole-world
/// postconditions among 1,000 noisy blobs then cost about a test per pattern, where the
/// assignment lists every pattern's candidates first (each a scan of a fifth of the world).
struct Placing<'s, 'w> {
    m: &'s Matcher,
    index: &'s Index<'w, Observation>,
    pats: &'s [Pattern],
    b: &'s Binding,
    /// Pattern → every observation admitting it, once worked out.
    cands: Vec<Option<Vec<usize>>>,
}

impl CandidateLists for Placing<'_, '_> {
    /// Every observation admitting pattern `k`, ascending (worked out once).
    fn list(&mut self, k: usize) -> &[usize] {
        let (m, index, p, b) = (self.m, self.index, &self.pats[k], self.b);
        self.cands[k].get_or_insert_with(|| index.candidates(m, p, b))
    }
}

impl<'s, 'w> Placing<'s, 'w> {
    fn placed(
        m: &'s Matcher,
        index: &'s Index<'w, Observation>,
        pats: &'s [Pattern],
        b: &'s Binding,
    ) -> bool {
        // More patterns of a sensor than observations of it: no distinct ones for all.
        let mut per_sensor: StepMap<(&str, bool), usize> = StepMap::default();
        for p in pats {
            let n = per_sensor.entry((p.sensor.as_str(), p.body)).or_default();
            *n += 1;
            if *n > index.of_sensor(p) {
                return false;
            }
        }
        // The rarest sensors' patterns first, as the assignment orders its classes: where the
        // state differs, one of them usually admits nothing.
        let mut order: Vec<usize> = (0..pats.len()).collect();
        order.sort_by_key(|&k| index.of_sensor(&pats[k]));
        let mut lists = Placing {
            m,
            index,
            pats,
            b,
            cands: vec![None; pats.len()],
        };
        // Observation → the pattern placed on it.
        let mut owner: Vec<Option<usize>> = vec![None; index.ws.len()];
        for k in order {
            let mut admits_any = false;
            let free = index.first_admitted(m, &pats[k], b, |i| {
                admits_any = true;
                owner[i].is_none()
            });
            match free {
                Some(i) => owner[i] = Some(k),
                None if !admits_any => return false,
                None => {
                    #[cfg(test)]
                    AUGMENTED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if !alternating_path(k, pats.len(), &mut lists, |_| false, &mut owner) {
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// How many alternating paths [`Placing`] has looked for (tests: that they were exercised).
#[cfg(test)]
static AUGMENTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The entry named `name` of a list sorted by name with each name once. In a short list, first
/// by address (the same interned text: the same name), then compared for equality; in a long
/// one by binary search.
fn find<'l, T>(list: &'l [(Name, T)], name: &str) -> Option<&'l (Name, T)> {
    if list.len() <= 8 {
        let same_text = |n: &Name| std::ptr::eq(n.as_str(), name);
        list.iter()
            .find(|(n, _)| same_text(n))
            .or_else(|| list.iter().find(|(n, _)| n.as_str() == name))
    } else {
        list.binary_search_by(|(n, _)| n.as_str().cmp(name))
            .ok()
            .and_then(|i| list.get(i))
    }
}

fn undo(b: &mut Binding, added: &[String]) {
    for k in added {
        b.0.remove(k);
    }
}

/// The step hash of an observation's whole content (sensor, body, properties in order), as
/// [`concrete_hash`] gives it for the pattern of exactly that content.
fn content_hash(o: &Observation) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = super::step_hash::StepHasher::default();
    o.sensor.hash(&mut h);
    o.body.hash(&mut h);
    for (k, v) in &o.props {
        k.hash(&mut h);
        v.hash(&mut h);
    }
    h.finish()
}

/// [`content_hash`] of the observation a pattern without variables stands for; `None` if it
/// has a variable.
fn concrete_hash(p: &Pattern) -> Option<u64> {
    use std::hash::{Hash, Hasher};
    let mut h = super::step_hash::StepHasher::default();
    p.sensor.hash(&mut h);
    p.body.hash(&mut h);
    for (k, t) in &p.props {
        let Term::Val(v) = t else { return None };
        k.hash(&mut h);
        v.hash(&mut h);
    }
    Some(h.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (the test needs no crate).
    struct Lcg(u64);
    impl Lcg {
        fn below(&mut self, n: u64) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 33) % n
        }
    }

    fn observation(r: &mut Lcg) -> Observation {
        let sensor = ["visual", "touch"][r.below(2) as usize];
        let mut props: Props<Value> = Props::new();
        props.insert("x".into(), Value::Int(r.below(4) as i64));
        props.insert(
            "colour".into(),
            Value::Sym(["red", "blue"][r.below(2) as usize].into()),
        );
        // Some observations of a sensor have one property more, so that the sensor's names
        // differ and the content lookup must not be used for it.
        if r.below(6) == 0 {
            props.insert("y".into(), Value::Int(r.below(3) as i64));
        }
        Observation {
            sensor: sensor.into(),
            body: r.below(8) == 0,
            props,
        }
    }

    fn pattern(r: &mut Lcg, ws: &[Observation]) -> Pattern {
        let mut p = match ws.get(r.below(ws.len() as u64 + 1) as usize) {
            Some(o) => Pattern::of(o),
            None => Pattern::of(&observation(r)),
        };
        match r.below(5) {
            0 => {
                p.props.remove("colour");
            }
            1 => {
                p.props
                    .insert("x".into(), Term::Val(Value::Int(r.below(5) as i64)));
            }
            2 => {
                p.props.insert(
                    "x".into(),
                    Term::Var {
                        var: "v".into(),
                        offset: 0,
                    },
                );
            }
            _ => {}
        }
        p
    }

    /// Two perceptions are alike when every property is ≅: with tolerance 0.1 and no declared
    /// range, numbers within a tenth of the larger (50 and 54: |4| ≤ 5.4) are, 50 and 60
    /// (|10| > 6) are not; another property set, sensor or body flag is never alike.
    #[test]
    fn alike_perceptions_are_the_same_within_the_tolerance() {
        let obs = |sensor: &str, x: f64, extra: bool| {
            let mut props: Props<Value> = Props::new();
            props.insert("x".into(), Value::Float(x));
            props.insert("colour".into(), Value::Sym("red".into()));
            if extra {
                props.insert("y".into(), Value::Int(1));
            }
            Observation {
                sensor: sensor.into(),
                body: false,
                props,
            }
        };
        let m = Matcher::new(&BodySpec::default(), 0.1);
        assert!(m.alike(&obs("visual", 50.0, false), &obs("visual", 54.0, false)));
        assert!(!m.alike(&obs("visual", 50.0, false), &obs("visual", 60.0, false)));
        assert!(!m.alike(&obs("visual", 50.0, false), &obs("visual", 50.0, true)));
        assert!(!m.alike(&obs("visual", 50.0, false), &obs("touch", 50.0, false)));
        let mut body = obs("visual", 50.0, false);
        body.body = true;
        assert!(!m.alike(&obs("visual", 50.0, false), &body));
        // Without a tolerance only equal perceptions are alike.
        let exact = Matcher::default();
        assert!(exact.alike(&obs("visual", 50.0, false), &obs("visual", 50.0, false)));
        assert!(!exact.alike(&obs("visual", 50.0, false), &obs("visual", 54.0, false)));
    }

    /// `without_alike` keeps exactly the observations a scan of every pair with `alike` keeps,
    /// in order: random observations (ints, floats, a symbol, sometimes a property more, some
    /// of the body), with and without a tolerance.
    #[test]
    fn bucketed_alike_is_the_pairwise_scan() {
        // `g` has a range on `visual` (the cells are used there), none on `touch`.
        let ranged = BodySpec {
            ranges: vec![crate::body::PropRange {
                sensor: "visual".into(),
                prop: "g".into(),
                min: 0.0,
                max: 10.0,
            }],
            ..BodySpec::default()
        };
        let spec = BodySpec::default();
        let mut r = Lcg(11);
        let mut kept_some = 0;
        for m in [
            Matcher::new(&ranged, 0.3),
            Matcher::new(&ranged, 0.05),
            Matcher::new(&spec, 0.3),
            Matcher::default(),
        ] {
            for _ in 0..300 {
                let noisy = |r: &mut Lcg| {
                    let mut o = observation(r);
                    if r.below(4) != 0 {
                        // Values also just outside the range: cells below 0 and above the top.
                        let g = r.below(130) as f64 / 10.0 - 1.5;
                        o.props.insert("g".into(), Value::Float(g));
                    }
                    o
                };
                let a: Vec<Observation> = (0..r.below(12)).map(|_| noisy(&mut r)).collect();
                let b: Vec<Observation> = (0..r.below(12)).map(|_| noisy(&mut r)).collect();
                let (a, b): (Vec<&Observation>, Vec<&Observation>) =
                    (a.iter().collect(), b.iter().collect());
                let scanned = m.without_alike_scanned(&a, &b);
                assert_eq!(m.without_alike(&a, &b), scanned);
                kept_some += usize::from(!scanned.is_empty() && scanned.len() < a.len());
            }
        }
        assert!(kept_some > 50, "too few mixed cases: {kept_some}");
    }

    /// Every class of `Assignment::new(m, pats, ws, b)` has exactly the observations a scan
    /// with `admits` gives it, up to the first class that admits none (`hopeless`); the
    /// classes after it are left empty. Returns how many classes were compared.
    fn assert_scanned(m: &Matcher, pats: &[Pattern], ws: &[Observation], b: &Binding) -> usize {
        let a = Assignment::new(m, pats, ws, b);
        let mut seen_empty = false;
        for (c, cands) in a.cands.iter().enumerate() {
            if seen_empty {
                assert!(cands.is_empty(), "a class after a hopeless one");
                continue;
            }
            let rep = a.class.iter().position(|&k| k == c).map(|i| &pats[i]);
            let rep = rep.expect("every class has a pattern");
            let scanned: Vec<usize> = (0..ws.len())
                .filter(|&i| m.admits(rep, &ws[i], b))
                .collect();
            assert_eq!(cands, &scanned, "pattern {rep:?}");
            seen_empty = scanned.is_empty();
        }
        assert_eq!(a.hopeless, seen_empty);
        a.cands.len()
    }

    /// A state indexed once ([`Matcher::state`]) answers every condition as
    /// [`Matcher::satisfied`] does, and [`Matcher::matched_by_any`] marks the observations a
    /// scan of every pattern against every observation marks.
    #[test]
    fn a_state_indexed_once_answers_as_satisfied_and_matched_as_the_scan() {
        // States of 64+ observations (indexed) and smaller ones, many patterns (so that
        // `matched_by_any` looks them up) and few, with and without a tolerance and a binding.
        let spec = BodySpec::default();
        let matchers = [Matcher::default(), Matcher::new(&spec, 0.3)];
        let mut r = Lcg(11);
        let (mut held, mut not_held, mut hits) = (0, 0, 0);
        for _ in 0..200 {
            let ws: Vec<Observation> = (0..1 + r.below(90)).map(|_| observation(&mut r)).collect();
            let bound = Binding(BTreeMap::from([("v".to_string(), Value::Int(1))]));
            for m in &matchers {
                let state = m.state(&ws);
                for _ in 0..4 {
                    let many = r.below(2) == 0;
                    let n = 1 + r.below(if many { 80 } else { 4 });
                    let pats: Vec<Pattern> = (0..n).map(|_| pattern(&mut r, &ws)).collect();
                    for b in [Binding::default(), bound.clone()] {
                        let want = m.satisfied(&pats, &ws, &b);
                        assert_eq!(state.satisfies(&pats, &b), want, "{pats:?}");
                        if want {
                            held += 1
                        } else {
                            not_held += 1
                        }
                        let scanned: Vec<bool> = ws
                            .iter()
                            .map(|o| pats.iter().any(|p| m.matches(p, o, &mut b.clone())))
                            .collect();
                        assert_eq!(m.matched_by_any(&pats, &ws, &b), scanned);
                        hits += scanned.iter().filter(|h| **h).count();
                    }
                }
            }
        }
        // Both answers, and matches, were seen.
        assert!(
            held > 50 && not_held > 50 && hits > 1000,
            "{held} {not_held} {hits}"
        );
    }

    /// Noisy patterns without variables placed one by one (`Placing`: the nearest free
    /// candidate, then alternating paths) answer as the assignment's bipartite matching does,
    /// through `Matcher::satisfied` and an indexed `State` too: crowded look-alikes (two ranged
    /// numbers within each other's reach), patterns from perturbed observations, sometimes
    /// more patterns of a sensor than observations of it, sometimes one that nothing admits.
    #[test]
    fn placing_one_by_one_answers_as_the_assignment() {
        let range = |prop: &str| crate::body::PropRange {
            sensor: "visual".into(),
            prop: prop.into(),
            min: 0.0,
            max: 10.0,
        };
        let spec = BodySpec {
            ranges: vec![range("g"), range("h")],
            ..BodySpec::default()
        };
        let m = Matcher::new(&spec, 0.1);
        let mut r = Lcg(5);
        let blob = |r: &mut Lcg, g: f64, h: f64| {
            let mut props: Props<Value> = Props::new();
            props.insert("g".into(), Value::Float(g));
            props.insert("h".into(), Value::Float(h));
            props.insert(
                "colour".into(),
                Value::Sym(["red", "blue"][r.below(2) as usize].into()),
            );
            Observation {
                sensor: "visual".into(),
                body: false,
                props,
            }
        };
        let none = Binding::default();
        let (mut yes, mut no) = (0, 0);
        let before = AUGMENTED.load(std::sync::atomic::Ordering::Relaxed);
        for _ in 0..300 {
            let n = 9 + r.below(60) as usize;
            let ws: Vec<Observation> = (0..n)
                .map(|_| {
                    let (g, h) = (r.below(50) as f64 / 10.0, r.below(50) as f64 / 10.0);
                    blob(&mut r, g, h)
                })
                .collect();
            let k = 9 + r.below(n as u64 - 7) as usize;
            let pats: Vec<Pattern> = (0..k)
                .map(|_| {
                    let o = &ws[r.below(n as u64) as usize];
                    let shift = |r: &mut Lcg, v: Option<&Value>| {
                        v.and_then(Value::as_f64).unwrap_or(0.0) + (r.below(11) as f64 - 5.0) / 10.0
                    };
                    let (g, h) = (
                        shift(&mut r, o.props.get("g")),
                        shift(&mut r, o.props.get("h")),
                    );
                    let mut p = Pattern::of(&blob(&mut r, g, h));
                    if r.below(400) == 0 {
                        p.props.insert("g".into(), Term::Val(Value::Float(50.0)));
                    }
                    p
                })
                .collect();
            let want = m.assigned(Assignment::new(&m, &pats, &ws, &none), &ws, &none);
            assert_eq!(
                Placing::placed(&m, &Index::new(&m, &ws), &pats, &none),
                want,
                "{pats:?} in {ws:?}"
            );
            assert_eq!(m.satisfied(&pats, &ws, &none), want);
            let state = m.state(&ws);
            for _ in 0..2 {
                assert_eq!(state.satisfies(&pats, &none), want);
            }
            if want {
                yes += 1;
            } else {
                no += 1;
            }
        }
        let augmented = AUGMENTED.load(std::sync::atomic::Ordering::Relaxed) - before;
        assert!(
            yes > 30 && no > 30 && augmented > 30,
            "{yes} {no} {augmented}"
        );
    }

    /// The index of an assignment (the content lookup among it) gives every class exactly the
    /// observations `admits` gives it when all are scanned, for many patterns (more than
    /// `SCAN_CLASSES` classes), with and without a tolerance, with and without a binding.
    #[test]
    fn indexed_candidates_are_the_scanned_ones() {
        let spec = BodySpec::default();
        let matchers = [Matcher::default(), Matcher::new(&spec, 0.3)];
        let mut r = Lcg(7);
        let mut looked_up = 0;
        for _ in 0..400 {
            let ws: Vec<Observation> = (0..9 + r.below(20)).map(|_| observation(&mut r)).collect();
            let pats: Vec<Pattern> = (0..9 + r.below(20)).map(|_| pattern(&mut r, &ws)).collect();
            let bound = Binding(BTreeMap::from([("v".to_string(), Value::Int(1))]));
            for m in &matchers {
                for b in [Binding::default(), bound.clone()] {
                    assert_scanned(m, &pats, &ws, &b);
                    looked_up += usize::from(!m.tolerant())
                        * pats.iter().filter(|p| concrete_hash(p).is_some()).count();
                }
            }
        }
        assert!(
            looked_up > 1000,
            "the content lookup was tried {looked_up} times"
        );
    }

    /// With a tolerance and ranges, the numbers' index (binary searches, then the other
    /// numbers' runs) gives every class exactly the scanned observations: noisy floats, ints,
    /// numbers exactly at, just inside and just outside the reach, outside the range, NaN and
    /// infinite, a property without a range, a degenerate range, a symbol where a number is
    /// expected, a property missing; concrete patterns and bound variables, for several
    /// tolerances; with many patterns (the index) and few (the scan).
    #[test]
    fn indexed_numbers_are_the_scanned_ones() {
        let range = |prop: &str, min: f64, max: f64| crate::body::PropRange {
            sensor: "colour".into(),
            prop: prop.into(),
            min,
            max,
        };
        let spec = BodySpec {
            ranges: vec![
                range("hue", 0.0, 100.0),
                range("gaze", -5.0, 5.0),
                range("flat", 3.0, 3.0),
            ],
            ..BodySpec::default()
        };
        let mut r = Lcg(23);
        let (mut compared, mut narrowed) = (0, 0);
        for tolerance in [0.1, 0.3, 1e-9, 0.0] {
            let m = Matcher::new(&spec, tolerance);
            let reach = |prop: &str| m.reach("colour", prop).unwrap_or(0.0);
            for _ in 0..150 {
                let n = 1 + r.below(60) as usize;
                let number = |r: &mut Lcg, lo: f64, hi: f64| -> Value {
                    match r.below(12) {
                        0 => Value::Int((lo + r.below((hi - lo) as u64 + 1) as f64) as i64),
                        1 => Value::Float(f64::NAN),
                        2 => Value::Float(f64::INFINITY),
                        3 => Value::Sym("none".into()),
                        _ => {
                            Value::Float(lo - 2.0 + r.below(1000) as f64 * (hi - lo + 4.0) / 1000.0)
                        }
                    }
                };
                let ws: Vec<Observation> = (0..n)
                    .map(|_| {
                        let mut props: Props<Value> = Props::new();
                        props.insert("hue".into(), number(&mut r, 0.0, 100.0));
                        if r.below(5) != 0 {
                            props.insert("gaze".into(), number(&mut r, -5.0, 5.0));
                        }
                        props.insert("flat".into(), number(&mut r, 0.0, 6.0));
                        props.insert("free".into(), number(&mut r, 0.0, 50.0));
                        props.insert(
                            "tag".into(),
                            Value::Sym(["a", "b"][r.below(2) as usize].into()),
                        );
                        Observation {
                            sensor: ["colour", "touch"][usize::from(r.below(10) == 0)].into(),
                            body: r.below(10) == 0,
                            props,
                        }
                    })
                    .collect();
                // A pattern of an observation, its numbers moved by about the reach.
                let pattern = |r: &mut Lcg| -> Pattern {
                    let mut p = Pattern::of(&ws[r.below(n as u64) as usize]);
                    for (k, t) in p.props.iter_mut() {
                        let Term::Val(v) = t else { continue };
                        let Some(x) = v.as_f64() else { continue };
                        let d = reach(k.as_str());
                        let moved = match r.below(8) {
                            0 => x + d,
                            1 => x - d,
                            2 => x + d * (1.0 + 1e-15),
                            3 => x - d * (1.0 - 1e-15),
                            4 => x + d * 1.5,
                            5 => x + (r.below(100) as f64 - 50.0) / 10.0,
                            _ => x,
                        };
                        *t = Term::Val(Value::Float(moved));
                    }
                    match r.below(10) {
                        0 => {
                            p.props.insert(
                                "hue".into(),
                                Term::Var {
                                    var: "h".into(),
                                    offset: 0,
                                },
                            );
                        }
                        1 => {
                            p.props.remove("gaze");
                        }
                        _ => {}
                    }
                    p
                };
                let count = if r.below(4) == 0 {
                    1 + r.below(8)
                } else {
                    9 + r.below(40)
                };
                let pats: Vec<Pattern> = (0..count).map(|_| pattern(&mut r)).collect();
                let bound = Binding(BTreeMap::from([(
                    "h".to_string(),
                    Value::Float(r.below(100) as f64),
                )]));
                for b in [Binding::default(), bound] {
                    compared += assert_scanned(&m, &pats, &ws, &b);
                    let a = Assignment::new(&m, &pats, &ws, &b);
                    narrowed += usize::from(
                        m.tolerant() && a.cands.iter().any(|c| !c.is_empty() && c.len() * 4 < n),
                    );
                }
            }
        }
        assert!(compared > 10_000, "{compared} classes compared");
        assert!(narrowed > 100, "{narrowed} assignments narrowed");
    }
}
