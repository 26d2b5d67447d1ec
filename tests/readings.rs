//! The readings of the paper as switches: `--set`, `model { }`, the presets, and random
//! tie-breaking (different infants from one weight setting, one seed one trace).

#[path = "support/cli.rs"]
mod support_cli;
#[path = "support/traced.rs"]
mod traced;
use support_cli::dps;

fn trace(args: &[&str], name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("dps-readings-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(name);
    let mut all: Vec<&str> = args.to_vec();
    let p = path.to_string_lossy().into_owned();
    all.extend(["--trace", p.as_str(), "-q"]);
    let (code, _, err) = dps(&all);
    assert_eq!(code, 0, "{err}");
    std::fs::read_to_string(&path).unwrap_or_default()
}

/// The actions of the `play` stage, in order.
fn played(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|r| r["type"] == "step" && r["stage"] == "play")
        .map(|r| r["actions"].to_string())
        .collect()
}

#[test]
fn random_ties_give_different_infants_and_one_seed_one_trace() {
    let world = "scenarios/suite/exp2-two-toys.dps";
    let args = |seed: &'static str| {
        vec![
            "run",
            world,
            "--excitation",
            "paper",
            "--set",
            "ties=random",
            "--seed",
            seed,
        ]
    };
    let a = trace(&args("1"), "a.jsonl");
    let a2 = trace(&args("1"), "a2.jsonl");
    assert_eq!(a, a2, "the same seed must give a byte-identical trace");
    let runs: Vec<Vec<String>> = ["2", "3", "4", "5"]
        .iter()
        .map(|s| played(&trace(&args(s), &format!("s{s}.jsonl"))))
        .collect();
    let first = played(&a);
    assert!(
        runs.iter().any(|r| r != &first),
        "random tie-breaking changed nothing across seeds in a noise-free world"
    );
    // With ties by age the seed changes nothing in a noise-free world.
    let age = |seed: &'static str| {
        played(&trace(
            &["run", world, "--excitation", "paper", "--seed", seed],
            &format!("age{seed}.jsonl"),
        ))
    };
    assert_eq!(age("1"), age("2"));
}

#[test]
fn action_ties_keep_the_first_declared_action_and_vary_its_target() {
    let world = "scenarios/suite/exp2-two-toys.dps";
    let args = |seed: &'static str| vec!["run", world, "--set", "ties=action", "--seed", seed];
    let a = trace(&args("1"), "action1.jsonl");
    assert_eq!(
        a,
        trace(&args("1"), "action1b.jsonl"),
        "one seed, one trace"
    );
    let runs: Vec<Vec<String>> = ["1", "2", "3", "4", "5"]
        .iter()
        .map(|s| played(&trace(&args(s), &format!("action-s{s}.jsonl"))))
        .collect();
    // The first three steps: untried reaches tie with grasp and release at 0.7 (the hand is
    // at an object from step 2 on), and `reach` is declared first, so every seed reaches;
    // which object it reaches is the seed's.
    for run in &runs {
        for step in &run[..3] {
            assert!(step.starts_with("[\"reach "), "{run:?}");
        }
    }
    let firsts: std::collections::BTreeSet<&String> = runs.iter().map(|r| &r[0]).collect();
    assert!(
        firsts.len() > 1,
        "every seed reached the same object first: {firsts:?}"
    );
}

/// The effects of the first schema learned in the iCub world (reaching the ball): with
/// `change: exact` every noisy re-perception is an effect, the hole's colour blob (gaze near
/// 75, 25) included; with `tolerant` only what the reach brought about beyond the noise.
fn first_learned_effects(change: &str, name: &str) -> Vec<serde_json::Value> {
    let set = format!("change={change}");
    let (_, memory) = traced::traced_run(
        &[
            "run",
            "scenarios/experiment-2-icub.dps",
            "--seed",
            "1",
            "--set",
            &set,
            "-q",
        ],
        name,
    );
    let first = memory["schemas"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["bootstrap"] == false)
        .expect("a learned schema")
        .clone();
    assert_eq!(first["action"]["name"], "reach");
    first["effects"].as_array().unwrap().clone()
}

