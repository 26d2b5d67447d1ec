//! The excitation models (section 2.1, eqs. 1–8; Alg. 1 lines 25–46 for chains).
//!
//! Every formula here consults the agent's [`Readings`] (one switch per reading of the paper);
//! the presets `paper`, `authors` and `play` are named sets of them. All are pure functions of
//! the memory, the world state and the time; see `docs/model.md`.

use serde::Serialize;

use super::config::{
    Aim, ChainScore, Diff, Habituation, Lambda, Novelty, ObjectTerm, Readings, Recency, Similarity,
    Weights,
};
use super::memory::{Memory, StatKey};
use super::schema::{Binding, ChainRecord, Matcher, Pattern, Schema};
use super::step_hash::StepMap;
use crate::body::{Name, Observation};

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

fn ratio(t: u64, now: u64) -> f64 {
    if now == 0 { 0.0 } else { t as f64 / now as f64 }
}

/// Eq. 3: `τ1 = C(O_s) / C(O_e)`; the two counts may be kept under different keys
/// (`keys: pair`: executions per object–action pair over perceptions per object).
fn tau1(mem: &Memory, num: &StatKey, den: &StatKey) -> f64 {
    let perceived = mem.stat(den).map_or(0, |s| s.perceived);
    if perceived == 0 {
        return 0.0;
    }
    mem.stat(num).map_or(0, |s| s.in_schemas) as f64 / perceived as f64
}

/// Eq. 4: mean `T_s / T_c` over the schemas containing the perception executed at least twice.
fn tau2_paper(mem: &Memory, key: &StatKey, now: u64) -> f64 {
    match mem.stat(key) {
        Some(s) if s.hab_n > 0 && now > 0 => (s.hab_sum as f64 / s.hab_n as f64) / now as f64,
        _ => 0.0,
    }
}

/// The authors' habituation: once schemas containing the perception have run at three or more
/// time steps, the mean of the last three over the current time step `T_c`.
fn tau2_authors(mem: &Memory, key: &StatKey, now: u64) -> f64 {
    match mem.stat(key) {
        Some(s) if s.recent.len() >= 3 && now > 0 => {
            s.recent.iter().map(|&t| t as f64).sum::<f64>() / s.recent.len() as f64 / now as f64
        }
        _ => 0.0,
    }
}

/// Mean plus sample variance (Python's `statistics.variance`), as the authors' code aggregates.
pub fn mean_plus_variance(xs: &[f64]) -> f64 {
    match xs.len() {
        0 => 0.0,
        1 => xs[0],
        n => {
            let m = xs.iter().sum::<f64>() / n as f64;
            m + xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64
        }
    }
}

/// The authors' schema term: `|e^(−1.1 T_s/T_c) (1 + successes) / (1 + activations)|`.
pub fn lambda_authors(successes: u32, activations: u32, last_run: u64, now: u64) -> f64 {
    ((-1.1 * ratio(last_run, now)).exp() * f64::from(1 + successes) / f64::from(1 + activations))
        .abs()
}

