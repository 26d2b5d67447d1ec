//! Weights that change with experience (the paper's conclusion, issue 13): the `adapt { }`
//! rules of the agent block.
//!
//! The paper keeps ω1..ω4 fixed for a run and names "allowing the agent to dynamically adjust
//! the weights" as future work, so that play can shift "from exploratory play behavior to more
//! exploitative or focused behavior". A rule moves one weight after every execution it counts
//! (every execution, or only successes or failures), in one of two ways:
//!
//! - `until L`: by a fixed step, `w ← w ∓ r`, stopping at `L`;
//! - `toward L`: by a fraction of the way left, `w ← w + r (L − w)` (an exponential approach).
//!
//! `decay` only ever lowers its weight and `grow` only raises it: a weight already past its
//! limit stays where it is. The weight's partner follows (`novelty` moves `similarity` to
//! `1 − novelty`), so `similarity + novelty == 1` and `object + schema == 1` hold after every
//! update, and the weight stays between where it started and its limit, within 0..1.
//! `docs/model.md` has the rule and its defaults.

use serde::{Deserialize, Serialize};

use super::config::{Weights, switch};

switch! {
    /// Which of ω1..ω4 a rule moves (its partner follows).
    WeightName {
        /// ω1 (eq. 6).
        Similarity = "similarity",
        /// ω2 (eq. 6): the preference for novel, less habituated objects.
        Novelty = "novelty",
        /// ω3 (eq. 8).
        Object = "object",
        /// ω4 (eq. 8): the weight of a schema's reliability λ.
        Schema = "schema",
    }
}

switch! {
    /// Which way a rule moves its weight.
    Direction {
        /// Down, never up.
        Decay = "decay",
        /// Up, never down.
        Grow = "grow",
    }
}

switch! {
    /// Which executions a rule counts (`per success`).
    Event {
        /// Every execution (the default): familiarity with the world.
        Execution = "execution",
        /// Executions whose outcome matched the prediction (the step's `success`).
        Success = "success",
        /// Executions whose outcome did not.
        Failure = "failure",
    }
}

switch! {
    /// How a rule approaches its limit.
    Approach {
        /// A fixed step per counted execution, stopping at the limit.
        Until = "until",
        /// A fraction of the remaining distance per counted execution.
        Toward = "toward",
    }
}

impl WeightName {
    /// The weight of the same equation that sums with this one to 1.
    pub fn partner(self) -> WeightName {
        match self {
            WeightName::Similarity => WeightName::Novelty,
            WeightName::Novelty => WeightName::Similarity,
            WeightName::Object => WeightName::Schema,
            WeightName::Schema => WeightName::Object,
        }
    }

    /// Its value in `w`.
    pub fn get(self, w: &Weights) -> f64 {
        match self {
            WeightName::Similarity => w.similarity,
            WeightName::Novelty => w.novelty,
            WeightName::Object => w.object,
            WeightName::Schema => w.schema,
        }
    }

    /// Set it to `v` and its partner to `1 − v`, so the pair still sums to 1.
    pub fn set(self, w: &mut Weights, v: f64) {
        let partner = 1.0 - v;
        match self {
            WeightName::Similarity => (w.similarity, w.novelty) = (v, partner),
            WeightName::Novelty => (w.novelty, w.similarity) = (v, partner),
            WeightName::Object => (w.object, w.schema) = (v, partner),
            WeightName::Schema => (w.schema, w.object) = (v, partner),
        }
    }
}

/// One rule: `novelty: decay 0.01 toward 0.2`, `schema: grow 0.02 per success until 0.7`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdaptRule {
    pub weight: WeightName,
    pub direction: Direction,
    /// `until`: the step; `toward`: the fraction of the remaining distance (both in (0, 1]).
    pub rate: f64,
    pub event: Event,
    pub approach: Approach,
    /// Where the weight stops (0..1).
    pub limit: f64,
}

/// The part of a rule a problem is about (for the checker's spans and codes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    Weight,
    Verb,
    Rate,
    Event,
    Bound,
    Limit,
}

/// A rule that cannot be: what is wrong, where, and the words that would have been accepted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct AdaptError {
    pub part: Part,
    pub message: String,
    pub expected: Vec<&'static str>,
}

