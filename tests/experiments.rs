//! The paper's results, from the shipped scenarios, through the same code `dps run` and
//! `dps sweep` use (Kumar et al. 2018, sections 2.6–2.10).

use dps::agent::config::{AgentConfig, ExcitationModel};
use dps::experiment::run::RunOptions;
use dps::experiment::sim::simulate;
use dps::experiment::trace::{EndReason, Record, StepRecord};
use dps::experiment::weights;
use dps::model::{self, Scenario};

fn scenario(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.dps", env!("CARGO_MANIFEST_DIR"));
    match model::load(std::path::Path::new(&path)) {
        Ok(s) => s,
        Err(d) => panic!("{name} does not check:\n{d}"),
    }
}

fn run(s: &Scenario, config: AgentConfig, seed: u64) -> Vec<Record> {
    let options = RunOptions {
        candidates: true,
        stop: None,
    };
    match simulate(s, config, None, seed, &options) {
        Ok((_, records)) => records,
        Err(e) => panic!("run failed: {e}"),
    }
}

fn steps<'a>(records: &'a [Record], stage: &str) -> Vec<&'a StepRecord> {
    records
        .iter()
        .filter_map(|r| match r {
            Record::Step(s) if s.stage == stage => Some(s),
            _ => None,
        })
        .collect()
}

fn stage_end(records: &[Record], stage: &str) -> (u32, EndReason) {
    records
        .iter()
        .find_map(|r| match r {
            Record::StageEnd(e) if e.stage == stage => Some((e.steps, e.reason)),
            _ => None,
        })
        .unwrap_or_else(|| panic!("stage {stage} did not end"))
}

// ---- Experiment 2 (sections 2.8, 2.9) ----------------------------------------------------

/// The scenario's agent under a preset.
fn preset(s: &Scenario, model: ExcitationModel) -> AgentConfig {
    let mut config = s.agent.clone();
    config.set_excitation(model);
    config
}

#[test]
fn experiment_2_drops_the_cube_in_play_and_exploits_the_four_schema_chain() {
    let s = scenario("experiment-2-sim");
    for seed in [0, 1, 7, 42, 1234] {
        let records = run(&s, preset(&s, ExcitationModel::Paper), seed);
        let (n, reason) = stage_end(&records, "play");
        assert_eq!(
            reason,
            EndReason::Condition,
            "seed {seed}: play never dropped the cube"
        );
        assert!(n <= 100, "seed {seed}");
        let exploit = steps(&records, "exploit");
        let first = exploit[0];
        assert_eq!(first.kind, "chain", "seed {seed}: {first:?}");
        assert_eq!(
            first.actions,
            ["reach 1 3", "grasp", "reach 3 1", "release"],
            "seed {seed}"
        );
        assert_eq!(first.mode, "reflex", "seed {seed}");
        assert!(first.success, "seed {seed}");
        assert!(
            !first.world.contains_key("cube"),
            "seed {seed}: the cube should be gone: {:?}",
            first.world
        );
        assert!(
            steps(&records, "play")
                .last()
                .is_some_and(|s| !s.world.contains_key("cube"))
        );
        assert_eq!(
            stage_end(&records, "exploit"),
            (1, EndReason::Condition),
            "seed {seed}"
        );
    }
}

#[test]
fn experiment_2_under_the_default_drops_the_cube_within_30_and_mostly_repeats_it() {
    // docs/experiments.md, "the default preset": every seed drops the cube within 30
    // executions; the exploit stage puts it in the hole again for most seeds (17 of 20), but its
    // first execution is the paper's 4-schema chain for only some of them.
    let s = scenario("experiment-2-sim");
    assert_eq!(s.agent.excitation, ExcitationModel::Play);
    let mut again = 0;
    for seed in 1..=20 {
        let records = run(&s, s.agent.clone(), seed);
        let (n, reason) = stage_end(&records, "play");
        assert_eq!(reason, EndReason::Condition, "seed {seed}");
        assert!(n <= 30, "seed {seed}: {n} executions");
        if stage_end(&records, "exploit").1 == EndReason::Condition {
            again += 1;
        }
    }
    assert!(again >= 15, "{again} of 20");
}

#[test]
fn experiment_2_is_deterministic() {
    let s = scenario("experiment-2-sim");
    let a = dps::experiment::trace::to_jsonl(&run(&s, s.agent.clone(), 3));
    let b = dps::experiment::trace::to_jsonl(&run(&s, s.agent.clone(), 3));
    assert_eq!(a, b);
}

// ---- Experiment 1A, Table 2 (sections 2.4, 2.6, 3.1) --------------------------------------

/// For ω1 = 0.5 … 0.9: does the first reach of stage `test` go to the familiar object?
fn table_2_row(name: &str, model: ExcitationModel) -> Vec<(f64, bool)> {
    let s = scenario(name);
    let (_, points) = weights::parse_axis("similarity=0.5:0.9:0.1").unwrap_or_default();
    points
        .into_iter()
        .map(|w1| {
            let mut config = s.agent.clone();
            config.set_excitation(model);
            weights::set(&mut config.weights, "similarity", w1).unwrap_or(());
            let records = run(&s, config, 0);
            let first = steps(&records, "test")[0];
            // The familiar red cube is at (1, 3), the novel object at (3, 1) (CONTRACT).
            let to_familiar = first.actions.first().is_some_and(|a| a == "reach 1 3");
            let to_novel = first.actions.first().is_some_and(|a| a == "reach 3 1");
            assert!(
                to_familiar || to_novel,
                "{name} ω1={w1}: {:?}",
                first.actions
            );
            (w1, to_familiar)
        })
        .collect()
}

