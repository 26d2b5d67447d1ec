//! One test per reading of the paper in docs/model.md that the other suites do not cover, on
//! the mock grid body.

mod common;

use dps::agent::{Agent, Memory, Mode, StepKind};
use dps::body::Body;

fn exp2_agent() -> (common::Grid, Agent) {
    let (g, cfg) = common::exp2();
    let a = Agent::new(cfg, g.spec().clone());
    (g, a)
}

#[test]
fn empty_post_succeeds() {
    // The bootstrap grasp predicts nothing, so it cannot fail.
    let (mut g, cfg) = common::exp2();
    let cfg = dps::agent::AgentConfig {
        bootstrap: vec![common::plain("grasp")],
        ..cfg
    };
    let mut a = Agent::new(cfg, g.spec().clone());
    let st = a.step(&mut g).unwrap();
    assert_eq!(st.actions[0].to_string(), "grasp");
    assert!(st.success);
    // It changed the grip, which it did not predict: a schema records that.
    assert_eq!(st.learned.len(), 1);
}

#[test]
fn learning_needs_a_change_and_is_stored_once() {
    let (mut g, mut a) = exp2_agent();
    // reach 1 3: the hand moves as predicted, but touch appears: learned.
    let first = a.step(&mut g).unwrap();
    assert_eq!(first.actions[0].to_string(), "reach 1 3");
    assert_eq!(first.learned, ["s27"]);
    let s = &a.memory().schemas()[27];
    assert_eq!(s.action.to_string(), "reach 1 3");
    // Preconditions: the world before without the hand position the reach sets; grip stays.
    let pre: Vec<String> = s.pre.iter().map(|p| p.to_string()).collect();
    assert!(
        pre.contains(&"proprioception { grip: 0.0 }".to_string()),
        "{pre:?}"
    );
    assert!(!pre.iter().any(|p| p.contains("x: 0")), "{pre:?}");
    // Postconditions: the whole world after.
    assert_eq!(s.post.len(), 4);
    // The same experience again is not stored again.
    let n = a.memory().schemas().len();
    let mut g2 = g0_like();
    let mut b = a.clone();
    let again = b.step(&mut g2).unwrap();
    if again.actions[0].to_string() == "reach 1 3" {
        assert!(again.learned.is_empty());
        assert_eq!(b.memory().schemas().len(), n);
    }
}

fn g0_like() -> common::Grid {
    common::exp2().0
}

#[test]
fn nothing_changes_nothing_learned() {
    // Holding the cube, grasp again: grip stays 1, the world is the same, nothing is learned.
    let (mut g, cfg) = common::exp2();
    let cfg = dps::agent::AgentConfig {
        bootstrap: vec![common::plain("grasp")],
        ..cfg
    };
    g.hand = (1, 3);
    g.act(&dps::body::ActionCall::new("grasp", vec![])).unwrap();
    let mut a = Agent::new(cfg, g.spec().clone());
    let st = a.step(&mut g).unwrap();
    assert_eq!(st.actions[0].to_string(), "grasp");
    assert!(st.learned.is_empty());
}

#[test]
fn empty_cells_are_not_candidates() {
    let (mut g, mut a) = exp2_agent();
    let st = a.step(&mut g).unwrap();
    // Only the reaches aimed at the cube and the hole compete (paper model).
    let acts: Vec<&str> = st
        .candidates
        .iter()
        .map(|c| c.actions[0].as_str())
        .collect();
    assert_eq!(acts, ["reach 1 3", "reach 3 1"]);
}

#[test]
fn no_op_schemas_are_not_candidates() {
    let (mut g, mut a) = exp2_agent();
    a.step(&mut g).unwrap(); // the hand is now at the cube
    let st = a.step(&mut g).unwrap();
    assert!(
        !st.candidates.iter().any(|c| c.actions == ["reach 1 3"]),
        "reaching where the hand already is predicts no change"
    );
}

