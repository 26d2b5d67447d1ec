//! The language as a whole: the shipped files check, scenarios mean what CONTRACT.md fixes,
//! bad input never panics, and the editors know every keyword.

use std::path::{Path, PathBuf};
use std::process::Command;

use dps::agent::config::ExcitationModel;
use dps::body::{ActionCall, Value};
use dps::model::{BottleItem, PerceptionSource, StageOp, load, load_str};

fn files(dir: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "dps"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_scenario_and_stdlib_file_checks_clean() {
    let all: Vec<PathBuf> = files("scenarios")
        .into_iter()
        .chain(files("scenarios/suite"))
        .chain(files("scenarios/examples"))
        .chain(files("stdlib"))
        .collect();
    assert!(all.len() >= 25, "{all:?}");
    for f in all {
        if let Err(d) = load(&f) {
            panic!("{} does not check:\n{d}", f.display());
        }
    }
    // And as embedded in the binary.
    for (name, _) in dps::model::stdlib::MODULES {
        assert!(
            load_str("t.dps", &format!("use std::{name}")).is_ok(),
            "std::{name}"
        );
    }
}

/// The world suite (`dps eval scenarios/suite`): at least ten worlds, each saying what it tests,
/// its goal and its fewest actions, with a `play` stage, a reset and an `exploit` stage.
#[test]
fn the_suite_worlds_say_what_they_test_and_play_then_exploit() {
    let suite = files("scenarios/suite");
    assert!(suite.len() >= 10, "{suite:?}");
    for f in suite {
        let text = std::fs::read_to_string(&f).unwrap_or_default();
        for part in ["// Suite:", "// Tests:", "// Goal:", "// Fewest actions:"] {
            assert!(text.contains(part), "{} has no `{part}`", f.display());
        }
        let s = load(&f).unwrap_or_else(|d| panic!("{}: {d}", f.display()));
        let names: Vec<&str> = s.stages.iter().map(|st| st.name.as_str()).collect();
        assert_eq!(names, ["play", "exploit"], "{}", f.display());
        for st in &s.stages {
            assert!(st.until.is_some() && st.limit.is_some(), "{}", f.display());
        }
        assert_eq!(
            s.stages[1].on_start.first(),
            Some(&StageOp::ResetWorld),
            "{}: the exploit stage starts from a reset world",
            f.display()
        );
    }
}

#[test]
fn the_paper_scenarios_exist_with_a_header_citing_the_paper() {
    for name in [
        "experiment-1a-identical",
        "experiment-1a-blue-cube",
        "experiment-1a-red-ball",
        "experiment-1a-blue-ball",
        "experiment-1b",
        "experiment-2-sim",
        "experiment-2-icub",
    ] {
        let text = std::fs::read_to_string(format!("scenarios/{name}.dps")).expect(name);
        let header: String = text.lines().take(4).collect();
        assert!(
            header.contains("Kumar et al. 2018, section"),
            "{name}: {header}"
        );
    }
}

#[test]
fn experiment_2_is_what_the_contract_fixes() {
    let s = load(Path::new("scenarios/experiment-2-sim.dps")).unwrap();
    assert_eq!((s.world.width, s.world.height), (5, 5));
    let names: Vec<&str> = s.world.entities.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["hand", "cube", "hole"]);
    // 25 reaches, grasp, release.
    assert_eq!(s.agent.bootstrap.len(), 27);
    let reach = s
        .agent
        .bootstrap
        .iter()
        .find(|b| b.action == ActionCall::new("reach", vec![Value::Int(2), Value::Int(3)]))
        .expect("reach 2 3 is bootstrapped");
    assert_eq!(reach.post.len(), 1);
    assert_eq!(reach.post[0].sensor, "proprioception");
    assert!(reach.post[0].body);
    assert_eq!(reach.post[0].props.len(), 2);
    assert_eq!(reach.post[0].get("x"), Some(&Value::Int(2)));
    assert_eq!(reach.post[0].get("y"), Some(&Value::Int(3)));
    let grasp = s
        .agent
        .bootstrap
        .iter()
        .find(|b| b.action.name == "grasp")
        .unwrap();
    assert!(grasp.post.is_empty() && grasp.action.args.is_empty());
    let w = s.agent.weights;
    assert_eq!(
        (w.similarity, w.novelty, w.object, w.schema),
        (0.5, 0.5, 0.6, 0.4)
    );
    assert_eq!(s.agent.chain_limit, 5);
    // No `excitation` line: the default preset.
    assert_eq!(s.agent.excitation, ExcitationModel::Play);
    // play until the cube is gone, at most 100; reset; exploit at most 5.
    assert_eq!(s.stages.len(), 2);
    assert_eq!(s.stages[0].name, "play");
    assert_eq!(s.stages[0].limit, Some(100));
    assert!(s.stages[0].until.is_some() && s.stages[0].on_start.is_empty());
    assert_eq!(s.stages[1].name, "exploit");
    assert_eq!(s.stages[1].limit, Some(5));
    assert_eq!(s.stages[1].on_start, vec![StageOp::ResetWorld]);
}

