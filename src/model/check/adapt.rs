//! The agent block's `adapt { }` rules (`agent/adapt.rs`): each word and number checked, one
//! rule per pair of weights, and no rule that could never move its weight.

use super::*;
use crate::agent::adapt::{AdaptRule, Direction, Part, pair_conflict};

impl Checker<'_> {
    /// Check the rules once the block's weights are known (a rule is read against them).
    pub(super) fn adapt(&mut self, decls: &[&ast::AdaptDecl], out: &mut AgentConfig) {
        let mut rules: Vec<(AdaptRule, &ast::AdaptDecl)> = Vec::new();
        for d in decls {
            let rule = AdaptRule::from_words(
                &d.weight.name,
                &d.verb.name,
                &d.rate.0,
                d.event.as_ref().map(|e| e.name.as_str()),
                &d.bound.name,
                &d.limit.0,
            );
            match rule {
                Ok(r) => rules.push((r, d)),
                Err(e) => {
                    let (code, span, label, word, help) = match e.part {
                        Part::Weight => (
                            "dps::check::unknown_weight",
                            d.weight.span,
                            "not a weight",
                            d.weight.name.as_str(),
                            "the weights are `similarity`, `novelty`, `object` and `schema` (ω1..ω4)",
                        ),
                        Part::Verb => (
                            "dps::check::adapt_verb",
                            d.verb.span,
                            "not `decay` or `grow`",
                            d.verb.name.as_str(),
                            "`decay` lowers the weight, `grow` raises it",
                        ),
                        Part::Event => {
                            let e = d.event.as_ref().unwrap_or(&d.verb);
                            (
                                "dps::check::adapt_event",
                                e.span,
                                "not an event",
                                e.name.as_str(),
                                "leave `per …` out to count every execution",
                            )
                        }
                        Part::Bound => (
                            "dps::check::adapt_bound",
                            d.bound.span,
                            "not `until` or `toward`",
                            d.bound.name.as_str(),
                            "`until L` moves by the rate each time and stops at L; `toward L` moves the rate's fraction of the way to L",
                        ),
                        Part::Rate => (
                            "dps::check::adapt_value",
                            d.rate.1,
                            "not in (0, 1]",
                            d.rate.0.as_str(),
                            "a rate is above 0 and at most 1, e.g. `0.01`",
                        ),
                        Part::Limit => (
                            "dps::check::adapt_value",
                            d.limit.1,
                            "not in 0..1",
                            d.limit.0.as_str(),
                            "a limit is a weight, from 0 to 1",
                        ),
                    };
                    let p = Problem::at(code, e.message.clone(), span, label);
                    let p = did_you_mean(p, word, e.expected.iter().copied());
                    self.problems.push(p.help_or(help));
                }
            }
        }
        let mut kept: Vec<(AdaptRule, &ast::AdaptDecl)> = Vec::new();
        for (r, d) in rules {
            let mut all: Vec<AdaptRule> = kept.iter().map(|k| k.0).collect();
            all.push(r);
            if let Some((i, _)) = pair_conflict(&all) {
                let first = kept[i].1;
                self.problems.push(
                    Problem::at(
                        "dps::check::adapt_pair",
                        format!(
                            "`{}` and `{}` both adapt, but they are one pair (eq. {}): each is 1 minus the other",
                            first.weight.name,
                            d.weight.name,
                            if matches!(d.weight.name.as_str(), "similarity" | "novelty") { 6 } else { 8 }
                        ),
                        d.weight.span,
                        "second rule for this pair",
                    )
                    .label(first.weight.span, "first rule")
                    .help("give one rule per pair: its partner follows it"),
                );
                continue;
            }
            if let Some(why) = r.inert_from(&out.weights) {
                self.problems.push(
                    Problem::at("dps::check::adapt_direction", why, d.span, "never moves")
                        .label(d.limit.1, "the limit")
                        .help(format!(
                            "`decay` needs a limit below the weight, `grow` one above it; try `{}`",
                            match r.direction {
                                Direction::Decay => "grow",
                                Direction::Grow => "decay",
                            }
                        )),
                );
                continue;
            }
            kept.push((r, d));
        }
        out.adapt.extend(kept.into_iter().map(|k| k.0));
    }
}