#[test]
fn chain_becomes_motor_program_after_four_successes() {
    // The Exp. 2 play runs reach → grasp as a reflex four times, then as a motor program.
    let (mut g, mut a) = exp2_agent();
    let mut modes = Vec::new();
    while g.present("cube") && modes.len() < 100 {
        let st = a.step(&mut g).unwrap();
        if st.kind == StepKind::Chain
            && st.actions.iter().map(|x| x.to_string()).collect::<Vec<_>>()
                == ["reach 1 3", "grasp"]
        {
            modes.push(st.mode);
        }
    }
    assert!(modes.len() >= 5, "{modes:?}");
    assert_eq!(
        &modes[..5],
        &[
            Mode::Reflex,
            Mode::Reflex,
            Mode::Reflex,
            Mode::Reflex,
            Mode::Motor
        ]
    );
    let c = a
        .graph()
        .chains
        .into_iter()
        .find(|c| c.members.len() == 2 && c.motor_program);
    assert!(c.is_some());
}

/// The grid, with the cube moved away right after the first action it is sent.
struct Sabotage(common::Grid);
impl Body for Sabotage {
    fn spec(&self) -> &dps::body::BodySpec {
        self.0.spec()
    }
    fn perceive(&mut self) -> Result<Vec<dps::body::Observation>, dps::body::BodyError> {
        self.0.perceive()
    }
    fn act(
        &mut self,
        c: &dps::body::ActionCall,
    ) -> Result<dps::body::Performed, dps::body::BodyError> {
        let r = self.0.act(c);
        let cube = &mut self.0.objects[0];
        cube.x = 4;
        cube.y = 4;
        r
    }
}

#[test]
fn a_failing_reflex_stops_and_sits_out_the_next_step() {
    // Play, reset, and exploit in a world that moves the cube as soon as the agent acts: the
    // 4-chain's first reach finds no cube, the reflex stops there.
    let (g0, cfg) = common::exp2();
    let mut g = g0.clone();
    let mut a = Agent::new(cfg, g.spec().clone());
    while g.present("cube") {
        a.step(&mut g).unwrap();
    }
    let mut body = Sabotage(g0.clone());
    let st = a.step(&mut body).unwrap();
    assert_eq!(st.kind, StepKind::Chain);
    assert_eq!(st.mode, Mode::Reflex);
    assert!(!st.success);
    assert_eq!(st.actions.len(), 1, "stopped after the first mismatch");
    assert!(
        !st.learned.is_empty(),
        "the surprise is recorded as a schema"
    );
    let failed = st.id.clone();
    // The world is back to normal: the failed chain is not a candidate in the next step.
    let mut g = g0.clone();
    let next = a.step(&mut g).unwrap();
    assert!(!next.candidates.iter().any(|c| c.id == failed));
}

#[test]
fn body_error_mid_chain_keeps_memory_consistent() {
    // Run the Exp. 2 play, reset, and fail the body on the second action of the exploit chain.
    let (g0, cfg) = common::exp2();
    let mut g = g0.clone();
    let mut a = Agent::new(cfg, g.spec().clone());
    while g.present("cube") {
        a.step(&mut g).unwrap();
    }
    let mut g = g0.clone();
    g.fail_on_act = Some(2);
    let time = a.memory().time();
    let total = |a: &Agent| -> (u32, u32) {
        a.memory()
            .chains()
            .iter()
            .fold((0, 0), |(x, y), c| (x + c.activations, y + c.successes))
    };
    let runs = |a: &Agent| -> u32 { a.memory().schemas().iter().map(|s| s.activations).sum() };
    let (acts, succ) = total(&a);
    let schema_runs = runs(&a);
    let err = a.step(&mut g).unwrap_err();
    assert!(err.message.contains("lost"));
    // The clock advanced, the chain counts one activation and no success, the first schema ran.
    assert_eq!(a.memory().time(), time + 1);
    assert_eq!(total(&a), (acts + 1, succ));
    assert_eq!(runs(&a), schema_runs + 1);
    // The memory still serialises and resumes.
    let json = serde_json::to_string(a.memory()).unwrap();
    let back: Memory = serde_json::from_str(&json).unwrap();
    assert_eq!(back.schemas().len(), a.memory().schemas().len());
}

