//! Table 2 (Experiment 1A, CONTRACT.md) on the mock grid body: after four familiarisation
//! reaches to a red cube, the first reach of stage `test` goes to the novel object below the
//! flip and to the familiar one from the flip on.

mod common;

use dps::agent::config::ExcitationModel;
use dps::agent::{Agent, Step};
use dps::body::Body;

/// The novel objects of section 2.6 (name, colour, shape, feel).
const NOVEL: [(&str, &str, &str, &str); 4] = [
    ("identical", "red", "cube", "hard"),
    ("blue cube", "blue", "cube", "hard"),
    ("red ball", "red", "ball", "soft"),
    ("blue ball", "blue", "ball", "soft"),
];

/// Familiarise (4 reaches, hand reset after each), add the novel object at (3, 1), and return
/// the agent's first step of stage `test` and the familiarisation actions.
fn first_test_step(model: ExcitationModel, w1: f64, novel: usize) -> (Step, Vec<String>) {
    first_test_step_in(model, w1, novel, false)
}

fn first_test_step_in(
    model: ExcitationModel,
    w1: f64,
    novel: usize,
    y_major: bool,
) -> (Step, Vec<String>) {
    let (mut g, mut cfg) = common::exp1a(w1);
    cfg.set_excitation(model);
    if y_major {
        cfg.bootstrap
            .sort_by_key(|b| (b.action.args[1].clone(), b.action.args[0].clone()));
    }
    let mut agent = Agent::new(cfg, g.spec().clone());
    let mut fam = Vec::new();
    for _ in 0..4 {
        let st = agent.step(&mut g).unwrap();
        fam.push(st.actions[0].to_string());
        g.reset_hand((0, 0));
    }
    let (_, c, s, f) = NOVEL[novel];
    g.add(common::obj("novel", c, s, f, true, 3, 1));
    (agent.step(&mut g).unwrap(), fam)
}

/// The first ω1 in 0.5..=0.9 at which the familiar object is reached, checking that every
/// lower weight reaches the novel one and every higher the familiar one.
fn flip(model: ExcitationModel, novel: usize) -> Option<f64> {
    let mut flip = None;
    for k in 5..=9 {
        let w1 = f64::from(k) / 10.0;
        let (st, fam) = first_test_step(model, w1, novel);
        assert_eq!(fam, ["reach 1 3"; 4], "familiarisation must reach the cube");
        let target = st.actions[0].to_string();
        match (target.as_str(), flip) {
            ("reach 1 3", None) => flip = Some(w1),
            ("reach 1 3", Some(_)) => {}
            ("reach 3 1", None) => {}
            (t, f) => panic!(
                "{model:?} {} at {w1}: `{t}` after flip {f:?}",
                NOVEL[novel].0
            ),
        }
    }
    flip
}

#[test]
fn authors_model_gives_table_2_exactly() {
    let got: Vec<Option<f64>> = (0..4).map(|n| flip(ExcitationModel::Authors, n)).collect();
    assert_eq!(got, [Some(0.6), Some(0.8), Some(0.8), Some(0.9)]);
}

#[test]
fn paper_model_flips_rise_with_differing_properties() {
    let got: Vec<f64> = (0..4)
        .map(|n| flip(ExcitationModel::Paper, n).expect("familiar at 0.9"))
        .collect();
    // Novel at 0.5, familiar at 0.9 for all four, and never earlier for a less similar object.
    for f in &got {
        assert!(*f > 0.5 && *f <= 0.9, "{got:?}");
    }
    assert!(got[0] <= got[1] && got[0] <= got[2] && got[1] <= got[3] && got[2] <= got[3]);
    assert!(got[0] < got[3], "{got:?}");
    assert_eq!(got, [0.7, 0.8, 0.8, 0.8], "measured flips changed");
}

#[test]
fn authors_identity_ignores_location_paper_does_not() {
    // An identical cube elsewhere shares the familiar cube's novelty under `authors` (identity
    // without coordinates); under `paper` its new x and y values are novel features.
    let (a, _) = first_test_step(ExcitationModel::Authors, 0.5, 0);
    let (p, _) = first_test_step(ExcitationModel::Paper, 0.5, 0);
    let novel_a = a
        .candidates
        .iter()
        .find(|c| c.actions == ["reach 3 1"])
        .unwrap();
    let fam_a = a
        .candidates
        .iter()
        .find(|c| c.actions == ["reach 1 3"])
        .unwrap();
    // Both authors candidates average the same two objects, so identical novelty shows equal.
    assert!((novel_a.novelty - fam_a.novelty).abs() < 1e-12);
    let novel_p = p
        .candidates
        .iter()
        .find(|c| c.actions == ["reach 3 1"])
        .unwrap();
    let fam_p = p
        .candidates
        .iter()
        .find(|c| c.actions == ["reach 1 3"] && c.similarity == 1.0)
        .unwrap();
    assert!(
        novel_p.novelty > fam_p.novelty + 0.3,
        "{novel_p:?} {fam_p:?}"
    );
}

#[test]
fn flips_do_not_depend_on_bootstrap_order() {
    for model in [ExcitationModel::Paper, ExcitationModel::Authors] {
        for (n, novel) in NOVEL.iter().enumerate() {
            for k in 5..=9 {
                let w1 = f64::from(k) / 10.0;
                let a = first_test_step_in(model, w1, n, false).0.actions[0].to_string();
                let b = first_test_step_in(model, w1, n, true).0.actions[0].to_string();
                assert_eq!(a, b, "{model:?} {} at {w1}", novel.0);
            }
        }
    }
}
