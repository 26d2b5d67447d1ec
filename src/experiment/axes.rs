//! Sweep and eval dimensions: a weight range (`similarity=0.5:0.9:0.1`) or a set of values of
//! one reading (`ties=age,random`) or of a parameter of an `adapt` rule
//! (`adapt.novelty.rate=0.01:0.05:0.01`), and `--set NAME=VALUE` for a single reading or rule
//! parameter. A point of a grid is a whole agent configuration, so they all vary together.

use crate::agent::adapt;
use crate::agent::config::{AgentConfig, ReadingError, Readings};
use crate::experiment::weights;

/// The most points a whole grid may have (each axis alone is capped the same way).
pub const MAX_POINTS: usize = 10_000;

/// One `--vary` dimension.
#[derive(Clone, Debug, PartialEq)]
pub enum Axis {
    /// A weight from START to STOP by STEP (its partner follows).
    Weight { name: String, values: Vec<f64> },
    /// Values of one reading of the paper (`docs/model.md`).
    Reading { name: String, values: Vec<String> },
    /// Values of a parameter of an `adapt` rule: `adapt.novelty.rate` (`agent/adapt.rs`).
    Adapt { name: String, values: Vec<f64> },
}

impl Axis {
    pub fn name(&self) -> &str {
        match self {
            Axis::Weight { name, .. } | Axis::Reading { name, .. } | Axis::Adapt { name, .. } => {
                name
            }
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Axis::Weight { values, .. } => values.len(),
            Axis::Reading { values, .. } => values.len(),
            Axis::Adapt { values, .. } => values.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A bad `--vary` or `--set`: a usage error (exit 2) that says what to write.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct AxisError(pub String);

impl From<weights::WeightError> for AxisError {
    fn from(e: weights::WeightError) -> Self {
        AxisError(e.0)
    }
}

fn reading_error(e: ReadingError, word: &str) -> AxisError {
    let hint = e
        .expected
        .iter()
        .min_by_key(|n| strsim::levenshtein(n, word))
        .filter(|n| strsim::levenshtein(n, word) <= 3)
        .map(|n| format!("; did you mean `{n}`?"))
        .unwrap_or_default();
    AxisError(format!("{}{hint}", e.message))
}

/// `similarity=0.5:0.9:0.1` (a weight) or `keys=feature,pair` (a reading; `keys=*` for all its
/// values).
pub fn parse_axis(spec: &str) -> Result<Axis, AxisError> {
    let Some((name, values)) = spec.split_once('=') else {
        return Err(AxisError(format!(
            "`{spec}` is not `WEIGHT=START:STOP:STEP` (e.g. `similarity=0.5:0.9:0.1`) or \
             `READING=VALUE,VALUE` (e.g. `ties=age,random`)"
        )));
    };
    let name = name.trim();
    if let Some(param) = name.strip_prefix(adapt::PREFIX) {
        return adapt_axis(spec, name, param, values);
    }
    // `similarity` and `novelty` name both a weight (eq. 6) and a reading (eqs. 1 and 2): the
    // values say which is varied, a range (`similarity=0.5:0.9:0.1`) or the reading's values
    // (`similarity=eq1,authors`, `novelty=*`).
    let is_reading = Readings::values(name).is_some();
    let range = values.contains(':');
    if (weights::NAMES.contains(&name) && (range || !is_reading)) || (range && !is_reading) {
        let (name, values) = weights::parse_axis(spec)?;
        return Ok(Axis::Weight { name, values });
    }
    let Some(known) = Readings::values(name) else {
        let mut all: Vec<&str> = weights::NAMES.to_vec();
        all.extend(Readings::NAMES);
        let e = ReadingError {
            message: format!(
                "unknown weight or reading `{name}`; the weights are {} and the readings {}",
                list(&weights::NAMES),
                list(&Readings::NAMES)
            ),
            expected: all,
        };
        return Err(reading_error(e, name));
    };
    let values: Vec<String> = if values.trim() == "*" {
        known.iter().map(|v| v.to_string()).collect()
    } else {
        values
            .split(',')
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
            .collect()
    };
    if values.is_empty() {
        return Err(AxisError(format!("`{spec}` names no values")));
    }
    if values.len() > MAX_POINTS {
        return Err(AxisError(format!(
            "`{spec}` has more than {MAX_POINTS} points"
        )));
    }
    let mut probe = Readings::default();
    for v in &values {
        probe.set(name, v).map_err(|e| reading_error(e, v))?;
    }
    Ok(Axis::Reading {
        name: name.to_string(),
        values,
    })
}

/// `adapt.novelty.rate=0.01:0.05:0.01` or `adapt.novelty.limit=0.1,0.2`: numbers, each
/// checked against the parameter's range (the rule itself must exist when the grid is made).
fn adapt_axis(spec: &str, name: &str, param: &str, values: &str) -> Result<Axis, AxisError> {
    let (weight, p) = param.split_once('.').ok_or_else(|| {
        AxisError(format!(
            "`{name}` is not `adapt.WEIGHT.PARAM`; vary e.g. `adapt.novelty.rate=0.01:0.05:0.01` or `adapt.novelty.limit=0.1,0.2` (the parameters are {})",
            list(&adapt::PARAMS)
        ))
    })?;
    let mut probe =
        adapt::AdaptRule::parse(weight, "decay 0.5 until 0").map_err(|e| AxisError(e.message))?;
    let points: Vec<f64> = if values.contains(':') {
        // The same START:STOP:STEP as a weight's, expanded without a weight's name check.
        let (_, pts) = weights::parse_axis(&format!("similarity={values}"))
            .map_err(|_| AxisError(format!("`{spec}` is not `{name}=START:STOP:STEP` with numbers from 0 to 1 (e.g. `{name}=0.01:0.05:0.01`)")))?;
        pts
    } else {
        values
            .split(',')
            .map(str::trim)
            .filter(|v| !v.is_empty())
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| AxisError(format!("`{v}` in `{spec}` is not a number")))
            })
            .collect::<Result<_, _>>()?
    };
    if points.is_empty() {
        return Err(AxisError(format!("`{spec}` names no values")));
    }
    if points.len() > MAX_POINTS {
        return Err(AxisError(format!(
            "`{spec}` has more than {MAX_POINTS} points"
        )));
    }
    for v in &points {
        probe
            .set_param(p, &v.to_string())
            .map_err(|e| AxisError(e.message))?;
    }
    Ok(Axis::Adapt {
        name: name.to_string(),
        values: points,
    })
}