/// The authors' similarity of a perceived observation `o` to one postcondition `o2`: the
/// non-location properties (same sensor only: 1 same, 0.5 different, 0 missing, averaged),
/// and, when the action has location arguments, the location properties weighted 25 %
/// (each: 1 same, 0.5 different, 0 missing, whatever the sensor).
pub fn similarity_authors(
    m: &Matcher,
    o: &Observation,
    o2: &Observation,
    location: &std::collections::BTreeSet<String>,
    with_location: bool,
) -> f64 {
    let (loc, other): (Vec<&Name>, Vec<&Name>) =
        o.props.keys().partition(|k| location.contains(k.as_str()));
    let props = if other.is_empty() {
        if o.sensor == o2.sensor { 1.0 } else { 0.0 }
    } else if o.sensor != o2.sensor {
        0.0
    } else {
        other
            .iter()
            .map(|k| match (o.props.get(*k), o2.props.get(*k)) {
                (Some(a), Some(b)) if m.same(&o.sensor, k, a, b) => 1.0,
                (Some(_), Some(_)) => 0.5,
                _ => 0.0,
            })
            .sum::<f64>()
            / other.len() as f64
    };
    if !with_location {
        return props;
    }
    let coords = if loc.is_empty() {
        1.0
    } else {
        loc.iter()
            .map(|k| match (o.props.get(*k), o2.props.get(*k)) {
                (Some(a), Some(b)) if m.same(&o.sensor, k, a, b) => 1.0,
                (Some(_), Some(_)) => 0.5,
                _ => 0.0,
            })
            .sum::<f64>()
            / loc.len() as f64
    };
    0.75 * props + 0.25 * coords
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
    match location_weight {
        Some(w) => {
            let sim = |k: &Name| -> f64 {
                match (rho.props.get(k), zeta.props.get(k)) {
                    (Some(a), Some(b)) => m.prop_sim(&rho.sensor, k, a, b),
                    _ => 0.0,
                }
            };
            let (loc, other): (Vec<&Name>, Vec<&Name>) = rho
                .props
                .keys()
                .partition(|k| location.contains(k.as_str()));
            let mean = |ks: &[&Name]| -> Option<f64> {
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
        None => {
            // Both maps are sorted by property: one walk pairs ρ's properties with ζ's (the
            // same terms, summed in ρ's order, as a lookup per property would give).
            let mut z = zeta.props.iter().peekable();
            rho.props
                .iter()
                .map(|(k, a)| {
                    while z.next_if(|(zk, _)| zk.as_str() < k.as_str()).is_some() {}
                    match z.peek() {
                        Some((zk, b)) if *zk == k => m.prop_sim(&rho.sensor, k, a, b),
                        _ => 0.0,
                    }
                })
                .sum::<f64>()
                / rho.props.len() as f64
        }
    }
}

/// Action → (an object outside the world state → novelty and habituation).
type ForeignMemo = StepMap<String, StepMap<Observation, (f64, f64)>>;

/// Action → (canonical position → novelty and habituation).
type NovHabMemo = std::collections::HashMap<String, Vec<Option<(f64, f64)>>>;

/// What one selection step computes once and every candidate reuses: which perceived
/// observations are equal (their terms are then equal too), and the novelty and habituation
/// of each perceived object for each action (eqs. 2–5 read only the memory, which does not
/// change while a step scores). Pure memoisation: every value is the one computed afresh.
#[derive(Default)]
pub struct StepCache {
    /// Position in the world state → the first position holding an equal observation.
    canon: std::cell::OnceCell<Vec<u32>>,
    /// Action → (first position → novelty and habituation).
    nov_hab: std::cell::RefCell<NovHabMemo>,
    /// Action → (an object not in the world state → novelty and habituation): a chain
    /// member's focus objects are instantiated from its patterns, and thousands of chains
    /// share a few members' foci (issue 9).
    foreign: std::cell::RefCell<ForeignMemo>,
}

impl StepCache {
    /// The canonical position of `o` in `ws` if `o` is one of its observations.
    fn canonical(&self, ws: &[Observation], o: &Observation) -> Option<usize> {
        let size = std::mem::size_of::<Observation>();
        let base = ws.as_ptr() as usize;
        let at = o as *const Observation as usize;
        if size == 0
            || at < base
            || at >= base + std::mem::size_of_val(ws)
            || !(at - base).is_multiple_of(size)
        {
            return None;
        }
        let canon = self.canon.get_or_init(|| {
            let mut first: StepMap<&Observation, u32> = StepMap::default();
            first.reserve(ws.len());
            ws.iter()
                .enumerate()
                .map(|(i, o)| *first.entry(o).or_insert(i as u32))
                .collect()
        });
        canon.get((at - base) / size).map(|&c| c as usize)
    }
}

/// Everything a score needs besides the candidate itself.
pub struct Ctx<'a> {
    pub readings: Readings,
    pub weights: Weights,
    pub memory: &'a Memory,
    pub matcher: &'a Matcher,
    pub ws: &'a [Observation],
    /// `T_c`: the current time step (1 for the first execution).
    pub now: u64,
    /// Work shared by the candidates of this step (build a fresh one per step).
    pub cache: StepCache,
}

/// Novelty and habituation of one perceived object for a schema with this action (eqs. 2–5),
/// counted as `readings.keys` says, averaged over the keys (`feature`: over its properties).
fn novelty_habituation(ctx: &Ctx<'_>, rho: &Observation, action: &str) -> (f64, f64) {
    let Some(c) = ctx.cache.canonical(ctx.ws, rho) else {
        // Eqs. 2–5 read the object's content only (its keys), so equal objects share one.
        if let Some(&v) = ctx
            .cache
            .foreign
            .borrow()
            .get(action)
            .and_then(|m| m.get(rho))
        {
            return v;
        }
        let v = novelty_habituation_of(ctx, rho, action);
        ctx.cache
            .foreign
            .borrow_mut()
            .entry(action.to_string())
            .or_default()
            .insert(rho.clone(), v);
        return v;
    };
    if let Some(Some(v)) = ctx.cache.nov_hab.borrow().get(action).map(|v| v[c]) {
        return v;
    }
    let v = novelty_habituation_of(ctx, rho, action);
    let mut memo = ctx.cache.nov_hab.borrow_mut();
    let per = memo
        .entry(action.to_string())
        .or_insert_with(|| vec![None; ctx.ws.len()]);
    per[c] = Some(v);
    v
}

fn novelty_habituation_of(ctx: &Ctx<'_>, rho: &Observation, action: &str) -> (f64, f64) {
    let mem = ctx.memory;
    let r = ctx.readings;
    let keys = mem.stat_keys(rho, action);
    let n = if r.keys == super::config::Keys::Feature {
        rho.props.len().max(1) as f64
    } else {
        keys.len().max(1) as f64
    };
    let (mut nov, mut hab) = (0.0, 0.0);
    for (num, den) in &keys {
        let t1 = tau1(mem, num, den);
        nov += match r.novelty {
            Novelty::Eq2 => novelty_paper(t1),
            Novelty::Authors => novelty_authors(t1),
        };
        hab += habituation(match r.habituation {
            Habituation::Eq4 => tau2_paper(mem, num, ctx.now),
            Habituation::Recent3 => tau2_authors(mem, num, ctx.now),
        });
    }
    (nov / n, hab / n)
}

/// An object part and the means of its terms: `(object part, similarity, novelty, habituation)`.
pub(crate) type ObjectPart = (f64, f64, f64, f64);

/// The object part of eq. 8 for one schema and the objects it is scored by, with the means
/// of its terms for the trace: `(object part, similarity, novelty, habituation)`.
pub(crate) fn object_part(
    ctx: &Ctx<'_>,
    s: &Schema,
    binding: &Binding,
    objects: &[&Observation],
    has_location_args: bool,
) -> ObjectPart {
    let w = ctx.weights;
    let r = ctx.readings;
    let mem = ctx.memory;
    // Instantiated only if some object is not in the postconditions as it is (a learned
    // schema's postconditions are the whole world: issue 9).
    let post = std::cell::OnceCell::new();
    let post = || -> &Vec<Observation> {
        post.get_or_init(|| {
            s.post
                .iter()
                .filter(|p| r.similarity == Similarity::Authors || !p.body)
                .filter_map(|p| p.instantiate(binding))
                .collect()
        })
    };
    let action = mem.pair_action(&s.action, binding);
    let (mut ss, mut sn, mut sh) = (0.0, 0.0, 0.0);
    let mut phis = Vec::with_capacity(objects.len());
    let sim_of = |rho: &Observation| {
        // An object the postconditions hold exactly is as similar as can be (eq. 1: every
        // property the same, 1; the authors' form too): the maximum, without the scan.
        if s.post.iter().any(|p| stands_for(p, rho)) {
            return 1.0;
        }
        post()
            .iter()
            .map(|z| match r.similarity {
                Similarity::Eq1 => similarity(ctx.matcher, rho, z, &mem.location_props, None),
                Similarity::Authors => {
                    similarity_authors(ctx.matcher, rho, z, &mem.location_props, has_location_args)
                }
            })
            .fold(0.0, f64::max)
    };
    // Equal perceived objects have equal similarity: computed once per kind of object.
    let mut sims: StepMap<usize, f64> = StepMap::default();
    for rho in objects {
        let sim = match ctx.cache.canonical(ctx.ws, rho) {
            Some(c) if objects.len() > 4 => *sims.entry(c).or_insert_with(|| sim_of(rho)),
            _ => sim_of(rho),
        };
        let (nov, hab) = novelty_habituation(ctx, rho, &action);
        phis.push(w.similarity * sim + w.novelty * (nov - hab));
        ss += sim;
        sn += nov;
        sh += hab;
    }
    let m = objects.len().max(1) as f64;
    let object = match r.object_term {
        ObjectTerm::Mean => phis.iter().sum::<f64>() / m,
        ObjectTerm::MeanVariance => mean_plus_variance(&phis),
    };
    (object, ss / m, sn / m, sh / m)
}

/// Whether `p` is the concrete pattern of exactly `o` (the same sensor, properties and values).
fn stands_for(p: &Pattern, o: &Observation) -> bool {
    p.sensor == o.sensor
        && p.body == o.body
        && p.props.len() == o.props.len()
        && p.props
            .iter()
            .zip(&o.props)
            .all(|((k, t), (ok, v))| k == ok && matches!(t, super::schema::Term::Val(x) if x == v))
}

/// A schema's λ (eq. 7 or the authors' form).
pub(crate) fn lambda(ctx: &Ctx<'_>, s: &Schema) -> f64 {
    match ctx.readings.lambda {
        Lambda::Eq7 => lambda_paper(s.success_rate(), s.last_run, ctx.now),
        Lambda::Authors => lambda_authors(s.successes, s.activations, s.last_run, ctx.now),
    }
}

/// The excitation of one (instantiated) schema (Alg. 1 lines 7–23, eq. 8). `targets` are the
/// objects its action is aimed at (`aim: pair`, the object–action pairs); `aim: scene` scores
/// every perceived object instead, as the authors' code does.
pub fn score_schema(
    ctx: &Ctx<'_>,
    s: &Schema,
    binding: &Binding,
    targets: &[&Observation],
    has_location_args: bool,
) -> Scores {
    let scene: Vec<&Observation>;
    let objects = match ctx.readings.aim {
        Aim::Pair | Aim::Open | Aim::Here => targets,
        Aim::Scene => {
            scene = ctx.ws.iter().filter(|o| !o.body).collect();
            &scene[..]
        }
    };
    let (object, similarity, novelty, habituation) =
        object_part(ctx, s, binding, objects, has_location_args);
    let lambda = lambda(ctx, s);
    Scores {
        excitation: ctx.weights.object * object + ctx.weights.schema * lambda,
        similarity,
        novelty,
        habituation,
        lambda,
    }
}

fn concrete(pats: &[Pattern]) -> Vec<Observation> {
    pats.iter()
        .filter_map(|p| p.instantiate(&Binding::default()))
        .collect()
}

/// What a chain's excitation needs of its members that does not change from step to step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ChainStatics {
    /// `paper`: Σ Diff(s_i, s_{i+1}), observations that differ between `pre(s_i)` and
    /// `post(s_{i+1})`, either way.
    pub paper_diff: u32,
    /// `diff: changed`: Σ 2 · |pre(s_i) \ post(s_{i+1})|, what each step changed of what the
    /// step before it was about.
    pub changed_diff: u32,
    /// `authors`: Σ |pre(s_i) \ post(s_{i+1})|.
    pub authors_links: u32,
}