/// The first ω1 from which the familiar object wins; novel everywhere below it.
fn flip(row: &[(f64, bool)]) -> f64 {
    let at = row.iter().position(|(_, f)| *f).unwrap_or(row.len());
    assert!(
        row[at..].iter().all(|(_, f)| *f),
        "preference flips back to novel after {at}: {row:?}"
    );
    row.get(at).map(|p| p.0).unwrap_or(f64::INFINITY)
}

const EXP_1A: [&str; 4] = [
    "experiment-1a-identical",
    "experiment-1a-blue-cube",
    "experiment-1a-red-ball",
    "experiment-1a-blue-ball",
];

#[test]
fn table_2_with_the_authors_model_gives_the_published_flips() {
    let flips: Vec<f64> = EXP_1A
        .iter()
        .map(|n| flip(&table_2_row(n, ExcitationModel::Authors)))
        .collect();
    assert_eq!(flips, [0.6, 0.8, 0.8, 0.9]);
}

#[test]
fn table_2_with_the_paper_model_flips_later_the_more_the_objects_differ() {
    let rows: Vec<Vec<(f64, bool)>> = EXP_1A
        .iter()
        .map(|n| table_2_row(n, ExcitationModel::Paper))
        .collect();
    for (name, row) in EXP_1A.iter().zip(&rows) {
        assert!(
            !row[0].1,
            "{name}: the novel object must win at ω1 = 0.5: {row:?}"
        );
        assert!(
            row[4].1,
            "{name}: the familiar object must win at ω1 = 0.9: {row:?}"
        );
    }
    let flips: Vec<f64> = rows.iter().map(|r| flip(r)).collect();
    // Two matching properties (identical) ≤ one (blue cube, red ball) ≤ none (blue ball),
    // and the identical object strictly earlier than the completely novel one.
    assert!(flips[0] <= flips[1] && flips[0] <= flips[2], "{flips:?}");
    assert!(flips[1] <= flips[3] && flips[2] <= flips[3], "{flips:?}");
    assert!(flips[0] < flips[3], "{flips:?}");
}

// ---- Experiment 1B, Figure 8 (sections 2.5, 2.7) ------------------------------------------

fn switches(w4: f64, model: ExcitationModel) -> usize {
    let s = scenario("experiment-1b");
    let mut config = preset(&s, model);
    weights::set(&mut config.weights, "schema", w4).unwrap_or(());
    let records = run(&s, config, 0);
    let play = steps(&records, "play");
    assert_eq!(play.len(), 10);
    play.windows(2)
        .filter(|w| w[0].actions != w[1].actions)
        .count()
}

#[test]
fn figure_8_switches_grow_with_the_schema_weight() {
    for model in [ExcitationModel::Paper, ExcitationModel::Authors] {
        let counts: Vec<usize> = (1..=9).map(|i| switches(i as f64 / 10.0, model)).collect();
        assert!(
            counts.windows(2).all(|w| w[0] <= w[1]),
            "{model:?} {counts:?}"
        );
        assert!(counts[8] > counts[0], "{model:?} {counts:?}");
    }
}

#[test]
fn figure_8_under_the_default_always_alternates() {
    // Object–action statistics (`keys: pair`) keep the untried action novel, so the default
    // alternates whatever ω4 is: Figure 8's trend needs the paper's per-feature statistics
    // (docs/experiments.md).
    let counts: Vec<usize> = (1..=9)
        .map(|i| switches(i as f64 / 10.0, ExcitationModel::Play))
        .collect();
    assert_eq!(counts, vec![7; 9]);
}

// ---- Experiment 2 on the iCub-like body (sections 2.8.1, 2.10) ---------------------------

#[test]
fn experiment_2_icub_drops_the_ball_in_play_for_most_seeds_under_the_default() {
    let s = scenario("experiment-2-icub");
    let dropped = (1..=5)
        .filter(|seed| {
            stage_end(&run(&s, s.agent.clone(), *seed), "play").1 == EndReason::Condition
        })
        .count();
    assert!(dropped >= 4, "{dropped} of 5");
}

#[test]
fn experiment_2_icub_runs_with_noise_and_the_seed_matters() {
    let s = scenario("experiment-2-icub");
    let a = dps::experiment::trace::to_jsonl(&run(&s, s.agent.clone(), 1));
    let b = dps::experiment::trace::to_jsonl(&run(&s, s.agent.clone(), 1));
    let c = dps::experiment::trace::to_jsonl(&run(&s, s.agent.clone(), 2));
    assert_eq!(a, b, "same seed, same trace");
    assert_ne!(a, c, "the sensor noise is seeded");
}
