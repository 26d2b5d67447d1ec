//! Running the stages of an experiment: the agent plays, the stage decides when to stop and
//! what to change in the world between executions.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::agent::{Agent, Step};
use crate::body::{Body, BodyError};
use crate::experiment::trace::{
    CandidateRecord, EndReason, MemberRecord, Record, StageEnd, StepRecord,
};
use crate::model::{Condition, Stage, StageOp};

/// What a stage needs of the world besides the body: changing it between executions, asking
/// whether a stage's condition holds, and its true state for the trace.
///
/// The simulator has all of it; a robot can only do some (`docs/hardware.md`).
pub trait Environment {
    /// The body the agent plays with.
    fn body(&mut self) -> &mut dyn Body;
    /// Carry out a stage operation (reset, add, remove).
    fn apply(&mut self, op: &StageOp) -> Result<(), BodyError>;
    /// Whether a stage's `until` condition holds now.
    fn holds(&mut self, condition: &Condition) -> Result<bool, BodyError>;
    /// The true state (entity → property → value); empty when it is not known (a robot).
    fn state(&self) -> BTreeMap<String, BTreeMap<String, serde_json::Value>>;
    /// A stage goal read in the agent's predicted perceptions, against the world as it is now
    /// (`None` where the world cannot be read back from a perception: a robot); a goal stage
    /// then plays until the goal holds.
    fn goal_reader(&self, _goal: &Condition) -> Option<super::goal::GoalReader> {
        None
    }
}

/// Options of one run that are not in the scenario.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Keep every candidate's scores and the world before each execution in the step records
    /// (the trace, plots and reports need them).
    pub candidates: bool,
    /// Set by Ctrl-C: the run stops between executions, never in the middle of one.
    pub stop: Option<Arc<AtomicBool>>,
}

/// Why a run stopped early. The agent's memory is intact in every case: the caller saves it.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum RunError {
    #[error("the body failed in stage `{stage}` at execution {step}")]
    #[diagnostic(
        code(dps::run::body),
        help("what the agent learned up to this execution is kept; save it with `--memory-out`")
    )]
    Body {
        stage: String,
        step: u32,
        #[source]
        #[diagnostic_source]
        source: BodyError,
    },
    #[error("interrupted in stage `{stage}` after execution {step}")]
    #[diagnostic(
        code(dps::run::interrupted),
        help("the memory learned so far is kept and saved with `--memory-out`")
    )]
    Interrupted { stage: String, step: u32 },
}

/// Run every stage in order, handing each record to `sink` as soon as it exists (so a trace
/// file is complete up to the last execution even when the run fails).
pub fn run_stages(
    stages: &[Stage],
    agent: &mut Agent,
    env: &mut dyn Environment,
    options: &RunOptions,
    sink: &mut dyn FnMut(&Record),
) -> Result<(), RunError> {
    let mut executed = u32::try_from(agent.memory().time).unwrap_or(u32::MAX);
    for stage in stages {
        run_stage(stage, agent, env, options, &mut executed, sink)?;
    }
    Ok(())
}