#[test]
fn experiment_1a_familiarises_then_tests_with_the_hand_reset_after_each() {
    for (file, colour, shape) in [
        ("identical", "red", "cube"),
        ("blue-cube", "blue", "cube"),
        ("red-ball", "red", "ball"),
        ("blue-ball", "blue", "ball"),
    ] {
        let s = load(Path::new(&format!("scenarios/experiment-1a-{file}.dps"))).unwrap();
        let names: Vec<&str> = s.world.entities.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(names, ["hand", "familiar"]);
        assert_eq!(
            s.agent.bootstrap.len(),
            25,
            "{file}: only the reach bootstrap"
        );
        assert!(s.agent.bootstrap.iter().all(|b| b.action.name == "reach"));
        let [fam, test] = &s.stages[..] else {
            panic!("{file}: two stages")
        };
        assert_eq!((fam.name.as_str(), fam.limit), ("familiarise", Some(4)));
        assert_eq!(fam.after_each, vec![StageOp::ResetEntity("hand".into())]);
        assert_eq!((test.name.as_str(), test.limit), ("test", Some(3)));
        assert_eq!(test.after_each, vec![StageOp::ResetEntity("hand".into())]);
        let [StageOp::Add(novel)] = &test.on_start[..] else {
            panic!("{file}: adds novel")
        };
        assert_eq!(novel.name, "novel");
        assert_eq!(
            novel.props.get("colour").map(|v| v.to_string()).as_deref(),
            Some(colour)
        );
        assert_eq!(
            novel.props.get("shape").map(|v| v.to_string()).as_deref(),
            Some(shape)
        );
        let feel = if shape == "ball" { "soft" } else { "hard" };
        assert_eq!(
            novel.props.get("feel").map(|v| v.to_string()).as_deref(),
            Some(feel)
        );
        assert_eq!(
            novel.props.get("at"),
            Some(&dps::model::Val::Position(3, 1))
        );
    }
}

#[test]
fn experiment_1b_has_only_press_and_squish() {
    let s = load(Path::new("scenarios/experiment-1b.dps")).unwrap();
    let actions: Vec<&str> = s
        .world
        .actions
        .iter()
        .map(|a| a.spec.name.as_str())
        .collect();
    assert_eq!(actions, ["press", "squish"]);
    let boot: Vec<&str> = s
        .agent
        .bootstrap
        .iter()
        .map(|b| b.action.name.as_str())
        .collect();
    assert_eq!(boot, ["press", "squish"]);
    assert_eq!(s.stages.len(), 1);
    assert_eq!(s.stages[0].limit, Some(10));
}