#[test]
fn tolerant_change_keeps_noise_out_of_what_an_action_brought_about() {
    let hole_blob = |e: &serde_json::Value| {
        e["sensor"] == "colour" && e["props"]["gaze_x"].as_f64().is_some_and(|x| x > 60.0)
    };
    let exact = first_learned_effects("exact", "change-exact");
    assert!(exact.iter().any(hole_blob), "{exact:?}");
    let tolerant = first_learned_effects("tolerant", "change-tolerant");
    assert!(!tolerant.iter().any(hole_blob), "{tolerant:?}");
    // What the reach did bring about is kept: the hand's new place and the touch.
    assert!(!tolerant.is_empty());
}

#[test]
fn set_changes_one_reading_and_bad_values_are_usage_errors() {
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--set",
        "ties=randon",
        "-q",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("did you mean `random`"), "{err}");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--set",
        "habituatoin=eq4",
        "-q",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("did you mean `habituation`"), "{err}");
    // --set keys=pair on the paper preset is not the paper preset any more.
    let paper = trace(
        &[
            "run",
            "scenarios/suite/exp2-one-toy.dps",
            "--excitation",
            "paper",
        ],
        "paper.jsonl",
    );
    let paired = trace(
        &[
            "run",
            "scenarios/suite/exp2-one-toy.dps",
            "--excitation",
            "paper",
            "--set",
            "keys=pair",
        ],
        "paired.jsonl",
    );
    assert_ne!(played(&paper), played(&paired));
}

#[test]
fn the_agent_block_sets_readings_like_the_command_line() {
    let dir = std::env::temp_dir().join(format!("dps-readings-block-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let src = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/suite/exp2-one-toy.dps"),
    )
    .unwrap_or_default();
    let with_block = src.replacen(
        "agent {",
        "agent {\n  excitation paper\n  model { keys: pair }",
        1,
    );
    assert_ne!(with_block, src);
    let file = dir.join("block.dps");
    std::fs::write(&file, with_block).unwrap_or_default();
    let f = file.to_string_lossy().into_owned();
    let from_block = trace(&["run", f.as_str()], "block.jsonl");
    let from_cli = trace(
        &[
            "run",
            "scenarios/suite/exp2-one-toy.dps",
            "--excitation",
            "paper",
            "--set",
            "keys=pair",
        ],
        "cli.jsonl",
    );
    assert_eq!(played(&from_block), played(&from_cli));
}

