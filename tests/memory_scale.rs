//! Big memories load, keep every schema and link as a small one does (issue 9): Experiment 2's
//! learned schemas repeated over the cells.

#[path = "../benches/support/memories.rs"]
mod memories;

use dps::agent::Memory;
use dps::agent::schema::{Schema, Term};

#[test]
fn a_repeated_memory_saves_and_loads_back() {
    let base = memories::exp2_memory();
    let one: Memory = serde_json::from_value(base.clone()).expect("loads");
    let learned = one.schemas().iter().filter(|s| !s.bootstrap).count();
    let boot = one.schemas().len() - learned;
    let t = std::time::Instant::now();
    let big = memories::exp2_repeated_memory(
        &base,
        std::env::var("DPS_SCHEMAS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(3000),
    );
    eprintln!(
        "loaded {} schemas in {:?}",
        big.schemas().len(),
        t.elapsed()
    );
    assert!(big.schemas().len() >= 3000 + boot);
    // Saved and loaded again: the same schemas.
    let t = std::time::Instant::now();
    let text = serde_json::to_string(&big).expect("saves");
    let again: Memory = serde_json::from_str(&text).expect("loads back");
    eprintln!("saved and loaded again in {:?}", t.elapsed());
    assert_eq!(again.schemas(), big.schemas());
}

/// A graph edge: the ids of the schemas it leads from and to.
type Link = (String, String);

/// Experiment 2's schemas repeated 400 times: the links the agent's indexes build under
/// `links: LINKS` (`paper` preset otherwise), and the pairwise definition: every pair of
/// concrete schemas where `s`'s predictions entail `t`'s preconditions, `t` would still change
/// something, and `also(s, t)`.
fn indexed_and_pairwise(
    links: &str,
    also: impl Fn(&Schema, &Schema) -> bool,
) -> (Vec<Link>, Vec<Link>) {
    use dps::agent::schema::{Binding, Matcher};
    use dps::body::{Body, Observation};
    let base = memories::exp2_memory();
    let mem = memories::exp2_repeated_memory(&base, 400);
    let s = memories::scenario("experiment-2-sim");
    let world = dps::world::World::new(&s, 1);
    let spec = world.spec().clone();
    let m = Matcher::new(&spec, s.agent.tolerance);
    let mut want = Vec::new();
    let schemas = mem.schemas().to_vec();
    for a in schemas.iter().filter(|a| !a.generalised) {
        let obs: Vec<Observation> = a
            .post
            .iter()
            .filter_map(|p| p.instantiate(&Binding::default()))
            .collect();
        for b in schemas
            .iter()
            .filter(|b| !b.generalised && !b.pre.is_empty())
        {
            if a.id != b.id
                && !obs.is_empty()
                && m.satisfied(&b.pre, &obs, &Binding::default())
                && !m.satisfied(&b.post, &obs, &Binding::default())
                && also(a, b)
            {
                want.push((a.id.to_string(), b.id.to_string()));
            }
        }
    }
    let mut config = s.agent.clone();
    config.set_excitation(dps::agent::config::ExcitationModel::Paper);
    config.readings.set("links", links).expect("a reading");
    let agent = dps::agent::Agent::with_memory(config, spec, mem);
    let mut got: Vec<Link> = agent
        .graph()
        .edges
        .into_iter()
        .map(|e| (e.from, e.to))
        .collect();
    got.sort();
    want.sort();
    (got, want)
}

#[test]
fn links_through_the_indexes_are_the_pairwise_links() {
    // The definition is `links: entail` (the `paper` preset).
    let (got, want) = indexed_and_pairwise("entail", |_, _| true);
    assert!(!want.is_empty());
    assert_eq!(got, want);
}

#[test]
fn enabling_links_through_the_indexes_are_the_pairwise_ones() {
    // `links: enable` (asked before any state is built, issue 9): the `entail` links of which
    // `s` brings about a constant value that `t`'s preconditions require: of its effects, or
    // of its predictions when it has neither effects nor preconditions.
    let enables = |a: &Schema, b: &Schema| {
        let effects = if a.effects.is_empty() && a.pre.is_empty() {
            &a.post
        } else {
            &a.effects
        };
        b.pre.iter().any(|q| {
            q.props.iter().any(|(k, want)| {
                matches!(want, Term::Val(_))
                    && effects.iter().any(|p| {
                        p.sensor == q.sensor && p.body == q.body && p.props.get(k) == Some(want)
                    })
            })
        })
    };
    let (got, want) = indexed_and_pairwise("enable", enables);
    let (all, _) = indexed_and_pairwise("entail", |_, _| true);
    // A strict subset: the condition rules some links out, and keeps some.
    assert!(!want.is_empty() && want.len() < all.len());
    assert_eq!(got, want);
}
