//! Figure 8 (Experiment 1B, CONTRACT.md) on the mock grid body: press and squish produce the
//! same outcome, so only the schema term (ω4 λ) separates them; the higher ω4, the more often
//! the agent switches between the two actions in 10 executions.

mod common;

use dps::agent::Agent;
use dps::agent::config::ExcitationModel;
use dps::body::Body;

fn actions(model: ExcitationModel, w4: f64) -> Vec<String> {
    let (mut g, mut cfg) = common::exp1b(w4);
    cfg.set_excitation(model);
    let mut agent = Agent::new(cfg, g.spec().clone());
    (0..10)
        .map(|_| agent.step(&mut g).unwrap().actions[0].to_string())
        .collect()
}

fn switches(a: &[String]) -> usize {
    a.windows(2).filter(|w| w[0] != w[1]).count()
}

fn sweep(model: ExcitationModel) -> Vec<usize> {
    (1..=9)
        .map(|k| {
            let a = actions(model, f64::from(k) / 10.0);
            println!("{model:?} w4=0.{k} switches={} {:?}", switches(&a), a);
            switches(&a)
        })
        .collect()
}

#[test]
fn switches_grow_with_schema_weight() {
    for model in [ExcitationModel::Paper, ExcitationModel::Authors] {
        let s = sweep(model);
        assert!(s.windows(2).all(|w| w[0] <= w[1]), "{model:?}: {s:?}");
        assert_eq!(
            s[0], 0,
            "{model:?}: at ω4 = 0.1 the agent keeps to one action"
        );
        assert!(
            s[8] >= 7,
            "{model:?}: at ω4 = 0.9 it switches nearly every time: {s:?}"
        );
        // Measured (docs/model.md, Figure 8): a threshold between 0.4 and 0.5.
        assert_eq!(s, [0, 0, 0, 0, 7, 7, 7, 7, 7], "{model:?}");
    }
}

#[test]
fn only_the_schema_term_separates_the_actions_once_both_are_learned() {
    let (mut g, cfg) = common::exp1b(0.9);
    let mut agent = Agent::new(cfg, g.spec().clone());
    for _ in 0..4 {
        agent.step(&mut g).unwrap();
    }
    let st = agent.step(&mut g).unwrap();
    let press = st
        .candidates
        .iter()
        .find(|c| c.actions == ["press"])
        .unwrap();
    let squish = st
        .candidates
        .iter()
        .find(|c| c.actions == ["squish"])
        .unwrap();
    assert_eq!(press.similarity, squish.similarity);
    assert_eq!(press.novelty, squish.novelty);
    assert_eq!(press.habituation, squish.habituation);
    assert_ne!(press.lambda, squish.lambda);
}

#[test]
fn order_of_the_two_actions_does_not_matter() {
    // With squish declared first the same threshold comes out.
    for k in 1..=9 {
        let w4 = f64::from(k) / 10.0;
        let (mut g, mut cfg) = common::exp1b(w4);
        cfg.bootstrap.reverse();
        let mut agent = Agent::new(cfg, g.spec().clone());
        let a: Vec<String> = (0..10)
            .map(|_| agent.step(&mut g).unwrap().actions[0].to_string())
            .collect();
        let expect = if k <= 4 { 0 } else { 7 };
        assert_eq!(switches(&a), expect, "ω4 {w4}: {a:?}");
    }
}
