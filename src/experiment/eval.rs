//! Evaluating an agent on a suite of worlds: every (world × agent configuration × seed) run in
//! the simulator, summarised per run, per world and for the whole suite.
//!
//! This is how a researcher compares infants (weights) and model variants: not one trace, but
//! how often, and how fast, play finds each world's goal and the exploit stage finds it again.
//! The module is pure (no printing, no files): `dps eval` and any other front end (e.g. Python
//! bindings) give it checked scenarios, seeds and configurations and get summaries back.
//!
//! A world's stages are recognised by name: `play` (play until the goal) and `exploit` (after a
//! reset, with the memory kept). A stage "reached" the goal when it ended by its `until`
//! condition. Worlds without such stages are still run; what cannot be measured is `None` and
//! the world's summary says why in `note`.

use std::collections::{HashSet, VecDeque};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::agent::config::AgentConfig;
use crate::body::{ActionCall, Body};
use crate::experiment::run::RunOptions;
use crate::experiment::sim::simulate;
use crate::experiment::trace::{EndReason, Record};
use crate::model::{Condition, Scenario, Stage};
use crate::world::World;

/// The name of the stage in which the agent plays until it finds the goal.
pub const PLAY: &str = "play";
/// The name of the stage in which it should reach the goal again, memory kept.
pub const EXPLOIT: &str = "exploit";
/// The fewest-actions search looks this many actions deep at most.
pub const SEARCH_DEPTH: u32 = 8;
/// … and visits at most this many distinct world states.
pub const SEARCH_STATES: usize = 50_000;
/// An exploit stage counts as good play when it took at most the fewest actions plus this.
pub const EXPLOIT_SLACK: u32 = 2;

/// One agent configuration to evaluate a world with: a point of a `--vary` grid, or the
/// scenario's own configuration (label empty).
#[derive(Clone, Debug)]
pub struct Variant {
    /// What distinguishes this configuration, e.g. `similarity=0.6 ties=random`.
    pub label: String,
    pub config: AgentConfig,
}

/// A world to evaluate: the checked scenario and the configurations to run it with (each
/// world's configuration starts from its own agent block, so variants are per world).
#[derive(Clone, Debug)]
pub struct EvalWorld {
    /// How the world is named in the output (its path as given).
    pub file: String,
    pub scenario: Scenario,
    pub variants: Vec<Variant>,
}

/// One run: one world, one configuration, one seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    pub file: String,
    /// The variant's label (empty without `--vary`).
    pub vary: String,
    pub seed: u64,
    /// Stage `play` ended by its condition (`None`: the world has no `play` stage or the run
    /// failed before it ended).
    pub play_reached: Option<bool>,
    /// Executions in stage `play` (to the goal when it was reached).
    pub play_executions: Option<u32>,
    /// Stage `exploit` ended by its condition.
    pub exploit_reached: Option<bool>,
    /// Executions in stage `exploit` (a chain is one execution).
    pub exploit_executions: Option<u32>,
    /// Actions sent in stage `exploit` (a chain sends several).
    pub exploit_actions: Option<u32>,
    /// Play reached the goal and exploit reached it again in at most fewest + 2 actions
    /// (`None` when the fewest actions are not known or there is no `exploit` stage).
    pub exploit_within_fewest_plus_2: Option<bool>,
    /// The first execution of stage `exploit` was a chain.
    pub first_exploit_chain: Option<bool>,
    /// Schemas in memory at the end (bootstrap ones included).
    pub schemas: usize,
    /// Schemas learned (not bootstrap).
    pub learned: usize,
    pub chains: usize,
    pub motor_programs: usize,
    /// Wall time of this run.
    pub seconds: f64,
    /// Why the run stopped early (a body or world error), if it did.
    pub error: Option<String>,
}

/// Median and 90th percentile of a list of counts (`None` when the list is empty).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub median: Option<f64>,
    pub p90: Option<f64>,
}

