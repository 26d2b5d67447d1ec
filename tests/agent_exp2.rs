//! Experiment 2 end to end on the mock grid body (CONTRACT.md).

mod common;

use dps::agent::Agent;
use dps::body::Body;

#[test]
fn exp2_trace() {
    let (mut g, cfg) = common::exp2();
    let mut agent = Agent::new(cfg, g.spec().clone());
    for _ in 0..60 {
        let st = agent.step(&mut g).unwrap();
        let top: Vec<String> = st
            .candidates
            .iter()
            .take(4)
            .map(|c| {
                format!(
                    "{}:{}={:.3}[s{:.2} n{:.2} h{:.2} l{:.2}]",
                    c.id,
                    c.actions.join(">"),
                    c.excitation,
                    c.similarity,
                    c.novelty,
                    c.habituation,
                    c.lambda
                )
            })
            .collect();
        println!(
            "{} {} {:?} {:?} ok={} learned={:?} | {}",
            st.time,
            st.id,
            st.mode,
            st.actions.iter().map(|a| a.to_string()).collect::<Vec<_>>(),
            st.success,
            st.learned,
            top.join("  ")
        );
        if !g.present("cube") {
            println!("cube gone at {}", st.time);
            break;
        }
    }
}

#[test]
fn exp2_exploit_first_step_is_the_four_chain() {
    let (mut g, cfg) = common::exp2();
    let fresh = g.clone();
    let mut agent = Agent::new(cfg, g.spec().clone());
    let mut dropped = None;
    for t in 1..=100 {
        agent.step(&mut g).unwrap();
        if !g.present("cube") {
            dropped = Some(t);
            break;
        }
    }
    assert!(dropped.is_some(), "the cube never reached the hole in play");
    let mut g = fresh;
    let st = agent.step(&mut g).unwrap();
    for c in st.candidates.iter().take(8) {
        println!("{} {:?} {:.3}", c.id, c.actions, c.excitation);
    }
    let acts: Vec<String> = st.actions.iter().map(|a| a.to_string()).collect();
    assert_eq!(st.mode, dps::agent::Mode::Reflex);
    assert_eq!(acts, ["reach 1 3", "grasp", "reach 3 1", "release"]);
    assert!(st.success);
    assert!(!g.present("cube"));
}