impl AdaptError {
    fn new(part: Part, message: String, expected: &[&'static str]) -> AdaptError {
        AdaptError {
            part,
            message,
            expected: expected.to_vec(),
        }
    }
}

/// The numeric parameters of a rule, as `--set adapt.WEIGHT.PARAM=X` and `--vary` name them.
pub const PARAMS: [&str; 2] = ["rate", "limit"];

/// The prefix of the rule names on the command line: `adapt.novelty.rate`.
pub const PREFIX: &str = "adapt.";

impl AdaptRule {
    /// A rule from the words as written; `event` is `None` when there is no `per`.
    pub fn from_words(
        weight: &str,
        verb: &str,
        rate: &str,
        event: Option<&str>,
        bound: &str,
        limit: &str,
    ) -> Result<AdaptRule, AdaptError> {
        let weight = WeightName::from_name(weight).ok_or_else(|| {
            AdaptError::new(
                Part::Weight,
                format!("unknown weight `{weight}`"),
                WeightName::NAMES,
            )
        })?;
        let direction = Direction::from_name(verb).ok_or_else(|| {
            AdaptError::new(
                Part::Verb,
                format!("`{verb}` is not how a weight changes; it is `decay` or `grow`"),
                Direction::NAMES,
            )
        })?;
        let event = match event {
            None => Event::Execution,
            Some(e) => Event::from_name(e).ok_or_else(|| {
                AdaptError::new(
                    Part::Event,
                    format!(
                        "`per {e}` counts nothing the agent knows; it is `per execution`, `per success` or `per failure`"
                    ),
                    Event::NAMES,
                )
            })?,
        };
        let approach = Approach::from_name(bound).ok_or_else(|| {
            AdaptError::new(
                Part::Bound,
                format!(
                    "`{bound}` does not say where the weight stops; write `until L` (steps) or `toward L` (a fraction of the way)"
                ),
                Approach::NAMES,
            )
        })?;
        let mut rule = AdaptRule {
            weight,
            direction,
            rate: 0.0,
            event,
            approach,
            limit: 0.0,
        };
        rule.set_param("rate", rate)?;
        rule.set_param("limit", limit)?;
        Ok(rule)
    }

    /// `decay 0.01 toward 0.2` (the text after `novelty:`), as `--set adapt.novelty=...` takes it.
    pub fn parse(weight: &str, text: &str) -> Result<AdaptRule, AdaptError> {
        let words: Vec<&str> = text.split_whitespace().collect();
        let shape = || {
            AdaptError::new(
                Part::Verb,
                format!(
                    "`{text}` is not a rule; write e.g. `decay 0.01 toward 0.2` or `grow 0.02 per success until 0.7`"
                ),
                &[],
            )
        };
        match words[..] {
            [verb, rate, bound, limit] => {
                AdaptRule::from_words(weight, verb, rate, None, bound, limit)
            }
            [verb, rate, "per", event, bound, limit] => {
                AdaptRule::from_words(weight, verb, rate, Some(event), bound, limit)
            }
            _ => Err(shape()),
        }
    }

    /// Set `rate` or `limit` from its text, checking its range.
    pub fn set_param(&mut self, name: &str, value: &str) -> Result<(), AdaptError> {
        let x: Option<f64> = value.trim().parse().ok().filter(|x: &f64| x.is_finite());
        match name {
            "rate" => match x {
                Some(r) if r > 0.0 && r <= 1.0 => self.rate = r,
                _ => {
                    return Err(AdaptError::new(
                        Part::Rate,
                        format!(
                            "the rate of `{}` is `{value}`; it is a number above 0 and at most 1 ({})",
                            self.weight.name(),
                            match self.approach {
                                Approach::Until => "the step per counted execution",
                                Approach::Toward =>
                                    "the fraction of the way left per counted execution",
                            }
                        ),
                        &[],
                    ));
                }
            },
            "limit" => match x {
                Some(l) if (0.0..=1.0).contains(&l) => self.limit = l,
                _ => {
                    return Err(AdaptError::new(
                        Part::Limit,
                        format!(
                            "the limit of `{}` is `{value}`; weights go from 0 to 1",
                            self.weight.name()
                        ),
                        &[],
                    ));
                }
            },
            _ => {
                return Err(AdaptError::new(
                    Part::Rate,
                    format!("a rule has no parameter `{name}`; it has `rate` and `limit`"),
                    &PARAMS,
                ));
            }
        }
        Ok(())
    }

    /// The value of `rate` or `limit`.
    pub fn param(&self, name: &str) -> Option<f64> {
        match name {
            "rate" => Some(self.rate),
            "limit" => Some(self.limit),
            _ => None,
        }
    }

    /// Whether an execution that succeeded (or not) counts for this rule.
    pub fn counts(&self, success: bool) -> bool {
        match self.event {
            Event::Execution => true,
            Event::Success => success,
            Event::Failure => !success,
        }
    }