impl Spread {
    /// The spread of these values; see [`median`] and [`percentile`].
    pub fn of(values: &[f64]) -> Spread {
        Spread {
            median: median(values),
            p90: percentile(values, 90.0),
        }
    }
}

/// One world under one configuration, over all seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldSummary {
    pub file: String,
    pub vary: String,
    pub runs: usize,
    /// The world has a `play` stage with a goal (else `play_reached` is 0 and means nothing).
    pub play_goal: bool,
    /// The world has an `exploit` stage with a goal.
    pub exploit_goal: bool,
    /// Runs whose `play` stage reached the goal.
    pub play_reached: usize,
    /// Executions to the goal in play, over the runs that reached it.
    pub play_executions: Spread,
    /// Runs whose `exploit` stage reached the goal.
    pub exploit_reached: usize,
    /// Executions and actions of the exploit stage, over the runs that reached the goal in it.
    pub exploit_executions: Spread,
    pub exploit_actions: Spread,
    /// Runs that reached the goal in play and again in exploit within fewest + 2 actions.
    pub exploit_within_fewest_plus_2: usize,
    /// The fewest actions that reach the exploit goal from the exploit stage's start
    /// (`None`: not found within [`SEARCH_DEPTH`] actions and [`SEARCH_STATES`] states).
    pub fewest_actions: Option<u32>,
    /// Runs whose first exploit execution was a chain.
    pub first_exploit_chain: usize,
    /// Means over the runs, at the end of each run.
    pub schemas: f64,
    pub chains: f64,
    pub motor_programs: f64,
    /// Sum of the runs' wall times (they run in parallel, so this is work, not elapsed time).
    pub seconds: f64,
    /// Runs that stopped on an error.
    pub errors: usize,
    /// What could not be measured, e.g. "no stage `exploit`".
    pub note: Option<String>,
}

/// The whole suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TotalSummary {
    pub worlds: usize,
    pub runs: usize,
    /// Runs of worlds whose `play` stage has a goal: what the play rate is counted over.
    pub goal_runs: usize,
    pub play_reached: usize,
    /// play_reached / goal_runs.
    pub play_rate: Option<f64>,
    pub exploit_within_fewest_plus_2: usize,
    /// exploit_within_fewest_plus_2 / play_reached.
    pub exploit_rate: Option<f64>,
    /// Elapsed wall time of the whole evaluation.
    pub seconds: f64,
}

/// Everything an evaluation found: runs in (world, variant, seed) order, worlds in (world,
/// variant) order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    pub runs: Vec<RunSummary>,
    pub worlds: Vec<WorldSummary>,
    pub total: TotalSummary,
}

/// Run every (world × variant × seed) in parallel on rayon's current pool; `progress` is
/// called once after each run (from any thread), for a progress bar.
pub fn evaluate(worlds: &[EvalWorld], seeds: &[u64], progress: &(dyn Fn() + Sync)) -> Evaluation {
    let started = Instant::now();
    let jobs: Vec<(usize, usize, u64)> = worlds
        .iter()
        .enumerate()
        .flat_map(|(wi, w)| {
            (0..w.variants.len()).flat_map(move |vi| seeds.iter().map(move |&s| (wi, vi, s)))
        })
        .collect();
    // The searches for the fewest actions run alongside the runs (they are needed only to
    // judge the runs afterwards), so a slow search does not hold the runs back.
    let (fewest, mut runs): (Vec<Option<u32>>, Vec<RunSummary>) = rayon::join(
        || {
            worlds
                .par_iter()
                .map(|w| fewest_actions(&w.scenario, SEARCH_DEPTH, SEARCH_STATES))
                .collect()
        },
        || {
            jobs.par_iter()
                .map(|&(wi, vi, seed)| {
                    let w = &worlds[wi];
                    let r = run_one(w, &w.variants[vi], seed, None);
                    progress();
                    r
                })
                .collect()
        },
    );
    for (r, &(wi, _, _)) in runs.iter_mut().zip(&jobs) {
        r.exploit_within_fewest_plus_2 = within(r, fewest[wi]);
    }
    let mut summaries = Vec::new();
    let mut i = 0;
    for (wi, w) in worlds.iter().enumerate() {
        for v in &w.variants {
            let these = &runs[i..i + seeds.len()];
            i += seeds.len();
            summaries.push(summarise(w, v, these, fewest[wi]));
        }
    }
    let total = total(&summaries, started.elapsed().as_secs_f64());
    Evaluation {
        runs,
        worlds: summaries,
        total,
    }
}