impl std::ops::Add for ChainStatics {
    type Output = ChainStatics;
    fn add(self, o: ChainStatics) -> ChainStatics {
        ChainStatics {
            paper_diff: self.paper_diff + o.paper_diff,
            changed_diff: self.changed_diff + o.changed_diff,
            authors_links: self.authors_links + o.authors_links,
        }
    }
}

impl ChainStatics {
    /// Σ Diff over the links as the `diff` reading counts it.
    pub fn diff(&self, reading: Diff) -> u32 {
        match reading {
            Diff::Both => self.paper_diff,
            Diff::Changed => self.changed_diff,
        }
    }

    pub fn of(members: &[&Schema]) -> ChainStatics {
        let mut st = ChainStatics::default();
        for w in members.windows(2) {
            let (pre, post) = (&w[0].pre, &w[1].post);
            let gone = missing_concrete(pre, post) as u32;
            st.paper_diff += missing_concrete(post, pre) as u32 + gone;
            st.changed_diff += 2 * gone;
            st.authors_links += gone;
        }
        st
    }
}

/// Concrete patterns of `a` that no concrete pattern of `b` equals (the observations they
/// stand for), without building them: a pattern
/// with a variable has no observation under the empty binding, and two concrete patterns are
/// equal exactly when their observations are.
fn missing_concrete(a: &[Pattern], b: &[Pattern]) -> usize {
    a.iter()
        .filter(|p| p.is_concrete())
        .filter(|p| !b.iter().any(|q| q.is_concrete() && q == *p))
        .count()
}

