//! `dps graph --format pddl` (issue 13): the learned schemas as a STRIPS domain, the world and
//! a goal as a problem. `.ci/pddl.sh` has pyperplan solve it; here the text itself is checked,
//! and a breadth-first search over the exported actions (a planner of a few lines, reading
//! only the PDDL) finds the plan that `dps simulate` then runs.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::{dps, tmp};

fn export(goal: &str, tag: &str) -> (String, String) {
    let memory = tmp(&format!("{tag}-exp2.json"));
    let (code, _, err) = dps(&[
        "run",
        "scenarios/experiment-2-sim.dps",
        "--seed",
        "1",
        // The memory the expected facts and schema ids were read off (ties: random, the
        // default before session 13).
        "--set",
        "ties=random",
        "-q",
        "--memory-out",
        memory.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    let problem = tmp(&format!("{tag}-problem.pddl"));
    let (code, domain, err) = dps(&[
        "graph",
        "scenarios/experiment-2-sim.dps",
        "--memory-in",
        memory.to_str().unwrap_or_default(),
        "--format",
        "pddl",
        "--goal",
        goal,
        "--problem",
        problem.to_str().unwrap_or_default(),
    ]);
    assert_eq!(code, 0, "{err}");
    (
        domain,
        std::fs::read_to_string(&problem).unwrap_or_default(),
    )
}

/// One ground STRIPS action as the export writes it.
#[derive(Debug)]
struct Action {
    name: String,
    pre: BTreeSet<String>,
    add: BTreeSet<String>,
    del: BTreeSet<String>,
}

/// The atoms `(x)` and `(not (x))` of one line.
fn atoms(text: &str) -> (BTreeSet<String>, BTreeSet<String>) {
    let mut pos = BTreeSet::new();
    let mut neg = BTreeSet::new();
    let mut rest = text;
    while let Some(i) = rest.find('(') {
        rest = &rest[i + 1..];
        if let Some(r) = rest.strip_prefix("not (") {
            let end = r.find(')').unwrap_or(r.len());
            neg.insert(r[..end].to_string());
            rest = &r[end..];
        } else {
            let end = rest.find(')').unwrap_or(rest.len());
            let a = &rest[..end];
            if a != "and" && !a.is_empty() && !a.contains(' ') {
                pos.insert(a.to_string());
            }
            rest = &rest[end..];
        }
    }
    pos.remove("and");
    (pos, neg)
}

fn actions(domain: &str) -> Vec<Action> {
    let lines: Vec<&str> = domain.lines().collect();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        let Some(name) = l.trim().strip_prefix("(:action ") else {
            continue;
        };
        let pre = lines[i + 2].trim().trim_start_matches(":precondition");
        let eff = lines[i + 3].trim().trim_start_matches(":effect");
        let (pre, _) = atoms(pre);
        let (add, del) = atoms(eff);
        out.push(Action {
            name: name.to_string(),
            pre,
            add,
            del,
        });
    }
    out
}

/// Breadth-first search over the ground actions: the shortest plan to `goal-reached`.
fn solve(domain: &str, problem: &str) -> Option<Vec<String>> {
    let acts = actions(domain);
    let init_line = problem.lines().find(|l| l.contains("(:init"))?;
    let (init, _) = atoms(init_line.trim().trim_start_matches("(:init"));
    let mut seen: BTreeMap<BTreeSet<String>, ()> = BTreeMap::new();
    let mut queue = VecDeque::from([(init.clone(), Vec::<String>::new())]);
    seen.insert(init, ());
    while let Some((s, plan)) = queue.pop_front() {
        if s.contains("goal-reached") {
            return Some(plan);
        }
        for a in &acts {
            if a.pre.is_subset(&s) {
                let mut n: BTreeSet<String> = s.difference(&a.del).cloned().collect();
                n.extend(a.add.iter().cloned());
                if seen.insert(n.clone(), ()).is_none() {
                    let mut p = plan.clone();
                    p.push(a.name.clone());
                    queue.push_back((n, p));
                }
            }
        }
    }
    None
}

/// `reach-1-3--s27-0` → `reach 1 3`.
fn call_of(action: &str) -> String {
    action
        .split("--")
        .next()
        .unwrap_or_default()
        .replace('-', " ")
}

#[test]
fn the_export_is_strips_with_the_world_now_and_the_goal() {
    let (domain, problem) = export("gone(cube)", "text");
    assert!(
        domain.contains("(define (domain experiment-2-sim)"),
        "{domain}"
    );
    assert!(domain.contains("(:requirements :strips)"));
    // The initial perception: the cube, the hole and the hand at (0, 0), open.
    let facts: BTreeMap<String, String> = domain
        .lines()
        .filter_map(|l| {
            let l = l.trim();
            let (atom, what) = l.split_once(" ; ")?;
            Some((atom.trim_matches(['(', ')']).to_string(), what.to_string()))
        })
        .collect();
    let init_line = problem
        .lines()
        .find(|l| l.contains("(:init"))
        .unwrap_or_default();
    let (init, _) = atoms(init_line.trim().trim_start_matches("(:init"));
    let init: BTreeSet<&str> = init.iter().map(|a| facts[a].as_str()).collect();
    assert_eq!(
        init,
        BTreeSet::from([
            "visual { colour: red, shape: cube, x: 1, y: 3 }",
            "visual { colour: green, shape: cube, x: 3, y: 1 }",
            "proprioception { grip: 0.0, x: 0, y: 0 } (body)",
        ])
    );
    assert!(
        problem.contains("(:goal (and (goal-reached)))"),
        "{problem}"
    );
    // Only the learned release over the hole (s31) reaches the goal.
    let acts = actions(&domain);
    let reaching: BTreeSet<String> = acts
        .iter()
        .filter(|a| a.add.contains("goal-reached"))
        .map(|a| a.name.split("--").nth(1).unwrap_or_default().to_string())
        .collect();
    assert_eq!(reaching, BTreeSet::from(["s31-0".to_string()]));
    // Every action name is a valid PDDL name.
    for a in &acts {
        assert!(
            a.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'),
            "{}",
            a.name
        );
    }
}

#[test]
fn a_plan_of_the_exported_problem_runs_in_simulate_and_drops_the_cube() {
    let (domain, problem) = export("gone(cube)", "solve");
    let plan = solve(&domain, &problem).unwrap_or_else(|| panic!("no plan"));
    let calls: Vec<String> = plan.iter().map(|a| call_of(a)).collect();
    assert_eq!(calls, ["reach 1 3", "grasp", "reach 3 1", "release"]);
    let mut args = vec!["simulate", "scenarios/experiment-2-sim.dps"];
    for c in &calls {
        args.push("--do");
        args.push(c);
    }
    let (code, out, err) = dps(&args);
    assert_eq!(code, 0, "{err}");
    let last = out.rsplit("after ").next().unwrap_or_default();
    assert!(last.starts_with("release"), "{last}");
    assert!(!last.contains("object cube"), "{last}");
    assert!(last.contains("object hole"), "{last}");
}

#[test]
fn a_goal_on_the_hand_alone_is_one_bootstrap_reach() {
    let (domain, problem) = export("hand.at == (2, 2)", "hand");
    let plan = solve(&domain, &problem).unwrap_or_else(|| panic!("no plan"));
    let calls: Vec<String> = plan.iter().map(|a| call_of(a)).collect();
    assert_eq!(calls, ["reach 2 2"]);
}

#[test]
fn pddl_options_are_checked() {
    let (code, _, err) = dps(&[
        "graph",
        "scenarios/experiment-2-sim.dps",
        "--format",
        "pddl",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--goal"), "{err}");
    let (code, _, err) = dps(&[
        "graph",
        "scenarios/experiment-2-sim.dps",
        "--goal",
        "gone(cube)",
    ]);
    assert_eq!(code, 2, "{err}");
    // The problem may not overwrite the scenario.
    let (code, _, err) = dps(&[
        "graph",
        "scenarios/experiment-2-sim.dps",
        "--format",
        "pddl",
        "--goal",
        "gone(cube)",
        "--problem",
        "scenarios/experiment-2-sim.dps",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("input file"), "{err}");
}