fn stage<'a>(scenario: &'a Scenario, name: &str) -> Option<&'a Stage> {
    scenario.stages.iter().find(|s| s.name == name)
}

/// The scenario has a stage of this name that ends on a goal (`until`).
pub fn has_goal(scenario: &Scenario, name: &str) -> bool {
    stage(scenario, name).is_some_and(|s| s.until.is_some())
}

/// One run in the simulator, as `dps run --seed SEED` would do it.
pub fn run_one(world: &EvalWorld, variant: &Variant, seed: u64, fewest: Option<u32>) -> RunSummary {
    let started = Instant::now();
    let options = RunOptions {
        candidates: false,
        stop: None,
    };
    let (agent, records, error) = match simulate(
        &world.scenario,
        variant.config.clone(),
        None,
        seed,
        &options,
    ) {
        Ok((agent, records)) => (Some(agent), records, None),
        // `simulate` keeps no records of a failed run: it counts as not reaching either goal
        // (its stages are `None`) and says why in `error`.
        Err(e) => (None, Vec::new(), Some(error_text(&e))),
    };
    let mut summary = summarise_records(&records, fewest);
    // A stage without a goal cannot reach it: not measured, rather than "not reached".
    if !has_goal(&world.scenario, PLAY) {
        summary.play_reached = None;
    }
    if !has_goal(&world.scenario, EXPLOIT) {
        summary.exploit_reached = None;
    }
    summary.exploit_within_fewest_plus_2 = within(&summary, fewest);
    summary.file = world.file.clone();
    summary.vary = variant.label.clone();
    summary.seed = seed;
    if let Some(agent) = agent {
        let g = agent.graph();
        summary.schemas = g.nodes.len();
        summary.learned = g.nodes.iter().filter(|n| !n.bootstrap).count();
        summary.chains = g.chains.len();
        summary.motor_programs = g.chains.iter().filter(|c| c.motor_program).count();
    }
    summary.error = error;
    summary.seconds = started.elapsed().as_secs_f64();
    summary
}

