//! Goals and plans (issue 13): `dps plan`, goal stages, replanning, and the diagnostic when
//! nothing learned reaches the goal.

use dps::agent::Agent;
use dps::agent::plan::NoPlan;
use dps::body::{Body, Observation};
use dps::experiment::goal::GoalReader;
use dps::experiment::run::RunOptions;
use dps::model::StageOp;
use dps::world::World;

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::{dps, tmp};

/// Experiment 2 learned with seed 1, saved as a memory file.
fn learned_exp2(name: &str) -> std::path::PathBuf {
    let memory = tmp(name);
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--seed",
        "1",
        "-q",
        "--memory-out",
        memory.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    memory
}

#[test]
fn plan_from_the_reset_world_is_reach_grasp_reach_release() {
    let memory = learned_exp2("plan-json.json");
    let (code, out, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        memory.to_str().unwrap_or_default(),
        "--goal",
        "gone(cube)",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"));
    assert_eq!(
        v["actions"],
        serde_json::json!(["reach 1 3", "grasp", "reach 3 1", "release"])
    );
    let schemas = v["schemas"].as_array().cloned().unwrap_or_default();
    assert_eq!(schemas.len(), 4);
    // After the first reach, every step is a learned schema (the bootstrap ones are s0..s26
    // in this world); the reach may be the bootstrap one, whose prediction (the hand at the
    // cube) the learned grasp follows (`bootstrap_links: predicted`).
    for s in &schemas[1..] {
        let n: u32 = s.as_str().unwrap_or("s0")[1..].parse().unwrap_or(0);
        assert!(n >= 27, "{s} is a bootstrap schema");
    }
    // Four reliable schemas: cost 4, and the world expected has no cube, the hand over the hole.
    assert_eq!(v["cost"], serde_json::json!(4.0));
    let world = &v["expected"]["world"];
    assert!(world.get("cube").is_none(), "{world}");
    assert_eq!(world["hand"]["at"], serde_json::json!([3, 1]));
    // The human form lists the same actions in order.
    let (code, text, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        memory.to_str().unwrap_or_default(),
        "--goal",
        "gone(cube)",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("4 actions, cost 4.00"), "{text}");
    let order: Vec<usize> = ["1. reach 1 3", "2. grasp", "3. reach 3 1", "4. release"]
        .iter()
        .map(|a| {
            text.find(a)
                .unwrap_or_else(|| panic!("{a} missing: {text}"))
        })
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{text}");
}

#[test]
fn a_goal_already_holding_needs_nothing_and_a_near_goal_one_reach() {
    let memory = learned_exp2("plan-near.json");
    let m = memory.to_str().unwrap_or_default();
    let (code, out, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        m,
        "--goal",
        "hand.at == (0, 0)",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap_or_default();
    assert_eq!(v["actions"], serde_json::json!([]));
    // From the world after `reach 4 4`, the hand at (2, 2) is one bootstrap reach away.
    let (code, out, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        m,
        "--do",
        "reach 4 4",
        "--goal",
        "hand.at == (2, 2)",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap_or_default();
    assert_eq!(v["actions"], serde_json::json!(["reach 2 2"]));
    assert_eq!(
        v["expected"]["world"]["cube"]["at"],
        serde_json::json!([1, 3])
    );
}

#[test]
fn a_goal_nothing_learned_reaches_is_a_diagnostic() {
    let memory = learned_exp2("plan-none.json");
    let (code, out, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        memory.to_str().unwrap_or_default(),
        "--goal",
        "gone(hole)",
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.is_empty(), "{out}");
    assert!(err.contains("dps::plan::unreachable"), "{err}");
    assert!(
        err.contains("no learned schema predicts a state where it holds"),
        "{err}"
    );
    assert!(err.contains("gone(hole)"), "{err}");
    // Without a memory the agent knows only its bootstrap schemas: the cube cannot be gone.
    let (code, _, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--goal",
        "gone(cube)",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("dps::plan::unreachable"), "{err}");
    // A goal that names no entity of the world is a check diagnostic pointing into it.
    let (code, _, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--goal",
        "gone(cub)",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("dps::check::unknown_entity"), "{err}");
    assert!(err.contains("did you mean `cube`"), "{err}");
    let (code, _, err) = dps(&[
        "plan",
        "scenarios/experiment-2-sim.dps",
        "--goal",
        "gone(cube) )",
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("dps::parse::syntax"), "{err}");
}

#[test]
fn a_goal_stage_runs_the_plan_and_reaches_the_goal() {
    let trace = tmp("fetch.jsonl");
    let (code, _, err) = dps(&[
        "run",
        "scenarios/goals/fetch.dps",
        "--seed",
        "1",
        "-q",
        "--trace",
        trace.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&trace).unwrap_or_default();
    let records: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    let fetch: Vec<&serde_json::Value> = records
        .iter()
        .filter(|r| r["type"] == "step" && r["stage"] == "fetch")
        .collect();
    let actions: Vec<&str> = fetch
        .iter()
        .map(|r| r["actions"][0].as_str().unwrap_or(""))
        .collect();
    assert_eq!(actions, ["reach 1 3", "grasp", "reach 3 1", "release"]);
    assert!(
        fetch
            .iter()
            .all(|r| r["mode"] == "plan" && r["success"] == true)
    );
    let end = records
        .iter()
        .find(|r| r["type"] == "stage_end" && r["stage"] == "fetch")
        .cloned()
        .unwrap_or_default();
    assert_eq!(end["reason"], "condition");
    assert_eq!(end["steps"], 4);
    // The cube is gone in the world after the last step.
    assert!(fetch[3]["world"].get("cube").is_none());
}

fn goal_reader(world: &World, text: &str, scenario: &mut dps::model::Scenario) -> GoalReader {
    let goal = dps::model::condition(scenario, "--goal", text).unwrap_or_else(|d| panic!("{d}"));
    GoalReader::new(world, &goal)
}

/// Experiment 2 (simulator) played once with seed 1, and a fresh world: the scenario, the
/// world, and an agent with what play learned.
fn exp2_after_play() -> (dps::model::Scenario, World, Agent) {
    let scenario = dps::model::load(std::path::Path::new("scenarios/experiment-2-sim.dps"))
        .unwrap_or_else(|d| panic!("{d}"));
    let (learned, _) = dps::experiment::sim::simulate(
        &scenario,
        scenario.agent.clone(),
        None,
        1,
        &RunOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let world = World::new(&scenario, 1);
    let spec = world.spec().clone();
    let agent = Agent::with_memory(learned.config().clone(), spec, learned.memory().clone());
    (scenario, world, agent)
}

#[test]
fn a_step_that_does_not_go_as_predicted_is_planned_again() {
    let (mut scenario, mut world, mut agent) = exp2_after_play();
    let mut pursuit = dps::agent::plan::Pursuit::default();
    let mut actions = Vec::new();
    for i in 0..8 {
        let reader = goal_reader(&world, "gone(cube)", &mut scenario);
        if reader.holds_now() {
            break;
        }
        let step = agent
            .step_towards(
                &mut world,
                &|ws: &[Observation]| reader.holds_in(ws),
                &mut pursuit,
            )
            .unwrap_or_else(|e| panic!("{e}"));
        actions.push(step.actions[0].to_string());
        // Someone takes the hand back to its start after the first reach: the world is not
        // what the plan predicted, so the agent plans again from there.
        if i == 0 {
            world
                .apply(&StageOp::ResetEntity("hand".into()))
                .unwrap_or_else(|e| panic!("{e}"));
        }
    }
    assert_eq!(
        actions,
        ["reach 1 3", "reach 1 3", "grasp", "reach 3 1", "release"]
    );
    let reader = goal_reader(&world, "gone(cube)", &mut scenario);
    assert!(reader.holds_now());
}

#[test]
fn the_plan_search_names_the_schema_that_predicts_an_unreachable_goal() {
    let mut scenario = dps::model::load(std::path::Path::new("scenarios/experiment-2-sim.dps"))
        .unwrap_or_else(|d| panic!("{d}"));
    // The memory the counts below were read off: seed 1 with `ties: random` (the default
    // before session 13).
    let mut agent = scenario.agent.clone();
    agent
        .readings
        .set("ties", "random")
        .unwrap_or_else(|e| panic!("{e:?}"));
    let (learned, _) =
        dps::experiment::sim::simulate(&scenario, agent, None, 1, &RunOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
    // The cube put where the agent never saw it: its learned reach, grasp and carry all ask
    // for the cube at (1, 3), and the bootstrap schemas predict only the hand's moves, so no
    // predicted state has the cube over the hole. The learned release into the hole still
    // predicts the goal: the search says so.
    let mut world = World::new(&scenario, 1);
    let mut cube = scenario
        .world
        .entities
        .iter()
        .find(|e| e.name == "cube")
        .cloned()
        .unwrap_or_else(|| panic!("no cube"));
    cube.props
        .insert("at".into(), dps::model::Val::Position(2, 2));
    world
        .apply(&StageOp::Add(cube))
        .unwrap_or_else(|e| panic!("{e}"));
    let reader = goal_reader(&world, "gone(cube)", &mut scenario);
    let ws = world.perceive().unwrap_or_default();
    let agent = Agent::with_memory(
        learned.config().clone(),
        world.spec().clone(),
        learned.memory().clone(),
    );
    let release_into_hole: Vec<_> = learned
        .memory()
        .schemas()
        .iter()
        .filter(|s| {
            s.action.name == "release"
                && !s.post.iter().any(|p| p.to_string().contains("red"))
                && !s.pre.is_empty()
        })
        .map(|s| s.id)
        .collect();
    assert_eq!(release_into_hole.len(), 1, "{release_into_hole:?}");
    match agent.plan(&ws, &|s| reader.holds_in(s)) {
        Err(NoPlan::Unreachable {
            predicting,
            explored,
        }) => {
            assert_eq!(predicting, release_into_hole);
            // The 25 cells the bootstrap reaches predict the hand at (the bootstrap grasp
            // and release predict nothing, and no learned schema applies to the moved cube).
            assert_eq!(explored, 25);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn generalised_schemas_take_the_cube_from_where_it_never_was_on_the_first_try() {
    // scenarios/goals/transfer.dps: play with the cube at (1, 3), then at (4, 4); the reach and
    // grasp generalise over the cube's cell. The fetch stage puts it at (0, 3).
    // Play under the default `ties: action` also learns an empty grasp at the hole while the
    // cube lay at (1, 3), and a carrying reach whose focused preconditions do not ask for the
    // cube. Read as whole states, their postconditions predicted "grasp at the hole: the cube
    // is at (1, 3)", then "reach: the cube is at the hole", and the fetch stage kept trying that
    // plan until its limit. A plan now expects a focused schema to change only what it is
    // about, and the carrying reach only where the cube is felt in the hand.
    let scenario = dps::model::load(std::path::Path::new("scenarios/goals/transfer.dps"))
        .unwrap_or_else(|d| panic!("{d}"));
    let options = RunOptions::default();
    let (agent, records) =
        dps::experiment::sim::simulate(&scenario, scenario.agent.clone(), None, 1, &options)
            .unwrap_or_else(|e| panic!("{e}"));
    let fetch: Vec<&dps::experiment::trace::StepRecord> = records
        .iter()
        .filter_map(|r| match r {
            dps::experiment::trace::Record::Step(s) if s.stage == "fetch" => Some(s),
            _ => None,
        })
        .collect();
    let actions: Vec<&str> = fetch.iter().map(|s| s.actions[0].as_str()).collect();
    assert_eq!(actions, ["reach 0 3", "grasp", "reach 3 1", "release"]);
    assert!(fetch.iter().all(|s| s.success && s.mode == "plan"));
    // The first two are generalised schemas: nothing concrete was ever learned at (0, 3).
    let generalised = |id: &str| {
        agent
            .memory()
            .schemas()
            .iter()
            .find(|s| s.id.to_string() == id)
            .is_some_and(|s| s.generalised)
    };
    assert!(generalised(&fetch[0].id), "{}", fetch[0].id);
    assert!(generalised(&fetch[1].id), "{}", fetch[1].id);
    assert!(!generalised(&fetch[2].id));
}

#[test]
fn an_interrupt_ends_a_plan_before_the_agent_acts() {
    // A goal stage's search looks at the run's stop flag as it settles states. Here the flag
    // is set while the search runs (by the goal test of its first state): the step ends with
    // an error and nothing is done in the world; without the flag the same step acts.
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let (mut scenario, mut world, agent) = exp2_after_play();
    let reader = goal_reader(&world, "gone(cube)", &mut scenario);
    let before = world.state();
    let stop = Arc::new(AtomicBool::new(false));
    let mut pursuit = dps::agent::plan::Pursuit::stoppable(stop.clone());
    let goal = |ws: &[Observation]| {
        stop.store(true, Ordering::SeqCst);
        reader.holds_in(ws)
    };
    let mut a = agent.clone();
    let step = a.step_towards(&mut world, &goal, &mut pursuit);
    assert!(step.is_err(), "{step:?}");
    assert_eq!(world.state(), before, "nothing was done");
    assert_eq!(a.memory().schemas().len(), agent.memory().schemas().len());
    // The same step, never interrupted, acts.
    let mut b = agent.clone();
    let mut calm = dps::agent::plan::Pursuit::default();
    let step = b
        .step_towards(
            &mut world,
            &|ws: &[Observation]| reader.holds_in(ws),
            &mut calm,
        )
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(step.actions[0].to_string(), "reach 1 3");
}
