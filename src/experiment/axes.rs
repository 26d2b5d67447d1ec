//! Sweep and eval dimensions: a weight range (`similarity=0.5:0.9:0.1`) or a set of values of
//! one reading (`ties=age,random`), and `--set NAME=VALUE` for a single reading. A point of a
//! grid is a whole agent configuration, so weights and readings vary together.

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
}

impl Axis {
    pub fn name(&self) -> &str {
        match self {
            Axis::Weight { name, .. } | Axis::Reading { name, .. } => name,
        }
    }

    pub fn len(&self) -> usize {
        match self {
            Axis::Weight { values, .. } => values.len(),
            Axis::Reading { values, .. } => values.len(),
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
    if weights::NAMES.contains(&name) || values.contains(':') {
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

fn list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `--set NAME=VALUE`: one reading.
pub fn apply_set(readings: &mut Readings, spec: &str) -> Result<(), AxisError> {
    let Some((name, value)) = spec.split_once('=') else {
        return Err(AxisError(format!(
            "`{spec}` is not `NAME=VALUE` (e.g. `keys=pair`)"
        )));
    };
    let (name, value) = (name.trim(), value.trim());
    readings.set(name, value).map_err(|e| {
        let word = if Readings::values(name).is_none() {
            name
        } else {
            value
        };
        reading_error(e, word)
    })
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
        assert_eq!(parse_axis("keys=*").unwrap().len(), 6);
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
        let mut r = Readings::PAPER;
        apply_set(&mut r, "keys=pair").unwrap();
        assert_eq!(r.keys, crate::agent::config::Keys::Pair);
        assert!(apply_set(&mut r, "keys").is_err());
        assert!(apply_set(&mut r, "sit_out=0").is_err());
        apply_set(&mut r, "sit_out=3").unwrap();
        assert_eq!(r.sit_out, 3);
    }
}