fn list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `--set NAME=VALUE`: one reading, or an `adapt` rule (`adapt.novelty=decay 0.01 toward 0.2`)
/// or one of its parameters (`adapt.novelty.rate=0.02`).
pub fn apply_set(config: &mut AgentConfig, spec: &str) -> Result<(), AxisError> {
    let Some((name, value)) = spec.split_once('=') else {
        return Err(AxisError(format!(
            "`{spec}` is not `NAME=VALUE` (e.g. `keys=pair`)"
        )));
    };
    let (name, value) = (name.trim(), value.trim());
    if let Some(rule) = name.strip_prefix(adapt::PREFIX) {
        return adapt::set(&mut config.adapt, rule, value)
            .map_err(|e| reading_error_adapt(e, rule));
    }
    config.readings.set(name, value).map_err(|e| {
        let word = if Readings::values(name).is_none() {
            name
        } else {
            value
        };
        reading_error(e, word)
    })
}

fn reading_error_adapt(e: adapt::AdaptError, word: &str) -> AxisError {
    let word = word.split('.').next().unwrap_or(word);
    let hint = e
        .expected
        .iter()
        .min_by_key(|n| strsim::levenshtein(n, word))
        .filter(|n| strsim::levenshtein(n, word) <= 3)
        .map(|n| format!("; did you mean `{n}`?"))
        .unwrap_or_default();
    AxisError(format!("{}{hint}", e.message))
}