#[test]
fn experiment_2_icub_uses_gaze_parameters_tolerance_and_hardware() {
    let s = load(Path::new("scenarios/experiment-2-icub.dps")).unwrap();
    assert_eq!(s.agent.tolerance, 0.10);
    let w = s.agent.weights;
    assert_eq!(
        (w.similarity, w.novelty, w.object, w.schema),
        (0.5, 0.5, 0.5, 0.5)
    );
    let reach = s.world.action("reach").unwrap();
    let params: Vec<&str> = reach.spec.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(params, ["gaze_x", "gaze_y"]);
    // The bootstrap reach to cell (1, 3) aims at gaze (25, 75).
    assert!(s.agent.bootstrap.iter().any(|b| b.action
        == ActionCall::new("reach", vec![Value::Float(25.0), Value::Float(75.0)])
        && b.post[0].get("gaze_x") == Some(&Value::Float(25.0))));

    let sandbox = s.hardware_profile("sandbox").expect("sandbox profile");
    assert_eq!(sandbox.command_port, "/sandbox/ActionsCommand:i");
    assert_eq!(
        sandbox.status_port.as_deref(),
        Some("/sandbox/ActionStatus:o")
    );
    assert_eq!(sandbox.success, ["SUCCESS"]);
    assert_eq!(
        sandbox.perception,
        PerceptionSource::Read {
            port: "/sandbox/Sensors:o".into()
        }
    );
    let call = ActionCall::new("reach", vec![Value::Float(50.0), Value::Float(25.0)]);
    assert_eq!(
        sandbox.actions["reach"].instantiate(&reach.spec, &call),
        Some(vec![
            BottleItem::Word("reach".into()),
            BottleItem::Word("x".into()),
            BottleItem::Float(50.0),
            BottleItem::Word("y".into()),
            BottleItem::Float(25.0),
        ])
    );

    assert_eq!(sandbox.home, Some(vec![BottleItem::Word("home".into())]));

    let are = s.hardware_profile("icub-are").expect("icub-are profile");
    assert_eq!(
        are.home,
        Some(vec![
            BottleItem::Word("home".into()),
            BottleItem::Word("all".into())
        ])
    );
    assert_eq!(are.command_port, "/actionsRenderingEngine/cmd:io");
    assert_eq!(are.success, ["[ack]"]);
    // ARE has no `release`.
    let release = &are.actions["release"];
    assert!(
        !release.text.split_whitespace().any(|w| w == "release"),
        "{}",
        release.text
    );
    // x = -0.45 + 0.0025 * 25 = -0.3875 m, y = -0.15 + 0.003 * 50 = 0 m, z = -0.05 m.
    let Some(items) = are.actions["reach"].instantiate(&reach.spec, &call) else {
        panic!()
    };
    let BottleItem::List(target) = &items[1] else {
        panic!("{items:?}")
    };
    let nums: Vec<f64> = target
        .iter()
        .map(|i| match i {
            BottleItem::Float(f) => *f,
            other => panic!("{other:?}"),
        })
        .collect();
    assert!(
        (nums[0] + 0.3875).abs() < 1e-12 && nums[1].abs() < 1e-12 && (nums[2] + 0.05).abs() < 1e-12,
        "{nums:?}"
    );
    // Normalisation: hue 180 degrees of 0..360 is 50.
    let colour = are
        .observations
        .iter()
        .find(|o| o.reply_name == "colour")
        .unwrap();
    let hue = colour.fields.iter().find(|f| f.prop == "hue").unwrap();
    assert_eq!(hue.normalise(180.0), 50.0);
    assert_eq!(hue.normalise(720.0), 100.0);
}

#[test]
fn agent_block_settings_are_read() {
    let s = load_str(
        "t.dps",
        "agent { weights { similarity: 0.7, object: 0.3 } excitation authors chain limit 3
                 motor program after 6 successes at 90% tolerance 0.05 }",
    )
    .unwrap();
    let a = s.agent;
    assert_eq!((a.weights.similarity, a.weights.object), (0.7, 0.3));
    // Partners follow.
    assert!((a.weights.novelty - 0.3).abs() < 1e-12 && (a.weights.schema - 0.7).abs() < 1e-12);
    assert_eq!(a.excitation, ExcitationModel::Authors);
    assert_eq!(a.chain_limit, 3);
    assert_eq!(a.motor_program.min_successes, 6);
    assert!((a.motor_program.min_rate - 0.9).abs() < 1e-12);
    assert_eq!(a.tolerance, 0.05);
    // Defaults without an agent block.
    let d = load_str("t.dps", "").unwrap().agent;
    assert_eq!(d, dps::agent::config::AgentConfig::default());
}