fn error_text(e: &dyn miette::Diagnostic) -> String {
    let mut text = e.to_string();
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// What a run's records say about the `play` and `exploit` stages (file, seed and the memory
/// counts are left for the caller).
pub fn summarise_records(records: &[Record], fewest: Option<u32>) -> RunSummary {
    let end = |name: &str| {
        records.iter().find_map(|r| match r {
            Record::StageEnd(e) if e.stage == name => Some(e),
            _ => None,
        })
    };
    let play = end(PLAY);
    let exploit = end(EXPLOIT);
    let exploit_steps: Vec<_> = records
        .iter()
        .filter_map(|r| match r {
            Record::Step(s) if s.stage == EXPLOIT => Some(s),
            _ => None,
        })
        .collect();
    let play_reached = play.map(|e| e.reason == EndReason::Condition);
    let exploit_reached = exploit.map(|e| e.reason == EndReason::Condition);
    let exploit_actions = exploit.map(|_| {
        exploit_steps
            .iter()
            .map(|s| u32::try_from(s.actions.len()).unwrap_or(u32::MAX))
            .sum::<u32>()
    });
    let mut summary = RunSummary {
        file: String::new(),
        vary: String::new(),
        seed: 0,
        play_reached,
        play_executions: play.map(|e| e.steps),
        exploit_reached,
        exploit_executions: exploit.map(|e| e.steps),
        exploit_actions,
        exploit_within_fewest_plus_2: None,
        first_exploit_chain: exploit.and_then(|_| exploit_steps.first().map(|s| s.kind == "chain")),
        schemas: 0,
        learned: 0,
        chains: 0,
        motor_programs: 0,
        seconds: 0.0,
        error: None,
    };
    summary.exploit_within_fewest_plus_2 = within(&summary, fewest);
    summary
}

/// Play reached the goal and exploit reached it again in at most fewest + 2 actions; `None`
/// when the fewest actions or a stage are missing.
fn within(run: &RunSummary, fewest: Option<u32>) -> Option<bool> {
    match (
        run.play_reached,
        run.exploit_reached,
        run.exploit_actions,
        fewest,
    ) {
        (Some(p), Some(e), Some(a), Some(f)) => Some(p && e && a <= f + EXPLOIT_SLACK),
        _ => None,
    }
}

fn summarise(
    world: &EvalWorld,
    variant: &Variant,
    runs: &[RunSummary],
    fewest: Option<u32>,
) -> WorldSummary {
    let mut notes = Vec::new();
    for name in [PLAY, EXPLOIT] {
        match stage(&world.scenario, name) {
            None => notes.push(format!("no stage `{name}`")),
            Some(s) if s.until.is_none() => {
                notes.push(format!("stage `{name}` has no `until` goal"))
            }
            Some(_) => {}
        }
    }
    if fewest.is_none() && stage(&world.scenario, EXPLOIT).is_some() {
        notes.push(format!(
            "fewest actions not found within {SEARCH_DEPTH} actions"
        ));
    }
    let known = WorldSummary {
        play_goal: has_goal(&world.scenario, PLAY),
        exploit_goal: has_goal(&world.scenario, EXPLOIT),
        fewest_actions: fewest,
        note: (!notes.is_empty()).then(|| notes.join("; ")),
        ..unmeasured(&world.file, &variant.label)
    };
    summarise_runs(&known, runs)
}

/// A world of which nothing is known yet: no goals, no runs.
fn unmeasured(file: &str, vary: &str) -> WorldSummary {
    WorldSummary {
        file: file.to_string(),
        vary: vary.to_string(),
        runs: 0,
        play_goal: false,
        exploit_goal: false,
        play_reached: 0,
        play_executions: Spread::of(&[]),
        exploit_reached: 0,
        exploit_executions: Spread::of(&[]),
        exploit_actions: Spread::of(&[]),
        exploit_within_fewest_plus_2: 0,
        fewest_actions: None,
        first_exploit_chain: 0,
        schemas: 0.0,
        chains: 0.0,
        motor_programs: 0.0,
        seconds: 0.0,
        errors: 0,
        note: None,
    }
}

/// A world's summary from its runs; what is known of the world without its runs (file, vary,
/// goals, fewest actions, note) is taken from `known`. `dps eval` summarises with it, and
/// merging shards (`experiment::shard`) recomputes a world from all its runs with it.
pub fn summarise_runs(known: &WorldSummary, runs: &[RunSummary]) -> WorldSummary {
    let count = |f: &dyn Fn(&RunSummary) -> bool| runs.iter().filter(|r| f(r)).count();
    let values = |f: &dyn Fn(&RunSummary) -> Option<u32>| -> Vec<f64> {
        runs.iter().filter_map(f).map(f64::from).collect()
    };
    let mean = |f: &dyn Fn(&RunSummary) -> usize| -> f64 {
        if runs.is_empty() {
            0.0
        } else {
            let sum: usize = runs.iter().map(f).sum();
            (sum as f64 / runs.len() as f64 * 10.0).round() / 10.0
        }
    };
    WorldSummary {
        file: known.file.clone(),
        vary: known.vary.clone(),
        runs: runs.len(),
        play_goal: known.play_goal,
        exploit_goal: known.exploit_goal,
        play_reached: count(&|r| r.play_reached == Some(true)),
        play_executions: Spread::of(&values(&|r| {
            r.play_executions.filter(|_| r.play_reached == Some(true))
        })),
        exploit_reached: count(&|r| r.exploit_reached == Some(true)),
        exploit_executions: Spread::of(&values(&|r| {
            r.exploit_executions
                .filter(|_| r.exploit_reached == Some(true))
        })),
        exploit_actions: Spread::of(&values(&|r| {
            r.exploit_actions
                .filter(|_| r.exploit_reached == Some(true))
        })),
        exploit_within_fewest_plus_2: count(&|r| r.exploit_within_fewest_plus_2 == Some(true)),
        fewest_actions: known.fewest_actions,
        first_exploit_chain: count(&|r| r.first_exploit_chain == Some(true)),
        schemas: mean(&|r| r.schemas),
        chains: mean(&|r| r.chains),
        motor_programs: mean(&|r| r.motor_programs),
        seconds: runs.iter().map(|r| r.seconds).sum(),
        errors: count(&|r| r.error.is_some()),
        note: known.note.clone(),
    }
}

/// The suite's rates from its worlds; `seconds` is the elapsed time.
pub fn total(worlds: &[WorldSummary], seconds: f64) -> TotalSummary {
    let runs: usize = worlds.iter().map(|w| w.runs).sum();
    let goal_runs: usize = worlds.iter().filter(|w| w.play_goal).map(|w| w.runs).sum();
    let play: usize = worlds.iter().map(|w| w.play_reached).sum();
    let within: usize = worlds.iter().map(|w| w.exploit_within_fewest_plus_2).sum();
    let rate = |a: usize, b: usize| (b > 0).then(|| a as f64 / b as f64);
    let mut files: Vec<&str> = worlds.iter().map(|w| w.file.as_str()).collect();
    files.dedup();
    TotalSummary {
        worlds: files.len(),
        runs,
        goal_runs,
        play_reached: play,
        play_rate: rate(play, goal_runs),
        exploit_within_fewest_plus_2: within,
        exploit_rate: rate(within, play),
        seconds,
    }
}

/// The median: the middle value, or the mean of the two middle values of an even count.
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(v[n / 2]),
        _ => Some((v[n / 2 - 1] + v[n / 2]) / 2.0),
    }
}