/// Every combination of the axes' points, first axis slowest; at most [`MAX_POINTS`].
pub fn grid(base: &AgentConfig, axes: &[Axis]) -> Result<Vec<AgentConfig>, AxisError> {
    let total = axes
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.len().max(1)))
        .filter(|n| *n <= MAX_POINTS);
    if total.is_none() {
        return Err(AxisError(format!(
            "the sweep has more than {MAX_POINTS} points in all ({}); narrow a range or take a \
             larger step",
            axes.iter()
                .map(|a| format!("{} × {}", a.name(), a.len()))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    let mut points = vec![base.clone()];
    for axis in axes {
        let mut next = Vec::with_capacity(points.len() * axis.len());
        for p in &points {
            match axis {
                Axis::Weight { name, values } => {
                    for v in values {
                        let mut c = p.clone();
                        weights::set(&mut c.weights, name, *v)?;
                        next.push(c);
                    }
                }
                Axis::Reading { name, values } => {
                    for v in values {
                        let mut c = p.clone();
                        c.readings.set(name, v).map_err(|e| reading_error(e, v))?;
                        next.push(c);
                    }
                }
                Axis::Adapt { name, values } => {
                    let rule = name.strip_prefix(adapt::PREFIX).unwrap_or(name);
                    for v in values {
                        let mut c = p.clone();
                        adapt::set(&mut c.adapt, rule, &v.to_string())
                            .map_err(|e| AxisError(e.message))?;
                        next.push(c);
                    }
                }
            }
        }
        points = next;
    }
    Ok(points)
}

/// The value of one axis at a point, as users write it (`0.6`, `random`).
pub fn value(config: &AgentConfig, axis: &Axis) -> String {
    match axis {
        Axis::Weight { name, .. } => format!("{}", round9(weight(config, name))),
        Axis::Reading { name, .. } => config.readings.get(name).unwrap_or_default(),
        Axis::Adapt { name, .. } => adapt::get(
            &config.adapt,
            name.strip_prefix(adapt::PREFIX).unwrap_or(name),
        )
        .map(|x| format!("{}", round9(x)))
        .unwrap_or_default(),
    }
}

/// A point's label: `similarity=0.6 ties=random` (the axes' values only).
pub fn label(config: &AgentConfig, axes: &[Axis]) -> String {
    axes.iter()
        .map(|a| format!("{}={}", a.name(), value(config, a)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A weight by name (`similarity`, `novelty`, `object`, `schema`).
pub fn weight(config: &AgentConfig, name: &str) -> f64 {
    match name {
        "similarity" => config.weights.similarity,
        "novelty" => config.weights.novelty,
        "object" => config.weights.object,
        _ => config.weights.schema,
    }
}

/// Weights print as they were written: 0.3, not 0.30000000000000004.
pub fn round9(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `similarity` and `novelty` are weights and readings: a range varies the weight, the
    /// reading's values (or `*`) the reading, and a value that is neither is a reading error.
    #[test]
    fn a_name_that_is_a_weight_and_a_reading_is_read_by_its_values() {
        assert_eq!(
            parse_axis("novelty=0.3:0.5:0.1").unwrap(),
            Axis::Weight {
                name: "novelty".into(),
                values: vec![0.3, 0.4, 0.5]
            }
        );
        assert_eq!(
            parse_axis("similarity=eq1,authors").unwrap(),
            Axis::Reading {
                name: "similarity".into(),
                values: vec!["eq1".into(), "authors".into()]
            }
        );
        assert_eq!(
            parse_axis("novelty=*").unwrap().len(),
            crate::agent::config::Novelty::NAMES.len()
        );
        let e = parse_axis("similarity=eq9").unwrap_err().0;
        assert!(e.contains("eq9"), "{e}");
    }

    #[test]
    fn weight_and_reading_axes() {
        assert_eq!(
            parse_axis("similarity=0.5:0.7:0.1").unwrap(),
            Axis::Weight {
                name: "similarity".into(),
                values: vec![0.5, 0.6, 0.7]
            }
        );
        assert_eq!(
            parse_axis("ties=age,random").unwrap(),
            Axis::Reading {
                name: "ties".into(),
                values: vec!["age".into(), "random".into()]
            }
        );
        assert_eq!(
            parse_axis("keys=*").unwrap().len(),
            crate::agent::config::Keys::NAMES.len()
        );
        let e = parse_axis("ties=age,randm").unwrap_err();
        assert!(e.0.contains("did you mean `random`"), "{e}");
        let e = parse_axis("tise=age").unwrap_err();
        assert!(e.0.contains("did you mean `ties`"), "{e}");
    }

    #[test]
    fn grid_crosses_axes_first_slowest_and_caps_the_product() {
        let axes = [
            parse_axis("similarity=0.5:0.6:0.1").unwrap(),
            parse_axis("ties=age,random").unwrap(),
        ];
        let pts = grid(&AgentConfig::default(), &axes).unwrap();
        let labels: Vec<String> = pts.iter().map(|p| label(p, &axes)).collect();
        assert_eq!(
            labels,
            [
                "similarity=0.5 ties=age",
                "similarity=0.5 ties=random",
                "similarity=0.6 ties=age",
                "similarity=0.6 ties=random"
            ]
        );
        // The novelty weight follows its partner.
        assert!((pts[2].weights.novelty - 0.4).abs() < 1e-12);
        // 101 × 101 points is over the cap, though each axis alone is not.
        let big = [
            parse_axis("similarity=0:1:0.01").unwrap(),
            parse_axis("schema=0:1:0.01").unwrap(),
        ];
        assert!(grid(&AgentConfig::default(), &big).is_err());
    }

    #[test]
    fn set_one_reading() {
        let mut c = AgentConfig {
            readings: Readings::PAPER,
            ..AgentConfig::default()
        };
        apply_set(&mut c, "keys=pair").unwrap();
        assert_eq!(c.readings.keys, crate::agent::config::Keys::Pair);
        assert!(apply_set(&mut c, "keys").is_err());
        assert!(apply_set(&mut c, "sit_out=0").is_err());
        apply_set(&mut c, "sit_out=3").unwrap();
        assert_eq!(c.readings.sit_out, 3);
    }

    #[test]
    fn adapt_rules_are_set_and_varied() {
        let mut c = AgentConfig::default();
        // A parameter of a rule that does not exist says how to add one.
        let e = apply_set(&mut c, "adapt.novelty.rate=0.1").unwrap_err();
        assert!(e.0.contains("no adapt rule for `novelty`"), "{e}");
        apply_set(&mut c, "adapt.novelty=decay 0.1 until 0.2").unwrap();
        apply_set(&mut c, "adapt.novelty.limit=0.3").unwrap();
        assert_eq!(c.adapt[0].limit, 0.3);
        let e = apply_set(&mut c, "adapt.novelty.rate=2").unwrap_err();
        assert!(e.0.contains("at most 1"), "{e}");
        let e = apply_set(&mut c, "adapt.novelt=decay 0.1 until 0.2").unwrap_err();
        assert!(e.0.contains("did you mean `novelty`"), "{e}");
        let axes = [parse_axis("adapt.novelty.rate=0.1:0.3:0.1").unwrap()];
        let pts = grid(&c, &axes).unwrap();
        let labels: Vec<String> = pts.iter().map(|p| label(p, &axes)).collect();
        assert_eq!(
            labels,
            [
                "adapt.novelty.rate=0.1",
                "adapt.novelty.rate=0.2",
                "adapt.novelty.rate=0.3"
            ]
        );
        assert_eq!(parse_axis("adapt.schema.limit=0.5,0.7").unwrap().len(), 2);
        assert!(parse_axis("adapt.schema.limit=0.5,1.7").is_err());
        assert!(parse_axis("adapt.schema=0.5,0.7").is_err());
        assert!(parse_axis("adapt.schema.speed=0.5").is_err());
        // A grid over a rule the scenario lacks is refused.
        assert!(grid(&AgentConfig::default(), &axes).is_err());
    }
}