    /// The weight after one counted execution, from `w`: never past the limit, never the
    /// wrong way.
    pub fn next(&self, w: f64) -> f64 {
        let moved = match (self.approach, self.direction) {
            (Approach::Until, Direction::Decay) => w - self.rate,
            (Approach::Until, Direction::Grow) => w + self.rate,
            (Approach::Toward, _) => w + self.rate * (self.limit - w),
        };
        match self.direction {
            Direction::Decay if w > self.limit => moved.max(self.limit),
            Direction::Grow if w < self.limit => moved.min(self.limit),
            _ => w,
        }
    }

    /// Why this rule would never move a weight that starts at `weights`, if it would not
    /// (`decay ... toward 0.7` from 0.5).
    pub fn inert_from(&self, weights: &Weights) -> Option<String> {
        let w = self.weight.get(weights);
        let stuck = match self.direction {
            Direction::Decay => w <= self.limit,
            Direction::Grow => w >= self.limit,
        };
        stuck.then(|| {
            let (verb, side, way) = match self.direction {
                Direction::Decay => ("decay", "at or below", "lowers"),
                Direction::Grow => ("grow", "at or above", "raises"),
            };
            format!(
                "`{}` starts at {}, {side} its limit {}: a `{verb}` only ever {way} it, so the rule never changes it",
                self.weight.name(),
                round9(w),
                self.limit
            )
        })
    }

    /// As written in the agent block: `decay 0.01 per success toward 0.2`.
    pub fn text(&self) -> String {
        let per = match self.event {
            Event::Execution => String::new(),
            e => format!(" per {}", e.name()),
        };
        format!(
            "{} {}{per} {} {}",
            self.direction.name(),
            self.rate,
            self.approach.name(),
            self.limit
        )
    }
}

/// Two rules on one pair (`novelty` and `similarity`, or one weight twice): the second's
/// weight, and the first rule's.
pub fn pair_conflict(rules: &[AdaptRule]) -> Option<(usize, usize)> {
    for (j, b) in rules.iter().enumerate() {
        for (i, a) in rules[..j].iter().enumerate() {
            if a.weight == b.weight || a.weight == b.weight.partner() {
                return Some((i, j));
            }
        }
    }
    None
}

/// Apply every rule once after an execution (in the order written); whether any weight moved.
pub fn after_execution(rules: &[AdaptRule], weights: &mut Weights, success: bool) -> bool {
    let mut moved = false;
    for r in rules.iter().filter(|r| r.counts(success)) {
        let w = r.weight.get(weights);
        let v = r.next(w);
        if v != w {
            r.weight.set(weights, v);
            moved = true;
        }
    }
    moved
}

/// Resume from weights saved with a memory: the adapting pairs continue where they stopped;
/// the others keep the scenario's (and `--weights`') values.
pub fn resume(rules: &[AdaptRule], weights: &mut Weights, saved: &Weights) {
    for r in rules {
        r.weight.set(weights, r.weight.get(saved));
    }
}

/// `--set adapt.novelty=TEXT`, `--set adapt.novelty.rate=X`: change or add a rule by name
/// (`name` without the `adapt.` prefix).
pub fn set(rules: &mut Vec<AdaptRule>, name: &str, value: &str) -> Result<(), AdaptError> {
    let (weight, param) = match name.split_once('.') {
        Some((w, p)) => (w, Some(p)),
        None => (name, None),
    };
    let Some(wn) = WeightName::from_name(weight) else {
        return Err(AdaptError::new(
            Part::Weight,
            format!(
                "`adapt.{weight}` names no weight; the weights are `similarity`, `novelty`, `object` and `schema`"
            ),
            WeightName::NAMES,
        ));
    };
    match param {
        None => {
            let rule = AdaptRule::parse(weight, value)?;
            rules.retain(|r| r.weight != wn && r.weight != wn.partner());
            rules.push(rule);
            Ok(())
        }
        Some(p) => {
            let Some(rule) = rules.iter_mut().find(|r| r.weight == wn) else {
                return Err(AdaptError::new(
                    Part::Weight,
                    format!(
                        "there is no adapt rule for `{weight}` to change; add one in the agent block (`adapt {{ {weight}: decay 0.01 toward 0.2 }}`) or with `--set 'adapt.{weight}=decay 0.01 toward 0.2'`"
                    ),
                    &[],
                ));
            };
            rule.set_param(p, value)
        }
    }
}

/// The value of `adapt.WEIGHT.PARAM` (`name` without the prefix), if there is such a rule.
pub fn get(rules: &[AdaptRule], name: &str) -> Option<f64> {
    let (weight, param) = name.split_once('.')?;
    let wn = WeightName::from_name(weight)?;
    rules.iter().find(|r| r.weight == wn)?.param(param)
}

fn round9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(text: &str) -> AdaptRule {
        let (w, rest) = text.split_once(':').unwrap();
        AdaptRule::parse(w.trim(), rest).unwrap()
    }