#[test]
fn every_problem_is_reported_not_only_the_first() {
    let d = load_str(
        "t.dps",
        "use std::grid\nbody hand { at: (9, 9) }\nobject c { colour: red, shap: cube, at: (1, 1) }\nrule r: on grap => remove c\nagent { weights { similarity: 2 } }",
    )
    .unwrap_err();
    assert_eq!(
        d.codes(),
        [
            "dps::check::outside_grid",
            "dps::check::unknown_property",
            "dps::check::unknown_action",
            "dps::check::range"
        ]
    );
}

#[test]
fn comments_and_header_are_accepted() {
    let s = load_str(
        "t.dps",
        "dps 1 /* block\n comment */ use std::grid // line\nbody hand { at: (0, 0) } /* */",
    )
    .unwrap();
    assert_eq!(s.version.as_deref(), Some("1"));
}

fn check_no_panic(name: &str, bytes: &[u8]) -> dps::model::Diagnostics {
    let dir = std::env::temp_dir().join(format!("dps-lang-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let out = std::panic::catch_unwind(|| load(&path));
    let _ = std::fs::remove_file(&path);
    match out {
        Ok(Err(d)) => d,
        Ok(Ok(_)) => panic!("{name}: no diagnostic"),
        Err(_) => panic!("{name}: panicked"),
    }
}

#[test]
fn bad_input_gives_diagnostics_never_panics() {
    // Binary garbage (a fixed pseudo-random sequence).
    let mut x: u32 = 12345;
    let garbage: Vec<u8> = (0..4096)
        .map(|_| {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (x >> 16) as u8
        })
        .collect();
    assert_eq!(
        check_no_panic("garbage.dps", &garbage).codes(),
        ["dps::parse::not_utf8"]
    );
    assert_eq!(
        check_no_panic("latin1.dps", b"object caf\xe9 {}").codes(),
        ["dps::parse::not_utf8"]
    );
    // Printable garbage.
    let printable: String = garbage.iter().map(|b| (b % 94 + 33) as char).collect();
    assert_eq!(
        check_no_panic("printable.dps", printable.as_bytes()).codes(),
        ["dps::parse::syntax"]
    );
    // 10,000 nested brackets of each kind, and 10,000 `not`s and minus signs.
    for (o, c) in [("(", ")"), ("{", "}"), ("[", "]")] {
        let deep = format!(
            "rule r: on a when {}true{} => remove o",
            o.repeat(10_000),
            c.repeat(10_000)
        );
        assert_eq!(
            check_no_panic("deep.dps", deep.as_bytes()).codes(),
            ["dps::parse::too_deep"]
        );
    }
    let nots = format!(
        "use std::grid\nrule r: on grasp when object o, {}o.held => remove o",
        "not ".repeat(10_000)
    );
    assert!(load_str("nots.dps", &nots).is_ok());
    let negs = format!(
        "use std::grid\nrule r: on grasp when object o, {}1 == 1 => remove o",
        "- ".repeat(10_000)
    );
    assert!(load_str("negs.dps", &negs).is_ok());
    // Long chains are refused before they can be deep; the longest allowed chain checks and
    // runs (on a test thread's small stack).
    let chain = format!(
        "use std::grid\nrule r: on grasp when body b, {} == 1 => remove b",
        vec!["1"; 100_000].join(" + ")
    );
    assert_eq!(
        check_no_panic("chain.dps", chain.as_bytes()).codes(),
        ["dps::parse::too_complex"]
    );
    let ands = format!(
        "use std::grid\nrule r: on grasp when body b, {} => remove b",
        vec!["true"; 100_000].join(" and ")
    );
    assert_eq!(
        check_no_panic("ands.dps", ands.as_bytes()).codes(),
        ["dps::parse::too_complex"]
    );
    let clauses = format!(
        "use std::grid\nrule r: on grasp when body b, {} => remove b",
        vec!["true"; 100_000].join(", ")
    );
    assert_eq!(
        check_no_panic("clauses.dps", clauses.as_bytes()).codes(),
        ["dps::parse::too_complex"]
    );
    let longest = format!(
        "use std::grid\nbody hand {{ at: (0, 0) }}\nrule r: on grasp when body b, {} == 499 => remove b",
        vec!["1"; 499].join(" + ")
    );
    let s = load_str("longest.dps", &longest).unwrap_or_else(|d| panic!("{d}"));
    let mut w = dps::world::World::new(&s, 0);
    w.perform(&ActionCall::new("grasp", vec![])).unwrap();
    assert!(
        !w.state().contains_key("hand"),
        "the rule fired: 499 ones make 499"
    );
    // Huge numbers.
    let huge = "use std::grid\ngrid 99999999999999999999 x 5\nproperty q: float = 1e999\nproperty z: int = 99999999999999999999";
    assert_eq!(
        check_no_panic("huge.dps", huge.as_bytes()).codes(),
        [
            "dps::check::range",
            "dps::check::number",
            "dps::check::number"
        ]
    );
    let far = "use std::grid\nbody hand { at: (99999999999999999999, -99999999999999999999) }";
    assert!(!check_no_panic("far.dps", far.as_bytes()).is_empty());
    // A 10 MB file of one long word, and one of many lines.
    let big = "a".repeat(10 * 1024 * 1024);
    assert_eq!(
        check_no_panic("big.dps", big.as_bytes()).codes(),
        ["dps::parse::syntax"]
    );
    let lines = "use std::grid\n".to_string() + &"object o { colour: red }\n".repeat(400_000);
    let d = check_no_panic("lines.dps", lines.as_bytes());
    assert!(d.codes().contains(&"dps::check::duplicate"));
    // Too big to read at all.
    let too_big = vec![b' '; 17 * 1024 * 1024];
    assert_eq!(
        check_no_panic("too-big.dps", &too_big).codes(),
        ["dps::load::too_big"]
    );
}

#[test]
fn empty_files_and_folders() {
    assert!(load_str("empty.dps", "").is_ok());
    assert!(load_str("blank.dps", "  \n// nothing\n").is_ok());
    let d = load(Path::new("scenarios")).unwrap_err();
    assert_eq!(d.codes(), ["dps::load::unreadable"]);
}

fn dps(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn dps_check_exit_codes_and_json() {
    let (code, out, _) = dps(&["check", "scenarios/experiment-2-sim.dps", "stdlib/grid.dps"]);
    assert_eq!(code, 0);
    assert!(out.contains("experiment-2-sim.dps: ok"));
    let (code, _, err) = dps(&[
        "check",
        "tests/ui/check_weights_sum.dps",
        "tests/ui/check_unknown_action.dps",
    ]);
    assert_eq!(code, 1);
    assert!(
        err.contains("dps::check::weights_sum") && err.contains("dps::check::unknown_action"),
        "{err}"
    );
    let (code, _, _) = dps(&["check"]);
    assert_eq!(code, 2);
    // A folder is its .dps files.
    let (code, out, err) = dps(&["check", "scenarios"]);
    assert_eq!(code, 0, "{err}");
    let shipped = std::fs::read_dir("scenarios")
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "dps"))
        .count();
    assert!(shipped >= 7);
    assert_eq!(out.lines().count(), shipped, "{out}");
    let (code, _, err) = dps(&[
        "--error-format",
        "json",
        "check",
        "tests/ui/check_unknown_action.dps",
    ]);
    assert_eq!(code, 1);
    let first = err.lines().next().unwrap_or_default();
    let v: serde_json::Value =
        serde_json::from_str(first).unwrap_or_else(|e| panic!("{e}: {first}"));
    assert_eq!(v["code"], "dps::check::unknown_action");
    assert_eq!(v["filename"], "tests/ui/check_unknown_action.dps");
    assert_eq!(v["help"], "did you mean `grasp`?");
    assert!(v["labels"][0]["span"]["offset"].as_u64().is_some());
}

#[test]
fn dps_simulate_runs_actions_by_hand() {
    let (code, out, err) = dps(&[
        "simulate",
        "scenarios/experiment-2-sim.dps",
        "--do",
        "reach 1 3",
        "--do",
        "grasp",
        "--do",
        "reach 3 1",
        "--do",
        "release",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("after reach 1 3") && out.contains("touch { feel: hard, holding: false }"),
        "{out}"
    );
    let last = out.rsplit("after release").next().unwrap_or_default();
    assert!(
        !last.contains("object cube") && last.contains("object hole"),
        "{last}"
    );
    let (code, out, err) = dps(&[
        "simulate",
        "scenarios/experiment-2-sim.dps",
        "--do",
        "grasp",
        "--do",
        "reach 7 0",
    ]);
    assert_eq!(code, 1);
    assert!(
        out.is_empty(),
        "nothing runs when an action is invalid: {out}"
    );
    assert!(err.contains("dps::simulate::out_of_range"), "{err}");
}

#[test]
fn every_keyword_of_the_grammar_is_highlighted() {
    let pest = std::fs::read_to_string("grammar/dps.pest").unwrap();
    // The string literals of the grammar (comments skipped, escapes honoured).
    let mut literals: Vec<String> = Vec::new();
    let mut chars = pest.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
            }
            '"' => {
                let mut lit = String::new();
                while let Some(c) = chars.next() {
                    match c {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        c => lit.push(c),
                    }
                }
                literals.push(lit);
            }
            _ => {}
        }
    }
    let mut keywords: Vec<String> = Vec::new();
    for part in &literals {
        // Quoted words of two letters or more; `x` (grid 5 x 5), `s` (60s) and the exponent `e`
        // are matched by the number patterns instead.
        if part.len() >= 2 && part.chars().all(|c| c.is_ascii_lowercase()) {
            keywords.push(part.to_string());
        }
    }
    keywords.sort();
    keywords.dedup();
    assert!(keywords.len() > 60, "{keywords:?}");
    let tm: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("editors/vscode/syntaxes/dps.tmLanguage.json").unwrap(),
    )
    .unwrap();
    let mut highlighted: Vec<String> = Vec::new();
    fn collect(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(m) => {
                if let Some(serde_json::Value::String(re)) = m.get("match") {
                    // Alternations of plain words inside `\b(...)\b`.
                    for group in re.split("\\b(").skip(1) {
                        let words = group.split(")\\b").next().unwrap_or_default();
                        out.extend(words.split('|').map(str::to_string));
                    }
                }
                m.values().for_each(|x| collect(x, out));
            }
            serde_json::Value::Array(a) => a.iter().for_each(|x| collect(x, out)),
            _ => {}
        }
    }
    collect(&tm, &mut highlighted);
    let vim = std::fs::read_to_string("editors/vim/syntax/dps.vim").unwrap();
    let vim_words: Vec<&str> = vim
        .lines()
        .filter(|l| l.starts_with("syn keyword"))
        .flat_map(|l| l.split_whitespace().skip(3))
        .collect();
    for k in &keywords {
        assert!(
            highlighted.contains(k),
            "`{k}` is not highlighted by the TextMate grammar"
        );
        assert!(
            vim_words.contains(&k.as_str()) || k == "dps",
            "`{k}` is not highlighted by the vim syntax"
        );
    }
}

