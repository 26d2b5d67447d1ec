//! Generalisation: reaching a cube at different cells forms `reach $x $y` aimed at the cube
//! wherever it is, which then applies in new situations and keeps memory from growing.

mod common;

use dps::agent::Agent;
use dps::body::Body;

/// Episodes of the reach-only world with the red cube at a new cell each time; the agent takes
/// `steps` executions per episode, hand reset to (0, 0) in between.
fn episodes(cells: &[(i64, i64)], steps: usize) -> (Agent, Vec<Vec<dps::agent::Step>>) {
    let (mut g, cfg) = common::exp1a(0.5);
    let mut agent = Agent::new(cfg, g.spec().clone());
    let mut all = Vec::new();
    for &(x, y) in cells {
        g.objects[0].x = x;
        g.objects[0].y = y;
        g.reset_hand((0, 0));
        let mut ep = Vec::new();
        for _ in 0..steps {
            ep.push(agent.step(&mut g).unwrap());
            g.reset_hand((0, 0));
        }
        all.push(ep);
    }
    (agent, all)
}

#[test]
fn two_positions_make_a_generalised_reach() {
    let (agent, eps) = episodes(&[(1, 3), (4, 2)], 1);
    let g = agent.graph();
    let general: Vec<_> = g.nodes.iter().filter(|n| n.generalised).collect();
    assert_eq!(
        general.len(),
        1,
        "{:#?}",
        g.nodes.iter().filter(|n| !n.bootstrap).collect::<Vec<_>>()
    );
    assert_eq!(general[0].action, "reach $x $y");
    assert!(
        general[0]
            .pre
            .iter()
            .any(|p| p == "visual { colour: red, shape: cube, x: $x, y: $y }"),
        "{:?}",
        general[0].pre
    );
    assert!(general[0].post.iter().any(|p| p.contains("touch")));
    // Learned in the second episode, together with the concrete schema it came from.
    assert_eq!(eps[1][0].learned.len(), 2);
}

#[test]
fn the_generalised_reach_applies_at_a_new_cell() {
    let (agent, _) = episodes(&[(1, 3), (4, 2)], 1);
    let memory = agent.memory().clone();
    let gid = memory
        .schemas()
        .iter()
        .find(|s| s.generalised)
        .unwrap()
        .id
        .to_string();
    let (mut g, cfg) = common::exp1a(0.5);
    g.objects[0].x = 2;
    g.objects[0].y = 4;
    let mut agent = Agent::with_memory(cfg, g.spec().clone(), memory);
    let st = agent.step(&mut g).unwrap();
    let cand = st
        .candidates
        .iter()
        .find(|c| c.id == gid)
        .expect("generalised schema is a candidate");
    assert_eq!(cand.actions, ["reach 2 4"]);
    // Its prediction (cube, touch and hand at the new cell) is what the world does.
    if st.id == gid {
        assert!(st.success);
        assert!(
            st.learned.is_empty(),
            "a covered experience is not stored again"
        );
    }
}

#[test]
fn memory_stays_bounded_over_many_positions() {
    let cells: Vec<(i64, i64)> = (0..5)
        .flat_map(|x| (0..5).map(move |y| (x, y)))
        .filter(|&c| c != (0, 0))
        .collect();
    let (agent, _) = episodes(&cells, 2);
    let learned = agent
        .memory()
        .schemas()
        .iter()
        .filter(|s| !s.bootstrap)
        .count();
    println!("{} learned schemas over {} positions", learned, cells.len());
    // Without generalisation every position would add at least one concrete reach schema.
    assert!(
        learned <= 6,
        "{learned} schemas for {} positions",
        cells.len()
    );
}
