//! Faults and signals in a run (issue 10): nothing learned is lost, no input is destroyed,
//! a memory is checked against the scenario it is used with.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn dps_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("cannot run dps: {e}"));
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn dps(args: &[&str]) -> (i32, String, String) {
    dps_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

/// A fresh folder for one test.
fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dps-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    dir
}

/// A small scenario: reach over a `size` × `size` grid, one stage of `steps` executions.
fn scenario(size: u32, steps: u32) -> String {
    format!(
        "dps 1\nuse std::grid\nuse std::senses\ngrid {size} x {size}\nbody hand {{ at: (0, 0) }}\n\
         object cube {{ colour: red, shape: cube, feel: hard, at: (1, 1) }}\n\
         agent {{\n  weights {{ similarity: 0.5, novelty: 0.5, object: 0.6, schema: 0.4 }}\n\
         bootstrap reach(x, y) for cell(x, y) expect proprioception {{ x: x, y: y }}\n  bootstrap grasp\n}}\n\
         experiment {{\n  stage play {{ run {steps} }}\n}}\n"
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap_or_default()
}

// ---- item 3: the memory is written through an exclusive temporary file ----

#[cfg(unix)]
#[test]
fn a_symlink_planted_where_the_temporary_file_used_to_go_is_not_followed() {
    let dir = folder("symlink");
    let sc = dir.join("s.dps");
    std::fs::write(&sc, scenario(3, 2)).unwrap();
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let memory = dir.join("m.json");
    std::os::unix::fs::symlink(&victim, dir.join("m.dps-tmp")).unwrap();
    let (code, _, err) = dps(&["run", s(&sc), "--quiet", "--memory-out", s(&memory)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&memory).unwrap()).unwrap();
    assert_eq!(m["version"], 1);
    // no temporary file is left behind: the scenario, the victim, its link and the memory
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 4, "{names:?}");
}