#[test]
fn memory_round_trips_and_resumes_identically() {
    let (g0, cfg) = common::exp2();
    let mut g = g0.clone();
    let mut a = Agent::new(cfg.clone(), g.spec().clone());
    for _ in 0..12 {
        a.step(&mut g).unwrap();
    }
    let json = serde_json::to_string(a.memory()).unwrap();
    let mem: Memory = serde_json::from_str(&json).unwrap();
    let mut b = Agent::with_memory(cfg, g.spec().clone(), mem);
    assert_eq!(serde_json::to_string(b.memory()).unwrap(), json);
    let mut g2 = g.clone();
    for _ in 0..20 {
        let x = a.step(&mut g).unwrap();
        let y = b.step(&mut g2).unwrap();
        assert_eq!(
            serde_json::to_string(&x).unwrap(),
            serde_json::to_string(&y).unwrap()
        );
    }
    assert_eq!(a.graph(), b.graph());
}

#[test]
fn runs_are_deterministic() {
    let run = || {
        let (mut g, mut a) = exp2_agent();
        (0..30)
            .map(|_| serde_json::to_string(&a.step(&mut g).unwrap()).unwrap())
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn a_hand_edited_memory_cannot_break_ids() {
    let (mut g, mut a) = exp2_agent();
    for _ in 0..12 {
        a.step(&mut g).unwrap();
    }
    let mut v: serde_json::Value = serde_json::to_value(a.memory()).unwrap();
    v["schemas"][3]["id"] = serde_json::json!(999);
    v["chains"].as_array_mut().unwrap().push(serde_json::json!({
        "id": 0, "members": [1, 99999], "activations": 0, "successes": 0, "last_run": 0, "motor": false
    }));
    let mem: Memory = serde_json::from_value(v).unwrap();
    assert_eq!(mem.schemas()[3].id.to_string(), "s3");
    assert_eq!(mem.chains().len(), a.memory().chains().len());
    let (_, cfg) = common::exp2();
    let mut b = Agent::with_memory(cfg, g.spec().clone(), mem);
    b.step(&mut g).unwrap();
}

#[test]
fn changed_conditions_keep_what_the_action_moved() {
    // Holding the cube at (1, 3), reach 3 1 carries it to the hole. With `focus` the learned
    // carrying reach's preconditions are the hand and the hole (what it is aimed at); with
    // `changed` they also hold the cube as it was in the hand, since the reach moved it.
    use dps::agent::config::{AgentConfig, Conditions};
    for (conditions, keeps_cube) in [(Conditions::Focus, false), (Conditions::Changed, true)] {
        let (mut g, cfg) = common::exp2();
        g.hand = (1, 3);
        g.act(&dps::body::ActionCall::new("grasp", vec![])).unwrap();
        let reach = common::reach_to(3, 1);
        let mut cfg = AgentConfig {
            bootstrap: vec![reach],
            ..cfg
        };
        cfg.readings.conditions = conditions;
        let mut a = Agent::new(cfg, g.spec().clone());
        let st = a.step(&mut g).unwrap();
        assert_eq!(st.actions[0].to_string(), "reach 3 1");
        let id: usize = st.learned[0].trim_start_matches('s').parse().unwrap();
        let pre: Vec<String> = a.memory().schemas()[id]
            .pre
            .iter()
            .map(|p| p.to_string())
            .collect();
        assert!(pre.iter().any(|p| p.contains("green")), "{pre:?}");
        assert_eq!(
            pre.iter().any(|p| p.contains("red")),
            keeps_cube,
            "{conditions:?}: {pre:?}"
        );
    }
}

#[test]
fn effects_success_ignores_a_bystander_that_moved() {
    // Reach 1 3 touches the cube; the learned schema's postconditions are the whole world after
    // it, the ball at (4, 4) included. The ball is then moved and the hand put back: run
    // again, the reach does what it did (the hand at the cube), so with `success: effects` it
    // succeeds; with `post` the moved ball makes it fail.
    use dps::agent::config::{AgentConfig, Conditions, Success};
    for (success, expect) in [(Success::Post, false), (Success::Effects, true)] {
        let (mut g, cfg) = common::exp2();
        g.objects
            .push(common::obj("ball", "blue", "ball", "soft", true, 4, 4));
        let reach = common::reach_to(1, 3);
        let mut cfg = AgentConfig {
            bootstrap: vec![reach],
            ..cfg
        };
        cfg.readings.conditions = Conditions::Focus;
        cfg.readings.success = success;
        let mut a = Agent::new(cfg, g.spec().clone());
        let first = a.step(&mut g).unwrap();
        assert_eq!(first.actions[0].to_string(), "reach 1 3");
        assert_eq!(first.learned.len(), 1, "{:?}", first.learned);
        g.hand = (0, 0);
        let ball = g.objects.iter_mut().find(|o| o.name == "ball").unwrap();
        ball.x = 0;
        let again = a.step(&mut g).unwrap();
        assert_eq!(
            again.id, first.learned[0],
            "the learned reach speaks for reach 1 3"
        );
        assert_eq!(again.success, expect, "{success:?}");
    }
}

#[test]
fn predicted_bootstrap_links_start_a_chain_from_the_reset_world() {
    // Reach 1 3 (a bootstrap schema: it predicts only the hand at 1, 3), then grasp the cube:
    // a learned grasp whose preconditions are the cube and the open hand at 1, 3. After the
    // hand is put back open and empty at 0, 0, `bootstrap_links: predicted` writes the reach's
    // prediction over the present world, where the learned grasp applies, so the chain
    // reach 1 3 → grasp (the bootstrap reach first) is a candidate; by the graph alone
    // (`graph`) there is no such chain (the learned reach starts one either way).
    use dps::agent::config::{AgentConfig, BootstrapLinks, Conditions, Links};
    for (links, expect) in [
        (BootstrapLinks::Graph, false),
        (BootstrapLinks::Predicted, true),
    ] {
        let (mut g, cfg) = common::exp2();
        let reach = common::reach_to(1, 3);
        let mut cfg = AgentConfig {
            bootstrap: vec![reach, common::plain("grasp")],
            ..cfg
        };
        cfg.readings.conditions = Conditions::Focus;
        cfg.readings.links = Links::Enable;
        cfg.readings.bootstrap_links = links;
        let mut a = Agent::new(cfg, g.spec().clone());
        let first = a.step(&mut g).unwrap();
        assert_eq!(first.actions[0].to_string(), "reach 1 3");
        let second = a.step(&mut g).unwrap();
        assert_eq!(second.actions[0].to_string(), "grasp");
        assert!(second.success, "the cube is in the hand");
        assert_eq!(second.learned.len(), 1, "{:?}", second.learned);
        g.reset_hand((0, 0));
        let grasp = dps::agent::schema::SchemaId(second.learned[0][1..].parse().unwrap());
        let third = a.step(&mut g).unwrap();
        // The chains from the bootstrap reach (s0) to the learned grasp.
        let from_bootstrap: Vec<_> = third
            .candidates
            .iter()
            .filter(|c| c.kind == dps::agent::StepKind::Chain)
            .filter(|c| {
                let id = dps::agent::schema::ChainId(c.id[1..].parse().unwrap());
                a.memory().chain(id).members[..] == [dps::agent::schema::SchemaId(0), grasp]
            })
            .collect();
        assert_eq!(
            !from_bootstrap.is_empty(),
            expect,
            "{links:?}: {:?}",
            third.candidates
        );
        if expect {
            assert_eq!(from_bootstrap[0].actions, ["reach 1 3", "grasp"]);
        }
    }
}

#[test]
fn effects_post_counts_a_bystander_as_no_failure_but_as_news() {
    // As `effects_success_ignores_a_bystander_that_moved`: the learned reach 1 3 runs again
    // after the ball it remembers at (4, 4) was moved to (0, 4). `effects` and `effects_post`
    // both count it a success (the hand is at the cube, as before); `effects` learns nothing
    // from it, `effects_post` learns the world as it now is (its postconditions did not hold),
    // as `post` does from its failure.
    use dps::agent::config::{AgentConfig, Conditions, Success};
    for (success, ok, learns) in [
        (Success::Post, false, true),
        (Success::Effects, true, false),
        (Success::EffectsPost, true, true),
    ] {
        let (mut g, cfg) = common::exp2();
        g.objects
            .push(common::obj("ball", "blue", "ball", "soft", true, 4, 4));
        let mut cfg = AgentConfig {
            bootstrap: vec![common::reach_to(1, 3)],
            ..cfg
        };
        cfg.readings.conditions = Conditions::Focus;
        cfg.readings.success = success;
        let mut a = Agent::new(cfg, g.spec().clone());
        let first = a.step(&mut g).unwrap();
        assert_eq!(first.learned.len(), 1, "{:?}", first.learned);
        g.hand = (0, 0);
        let ball = g.objects.iter_mut().find(|o| o.name == "ball").unwrap();
        ball.x = 0;
        let again = a.step(&mut g).unwrap();
        assert_eq!(again.id, first.learned[0]);
        assert_eq!(again.success, ok, "{success:?}");
        assert_eq!(
            !again.learned.is_empty(),
            learns,
            "{success:?}: {:?}",
            again.learned
        );
        let learned = &a.memory().schemas()[a.memory().schemas().len() - 1];
        if learns {
            // What it learned remembers the ball where it is now.
            let post: Vec<String> = learned.post.iter().map(|p| p.to_string()).collect();
            assert!(
                post.iter()
                    .any(|p| p.contains("blue") && p.contains("x: 0")),
                "{post:?}"
            );
        }
    }
}

#[test]
fn part_recency_makes_a_regrouping_of_a_run_chain_as_recent_as_that_run() {
    // Play Experiment 2 under the default preset for 300 steps (on after the cube is gone).
    // Whenever a chain ran to its end at step t,
    // a never-run chain in step t + 1 whose actions ran one after another in it has
    // `recency: part`'s T_last = t, so its λ term is eq. 7's e^(−1.1 t / (t + 1)) times what it
    // is under `recency: eq7` (T_last = 0): the same chain, in the same memory and world.
    use dps::agent::config::{ExcitationModel, Recency};
    let (mut g, mut cfg) = common::exp2();
    cfg.set_excitation(ExcitationModel::Play);
    assert_eq!(cfg.readings.recency, Recency::Part);
    let mut eq7 = cfg.clone();
    eq7.readings.recency = Recency::Eq7;
    let mut a = Agent::new(cfg, g.spec().clone());
    let mut ran: Vec<String> = Vec::new();
    let mut last: Option<(u64, Vec<String>)> = None;
    let mut compared = 0;
    for _ in 0..300 {
        let mut b = Agent::with_memory(eq7.clone(), g.spec().clone(), a.memory().clone());
        let mut g2 = g.clone();
        let st = a.step(&mut g).unwrap();
        if let Some((t, actions)) = last.take() {
            let plain = b.step(&mut g2).unwrap();
            let factor = (-1.1 * t as f64 / (t + 1) as f64).exp();
            let stretch = |c: &[String]| c.len() >= 2 && actions.windows(c.len()).any(|w| w == c);
            for c in st.candidates.iter().filter(|c| {
                c.kind == StepKind::Chain && !ran.contains(&c.id) && stretch(&c.actions)
            }) {
                let same = plain
                    .candidates
                    .iter()
                    .find(|d| d.id == c.id)
                    .expect("the same chain is a candidate under eq7");
                assert!(
                    (c.lambda - factor * same.lambda).abs() < 1e-9,
                    "{}: {} vs {factor} × {}",
                    c.id,
                    c.lambda,
                    same.lambda
                );
                compared += usize::from(same.lambda > 0.0);
            }
        }
        if st.kind == StepKind::Chain {
            ran.push(st.id.clone());
            if st.members.iter().all(|m| m.ran) {
                last = Some((st.time, st.actions.iter().map(|x| x.to_string()).collect()));
            }
        }
    }
    assert!(
        compared > 0,
        "no never-run stretch of a run chain was a candidate"
    );
}