/// The `p`th percentile by nearest rank: the smallest value with at least p % of the values
/// at or below it (so it is always one of the values, and p90 of ten runs is the 9th).
pub fn percentile(values: &[f64], p: f64) -> Option<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return None;
    }
    let rank = ((p / 100.0) * v.len() as f64).ceil() as usize;
    Some(v[rank.clamp(1, v.len()) - 1])
}

/// The fewest actions that reach the goal of the `exploit` stage (or, without one, of the
/// `play` stage) from the world as that stage starts, by breadth-first search over the
/// simulator with the agent's bootstrap actions.
///
/// States are told apart by the world's true state (`World::state`); a step the world
/// refuses (e.g. a rule moving something off the grid) is a dead end. `None` when no stage
/// has a goal, or none is found within `depth` actions and `budget` distinct states.
pub fn fewest_actions(scenario: &Scenario, depth: u32, budget: usize) -> Option<u32> {
    let stage = stage(scenario, EXPLOIT)
        .filter(|s| s.until.is_some())
        .or_else(|| stage(scenario, PLAY).filter(|s| s.until.is_some()))?;
    let goal = stage.until.as_ref()?;
    let mut start = World::new(scenario, 0);
    for op in &stage.on_start {
        start.apply(op).ok()?;
    }
    let mut calls: Vec<ActionCall> = Vec::new();
    for b in &scenario.agent.bootstrap {
        if !calls.contains(&b.action) {
            calls.push(b.action.clone());
        }
    }
    search(start, goal, &calls, &stage.after_each, depth, budget)
}