/// A chain's recency: eq. 7's form, or one that recovers with the steps since its last run.
fn chain_recency(r: Recency, last_run: u64, now: u64) -> f64 {
    match r {
        Recency::Eq7
        | Recency::Actions
        | Recency::Members
        | Recency::Freshest
        | Recency::Inherit
        | Recency::Part => (-1.1 * ratio(last_run, now)).exp(),
        Recency::Elapsed if last_run == 0 => 1.0,
        Recency::Elapsed => 1.0 - (-(now.saturating_sub(last_run) as f64) / 3.0).exp(),
    }
}

/// The excitation of a chain (Alg. 1 lines 28–41). `Diff` is defined in docs/model.md.
/// `object` is the chain's object part (eq. 8 for chains, `chain: eq8`): the mean of its
/// members' object parts, computed by the caller, which knows what each member is aimed at.
pub fn score_chain(
    ctx: &Ctx<'_>,
    chain: ChainRecord,
    members: &[&Schema],
    st: ChainStatics,
    object: Option<ObjectPart>,
) -> Scores {
    let len = members.len().max(1) as f64;
    let r = ctx.readings;
    match r.chain {
        ChainScore::Diff | ChainScore::Eq8 | ChainScore::Eq8Max | ChainScore::Eq8Own => {
            // Diff is "an excitation": the change, capped at 1, fading with the chain's own
            // recency as λ does (eq. 7); then times C_r (line 36).
            // `recency: freshest`: a chain never run last ran when its freshest member did.
            let last_run = match r.recency {
                Recency::Freshest if chain.activations == 0 => {
                    members.iter().map(|m| m.last_run).min().unwrap_or(0)
                }
                _ => chain.last_run,
            };
            let recency = chain_recency(r.recency, last_run, ctx.now);
            let promise = (f64::from(st.diff(r.diff)) / (2.0 * len)).min(1.0);
            // `recency: members`: a chain never run is as fresh and reliable as its stalest
            // member (the least λ of eq. 7), which already counts its least S_r.
            let stalest = (r.recency == Recency::Members && chain.activations == 0)
                .then(|| members.iter().map(|m| lambda(ctx, m)).fold(1.0, f64::min));
            let ex = promise * stalest.unwrap_or(recency * chain.success_rate());
            if r.chain == ChainScore::Diff {
                return Scores {
                    excitation: ex,
                    lambda: stalest.unwrap_or(recency * chain.success_rate()),
                    ..Scores::default()
                };
            }
            // On the schemas' scale a chain is only as reliable as its least reliable member:
            // a member that failed elsewhere fades every chain it is part of.
            let weakest = match stalest {
                Some(_) => 1.0,
                None => members.iter().map(|m| m.success_rate()).fold(1.0, f64::min),
            };
            let ex = ex * weakest;
            let (obj, similarity, novelty, habituation) = object.unwrap_or_default();
            Scores {
                excitation: ctx.weights.object * obj + ctx.weights.schema * ex,
                similarity,
                novelty,
                habituation,
                lambda: ex,
            }
        }
        ChainScore::Authors => {
            let last = members
                .last()
                .map(|s| concrete(&s.post))
                .unwrap_or_default();
            let diff =
                last.iter().filter(|o| !ctx.ws.contains(o)).count() as u32 + st.authors_links;
            let taus: Vec<f64> = members.iter().map(|s| ratio(s.last_run, ctx.now)).collect();
            let mean = taus.iter().sum::<f64>() / len;
            let var = taus.iter().map(|t| (t - mean) * (t - mean)).sum::<f64>() / len;
            let recency = (-1.1 * (mean + var)).exp();
            let rate = f64::from(1 + chain.successes) / f64::from(1 + chain.activations);
            let ex = (f64::from(diff) / (2.0 * len)).min(1.0) * recency * rate;
            Scores {
                excitation: ex,
                lambda: recency * rate,
                ..Scores::default()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use super::*;
    use crate::agent::schema::Chain;
    use crate::body::{BodySpec, PropRange, Value};

    /// A scoring context with no world perceived and the default weights, for scoring chains.
    fn no_world<'a>(
        readings: Readings,
        memory: &'a Memory,
        matcher: &'a Matcher,
        now: u64,
    ) -> Ctx<'a> {
        Ctx {
            readings,
            weights: Weights::default(),
            memory,
            matcher,
            ws: &[],
            now,
            cache: StepCache::default(),
        }
    }

    fn obs(sensor: &str, props: &[(&str, Value)]) -> Observation {
        Observation {
            sensor: sensor.into(),
            body: false,
            props: props
                .iter()
                .map(|(k, v)| (k.to_string().into(), v.clone()))
                .collect::<crate::body::Props<_>>(),
        }
    }
    fn sym(s: &str) -> Value {
        Value::Sym(s.into())
    }
    fn loc() -> BTreeSet<String> {
        ["x", "y"].iter().map(|s| s.to_string()).collect()
    }
    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-9, "{a} != {b}");
    }

    #[test]
    fn eq2_novelty_by_hand() {
        close(novelty_paper(0.0), 1.0);
        // (1 + cos 4.75) / 2 = (1 + 0.037602...) / 2
        close(novelty_paper(1.0), (1.0 + 4.75f64.cos()) / 2.0);
        assert!((novelty_paper(1.0) - 0.5188).abs() < 1e-4);
        // The minimum is at τ1 = π / 4.75.
        close(novelty_paper(std::f64::consts::PI / 4.75), 0.0);
    }

    #[test]
    fn authors_novelty_by_hand() {
        close(novelty_authors(0.0), 1.0);
        // τ1 = 0.5: 1 − 4 (0.5 · 0.95)² = 1 − 4 · 0.225625 = 0.0975
        close(novelty_authors(0.5), 0.0975);
        // τ1 = 1: 1 − 4 · 0.35² = 0.51
        close(novelty_authors(1.0), 0.51);
    }

    #[test]
    fn eq5_habituation_by_hand() {
        close(habituation(0.0), 0.0);
        close(habituation(0.2), 1.0 - (-1.0f64).exp());
        assert!((habituation(0.8) - 0.981_684).abs() < 1e-6);
    }

    #[test]
    fn eq7_lambda_by_hand() {
        // Never run: T_s = 0, λ = S_r.
        close(lambda_paper(1.0, 0, 5), 1.0);
        // S_r = 0.5, T_s = 4, T_c = 5: 0.5 e^(−0.88) = 0.5 · 0.414783 = 0.207391
        assert!((lambda_paper(0.5, 4, 5) - 0.207_391).abs() < 1e-6);
        // Authors: (1 + 3)/(1 + 3) e^(−1.1 · 4/5) = 0.414783
        assert!((lambda_authors(3, 3, 4, 5) - 0.414_783).abs() < 1e-6);
        // (1 + 0)/(1 + 2) e^0 = 1/3
        close(lambda_authors(0, 2, 0, 5), 1.0 / 3.0);
    }

    #[test]
    fn similarity_eq1_by_hand() {
        let m = Matcher::new(&BodySpec::default(), 0.0);
        let rho = obs(
            "visual",
            &[
                ("colour", sym("blue")),
                ("shape", sym("cube")),
                ("x", Value::Int(3)),
                ("y", Value::Int(1)),
            ],
        );
        let zeta = obs(
            "visual",
            &[
                ("colour", sym("red")),
                ("shape", sym("cube")),
                ("x", Value::Int(1)),
                ("y", Value::Int(3)),
            ],
        );
        // colour ~ 0.5, shape ≅ 1, x ~ 0.5, y ~ 0.5 → 2.5 / 4
        close(similarity(&m, &rho, &zeta, &loc(), None), 0.625);
        // A different sensor shares nothing.
        let hand = obs(
            "proprioception",
            &[("x", Value::Int(3)), ("y", Value::Int(1))],
        );
        close(similarity(&m, &rho, &hand, &loc(), None), 0.0);
        // A property the schema's object lacks scores 0: colour only → 1 / 4.
        let partial = obs("visual", &[("shape", sym("cube"))]);
        close(similarity(&m, &rho, &partial, &loc(), None), 0.25);
    }

    #[test]
    fn similarity_footnote_2_ranged_numbers() {
        let spec = BodySpec {
            actions: vec![],
            ranges: vec![PropRange {
                sensor: "visual".into(),
                prop: "x".into(),
                min: 0.0,
                max: 4.0,
            }],
        };
        let m = Matcher::new(&spec, 0.0);
        // |3 − 1| / 4 = 0.5 → 0.5 + 0.5 · 0.5 = 0.75
        close(
            m.prop_sim("visual", "x", &Value::Int(3), &Value::Int(1)),
            0.75,
        );
        // Farthest apart: 0.5; no range known: 0.5
        close(
            m.prop_sim("visual", "x", &Value::Int(4), &Value::Int(0)),
            0.5,
        );
        close(
            m.prop_sim("visual", "y", &Value::Int(4), &Value::Int(3)),
            0.5,
        );
        // Tolerance 10 % of the range: 0.4 apart is the same.
        let t = Matcher::new(&spec, 0.1);
        assert!(t.same("visual", "x", &Value::Float(2.0), &Value::Float(2.4)));
        assert!(!t.same("visual", "x", &Value::Float(2.0), &Value::Float(2.5)));
    }

    #[test]
    fn authors_similarity_weighs_coordinates_25_percent() {
        let m = Matcher::new(&BodySpec::default(), 0.0);
        let novel = obs(
            "visual",
            &[
                ("colour", sym("blue")),
                ("shape", sym("cube")),
                ("x", Value::Int(3)),
                ("y", Value::Int(1)),
            ],
        );
        let cube = obs(
            "visual",
            &[
                ("colour", sym("red")),
                ("shape", sym("cube")),
                ("x", Value::Int(1)),
                ("y", Value::Int(3)),
            ],
        );
        let hand = Observation {
            sensor: "proprioception".into(),
            body: true,
            props: [("x".into(), Value::Int(3)), ("y".into(), Value::Int(1))]
                .into_iter()
                .collect(),
        };
        // 0.75 · (0.5 + 1)/2 + 0.25 · (0.5 + 0.5)/2 = 0.5625 + 0.125
        close(similarity_authors(&m, &novel, &cube, &loc(), true), 0.6875);
        // Against the bootstrap reach's hand position: only the coordinates, both the same.
        close(similarity_authors(&m, &novel, &hand, &loc(), true), 0.25);
        // Without location arguments coordinates do not count.
        close(similarity_authors(&m, &novel, &cube, &loc(), false), 0.75);
    }

    #[test]
    fn mean_plus_sample_variance_by_hand() {
        close(mean_plus_variance(&[]), 0.0);
        close(mean_plus_variance(&[0.3]), 0.3);
        // mean 0.5, sample variance ((−0.5)² + 0.5²) / 1 = 0.5
        close(mean_plus_variance(&[0.0, 1.0]), 1.0);
    }

    /// A schema of action `a` with these pre- and postconditions, never run.
    fn mk(pre: &[Observation], post: &[Observation]) -> Schema {
        use crate::agent::schema::{ActionTemplate, SchemaId};
        Schema {
            id: SchemaId(0),
            action: ActionTemplate {
                name: "a".into(),
                args: vec![],
            },
            pre: pre.iter().map(Pattern::of).collect(),
            post: post.iter().map(Pattern::of).collect(),
            activations: 0,
            successes: 0,
            last_run: 0,
            generalised: false,
            bootstrap: false,
            sources: vec![],
            focus: vec![],
            effects: vec![],
        }
    }

    /// A chain never run (its members are passed to `score_chain` apart).
    fn never_run() -> Chain {
        Chain {
            id: crate::agent::schema::ChainId(0),
            members: vec![],
            activations: 0,
            successes: 0,
            last_run: 0,
            motor: false,
            failed_at: None,
        }
    }

    #[test]
    fn chain_diff_counts_changes_across_links() {
        let a = obs("visual", &[("x", Value::Int(1))]);
        let b = obs("touch", &[("holding", Value::Bool(false))]);
        let c = obs("touch", &[("holding", Value::Bool(true))]);
        let s1 = mk(std::slice::from_ref(&a), &[a.clone(), b.clone()]);
        let s2 = mk(&[a.clone(), b.clone()], &[a.clone(), c.clone()]);
        // Diff(s1, s2): post(s2) \ pre(s1) = {c}, pre(s1) \ post(s2) = {} → 1
        let st = ChainStatics::of(&[&s1, &s2]);
        assert_eq!(
            st,
            ChainStatics {
                paper_diff: 1,
                changed_diff: 0,
                authors_links: 0
            }
        );
        // Paper chain excitation: min(1 / (2 · 2), 1) · e^0 · 1 = 0.25
        let mem = Memory {
            readings: Readings::PAPER,
            ..Memory::default()
        };
        let m = Matcher::default();
        let ctx = no_world(Readings::PAPER, &mem, &m, 3);
        let chain = never_run();
        close(
            score_chain(&ctx, chain.record(), &[&s1, &s2], st, None).excitation,
            0.25,
        );
        // Run at step 2 and succeeded: 0.25 · e^(−1.1 · 2/3) · 1
        let ran = Chain {
            activations: 1,
            successes: 1,
            last_run: 2,
            ..chain.clone()
        };
        close(
            score_chain(&ctx, ran.record(), &[&s1, &s2], st, None).excitation,
            0.25 * (-1.1f64 * 2.0 / 3.0).exp(),
        );
        // Authors: the final postconditions not present now (2 of 2) + links 0 → 2 / 4 = 0.5
        let ctx = Ctx {
            readings: Readings::AUTHORS,
            cache: StepCache::default(),
            ..ctx
        };
        close(
            score_chain(&ctx, chain.record(), &[&s1, &s2], st, None).excitation,
            0.5,
        );
    }

    #[test]
    fn changed_diff_ignores_bystanders_of_the_whole_world_post() {
        // A focused precondition (the cube where it is, the hand open); the next step's
        // postconditions are the whole world after it: the cube held, the hand closed, and
        // two toys that never moved.
        let cube = obs(
            "visual",
            &[("x", Value::Int(1)), ("held", Value::Bool(false))],
        );
        let held = obs(
            "visual",
            &[("x", Value::Int(1)), ("held", Value::Bool(true))],
        );
        let ball = obs("visual", &[("x", Value::Int(4))]);
        let duck = obs("visual", &[("x", Value::Int(0))]);
        let s1 = mk(std::slice::from_ref(&cube), std::slice::from_ref(&cube));
        let s2 = mk(
            std::slice::from_ref(&cube),
            &[held.clone(), ball.clone(), duck.clone()],
        );
        let st = ChainStatics::of(&[&s1, &s2]);
        // both: post(s2) \ pre(s1) = {held, ball, duck} = 3, pre(s1) \ post(s2) = {cube} = 1.
        assert_eq!(st.paper_diff, 4);
        // changed: 2 · |{cube}| = 2; the toys are not a change.
        assert_eq!(st.changed_diff, 2);
        let mem = Memory {
            readings: Readings::PAPER,
            ..Memory::default()
        };
        let m = Matcher::default();
        let score = |diff: Diff| {
            let readings = Readings {
                diff,
                ..Readings::PAPER
            };
            let ctx = no_world(readings, &mem, &m, 1);
            let chain = never_run();
            score_chain(&ctx, chain.record(), &[&s1, &s2], st, None).excitation
        };
        // `chain: diff`, never run, len 2: min(4 / 4, 1) = 1 and min(2 / 4, 1) = 0.5.
        close(score(Diff::Both), 1.0);
        close(score(Diff::Changed), 0.5);
    }

    #[test]
    fn max_sim_is_per_schema() {
        // Two schemas scored in turn: the second's similarity is not lifted by the first's
        // (Alg. 1 line 4 never resets MaxSim; here it is per (object, schema)).
        use crate::agent::schema::{ActionTemplate, Binding, Pattern, SchemaId};
        let cube = obs("visual", &[("colour", sym("red")), ("shape", sym("cube"))]);
        let ball = obs("visual", &[("colour", sym("blue")), ("shape", sym("ball"))]);
        let mk = |post: &Observation| Schema {
            id: SchemaId(0),
            action: ActionTemplate {
                name: "a".into(),
                args: vec![],
            },
            pre: vec![],
            post: vec![Pattern::of(post)],
            activations: 0,
            successes: 0,
            last_run: 0,
            generalised: false,
            bootstrap: false,
            sources: vec![],
            focus: vec![],
            effects: vec![],
        };
        let mem = Memory {
            readings: Readings::PAPER,
            ..Memory::default()
        };
        let m = Matcher::default();
        let ws = [cube.clone()];
        let ctx = Ctx {
            readings: Readings::PAPER,
            weights: Weights::default(),
            memory: &mem,
            matcher: &m,
            ws: &ws,
            now: 1,
            cache: StepCache::default(),
        };
        let first = score_schema(&ctx, &mk(&cube), &Binding::default(), &[&cube], false);
        let second = score_schema(&ctx, &mk(&ball), &Binding::default(), &[&cube], false);
        close(first.similarity, 1.0);
        close(second.similarity, 0.5);
        // Eq. 6 and 8 by hand for the first: φ = 0.5 · 1 + 0.5 · (1 − 0) = 1; 0.6 · 1 + 0.4 · 1
        close(first.excitation, 1.0);
        // Second: φ = 0.5 · 0.5 + 0.5 = 0.75 → 0.6 · 0.75 + 0.4 = 0.85
        close(second.excitation, 0.85);
    }

    #[test]
    fn a_never_run_chain_of_habituated_members_is_not_fresh_under_members_and_freshest() {
        // Two members that ran lately (steps 8 and 9 of 10), one of them failing half the time;
        // a chain of them that has never run. `chain: eq8`, no object part: the ω4 term alone.
        let a = obs("visual", &[("x", Value::Int(1))]);
        let b = obs("visual", &[("x", Value::Int(2))]);
        let mut s1 = mk(std::slice::from_ref(&a), std::slice::from_ref(&b));
        let c = obs("visual", &[("x", Value::Int(3))]);
        let mut s2 = mk(std::slice::from_ref(&b), std::slice::from_ref(&c));
        (s1.activations, s1.successes, s1.last_run) = (2, 2, 8);
        (s2.activations, s2.successes, s2.last_run) = (2, 1, 9);
        let st = ChainStatics::of(&[&s1, &s2]);
        let mem = Memory::default();
        let m = Matcher::default();
        // The chain's excitation of `members` under a recency reading.
        let score_of = |recency: Recency, chain: &Chain, members: &[&Schema]| {
            let readings = Readings {
                chain: ChainScore::Eq8,
                recency,
                ..Readings::PAPER
            };
            let ctx = no_world(readings, &mem, &m, 10);
            score_chain(
                &ctx,
                chain.record(),
                members,
                ChainStatics::of(members),
                None,
            )
            .excitation
        };
        let score = |recency: Recency, chain: &Chain| score_of(recency, chain, &[&s1, &s2]);
        // Diff(s1, s2): c is new, a is gone → 2; min(2 / (2 · 2), 1) = 0.5.
        let promise = (f64::from(st.diff(Diff::Both)) / 4.0).min(1.0);
        close(promise, 0.5);
        let chain = never_run();
        // eq7: never run, recency 1 and C_r 1: ω4 · promise · min S_r = 0.4 · promise · 0.5.
        close(score(Recency::Eq7, &chain), 0.4 * promise * 0.5);
        // members: the least λ, min(1 · e^(−0.88), 0.5 · e^(−0.99)) = 0.5 · e^(−0.99).
        let stalest = 0.5 * (-1.1f64 * 9.0 / 10.0).exp();
        close(score(Recency::Members, &chain), 0.4 * promise * stalest);
        // freshest: T_last the earliest of the members' last runs (8), times min S_r.
        let freshest = (-1.1f64 * 8.0 / 10.0).exp() * 0.5;
        close(score(Recency::Freshest, &chain), 0.4 * promise * freshest);
        assert!(score(Recency::Members, &chain) < score(Recency::Freshest, &chain));
        assert!(score(Recency::Freshest, &chain) < score(Recency::Eq7, &chain));
        // A member never run makes the chain new for `freshest` (section 2.9), not `members`.
        let mut fresh = s2.clone();
        (fresh.activations, fresh.successes, fresh.last_run) = (0, 0, 0);
        let st2 = ChainStatics::of(&[&s1, &fresh]);
        let p2 = (f64::from(st2.diff(Diff::Both)) / 4.0).min(1.0);
        close(
            score_of(Recency::Freshest, &chain, &[&s1, &fresh]),
            0.4 * p2,
        );
        // A chain that ran is scored by its own statistics under all three.
        let ran = Chain {
            activations: 1,
            successes: 1,
            last_run: 5,
            ..never_run()
        };
        let own = 0.4 * promise * (-1.1f64 * 5.0 / 10.0).exp() * 0.5;
        for r in [Recency::Eq7, Recency::Members, Recency::Freshest] {
            close(score(r, &ran), own);
        }
    }
}
