//! The excitation models (section 2.1, eqs. 1–8; Alg. 1 lines 25–46 for chains).
//!
//! Two named models share the agent: `paper` (the equations as written, each schema scored by
//! the objects its action aims at) and `authors` (the formulas of the authors' own code). Both
//! are pure functions of the memory, the world state and the time; see `docs/model.md`.

use serde::Serialize;

use super::config::{ExcitationModel, Weights};
use super::memory::{Memory, StatKey};
use super::schema::{Binding, Chain, Matcher, Pattern, Schema};
use crate::body::Observation;

/// The parts of one candidate's excitation, for traces and plots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Scores {
    pub excitation: f64,
    pub similarity: f64,
    pub novelty: f64,
    pub habituation: f64,
    pub lambda: f64,
}

/// Eq. 2: `Novelty = (1 + cos(4.75 τ1)) / 2`.
pub fn novelty_paper(tau1: f64) -> f64 {
    (1.0 + (4.75 * tau1).cos()) / 2.0
}

/// The authors' code: `1 − 4 (τ1 (1.55 − 1.2 τ1))²`.
pub fn novelty_authors(tau1: f64) -> f64 {
    let a = tau1 * (1.55 - 1.2 * tau1);
    1.0 - 4.0 * a * a
}

/// Eq. 5: `Habituation = 1 − e^(−5 τ2)`.
pub fn habituation(tau2: f64) -> f64 {
    1.0 - (-5.0 * tau2).exp()
}

/// Eq. 7: `λ = S_r · e^(−1.1 T_s / T_c)`.
pub fn lambda_paper(success_rate: f64, last_run: u64, now: u64) -> f64 {
    success_rate * (-1.1 * ratio(last_run, now)).exp()
}

/// The authors' schema term: `|e^(−1.1 τ) (1 + successes) / (1 + activations)|`.
pub fn lambda_authors(successes: u32, activations: u32, last_run: u64, now: u64) -> f64 {
    ((-1.1 * ratio(last_run, now)).exp() * f64::from(1 + successes) / f64::from(1 + activations))
        .abs()
}

fn ratio(t: u64, now: u64) -> f64 {
    if now == 0 { 0.0 } else { t as f64 / now as f64 }
}

/// Eq. 3: `τ1 = C(O_s) / C(O_e)`.
fn tau1(mem: &Memory, key: &StatKey) -> f64 {
    match mem.stat(key) {
        Some(s) if s.perceived > 0 => s.in_schemas as f64 / s.perceived as f64,
        _ => 0.0,
    }
}

/// Eq. 4: mean `T_s / T_c` over the schemas containing the perception executed at least twice.
fn tau2_paper(mem: &Memory, key: &StatKey, now: u64) -> f64 {
    match mem.stat(key) {
        Some(s) if s.hab_n > 0 && now > 0 => (s.hab_sum as f64 / s.hab_n as f64) / now as f64,
        _ => 0.0,
    }
}

/// The authors' habituation: mean `T / T_c` over the last three executions of schemas
/// containing the perception (0 before any).
fn tau2_authors(mem: &Memory, key: &StatKey, now: u64) -> f64 {
    match mem.stat(key) {
        Some(s) if !s.recent.is_empty() && now > 0 => {
            s.recent.iter().map(|&t| t as f64).sum::<f64>() / s.recent.len() as f64 / now as f64
        }
        _ => 0.0,
    }
}

/// Eq. 1: the similarity of a perceived object ρ to one object ζ of a schema's postconditions:
/// each property of ρ scored against the same property of ζ (1 same, 0.5 different, footnote 2
/// for ranged numbers, 0 absent), averaged over ρ's properties. With `location_weight`, the
/// location properties together weigh that fraction (the `authors` model: 25 %).
pub fn similarity(
    m: &Matcher,
    rho: &Observation,
    zeta: &Observation,
    location: &std::collections::BTreeSet<String>,
    location_weight: Option<f64>,
) -> f64 {
    if rho.sensor != zeta.sensor || rho.props.is_empty() {
        return 0.0;
    }
    let sim = |k: &String| -> f64 {
        match (rho.props.get(k), zeta.props.get(k)) {
            (Some(a), Some(b)) => m.prop_sim(&rho.sensor, k, a, b),
            _ => 0.0,
        }
    };
    match location_weight {
        Some(w) => {
            let (loc, other): (Vec<&String>, Vec<&String>) =
                rho.props.keys().partition(|k| location.contains(*k));
            let mean = |ks: &[&String]| -> Option<f64> {
                if ks.is_empty() {
                    None
                } else {
                    Some(ks.iter().map(|k| sim(k)).sum::<f64>() / ks.len() as f64)
                }
            };
            match (mean(&loc), mean(&other)) {
                (Some(l), Some(o)) => w * l + (1.0 - w) * o,
                (Some(l), None) => l,
                (None, Some(o)) => o,
                (None, None) => 0.0,
            }
        }
        None => rho.props.keys().map(sim).sum::<f64>() / rho.props.len() as f64,
    }
}

/// Everything a score needs besides the candidate itself.
pub struct Ctx<'a> {
    pub model: ExcitationModel,
    pub weights: Weights,
    pub memory: &'a Memory,
    pub matcher: &'a Matcher,
    pub ws: &'a [Observation],
    /// `T_c`: the current time step (1 for the first execution).
    pub now: u64,
}