    #[test]
    fn a_step_stops_at_its_limit() {
        let r = rule("novelty: decay 0.1 until 0.2");
        let mut w = Weights::default(); // novelty 0.5
        let mut seen = Vec::new();
        for _ in 0..5 {
            after_execution(&[r], &mut w, true);
            seen.push(round9(w.novelty));
        }
        assert_eq!(seen, [0.4, 0.3, 0.2, 0.2, 0.2]);
        assert!((w.similarity - 0.8).abs() < 1e-12);
    }

    #[test]
    fn toward_takes_a_fraction_of_the_way_left() {
        // 0.4 + 0.5 (0.8 − 0.4) = 0.6, then 0.7, then 0.75.
        let r = rule("schema: grow 0.5 toward 0.8");
        let mut w = Weights::default(); // schema 0.4
        for want in [0.6, 0.7, 0.75] {
            after_execution(&[r], &mut w, false);
            assert!((w.schema - want).abs() < 1e-12, "{} != {want}", w.schema);
            assert!((w.object + w.schema - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn only_the_counted_executions_move_it() {
        let r = rule("schema: grow 0.05 per success until 0.7");
        let mut w = Weights::default();
        assert!(!after_execution(&[r], &mut w, false));
        assert_eq!(w.schema, 0.4);
        assert!(after_execution(&[r], &mut w, true));
        assert!((w.schema - 0.45).abs() < 1e-12);
        let f = rule("novelty: decay 0.1 per failure until 0");
        assert!(!after_execution(&[f], &mut w, true));
        assert!(after_execution(&[f], &mut w, false));
        assert!((w.novelty - 0.4).abs() < 1e-12);
    }

    #[test]
    fn never_the_wrong_way() {
        let r = rule("novelty: decay 0.1 toward 0.7");
        assert_eq!(r.next(0.5), 0.5);
        assert!(r.inert_from(&Weights::default()).is_some());
        assert_eq!(rule("novelty: grow 0.3 until 0.6").next(0.5), 0.6);
        assert!(
            rule("novelty: grow 0.3 until 0.6")
                .inert_from(&Weights::default())
                .is_none()
        );
    }

    #[test]
    fn bad_words_say_which_part() {
        let e = AdaptRule::parse("novelty", "shrink 0.1 until 0.2").unwrap_err();
        assert_eq!(e.part, Part::Verb);
        let e = AdaptRule::parse("novelty", "decay 0.1 per hour until 0.2").unwrap_err();
        assert_eq!(e.part, Part::Event);
        let e = AdaptRule::parse("novelty", "decay 0.1 down 0.2").unwrap_err();
        assert_eq!(e.part, Part::Bound);
        let e = AdaptRule::parse("novelty", "decay 0 until 0.2").unwrap_err();
        assert_eq!(e.part, Part::Rate);
        let e = AdaptRule::parse("novelty", "decay 0.1 until 1.5").unwrap_err();
        assert_eq!(e.part, Part::Limit);
        let e = AdaptRule::parse("speed", "decay 0.1 until 0.5").unwrap_err();
        assert_eq!(e.part, Part::Weight);
    }

    #[test]
    fn set_changes_a_parameter_or_replaces_the_pairs_rule() {
        let mut rules = vec![rule("novelty: decay 0.01 toward 0.2")];
        set(&mut rules, "novelty.rate", "0.05").unwrap();
        assert_eq!(get(&rules, "novelty.rate"), Some(0.05));
        assert!(set(&mut rules, "schema.rate", "0.05").is_err());
        set(&mut rules, "similarity", "grow 0.1 until 0.9").unwrap();
        assert_eq!(rules.len(), 1);
        assert_eq!(rules[0].weight, WeightName::Similarity);
        assert_eq!(rules[0].text(), "grow 0.1 until 0.9");
        assert!(pair_conflict(&rules).is_none());
        rules.push(rule("novelty: decay 0.1 until 0.1"));
        assert_eq!(pair_conflict(&rules), Some((0, 1)));
    }

    #[test]
    fn resume_restores_only_the_adapting_pairs() {
        let rules = [rule("novelty: decay 0.01 toward 0.2")];
        let mut w = Weights::default();
        let saved = Weights {
            similarity: 0.7,
            novelty: 0.3,
            object: 0.1,
            schema: 0.9,
        };
        resume(&rules, &mut w, &saved);
        assert_eq!((w.novelty, w.object), (0.3, 0.6));
    }
}