#[test]
fn a_sweep_varies_a_reading() {
    let (code, out, err) = dps(&[
        "sweep",
        "scenarios/experiment-1b.dps",
        "--vary",
        "ties=age,random",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let points: Vec<serde_json::Value> = out
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    assert_eq!(points.len(), 2);
    assert_eq!(points[0]["point"], "ties=age");
    assert_eq!(points[1]["readings"]["ties"], "random");
}

/// `chain: eq8_own`: a chain's later members are as similar as can be to their own focus, so
/// the drop chain (ending in the release that removes the cube) is not scored below the same
/// chain without the release; with `eq8` the removed cube, which the release's postconditions
/// no longer hold, lowered it (Experiment 2, seed 3, first exploit step).
#[test]
fn own_focus_similarity_keeps_the_release_in_the_drop_chain() {
    let first_exploit = |chain: &str, name: &str| -> (f64, f64, f64) {
        let set = format!("chain={chain}");
        let text = trace(
            &[
                "run",
                "scenarios/experiment-2-sim.dps",
                "--seed",
                "3",
                "--set",
                set.as_str(),
                // The run the scores below were read off (the default before session 13).
                "--set",
                "ties=random",
            ],
            name,
        );
        let step = text
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .find(|r| r["type"] == "step" && r["stage"] == "exploit")
            .expect("an exploit step");
        let best = |actions: &[&str]| -> (f64, f64) {
            step["candidates"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|c| c["kind"] == "chain" && c["actions"] == serde_json::json!(actions))
                .map(|c| {
                    (
                        c["excitation"].as_f64().unwrap(),
                        c["similarity"].as_f64().unwrap(),
                    )
                })
                .fold((f64::MIN, 0.0), |a, b| if b.0 > a.0 { b } else { a })
        };
        let (drop, drop_sim) = best(&["reach 1 3", "grasp", "reach 3 1", "release"]);
        let (carry, _) = best(&["reach 1 3", "grasp", "reach 3 1"]);
        (drop, carry, drop_sim)
    };
    let (drop, carry, sim) = first_exploit("eq8", "eq8.jsonl");
    assert!(drop < carry, "eq8: drop {drop} vs carry {carry}");
    assert!(sim < 1.0);
    let (drop, carry, sim) = first_exploit("eq8_own", "eq8_own.jsonl");
    assert!(drop > carry, "eq8_own: drop {drop} vs carry {carry}");
    assert!((sim - 1.0).abs() < 1e-9);
}

/// `paths: best` (Alg. 2 line 29): of the paths ending in the same schema only one is a
/// candidate, so where the two readings first score a step differently, the chains `best`
/// scores are some of those `all` scores, and the schemas are the same.
#[test]
fn best_paths_keep_one_chain_per_target() {
    let steps = |paths: &str, name: &str| -> Vec<serde_json::Value> {
        let set = format!("paths={paths}");
        let text = trace(
            &[
                "run",
                "scenarios/suite/exp2-four-toys.dps",
                "--seed",
                "10",
                "--set",
                set.as_str(),
            ],
            name,
        );
        text.lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter(|r| r["type"] == "step")
            .collect()
    };
    let ids = |step: &serde_json::Value, kind: &str| -> std::collections::BTreeSet<String> {
        step["candidates"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["kind"] == kind)
            .map(|c| c["id"].as_str().unwrap().to_string())
            .collect()
    };
    let all = steps("all", "paths-all.jsonl");
    let best = steps("best", "paths-best.jsonl");
    let (a, b) = all
        .iter()
        .zip(&best)
        .find(|(a, b)| a["candidates"] != b["candidates"])
        .expect("`best` leaves some path out");
    assert_eq!(ids(a, "schema"), ids(b, "schema"));
    let (ca, cb) = (ids(a, "chain"), ids(b, "chain"));
    assert!(
        !cb.is_empty(),
        "a best path per target is still a candidate"
    );
    assert!(
        cb.is_subset(&ca) && cb.len() < ca.len(),
        "step {}: {} chains of {}",
        a["step"],
        cb.len(),
        ca.len()
    );
}

/// The trace of the suite's crate-pushing world, seed 1, with one reading set.
fn push_crate(set: &str, name: &str) -> String {
    trace(
        &[
            "run",
            "scenarios/suite/push-crate.dps",
            "--seed",
            "1",
            "--set",
            set,
            // The run the terms below were read off (the default before session 13).
            "--set",
            "ties=random",
        ],
        name,
    )
}

/// The play steps of a trace with their candidates, up to (not including) the first step that
/// executed `until` (an action, alone or in a chain).
fn steps_before(text: &str, until: &str) -> Vec<serde_json::Value> {
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|r| r["type"] == "step" && r["stage"] == "play")
        .take_while(|r| {
            !r["actions"]
                .as_array()
                .is_some_and(|a| a.iter().any(|x| x == until))
        })
        .collect()
}

/// `(novelty, habituation)` of every schema candidate with exactly these actions.
fn terms_of(steps: &[serde_json::Value], action: &str) -> Vec<(f64, f64)> {
    steps
        .iter()
        .flat_map(|r| r["candidates"].as_array().cloned().unwrap_or_default())
        .filter(|c| c["kind"] == "schema" && c["actions"] == serde_json::json!([action]))
        .map(|c| {
            (
                c["novelty"].as_f64().unwrap(),
                c["habituation"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// `pair_action: choices` (eqs. 2–5): a push's direction is part of the action of an
/// object–action pair, so until the agent first pushes left, pushing left is new (novelty 1,
/// no habituation) whatever it pushed before; with `name`, the pushes right and down it did
/// first habituate it.
#[test]
fn a_new_direction_is_a_new_action_with_choices() {
    let untried = |value: &str, name: &str| -> Vec<(f64, f64)> {
        let text = push_crate(&format!("pair_action={value}"), name);
        terms_of(&steps_before(&text, "push left"), "push left")
    };
    let choices = untried("choices", "pair-choices.jsonl");
    assert!(!choices.is_empty());
    assert!(
        choices.iter().all(|&(n, h)| n == 1.0 && h == 0.0),
        "{choices:?}"
    );
    let name = untried("name", "pair-name.jsonl");
    assert!(name.iter().any(|&(n, h)| n < 1.0 && h > 0.0), "{name:?}");
}

/// `bootstrap_stats: bound` (eqs. 3–5): a bootstrap reach to the target mark, which nothing
/// happens to (it is not touchable), habituates the mark as it runs; with `skip` the mark
/// stays new for ever, since a bootstrap schema's focus is empty.
#[test]
fn bootstrap_runs_habituate_what_they_aim_at_when_bound() {
    let reach_mark = |value: &str, name: &str| -> Vec<(f64, f64)> {
        let text = push_crate(&format!("bootstrap_stats={value}"), name);
        terms_of(&steps_before(&text, "no such action"), "reach 3 2")
    };
    let skip = reach_mark("skip", "boot-skip.jsonl");
    assert!(skip.len() > 20);
    assert!(skip.iter().all(|&(n, h)| n == 1.0 && h == 0.0), "{skip:?}");
    let bound = reach_mark("bound", "boot-bound.jsonl");
    assert!(bound.iter().any(|&(n, h)| n < 1.0 && h > 0.0), "{bound:?}");
}

/// The exploit stage's first step, as a trace record.
fn first_exploit_step(text: &str) -> serde_json::Value {
    text.lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .find(|r| r["type"] == "step" && r["stage"] == "exploit")
        .unwrap_or_default()
}

/// Experiment 2 with a blue ball, seed 13: in play the ball was carried to the hole and left
/// there, so every schema learned after that remembers it at the hole. After the reset it lies
/// at (0, 4) again. Under `success: post` the drop chain's first reach fails on that bystander
/// and the chain stops; under `success: chains` each member did what it is about (the hand at
/// the cube, the cube held, carried, gone), the chain goes on, and the cube is dropped in that
/// one execution. Each member still counts as a failure for its own record (`S_r`).
#[test]
fn chains_go_on_past_a_bystander_their_members_remember_elsewhere() {
    let world = "scenarios/suite/exp2-one-toy.dps";
    let post = first_exploit_step(&trace(
        &["run", world, "--seed", "13", "--set", "success=post"],
        "success-post",
    ));
    assert_eq!(post["kind"], "chain");
    assert_eq!(post["success"], false);
    assert_eq!(post["actions"].as_array().map(Vec::len), Some(1));
    let chains = first_exploit_step(&trace(
        &["run", world, "--seed", "13", "--set", "success=chains"],
        "success-chains",
    ));
    assert_eq!(chains["kind"], "chain");
    let actions: Vec<String> = chains["actions"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|a| a.as_str().map(String::from))
        .collect();
    assert_eq!(actions, ["reach 1 3", "grasp", "reach 3 1", "release"]);
    assert!(chains["world"].get("cube").is_none(), "{}", chains["world"]);
    let members = chains["members"].as_array().cloned().unwrap_or_default();
    assert_eq!(members.len(), 4);
    assert!(
        members
            .iter()
            .all(|m| m["ran"] == true && m["success"] == false)
    );
}

/// Experiment 2 with a blue ball and a yellow cylinder, seed 11: in play the cylinder was left
/// at the hole, then the cube was carried there and dropped. The reach learned carrying the
/// cube asks only for a closed hand, the hole and the cylinder there, and the cylinder feels as
/// hard as the cube, so under `links: felt` the exploit stage begins by carrying the cylinder
/// into that reach and the release learned dropping the cube. Under `along` the reach follows
/// only a state with the red cube in the hand, and the stage begins with the cube.
#[test]
fn a_carrying_reach_follows_only_a_grasp_of_what_it_carried() {
    let world = "scenarios/suite/exp2-two-toys.dps";
    let first_actions = |links: &str| -> Vec<String> {
        let set = format!("links={links}");
        let step = first_exploit_step(&trace(
            &["run", world, "--seed", "11", "--set", &set],
            &format!("links-{links}"),
        ));
        assert_eq!(step["kind"], "chain", "{step}");
        step["actions"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(|a| a.as_str().map(String::from))
            .collect()
    };
    let felt = first_actions("felt");
    assert_eq!(
        felt.first().map(String::as_str),
        Some("reach 4 3"),
        "{felt:?}"
    );
    assert!(felt.contains(&"release".to_string()), "{felt:?}");
    let along = first_actions("along");
    assert_eq!(along[..3], ["reach 1 3", "grasp", "reach 3 1"], "{along:?}");
}