#[test]
fn a_body_with_a_bad_position_is_still_a_body() {
    let src = "use std::grid\nuse std::senses\ngrid 5 x 5\nbody hand { at: (0, 9) }\nobject cube { colour: red, shape: cube, at: (1, 3) }\n";
    match dps::model::load_str("bad-body.dps", src) {
        Ok(_) => panic!("a body outside the grid must not check"),
        Err(d) => assert_eq!(d.codes(), ["dps::check::outside_grid"]),
    }
}

#[test]
fn bootstraps_may_list_values_and_expand_them_in_order() {
    let src = "use std::grid\nuse std::senses\n\
               action push(dir: {left, right, up, down}, force: int -2..2)\n\
               agent { bootstrap push(d, f) for d in {right, left}, f in {-1, 1} }";
    let s = load_str("t.dps", src).unwrap_or_else(|d| panic!("{d}"));
    let calls: Vec<String> = s
        .agent
        .bootstrap
        .iter()
        .map(|b| b.action.to_string())
        .collect();
    // Generators left to right, each in the order written.
    assert_eq!(
        calls,
        [
            "push right -1",
            "push right 1",
            "push left -1",
            "push left 1"
        ]
    );
}

#[test]
fn a_range_for_a_symbol_parameter_says_to_list_the_symbols() {
    let src = "use std::grid\naction push(hand: {left, right})\n\
               agent { bootstrap push(h) for h in 0..1 }";
    let d = load_str("t.dps", src).unwrap_err();
    assert_eq!(d.codes(), ["dps::check::type"]);
    let p = &d.problems[0];
    assert!(
        p.message.contains("`h` is a whole number")
            && p.message
                .contains("parameter `hand` of `push` takes a symbol"),
        "{}",
        p.message
    );
    assert_eq!(
        p.help.as_deref(),
        Some("`hand` is one of `left`, `right`: list the values, e.g. `for h in {left, right}`")
    );
    // A value the parameter does not take is named, with the parameter and the action.
    let src = "use std::grid\naction push(hand: {left, right})\n\
               agent { bootstrap push(h) for h in {left, middle} }";
    let d = load_str("t.dps", src).unwrap_err();
    assert_eq!(d.codes(), ["dps::check::range"]);
    assert!(
        d.problems[0]
            .message
            .contains("`h` is `middle`, which does not fit parameter `hand` of `push`"),
        "{}",
        d.problems[0].message
    );
    // Mixed and repeated values.
    for (set, code) in [
        ("{left, 1}", "dps::check::type"),
        ("{left, left}", "dps::check::duplicate"),
    ] {
        let src = format!(
            "use std::grid\naction push(hand: {{left, right}})\nagent {{ bootstrap push(h) for h in {set} }}"
        );
        assert_eq!(
            load_str("t.dps", &src).unwrap_err().codes(),
            [code],
            "{set}"
        );
    }
}

