//! Chains of generalised schemas (`chain_members: generalised`) and generalised schemas that
//! habituate what they act on (`generalised_stats: bound`), on `scenarios/generalised-chain.dps`:
//! learned with the cube at (1, 3), then at (4, 4), the drop-into-the-hole chain runs with
//! the cube at (0, 3), where it has never been.

use serde_json::Value;

const WORLD: &str = "scenarios/generalised-chain.dps";

#[path = "support/traced.rs"]
mod traced;

fn run(seed: &str, extra: &[&str], name: &str) -> (Vec<Value>, Value) {
    let mut args = vec!["run", WORLD, "--seed", seed, "-q"];
    args.extend(extra);
    traced::traced_run(&args, &format!("transfer-{name}"))
}

fn stage<'a>(steps: &'a [Value], name: &str) -> Vec<&'a Value> {
    steps.iter().filter(|s| s["stage"] == name).collect()
}

fn actions(v: &Value) -> Vec<String> {
    v["actions"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default()
}

/// Whether the memory's chain `id` (`c12`) has a generalised member.
fn generalised_chain(memory: &Value, id: &str) -> bool {
    let schemas = memory["schemas"].as_array().cloned().unwrap_or_default();
    memory["chains"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|c| format!("c{}", c["id"]) == id)
        .flat_map(|c| c["members"].as_array().cloned().unwrap_or_default())
        .any(|m| {
            m.as_u64()
                .and_then(|i| schemas.get(i as usize))
                .is_some_and(|s| s["generalised"] == true)
        })
}

const GENERALISED: [&str; 4] = [
    "--set",
    "chain_members=generalised",
    "--set",
    "generalised_stats=bound",
];

#[test]
fn the_chain_learned_at_one_place_is_bound_at_another() {
    let drop_at_new_place = ["reach 0 3", "grasp", "reach 3 1", "release"];
    for seed in ["1", "4", "5"] {
        let (steps, memory) = run(seed, &GENERALISED, &format!("g{seed}"));
        let elsewhere = stage(&steps, "elsewhere");
        let first = elsewhere
            .first()
            .unwrap_or_else(|| panic!("no elsewhere stage"));
        // From the first step, the drop chain is a candidate bound to where the cube is now.
        let bound = first["candidates"]
            .as_array()
            .into_iter()
            .flatten()
            .find(|c| c["kind"] == "chain" && actions(c) == drop_at_new_place)
            .unwrap_or_else(|| panic!("seed {seed}: no bound drop chain at the first step"));
        let id = bound["id"].as_str().unwrap_or_default();
        assert!(
            generalised_chain(&memory, id),
            "seed {seed}: {id} has no generalised member"
        );
        // It runs in this stage, succeeds the first time, and the cube is gone.
        let ran: Vec<&&Value> = elsewhere.iter().filter(|s| s["id"] == id).collect();
        let run = ran
            .first()
            .unwrap_or_else(|| panic!("seed {seed}: {id} never ran"));
        assert_eq!(actions(run), drop_at_new_place, "seed {seed}");
        assert_eq!(run["success"], true, "seed {seed}");
        assert!(
            run["world"].get("cube").is_none(),
            "seed {seed}: the cube is still there"
        );
    }
}

#[test]
fn concrete_chains_never_leave_the_place_they_were_learned() {
    // A chain may start with the bootstrap reach to the new place (`bootstrap_links:
    // predicted` links its prediction to what can follow it there), but no learned member of
    // a concrete chain is ever bound to it: `reach 0 3` is at most a chain's first action.
    // Seed 1's run under `ties: random` (the default before session 13): under `ties: action`
    // play carries the cube to (0, 3), and a concrete schema is learned there.
    let (steps, _) = run(
        "1",
        &["--set", "chain_members=concrete", "--set", "ties=random"],
        "concrete",
    );
    for s in stage(&steps, "elsewhere") {
        for c in s["candidates"].as_array().into_iter().flatten() {
            if c["kind"] == "chain" {
                assert!(
                    !actions(c).iter().skip(1).any(|a| a == "reach 0 3"),
                    "a concrete chain reaches the new place: {c}"
                );
            }
        }
    }
    // With the graph's links only, no chain goes there at all.
    let (steps, _) = run(
        "1",
        &[
            "--set",
            "chain_members=concrete",
            "--set",
            "bootstrap_links=graph",
            "--set",
            "ties=random",
        ],
        "concrete-graph",
    );
    for s in stage(&steps, "elsewhere") {
        for c in s["candidates"].as_array().into_iter().flatten() {
            if c["kind"] == "chain" {
                assert!(
                    !actions(c).iter().any(|a| a == "reach 0 3"),
                    "a concrete chain reaches the new place: {c}"
                );
            }
        }
    }
}

/// The longest run of `grasp`, `release`, `grasp`, ... single executions in a stage.
fn longest_grasp_release_loop(steps: &[&Value]) -> usize {
    let (mut best, mut cur) = (0, 0);
    for s in steps {
        let a = actions(s);
        if s["kind"] == "schema" && (a == ["grasp"] || a == ["release"]) {
            cur += 1;
            best = best.max(cur);
        } else {
            cur = 0;
        }
    }
    best
}

#[test]
fn a_generalised_grasp_habituates_the_cube_it_grasps() {
    // Skipped, the generalised grasp and release never habituate the cube at (0, 3): the
    // agent grasps and drops it until the stage's limit. Bound, they fade as a concrete
    // schema's would, and the agent goes on to the hole. (With session 8's links and chain
    // scores; under `links: felt` and `chain: eq8_own` this seed's skipped run ends at 13.)
    let (skip, _) = run(
        "2",
        &[
            "--set",
            "generalised_stats=skip",
            "--set",
            "chain_members=concrete",
            "--set",
            "links=enable",
            "--set",
            "chain=eq8",
        ],
        "skip",
    );
    let (bound, _) = run(
        "2",
        &[
            "--set",
            "generalised_stats=bound",
            "--set",
            "links=enable",
            "--set",
            "chain=eq8",
        ],
        "bound",
    );
    let skip = stage(&skip, "elsewhere");
    let bound = stage(&bound, "elsewhere");
    assert_eq!(skip.len(), 40, "the loop should run to the limit");
    assert!(longest_grasp_release_loop(&skip) >= 30);
    assert!(
        longest_grasp_release_loop(&bound) <= 6,
        "{}",
        longest_grasp_release_loop(&bound)
    );
    assert!(bound.len() < 40);
}
