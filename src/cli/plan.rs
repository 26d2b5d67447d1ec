//! `dps plan`: the way the agent would take to a goal, from what it learned (a saved memory),
//! without running it (docs/model.md, "Goals and plans").

use std::io::Write;

use miette::{NamedSource, SourceSpan};

use super::prepare::{self, Prepared};
use super::{CmdResult, Failure, PlanArgs};
use crate::agent::Agent;
use crate::agent::plan::{MAX_PLAN_STATES, NoPlan, Plan};
use crate::body::Body;
use crate::experiment::goal::GoalReader;
use crate::world::{World, parse_action};

/// Why there is no plan.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum PlanError {
    #[error("no plan reaches `{goal}`: {why}")]
    #[diagnostic(
        code(dps::plan::unreachable),
        help(
            "the agent plans only over what it learned: let it play in this world until the \
             goal holds once (a stage with `until {goal}`), save its memory with `dps run \
             --memory-out`, and give that memory with `--memory-in`"
        )
    )]
    Unreachable {
        goal: String,
        why: String,
        #[source_code]
        text: NamedSource<String>,
        #[label("no learned schema reaches this")]
        at: SourceSpan,
    },
    #[error("no plan to `{goal}` within {explored} predicted states")]
    #[diagnostic(
        code(dps::plan::budget),
        help(
            "the search stops after {MAX_PLAN_STATES} states; a goal nearer the present world may be found"
        )
    )]
    Budget {
        goal: String,
        explored: usize,
        #[source_code]
        text: NamedSource<String>,
        #[label("not reached")]
        at: SourceSpan,
    },
}

pub fn run(args: &PlanArgs) -> CmdResult {
    let Prepared {
        mut scenario,
        config,
        memory,
    } = prepare::prepare(&args.file, &args.agent)?;
    let goal = crate::model::condition(&mut scenario, "--goal", &args.goal)
        .map_err(|d| Failure::Diagnostics(d.into()))?;
    let mut world = World::new(&scenario, args.agent.seed);
    let mut calls = Vec::new();
    let mut bad = Vec::new();
    for a in &args.actions {
        match parse_action(world.spec(), a) {
            Ok(c) => calls.push(c),
            Err(p) => bad.push(miette::Report::new(p)),
        }
    }
    if !bad.is_empty() {
        return Err(Failure::Diagnostics(bad));
    }
    for c in &calls {
        world
            .perform(c)
            .map_err(|p| Failure::Diagnostics(vec![miette::Report::new(*p)]))?;
    }
    let spec = world.spec().clone();
    let agent = match memory {
        Some(m) => Agent::with_memory(config, spec, m),
        None => Agent::new(config, spec),
    };
    let reader = GoalReader::new(&world, &goal);
    let ws = world.perceive()?;
    let text = || NamedSource::new("--goal", args.goal.clone());
    let at = SourceSpan::from((0, args.goal.len()));
    let plan = match agent.plan(&ws, &|s| reader.holds_in(s)) {
        Ok(p) => p,
        // `Agent::plan` has no stop flag (Ctrl-C ends `dps plan` at once), so it is never
        // interrupted; were it, it would have given up as at the budget.
        Err(NoPlan::Budget { explored } | NoPlan::Interrupted { explored }) => {
            return Err(PlanError::Budget {
                goal: args.goal.clone(),
                explored,
                text: text(),
                at,
            }
            .into());
        }
        Err(NoPlan::Unreachable {
            explored,
            predicting,
        }) => {
            let why = if predicting.is_empty() {
                format!(
                    "no learned schema predicts a state where it holds ({explored} predicted \
                     state{} reachable from here, the goal holds in none)",
                    if explored == 1 { "" } else { "s" }
                )
            } else {
                format!(
                    "{} predict{} a state where it holds, but none of the {explored} states the \
                     agent's schemas reach from here meets {} preconditions",
                    list(predicting.iter().map(|s| format!("`{s}`"))),
                    if predicting.len() == 1 { "s" } else { "" },
                    if predicting.len() == 1 {
                        "its"
                    } else {
                        "their"
                    },
                )
            };
            return Err(PlanError::Unreachable {
                goal: args.goal.clone(),
                why,
                text: text(),
                at,
            }
            .into());
        }
    };
    let out = if args.json {
        format!("{}\n", to_json(&args.goal, &plan, &reader))
    } else {
        to_text(&args.goal, &plan, &reader, !calls.is_empty())
    };
    let _ = std::io::stdout().lock().write_all(out.as_bytes());
    Ok(())
}

fn list(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join(", ")
}

/// `{"actions": [...], "schemas": [...], "chains": [...], "expected": {...}}`.
pub fn to_json(goal: &str, plan: &Plan, reader: &GoalReader) -> serde_json::Value {
    serde_json::json!({
        "goal": goal,
        "actions": plan.steps.iter().map(|s| s.call.to_string()).collect::<Vec<_>>(),
        "schemas": plan.steps.iter().map(|s| s.schema.to_string()).collect::<Vec<_>>(),
        "chains": plan.steps.iter().map(|s| s.chain.map(|c| c.to_string())).collect::<Vec<_>>(),
        "cost": plan.cost,
        "explored": plan.explored,
        "expected": {
            "world": reader.state_of(plan.expected()),
            "observations": plan.expected(),
        },
    })
}

fn to_text(goal: &str, plan: &Plan, reader: &GoalReader, moved: bool) -> String {
    let from = if moved {
        "the world after the `--do` actions"
    } else {
        "the world's initial state"
    };
    let mut s = String::new();
    if plan.steps.is_empty() {
        s.push_str(&format!(
            "`{goal}` already holds in {from}: nothing to do\n"
        ));
        return s;
    }
    let n = plan.steps.len();
    s.push_str(&format!(
        "plan to `{goal}` from {from}: {n} action{}, cost {:.2} ({} predicted states searched)\n",
        if n == 1 { "" } else { "s" },
        plan.cost,
        plan.explored
    ));
    let width = plan
        .steps
        .iter()
        .map(|st| st.call.to_string().len())
        .max()
        .unwrap_or(0);
    for (i, st) in plan.steps.iter().enumerate() {
        let chain = st
            .chain
            .map(|c| format!("  (chain {c})"))
            .unwrap_or_default();
        s.push_str(&format!(
            "  {:>2}. {:<width$}  {}{chain}\n",
            i + 1,
            st.call.to_string(),
            st.schema
        ));
    }
    s.push_str("expected afterwards:\n");
    for (name, props) in reader.state_of(plan.expected()) {
        let p: Vec<String> = props.iter().map(|(k, v)| format!("{k}: {v}")).collect();
        s.push_str(&format!("  {name} {{ {} }}\n", p.join(", ")));
    }
    s
}