/// Per-object parts (φ of eq. 6) of one object for one schema.
fn object_parts(
    ctx: &Ctx<'_>,
    rho: &Observation,
    post_objects: &[Observation],
    has_location_args: bool,
) -> (f64, f64, f64) {
    let mem = ctx.memory;
    let loc_w = match ctx.model {
        ExcitationModel::Authors if has_location_args => Some(0.25),
        _ => None,
    };
    let sim = post_objects
        .iter()
        .map(|z| similarity(ctx.matcher, rho, z, &mem.location_props, loc_w))
        .fold(0.0, f64::max);
    match ctx.model {
        ExcitationModel::Paper => {
            // Per-feature novelty and habituation, averaged over the object's properties.
            let n = rho.props.len().max(1) as f64;
            let mut nov = 0.0;
            let mut hab = 0.0;
            for (k, v) in &rho.props {
                let key = StatKey::Feature {
                    sensor: rho.sensor.clone(),
                    prop: k.clone(),
                    value: v.clone(),
                };
                nov += novelty_paper(tau1(mem, &key));
                hab += habituation(tau2_paper(mem, &key, ctx.now));
            }
            (sim, nov / n, hab / n)
        }
        ExcitationModel::Authors => {
            let key = mem.object_key(rho);
            let nov = novelty_authors(tau1(mem, &key));
            let hab = habituation(tau2_authors(mem, &key, ctx.now));
            (sim, nov, hab)
        }
    }
}

/// The excitation of one (instantiated) schema aimed at `targets` (Alg. 1 lines 7–23, eq. 8).
pub fn score_schema(
    ctx: &Ctx<'_>,
    s: &Schema,
    binding: &Binding,
    targets: &[&Observation],
    has_location_args: bool,
) -> Scores {
    let w = ctx.weights;
    let post_objects: Vec<Observation> = s
        .post
        .iter()
        .filter(|p| !p.body)
        .filter_map(|p| p.instantiate(binding))
        .collect();
    let mut phis = Vec::with_capacity(targets.len());
    let (mut ss, mut sn, mut sh) = (0.0, 0.0, 0.0);
    for rho in targets {
        let (sim, nov, hab) = object_parts(ctx, rho, &post_objects, has_location_args);
        phis.push(w.similarity * sim + w.novelty * (nov - hab));
        ss += sim;
        sn += nov;
        sh += hab;
    }
    let m = targets.len().max(1) as f64;
    let mean = phis.iter().sum::<f64>() / m;
    let (object, lambda) = match ctx.model {
        ExcitationModel::Paper => (mean, lambda_paper(s.success_rate(), s.last_run, ctx.now)),
        ExcitationModel::Authors => {
            let var = phis.iter().map(|p| (p - mean) * (p - mean)).sum::<f64>() / m;
            (
                mean + var,
                lambda_authors(s.successes, s.activations, s.last_run, ctx.now),
            )
        }
    };
    Scores {
        excitation: w.object * object + w.schema * lambda,
        similarity: ss / m,
        novelty: sn / m,
        habituation: sh / m,
        lambda,
    }
}

fn concrete(pats: &[Pattern]) -> Vec<Observation> {
    pats.iter()
        .filter_map(|p| p.instantiate(&Binding::default()))
        .collect()
}

/// Patterns of `a` that no pattern of `b` equals.
fn missing(a: &[Observation], b: &[Observation]) -> usize {
    a.iter().filter(|o| !b.contains(o)).count()
}

/// The excitation of a chain (Alg. 1 lines 28–41). `Diff` is defined in docs/model.md.
pub fn score_chain(ctx: &Ctx<'_>, chain: &Chain, members: &[&Schema]) -> Scores {
    let len = members.len().max(1) as f64;
    let pres: Vec<Vec<Observation>> = members.iter().map(|s| concrete(&s.pre)).collect();
    let posts: Vec<Vec<Observation>> = members.iter().map(|s| concrete(&s.post)).collect();
    match ctx.model {
        ExcitationModel::Paper => {
            // Diff(s_i, s_{i+1}): observations that change from s_i's preconditions to
            // s_{i+1}'s postconditions (in either direction).
            let mut diff = 0usize;
            for i in 0..members.len().saturating_sub(1) {
                diff += missing(&posts[i + 1], &pres[i]) + missing(&pres[i], &posts[i + 1]);
            }
            let ex = (diff as f64 / (2.0 * len)).min(1.0) * chain.success_rate();
            Scores {
                excitation: ex,
                lambda: chain.success_rate(),
                ..Scores::default()
            }
        }
        ExcitationModel::Authors => {
            let last = posts.last().map_or(&[][..], |v| v.as_slice());
            let mut diff = last.iter().filter(|o| !ctx.ws.contains(o)).count();
            for i in 0..members.len().saturating_sub(1) {
                diff += missing(&pres[i], &posts[i + 1]);
            }
            let taus: Vec<f64> = members.iter().map(|s| ratio(s.last_run, ctx.now)).collect();
            let mean = taus.iter().sum::<f64>() / len;
            let var = taus.iter().map(|t| (t - mean) * (t - mean)).sum::<f64>() / len;
            let recency = (-1.1 * (mean + var)).exp();
            let rate = f64::from(1 + chain.successes) / f64::from(1 + chain.activations);
            let ex = (diff as f64 / (2.0 * len)).min(1.0) * recency * rate;
            Scores {
                excitation: ex,
                lambda: recency * rate,
                ..Scores::default()
            }
        }
    }
}
