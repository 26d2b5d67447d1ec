//! `--weights similarity=0.6,object=0.5` and sweep points: overriding ω1..ω4 while keeping
//! each pair summing to 1 (eqs. 6 and 8).

use crate::agent::config::Weights;

/// The four weight names, as users write them.
pub const NAMES: [&str; 4] = ["similarity", "novelty", "object", "schema"];

/// A bad weight override: a usage error (exit 2), with a message that says what to write.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct WeightError(pub String);

/// Set one weight by name; its partner follows so that the pair still sums to 1.
pub fn set(weights: &mut Weights, name: &str, value: f64) -> Result<(), WeightError> {
    if !(0.0..=1.0).contains(&value) || !value.is_finite() {
        return Err(WeightError(format!(
            "weight `{name}` must be between 0 and 1, not {value}"
        )));
    }
    let partner = 1.0 - value;
    match name {
        "similarity" => (weights.similarity, weights.novelty) = (value, partner),
        "novelty" => (weights.novelty, weights.similarity) = (value, partner),
        "object" => (weights.object, weights.schema) = (value, partner),
        "schema" => (weights.schema, weights.object) = (value, partner),
        _ => {
            let hint = NAMES
                .iter()
                .min_by_key(|n| strsim::levenshtein(n, name))
                .map(|n| format!("; did you mean `{n}`?"))
                .unwrap_or_default();
            return Err(WeightError(format!(
                "unknown weight `{name}`: the weights are `similarity`, `novelty`, `object` and `schema`{hint}"
            )));
        }
    }
    Ok(())
}

/// Apply `name=value,name=value`; naming both weights of a pair must still sum to 1.
pub fn apply_overrides(weights: &mut Weights, spec: &str) -> Result<(), WeightError> {
    let mut named: Vec<(String, f64)> = Vec::new();
    for part in spec.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let Some((name, value)) = part.split_once('=') else {
            return Err(WeightError(format!(
                "`{part}` is not `NAME=VALUE` (e.g. `similarity=0.6`)"
            )));
        };
        let value: f64 = value
            .trim()
            .parse()
            .map_err(|_| WeightError(format!("`{}` in `{part}` is not a number", value.trim())))?;
        set(weights, name.trim(), value)?;
        named.push((name.trim().to_string(), value));
    }
    for (a, b) in [("similarity", "novelty"), ("object", "schema")] {
        let va = named.iter().find(|(n, _)| n == a).map(|p| p.1);
        let vb = named.iter().find(|(n, _)| n == b).map(|p| p.1);
        if let (Some(va), Some(vb)) = (va, vb)
            && (va + vb - 1.0).abs() > 1e-9
        {
            return Err(WeightError(format!(
                "`{a}` and `{b}` must sum to 1 (eq. {}), not {}",
                if a == "similarity" { 6 } else { 8 },
                va + vb
            )));
        }
    }
    Ok(())
}

/// A `NAME=START:STOP:STEP` sweep axis, expanded to its points (STOP included).
pub fn parse_axis(spec: &str) -> Result<(String, Vec<f64>), WeightError> {
    let bad = || {
        WeightError(format!(
            "`{spec}` is not `NAME=START:STOP:STEP` (e.g. `similarity=0.5:0.9:0.1`)"
        ))
    };
    let (name, range) = spec.split_once('=').ok_or_else(bad)?;
    let parts: Vec<f64> = range
        .split(':')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    let [start, stop, step] = parts[..] else {
        return Err(bad());
    };
    let name = name.trim().to_string();
    set(&mut Weights::default(), &name, start)?;
    set(&mut Weights::default(), &name, stop)?;
    if step.is_nan() || step <= 0.0 || stop < start {
        return Err(WeightError(format!(
            "in `{spec}` the step must be positive and STOP at least START"
        )));
    }
    let n = ((stop - start) / step + 1e-9).floor() as u64;
    if n > 10_000 {
        return Err(WeightError(format!("`{spec}` has more than 10,000 points")));
    }
    // Points are rounded to 1e-9 so that 0.5 + 3 × 0.1 prints as 0.8, not 0.8000000000000002.
    let points = (0..=n)
        .map(|i| ((start + i as f64 * step) * 1e9).round() / 1e9)
        .collect();
    Ok((name, points))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partner_follows() {
        let mut w = Weights::default();
        apply_overrides(&mut w, "similarity=0.7,schema=0.1").unwrap();
        assert_eq!((w.similarity, w.novelty), (0.7, 1.0 - 0.7));
        assert_eq!((w.object, w.schema), (1.0 - 0.1, 0.1));
    }

    #[test]
    fn a_pair_named_twice_must_sum_to_one() {
        let mut w = Weights::default();
        assert!(apply_overrides(&mut w, "similarity=0.7,novelty=0.3").is_ok());
        let e = apply_overrides(&mut w, "similarity=0.7,novelty=0.4").unwrap_err();
        assert!(e.0.contains("must sum to 1"), "{e}");
    }

    #[test]
    fn unknown_names_get_a_suggestion() {
        let e = apply_overrides(&mut Weights::default(), "similarty=0.7").unwrap_err();
        assert!(e.0.contains("did you mean `similarity`"), "{e}");
    }

    #[test]
    fn axis_includes_its_end_without_float_noise() {
        let (name, pts) = parse_axis("similarity=0.5:0.9:0.1").unwrap();
        assert_eq!(name, "similarity");
        assert_eq!(pts, vec![0.5, 0.6, 0.7, 0.8, 0.9]);
        assert!(parse_axis("similarity=0.9:0.5:0.1").is_err());
        assert!(parse_axis("similarity=0.5:0.9").is_err());
        assert!(parse_axis("speed=0.5:0.9:0.1").is_err());
    }
}
