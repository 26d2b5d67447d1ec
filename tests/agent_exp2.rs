//! Experiment 2 (sim) end to end on the mock grid body (CONTRACT.md): free play until the cube
//! is in the hole, a world reset with memory kept, and the exploit stage whose first execution
//! is the 4-schema chain reach → grasp → reach → release, run as a chain reflex.

mod common;

use dps::agent::config::{AgentConfig, ExcitationModel};
use dps::agent::{Agent, Mode, Step, StepKind};
use dps::body::Body;

/// The bootstrap reaches in y-major order (the checker may expand cells either way).
fn y_major(cfg: &mut AgentConfig) {
    let mut boot: Vec<_> = cfg
        .bootstrap
        .iter()
        .filter(|b| b.action.name == "reach")
        .cloned()
        .collect();
    boot.sort_by_key(|b| (b.action.args[1].clone(), b.action.args[0].clone()));
    boot.extend(
        cfg.bootstrap
            .iter()
            .filter(|b| b.action.name != "reach")
            .cloned(),
    );
    cfg.bootstrap = boot;
}

struct Run {
    play: Vec<Step>,
    exploit: Step,
    agent: Agent,
}

fn run(model: ExcitationModel, ymaj: bool) -> Run {
    let (mut g, mut cfg) = common::exp2();
    cfg.set_excitation(model);
    if ymaj {
        y_major(&mut cfg);
    }
    let fresh = g.clone();
    let mut agent = Agent::new(cfg, g.spec().clone());
    let mut play = Vec::new();
    while play.len() < 100 && g.present("cube") {
        play.push(agent.step(&mut g).unwrap());
    }
    assert!(
        !g.present("cube"),
        "the cube never reached the hole in 100 executions"
    );
    let mut g = fresh;
    let exploit = agent.step(&mut g).unwrap();
    assert!(
        !g.present("cube"),
        "the exploit step left the cube out of the hole"
    );
    Run {
        play,
        exploit,
        agent,
    }
}

fn acts(st: &Step) -> Vec<String> {
    st.actions.iter().map(|a| a.to_string()).collect()
}

fn check_exploit(r: &Run) {
    assert_eq!(r.exploit.kind, StepKind::Chain);
    assert_eq!(r.exploit.mode, Mode::Reflex);
    assert_eq!(
        acts(&r.exploit),
        ["reach 1 3", "grasp", "reach 3 1", "release"]
    );
    assert!(r.exploit.success);
    // It won because it is new and changes the most: other saturated chains tie, and the
    // longest wins; every schema is below it.
    let best_schema = r
        .exploit
        .candidates
        .iter()
        .filter(|c| c.kind == StepKind::Schema)
        .map(|c| c.excitation)
        .fold(f64::MIN, f64::max);
    assert!(r.exploit.excitation > best_schema);
}

#[test]
fn paper_model_plays_then_exploits_the_four_chain() {
    let r = run(ExcitationModel::Paper, false);
    let trace: Vec<String> = r
        .play
        .iter()
        .map(|s| format!("{}:{}", s.id, acts(s).join(">")))
        .collect();
    println!("play ({}): {}", r.play.len(), trace.join("  "));
    println!(
        "exploit: {} {:?} {:.3}",
        r.exploit.id,
        acts(&r.exploit),
        r.exploit.excitation
    );
    check_exploit(&r);
    // During play it discovered and ran the reach → grasp chain before dropping the cube.
    assert!(
        r.play
            .iter()
            .any(|s| s.kind == StepKind::Chain && acts(s) == ["reach 1 3", "grasp"])
    );
    // The drop: a release with the hand over the hole while holding the cube.
    let last = r.play.last().unwrap();
    assert_eq!(acts(last), ["release"]);
    assert_eq!(r.play.len(), 28, "measured play length changed");
}

#[test]
fn paper_model_is_independent_of_bootstrap_order() {
    let r = run(ExcitationModel::Paper, true);
    println!(
        "play ({}): {:?}",
        r.play.len(),
        r.play.iter().map(acts).collect::<Vec<_>>()
    );
    check_exploit(&r);
}

#[test]
fn learned_schemas_link_into_the_exploit_chain() {
    let r = run(ExcitationModel::Paper, false);
    let g = r.agent.graph();
    let chain = g.chains.iter().find(|c| c.id == r.exploit.id).unwrap();
    assert_eq!(chain.members.len(), 4);
    for w in chain.members.windows(2) {
        assert!(
            g.edges.iter().any(|e| e.from == w[0] && e.to == w[1]),
            "{w:?} not linked"
        );
    }
    // No member is a bootstrap schema: the chain is made of experience.
    for m in &chain.members {
        let n = g.nodes.iter().find(|n| &n.id == m).unwrap();
        assert!(!n.bootstrap, "{m} is a bootstrap schema");
    }
}