fn search(
    start: World,
    goal: &Condition,
    calls: &[ActionCall],
    after_each: &[crate::model::StageOp],
    depth: u32,
    budget: usize,
) -> Option<u32> {
    if start.holds(goal) {
        return Some(0);
    }
    let key = |w: &World| serde_json::to_string(&w.state()).unwrap_or_default();
    let mut seen: HashSet<String> = HashSet::new();
    seen.insert(key(&start));
    let mut queue = VecDeque::from([(start, 0u32)]);
    while let Some((world, d)) = queue.pop_front() {
        if d >= depth {
            continue;
        }
        for call in calls {
            let mut next = world.clone();
            if next.act(call).is_err() {
                continue;
            }
            if after_each.iter().any(|op| next.apply(op).is_err()) {
                continue;
            }
            if next.holds(goal) {
                return Some(d + 1);
            }
            if seen.len() >= budget || !seen.insert(key(&next)) {
                continue;
            }
            queue.push_back((next, d + 1));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::trace::{StageEnd, StepRecord};

    #[test]
    fn a_stage_without_a_goal_is_not_measured() {
        let s = crate::model::load(std::path::Path::new("scenarios/experiment-1b.dps"))
            .unwrap_or_else(|d| panic!("{d}"));
        let world = EvalWorld {
            file: "1b".into(),
            variants: vec![Variant {
                label: String::new(),
                config: s.agent.clone(),
            }],
            scenario: s,
        };
        let e = evaluate(&[world], &[1, 2], &|| {});
        let seeds: Vec<u64> = e.runs.iter().map(|r| r.seed).collect();
        assert_eq!(seeds, [1, 2]);
        assert_eq!(e.runs[0].play_reached, None);
        assert_eq!(e.runs[0].play_executions, Some(10));
        assert_eq!(e.runs[0].exploit_reached, None);
        let w = &e.worlds[0];
        assert!(!w.play_goal && !w.exploit_goal);
        assert_eq!((w.runs, w.play_reached, w.fewest_actions), (2, 0, None));
        assert_eq!(e.total.goal_runs, 0);
        assert_eq!(e.total.play_rate, None);
    }

    #[test]
    fn a_run_that_fails_is_reported_and_counts_as_not_reached() {
        // The first grasp sets the grip outside its range: the world refuses, the run stops.
        let s = scenario(
            "use std::grid\nbody hand { at: (0, 0) }\n\
             rule slip: on grasp when body b => set b.grip = b.grip + 2.0\n\
             agent { bootstrap grasp }\n\
             experiment { stage play { until gone(hand); at most 3 } }",
        );
        let world = EvalWorld {
            file: "slip".into(),
            variants: vec![Variant {
                label: String::new(),
                config: s.agent.clone(),
            }],
            scenario: s,
        };
        let e = evaluate(&[world], &[1], &|| {});
        assert!(e.runs[0].error.is_some(), "{:?}", e.runs[0]);
        assert_eq!(e.runs[0].play_reached, None);
        let w = &e.worlds[0];
        assert_eq!((w.runs, w.play_reached, w.errors), (1, 0, 1));
        assert_eq!(e.total.play_rate, Some(0.0));
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[7.0]), Some(7.0));
        assert_eq!(median(&[9.0, 1.0, 5.0]), Some(5.0));
        // 2, 4, 6, 30: the mean of 4 and 6.
        assert_eq!(median(&[30.0, 2.0, 6.0, 4.0]), Some(5.0));
    }

    #[test]
    fn p90_is_the_nearest_rank() {
        assert_eq!(percentile(&[], 90.0), None);
        // Ten values 1..=10: ceil(0.9 × 10) = 9th.
        let ten: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(percentile(&ten, 90.0), Some(9.0));
        // Eleven values: ceil(9.9) = 10th.
        let eleven: Vec<f64> = (1..=11).map(f64::from).collect();
        assert_eq!(percentile(&eleven, 90.0), Some(10.0));
        // Three values: ceil(2.7) = 3rd, the largest.
        assert_eq!(percentile(&[28.0, 12.0, 40.0], 90.0), Some(40.0));
        assert_eq!(percentile(&[5.0], 90.0), Some(5.0));
    }

    fn scenario(text: &str) -> Scenario {
        crate::model::load_str("t.dps", text).unwrap_or_else(|d| panic!("{d}"))
    }

    #[test]
    fn fewest_actions_of_experiment_2_is_reach_grasp_reach_release() {
        let s = crate::model::load(std::path::Path::new("scenarios/experiment-2-sim.dps"))
            .unwrap_or_else(|d| panic!("{d}"));
        assert_eq!(fewest_actions(&s, SEARCH_DEPTH, SEARCH_STATES), Some(4));
        // Three actions are not enough: the search to depth 3 finds nothing.
        assert_eq!(fewest_actions(&s, 3, SEARCH_STATES), None);
    }

    #[test]
    fn fewest_actions_is_zero_when_the_goal_holds_and_none_without_a_goal() {
        let holds = scenario(
            "use std::grid\nbody hand { at: (0, 0) }\nagent { bootstrap grasp }\n\
             experiment { stage play { until hand.at == (0, 0); at most 3 } }",
        );
        assert_eq!(fewest_actions(&holds, 8, 100), Some(0));
        let no_goal = scenario(
            "use std::grid\nbody hand { at: (0, 0) }\nagent { bootstrap grasp }\n\
             experiment { stage play { run 3 } }",
        );
        assert_eq!(fewest_actions(&no_goal, 8, 100), None);
    }

    fn step(stage: &str, kind: &str, actions: &[&str]) -> Record {
        Record::Step(StepRecord {
            stage: stage.into(),
            step: 0,
            kind: kind.into(),
            id: "x".into(),
            actions: actions.iter().map(|a| a.to_string()).collect(),
            mode: "single".into(),
            excitation: 0.0,
            success: true,
            learned: Vec::new(),
            weights: None,
            members: Vec::new(),
            before: Default::default(),
            world: Default::default(),
            candidates: Vec::new(),
        })
    }

    fn end(stage: &str, steps: u32, reason: EndReason) -> Record {
        Record::StageEnd(StageEnd {
            stage: stage.into(),
            steps,
            reason,
        })
    }

    #[test]
    fn a_run_counts_exploit_actions_from_its_chains() {
        let records = vec![
            step(PLAY, "schema", &["reach 1 3"]),
            end(PLAY, 1, EndReason::Condition),
            step(
                EXPLOIT,
                "chain",
                &["reach 1 3", "grasp", "reach 3 1", "release"],
            ),
            step(EXPLOIT, "schema", &["grasp"]),
            end(EXPLOIT, 2, EndReason::Condition),
        ];
        let r = summarise_records(&records, Some(4));
        assert_eq!(r.play_reached, Some(true));
        assert_eq!(r.play_executions, Some(1));
        assert_eq!(r.exploit_executions, Some(2));
        assert_eq!(r.exploit_actions, Some(5));
        assert_eq!(r.first_exploit_chain, Some(true));
        // 5 <= 4 + 2.
        assert_eq!(r.exploit_within_fewest_plus_2, Some(true));
        assert_eq!(
            summarise_records(&records, Some(2)).exploit_within_fewest_plus_2,
            Some(false)
        );
        assert_eq!(
            summarise_records(&records, None).exploit_within_fewest_plus_2,
            None
        );
    }

    #[test]
    fn exploit_does_not_count_when_play_failed_and_missing_stages_are_none() {
        let records = vec![
            end(PLAY, 100, EndReason::Limit),
            step(EXPLOIT, "schema", &["release"]),
            end(EXPLOIT, 1, EndReason::Condition),
        ];
        let r = summarise_records(&records, Some(1));
        assert_eq!(r.play_reached, Some(false));
        assert_eq!(r.exploit_reached, Some(true));
        assert_eq!(r.exploit_within_fewest_plus_2, Some(false));
        assert_eq!(r.first_exploit_chain, Some(false));
        let only = summarise_records(&[end("familiarise", 4, EndReason::Limit)], Some(1));
        assert_eq!(only.play_reached, None);
        assert_eq!(only.exploit_reached, None);
        assert_eq!(only.exploit_actions, None);
        assert_eq!(only.first_exploit_chain, None);
    }
}
