//! How many links loading builds for the repeated Experiment 2 memories the scale benchmarks
//! load (`benches/support/memories.rs`). Load and save times are measured by
//! `cargo bench --bench scale -- memory`, not here.

#[path = "../benches/support/memories.rs"]
mod memories;

/// The links loading builds grow with the schemas as the memory's shape says: each region's
/// copy links only within itself (linear), while with the hole fixed every carrying schema
/// shares the preconditions every grasp entails, so links grow with the square of the copies
/// (docs/performance.md, "Memory load and save").
#[test]
fn links_grow_linearly_in_regions_and_quadratically_with_the_hole_fixed() {
    let base = memories::exp2_memory();
    let s = memories::scenario("experiment-2-sim");
    let world = dps::world::World::new(&s, 1);
    let spec = dps::body::Body::spec(&world).clone();
    let links = |j| {
        let mem: dps::agent::Memory = serde_json::from_value(j).expect("loads");
        let agent = dps::agent::Agent::with_memory(s.agent.clone(), spec.clone(), mem);
        (agent.memory().schemas().len(), agent.graph().edges.len())
    };
    let (r1, r3) = (
        links(memories::exp2_regions(&base, 100)),
        links(memories::exp2_regions(&base, 300)),
    );
    let (f1, f3) = (
        links(memories::exp2_repeated(&base, 100)),
        links(memories::exp2_repeated(&base, 300)),
    );
    eprintln!("regions {r1:?} {r3:?}; hole fixed {f1:?} {f3:?}");
    // Three times the copies: three times the links in regions, far more with the hole fixed.
    assert!(r1.1 > 0 && r3.1 <= 4 * r1.1, "regions: {r1:?} → {r3:?}");
    assert!(f3.1 >= 6 * f1.1, "hole fixed: {f1:?} → {f3:?}");
}