#[test]
fn concurrent_runs_writing_one_memory_never_mix_their_files() {
    let dir = folder("concurrent");
    let sc = dir.join("s.dps");
    std::fs::write(&sc, scenario(3, 5)).unwrap();
    let memory = dir.join("m.json");
    let children: Vec<_> = (0..4)
        .map(|_| {
            Command::new(env!("CARGO_BIN_EXE_dps"))
                .args(["run", s(&sc), "--quiet", "--memory-out", s(&memory)])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let text = std::fs::read_to_string(&memory).unwrap();
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(m["time"], 5);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
}

// ---- item 8: an output that is an input is refused ----

#[test]
fn an_output_naming_an_input_is_a_usage_error_and_nothing_is_written() {
    let dir = folder("same");
    let sc = dir.join("s.dps");
    let text = scenario(3, 2);
    std::fs::write(&sc, &text).unwrap();
    let memory = dir.join("m.json");
    assert_eq!(
        dps(&["run", s(&sc), "--quiet", "--memory-out", s(&memory)]).0,
        0
    );
    let saved = std::fs::read(&memory).unwrap();
    let sc_other = format!("{}/./s.dps", dir.display());
    #[cfg(unix)]
    std::fs::hard_link(&memory, dir.join("hard.json")).unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec!["--trace", s(&sc)],
        vec!["--memory-out", &sc_other],
        vec!["--plot", s(&sc)],
        vec!["--memory-in", s(&memory), "--trace", s(&memory)],
        #[cfg(unix)]
        vec!["--memory-in", s(&memory), "--memory-out", "hard.json"],
        vec!["--trace", "t.json", "--plot", "./t.json"],
    ];
    for extra in cases {
        let mut args = vec!["run", s(&sc), "--quiet"];
        args.extend(extra.iter().copied());
        let (code, out, err) = dps_in(&dir, &args);
        assert_eq!(code, 2, "{extra:?}: {out}{err}");
        assert!(err.contains("nothing was written"), "{err}");
        assert_eq!(std::fs::read_to_string(&sc).unwrap(), text);
        assert_eq!(std::fs::read(&memory).unwrap(), saved);
        assert!(!dir.join("t.json").exists());
    }
}

// ---- item 7: SIGTERM saves like Ctrl-C ----

#[cfg(unix)]
#[test]
fn sigterm_saves_the_memory_and_exits_1_with_a_diagnostic() {
    let dir = folder("sigterm");
    let sc = dir.join("s.dps");
    std::fs::write(&sc, scenario(5, 100_000_000)).unwrap();
    let memory = dir.join("m.json");
    let trace = dir.join("t.jsonl");
    let child = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args([
            "run",
            s(&sc),
            "--quiet",
            "--memory-out",
            s(&memory),
            "--trace",
            s(&trace),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // wait until it has played a little
    let start = Instant::now();
    while std::fs::metadata(&trace).map(|m| m.len()).unwrap_or(0) < 2000 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("dps::run::interrupted"), "{err}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&memory).unwrap()).unwrap();
    let steps = std::fs::read_to_string(&trace)
        .unwrap()
        .lines()
        .filter(|l| l.contains(r#""type":"step""#))
        .count() as u64;
    assert!(steps > 0);
    assert_eq!(
        m["time"].as_u64(),
        Some(steps),
        "the memory has every execution traced"
    );
}

// ---- item 11: a memory is checked against the scenario ----

#[test]
fn a_memory_from_another_world_is_refused_saying_what_differs() {
    let dir = folder("fingerprint");
    let big = dir.join("big.dps");
    let small = dir.join("small.dps");
    std::fs::write(&big, scenario(10, 3)).unwrap();
    std::fs::write(&small, scenario(5, 3)).unwrap();
    let memory = dir.join("m.json");
    assert_eq!(
        dps(&["run", s(&big), "--quiet", "--memory-out", s(&memory)]).0,
        0
    );
    let text = std::fs::read_to_string(&memory).unwrap();
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(m["fingerprint"]["actions"].is_array(), "{m}");
    // the same scenario takes it back
    let (code, _, err) = dps(&["run", s(&big), "--quiet", "--memory-in", s(&memory)]);
    assert_eq!(code, 0, "{err}");
    // another does not, and says what differs
    let (code, _, err) = dps(&["run", s(&small), "--quiet", "--memory-in", s(&memory)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::run::memory_mismatch"), "{err}");
    assert!(err.contains("`reach`"), "{err}");
    assert!(
        err.contains("from 0 to 9") && err.contains("from 0 to 4"),
        "{err}"
    );
    // unless asked to
    let (code, _, err) = dps(&[
        "run",
        s(&small),
        "--quiet",
        "--memory-in",
        s(&memory),
        "--accept-mismatched-memory",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning"),
        "schemas for cells 5..9 are named: {err}"
    );
}

#[test]
fn a_memory_of_another_version_or_with_impossible_schemas_is_refused() {
    let dir = folder("version");
    let sc = dir.join("s.dps");
    std::fs::write(&sc, scenario(3, 3)).unwrap();
    let memory = dir.join("m.json");
    assert_eq!(
        dps(&["run", s(&sc), "--quiet", "--memory-out", s(&memory)]).0,
        0
    );
    let text = std::fs::read_to_string(&memory).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    // version 2
    let mut v2 = m.clone();
    v2["version"] = 2.into();
    let f = dir.join("v2.json");
    std::fs::write(&f, v2.to_string()).unwrap();
    let (code, _, err) = dps(&["run", s(&sc), "--quiet", "--memory-in", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("dps::run::memory_version") && err.contains("version 2"),
        "{err}"
    );
    // a schema of an action the body does not have
    m["schemas"][0]["action"]["name"] = "fly".into();
    let f = dir.join("fly.json");
    std::fs::write(&f, m.to_string()).unwrap();
    let (code, _, err) = dps(&["run", s(&sc), "--quiet", "--memory-in", s(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("dps::run::memory_invalid") && err.contains("`fly`"),
        "{err}"
    );
    // an old memory (no fingerprint) still loads, with a note
    let mut old: serde_json::Value = serde_json::from_str(&text).unwrap();
    old.as_object_mut().unwrap().remove("fingerprint");
    let f = dir.join("old.json");
    std::fs::write(&f, old.to_string()).unwrap();
    let (code, _, err) = dps(&["run", s(&sc), "--quiet", "--memory-in", s(&f)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("without a fingerprint"), "{err}");
}

#[test]
fn a_memory_that_cannot_be_written_goes_to_a_new_unpredictable_temporary_file() {
    let dir = folder("fallback");
    let sc = dir.join("s.dps");
    std::fs::write(&sc, scenario(3, 2)).unwrap();
    let nowhere = dir.join("no-such-folder").join("m.json");
    let (code, _, err) = dps(&["run", s(&sc), "--quiet", "--memory-out", s(&nowhere)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("dps::run::memory_write"), "{err}");
    let saved = err
        .split("saved to `")
        .nth(1)
        .and_then(|r| r.split('`').next())
        .unwrap_or_else(|| panic!("no fallback named: {err}"));
    let saved = PathBuf::from(saved);
    let name = saved.file_name().unwrap().to_string_lossy().into_owned();
    assert!(
        name.starts_with("dps-memory-") && name.ends_with(".json"),
        "{name}"
    );
    // not the old predictable `dps-memory-<pid>.json`: there is more than digits between
    let middle = &name["dps-memory-".len()..name.len() - ".json".len()];
    assert!(!middle.chars().all(|c| c.is_ascii_digit()), "{name}");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&saved).unwrap()).unwrap();
    assert_eq!(m["time"], 2);
    assert!(m["fingerprint"].is_object());
    let _ = std::fs::remove_file(&saved);
}