#[test]
fn the_grid_is_read_as_width_height_and_inside() {
    let base = "use std::grid\nbody hand { at: (0, 0) }\naction a\n";
    for (rule, code) in [
        (
            "rule r: on a when body b, grid => remove b",
            "dps::check::type",
        ),
        (
            "rule r: on a when body b, grid.depth > 1 => remove b",
            "dps::check::unknown_property",
        ),
        (
            "rule r: on a when body b, inside(1, 2, 3) => remove b",
            "dps::check::arity",
        ),
        (
            "rule r: on a when body b, inside(b) => remove b",
            "dps::check::type",
        ),
    ] {
        let d = load_str("t.dps", &format!("{base}{rule}")).unwrap_err();
        assert_eq!(d.codes(), [code], "{rule}");
    }
    let ok = format!(
        "{base}rule r: on a when body b, inside(b.at), inside(grid.width - 1, grid.height - 1), \
         not inside(grid.width, 0), not inside(-1, 0) => remove b"
    );
    let s = load_str("t.dps", &ok).unwrap_or_else(|d| panic!("{d}"));
    let mut w = dps::world::World::new(&s, 0);
    w.perform(&ActionCall::new("a", vec![])).unwrap();
    assert!(
        !w.state().contains_key("hand"),
        "every test held on a 5 x 5 grid"
    );
}

/// Every diagnostic code the program can print is in docs/language.md's tables.
#[test]
fn every_diagnostic_code_is_documented() {
    fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                rust_files(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut sources = Vec::new();
    rust_files(Path::new("src"), &mut sources);
    let docs = std::fs::read_to_string("docs/language.md").unwrap_or_default();
    let mut codes = std::collections::BTreeSet::new();
    for f in &sources {
        let text = std::fs::read_to_string(f).unwrap_or_default();
        // A code is written as a string (`"dps::check::type"`) or in `code(dps::run::body)`.
        for start in ["\"dps::", "code(dps::"] {
            for (i, _) in text.match_indices(start) {
                let from = i + start.len() - "dps::".len();
                let code: String = text[from..]
                    .chars()
                    .take_while(|c| {
                        c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_' || *c == ':'
                    })
                    .collect();
                let code = code.trim_end_matches(':').to_string();
                if code.len() > "dps::".len() {
                    codes.insert(code);
                }
            }
        }
    }
    assert!(codes.len() > 80, "{codes:?}");
    let missing: Vec<&String> = codes
        .iter()
        .filter(|c| !docs.contains(&format!("`{c}`")))
        .collect();
    assert!(missing.is_empty(), "not in docs/language.md: {missing:?}");
}