fn run_stage(
    stage: &Stage,
    agent: &mut Agent,
    env: &mut dyn Environment,
    options: &RunOptions,
    executed: &mut u32,
    sink: &mut dyn FnMut(&Record),
) -> Result<(), RunError> {
    let fail = |step: u32| {
        let stage = stage.name.clone();
        move |source| RunError::Body {
            stage,
            step,
            source,
        }
    };
    for op in &stage.on_start {
        env.apply(op).map_err(fail(*executed))?;
    }
    let mut steps = 0u32;
    // A goal stage's plan, kept while the world goes as it predicted, and its failed moves.
    let mut pursuit = match &options.stop {
        Some(stop) => crate::agent::plan::Pursuit::stoppable(stop.clone()),
        None => crate::agent::plan::Pursuit::default(),
    };
    // Whether the run was interrupted (Ctrl-C, SIGTERM), and the error that ends it then.
    let stopped = || {
        options
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::SeqCst))
    };
    let interrupted = |step: u32| RunError::Interrupted {
        stage: stage.name.clone(),
        step,
    };
    let reason = loop {
        if let Some(cond) = &stage.until
            && env.holds(cond).map_err(fail(*executed))?
        {
            break EndReason::Condition;
        }
        if let Some(goal) = &stage.goal
            && env.holds(goal).map_err(fail(*executed))?
        {
            break EndReason::Condition;
        }
        if stage.limit.is_some_and(|limit| steps >= limit) {
            break EndReason::Limit;
        }
        if stopped() {
            return Err(interrupted(*executed));
        }
        let before = if options.candidates {
            env.state()
        } else {
            BTreeMap::new()
        };
        let step = match stage.goal.as_ref().and_then(|g| env.goal_reader(g)) {
            Some(reader) => {
                let goal = |ws: &[crate::body::Observation]| reader.holds_in(ws);
                agent.step_towards(env.body(), &goal, &mut pursuit)
            }
            None => agent.step(env.body()),
        };
        // An interrupt that ended a plan (or a wait for the robot) is the interrupt, not a
        // failure of the body.
        let step = match step {
            Err(_) if stopped() => return Err(interrupted(*executed)),
            other => other.map_err(fail(*executed + 1))?,
        };
        *executed += 1;
        steps += 1;
        let mut record = step_record(
            &stage.name,
            *executed,
            &step,
            env.state(),
            options.candidates,
        );
        record.before = before;
        sink(&Record::Step(record));
        for op in &stage.after_each {
            env.apply(op).map_err(fail(*executed))?;
        }
    };
    sink(&Record::StageEnd(StageEnd {
        stage: stage.name.clone(),
        steps,
        reason,
    }));
    Ok(())
}

/// The trace record of one agent step.
pub fn step_record(
    stage: &str,
    number: u32,
    step: &Step,
    world: BTreeMap<String, BTreeMap<String, serde_json::Value>>,
    candidates: bool,
) -> StepRecord {
    StepRecord {
        stage: stage.to_string(),
        step: number,
        kind: kind_name(step.kind).into(),
        id: step.id.clone(),
        actions: step.actions.iter().map(|a| a.to_string()).collect(),
        mode: mode_name(step.mode).into(),
        excitation: round(step.excitation),
        success: step.success,
        learned: step.learned.clone(),
        weights: step
            .weights
            .map(|w| crate::experiment::trace::HeaderWeights {
                similarity: round(w.similarity),
                novelty: round(w.novelty),
                object: round(w.object),
                schema: round(w.schema),
            }),
        members: step
            .members
            .iter()
            .map(|m| MemberRecord {
                id: m.id.clone(),
                ran: m.ran,
                success: m.success,
            })
            .collect(),
        before: BTreeMap::new(),
        world,
        candidates: if candidates {
            step.candidates
                .iter()
                .map(|c| CandidateRecord {
                    id: c.id.clone(),
                    kind: kind_name(c.kind).into(),
                    actions: c.actions.clone(),
                    excitation: round(c.excitation),
                    similarity: round(c.similarity),
                    novelty: round(c.novelty),
                    habituation: round(c.habituation),
                    lambda: round(c.lambda),
                })
                .collect()
        } else {
            Vec::new()
        },
    }
}

/// Scores are printed to 12 significant decimals: enough to tell every tie the agent can tell
/// (`TIE` is 1e-12), and stable across platforms' last-bit differences in `exp`/`cos`.
fn round(x: f64) -> f64 {
    (x * 1e12).round() / 1e12
}

fn kind_name(kind: crate::agent::StepKind) -> &'static str {
    match kind {
        crate::agent::StepKind::Schema => "schema",
        crate::agent::StepKind::Chain => "chain",
    }
}

fn mode_name(mode: crate::agent::Mode) -> &'static str {
    match mode {
        crate::agent::Mode::Single => "single",
        crate::agent::Mode::Reflex => "reflex",
        crate::agent::Mode::Motor => "motor",
        crate::agent::Mode::Plan => "plan",
    }
}
