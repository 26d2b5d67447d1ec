//! Chains of chains (`chain_depth: 2`) on `scenarios/chain-of-chains.dps`: after practice, a
//! motor program is one step of a chain longer than a chain of schemas may be, and inside the
//! program's range only its last schema is checked.

use serde_json::Value;

const WORLD: &str = "scenarios/chain-of-chains.dps";

#[path = "support/traced.rs"]
mod traced;

/// The step records and the saved memory of one run, with `ties: random` (the default before
/// session 13: under `ties: action` no chain of chains ran in seeds 1–20, docs/model.md).
fn run(seed: &str, depth: &str) -> (Vec<Value>, Value) {
    let set = format!("chain_depth={depth}");
    traced::traced_run(
        &[
            "run",
            WORLD,
            "--seed",
            seed,
            "-q",
            "--set",
            &set,
            "--set",
            "ties=random",
        ],
        &format!("hierarchy-{seed}-{depth}"),
    )
}

/// The saved program ranges `(start, length)` of chain `c7`, if it is a chain of chains.
fn spans(memory: &Value, id: &str) -> Option<Vec<(usize, usize)>> {
    memory["programs"].as_array()?.iter().find_map(|e| {
        (format!("c{}", e[0]) == id).then(|| {
            e[1].as_array()
                .into_iter()
                .flatten()
                .filter_map(|s| Some((s[0].as_u64()? as usize, s[1].as_u64()? as usize)))
                .collect()
        })
    })
}

#[test]
fn a_motor_program_is_one_step_of_a_longer_chain_and_runs_unchecked_inside() {
    let (steps, memory) = run("12", "2");
    let long: Vec<&Value> = steps
        .iter()
        .filter(|s| s["kind"] == "chain" && s["members"].as_array().is_some_and(|m| m.len() > 5))
        .collect();
    assert!(!long.is_empty(), "no chain of more than five schemas ran");
    for s in long {
        let id = s["id"].as_str().unwrap_or_default();
        let spans = spans(&memory, id).unwrap_or_else(|| panic!("{id} has no program range"));
        assert!(!spans.is_empty());
        let members = s["members"].as_array().cloned().unwrap_or_default();
        for (i, m) in members.iter().enumerate() {
            if m["ran"] != true {
                continue;
            }
            let inner = spans.iter().any(|&(a, l)| i >= a && i + 1 < a + l);
            // A reflex checks every member but a program's inner ones; a motor program checks
            // only its last member.
            let checked = !m["success"].is_null();
            if s["mode"] == "reflex" {
                assert_eq!(checked, !inner, "{id} member {i}: {m}");
            }
        }
        // The program's range is a motor program of the memory with those members.
        let chains = memory["chains"].as_array().cloned().unwrap_or_default();
        let ids: Vec<String> = members
            .iter()
            .map(|m| m["id"].as_str().unwrap_or_default().to_string())
            .collect();
        for &(a, l) in &spans {
            let inside: Vec<String> = ids[a..a + l].to_vec();
            let program = chains.iter().find(|c| {
                let ms: Vec<String> = c["members"]
                    .as_array()
                    .into_iter()
                    .flatten()
                    .map(|m| format!("s{m}"))
                    .collect();
                ms == inside
            });
            let program = program.unwrap_or_else(|| panic!("{inside:?} is no chain"));
            assert_eq!(program["motor"], true, "{inside:?} is not a motor program");
        }
    }
}

#[test]
fn with_depth_one_no_chain_is_longer_than_five() {
    let (steps, memory) = run("12", "1");
    assert!(
        steps
            .iter()
            .all(|s| s["members"].as_array().is_none_or(|m| m.len() <= 5))
    );
    assert!(memory.get("programs").is_none());
}

#[test]
fn a_hand_edited_memory_with_bad_ranges_and_successions_loads() {
    let (_, mut memory) = run("12", "2");
    // A range past the end of any chain (its sum does not fit in 32 bits), a range on a chain
    // that does not exist, and successions of schemas that do not exist.
    memory["programs"] = serde_json::json!([
        [0, [[4_294_967_295u64, 4_294_967_295u64]]],
        [999_999, [[0, 2]]]
    ]);
    memory["successions"] = serde_json::json!([[999_999, 0], [0, 999_999]]);
    let dir = std::env::temp_dir().join(format!("dps-hierarchy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let path = dir.join("edited.memory.json");
    std::fs::write(&path, memory.to_string()).unwrap_or_else(|e| panic!("{e}"));
    let p = path.to_string_lossy().into_owned();
    let (steps, again) = traced::traced_run(
        &[
            "run",
            WORLD,
            "--seed",
            "4",
            "-q",
            "--set",
            "chain_depth=2",
            "--memory-in",
            &p,
        ],
        "hierarchy-edited",
    );
    assert!(!steps.is_empty());
    // The bad ranges are dropped, not kept.
    let kept = again["programs"].as_array().cloned().unwrap_or_default();
    assert!(
        kept.iter()
            .all(|e| e[0] != 999_999 && e[1][0][0] != 4_294_967_295u64)
    );
}
