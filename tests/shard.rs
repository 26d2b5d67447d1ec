//! `dps sweep --shard K/N`, `dps eval --shard K/N` and `dps merge`: the shards of a run merged
//! give what the unsharded run prints (an evaluation's wall times aside); bad shards are
//! refused with a usage error or a diagnostic.

use serde_json::Value;

#[path = "support/cli.rs"]
mod support_cli;
use support_cli::dps;

fn ok(args: &[&str]) -> String {
    let (code, out, err) = dps(args);
    assert_eq!(code, 0, "dps {args:?}: {err}");
    out
}

/// The lines with every `seconds` left out (wall times differ from run to run).
fn without_seconds(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            if let Some(o) = v.as_object_mut() {
                o.remove("seconds");
            }
            v
        })
        .collect()
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
    path.display().to_string()
}

const SWEEP: [&str; 6] = [
    "sweep",
    "scenarios/experiment-1a-blue-ball.dps",
    "--vary",
    "similarity=0.5:0.9:0.1",
    "--vary",
    "ties=age,random",
];

#[test]
fn sweep_shards_merge_into_the_unsharded_json_byte_for_byte() {
    let whole = ok(&[&SWEEP[..], &["--json"]].concat());
    assert_eq!(whole.lines().count(), 10);
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let mut files = Vec::new();
    let mut points = 0;
    for k in ["1/3", "2/3", "3/3"] {
        let out = ok(&[&SWEEP[..], &["--shard", k]].concat());
        let header: Value = serde_json::from_str(out.lines().next().unwrap_or_default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(header["type"], "shard");
        assert_eq!(header["items"], 10);
        points += out.lines().count() - 1;
        files.push(write(&dir, &k.replace('/', "-"), &out));
    }
    // 10 points dealt round robin: 4, 3 and 3.
    assert_eq!(points, 10);
    // Given in any order.
    files.reverse();
    let merged = ok(&[
        &["merge"][..],
        &files.iter().map(String::as_str).collect::<Vec<_>>(),
    ]
    .concat());
    assert_eq!(merged, whole);
}

#[test]
fn eval_shards_merge_into_the_unsharded_evaluation() {
    let run = [
        "eval",
        "scenarios/suite/exp2-one-toy.dps",
        "scenarios/suite/lid-box.dps",
        "--seeds",
        "1..5",
    ];
    let whole = ok(&[&run[..], &["--json"]].concat());
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let files: Vec<String> = ["1/2", "2/2"]
        .iter()
        .map(|k| {
            write(
                &dir,
                &k.replace('/', "-"),
                &ok(&[&run[..], &["--shard", k]].concat()),
            )
        })
        .collect();
    let args: Vec<&str> = files.iter().map(String::as_str).collect();
    let merged = ok(&[&["merge", "--json"][..], &args].concat());
    assert_eq!(without_seconds(&merged), without_seconds(&whole));
    // Without --json: the table `dps eval` prints, its times aside.
    let table = ok(&[&["merge"][..], &args].concat());
    let unsharded = ok(&run);
    let rows = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| l.split_whitespace().take(9).collect::<Vec<_>>().join(" "))
            .collect()
    };
    assert_eq!(rows(&table), rows(&unsharded));
}

#[test]
fn bad_shards_are_usage_errors() {
    for bad in ["0/2", "3/2", "1/0", "half"] {
        let (code, _, err) = dps(&["eval", "scenarios/suite/lid-box.dps", "--shard", bad]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--shard"), "{err}");
    }
}

#[test]
fn merging_a_missing_doubled_or_foreign_shard_is_a_diagnostic() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let one = write(
        &dir,
        "1",
        &ok(&[
            "eval",
            "scenarios/suite/lid-box.dps",
            "--seeds",
            "1..2",
            "--shard",
            "1/2",
        ]),
    );
    let other = write(
        &dir,
        "2",
        &ok(&[
            "eval",
            "scenarios/suite/lid-box.dps",
            "--seeds",
            "1..3",
            "--shard",
            "2/2",
        ]),
    );
    let (code, _, err) = dps(&["merge", &one]);
    assert_eq!(code, 1);
    assert!(
        err.contains("dps::merge::shards") && err.contains("missing shards 2/2"),
        "{err}"
    );
    let (code, _, err) = dps(&["merge", &one, &one]);
    assert_eq!(code, 1);
    assert!(err.contains("given twice"), "{err}");
    let (code, _, err) = dps(&["merge", &one, &other]);
    assert_eq!(code, 1);
    assert!(err.contains("1..3") && err.contains("1..2"), "{err}");
    let junk = write(&dir, "junk", "not json\n");
    let (code, _, err) = dps(&["merge", &junk]);
    assert_eq!(code, 1);
    assert!(err.contains("dps::merge::format"), "{err}");
    let (code, _, err) = dps(&["merge", "no-such-file.jsonl"]);
    assert_eq!(code, 1);
    assert!(err.contains("dps::merge::read"), "{err}");
}
