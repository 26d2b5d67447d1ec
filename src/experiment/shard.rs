//! Splitting a sweep or an evaluation into `N` shards for a batch scheduler (a Slurm array
//! job, Ray tasks) and merging what the shards printed back into what one unsharded run prints.
//!
//! `dps sweep --shard K/N` runs the points `K-1, K-1+N, …` of its grid; `dps eval --shard K/N`
//! runs every world and variant with the seeds `K-1, K-1+N, …` of its seed list (dealt round
//! robin, so that shards of a grid whose points differ in cost still take about as long). A
//! shard prints a header line first, `{"type":"shard","command":…,"shard":K,"of":N,…}`, then
//! the `--json` lines of its part. [`merge`] checks that the files are the shards `1..=N` of one
//! run, each once, and gives back the lines an unsharded `--json` run prints: a sweep's points
//! in grid order, an evaluation's worlds recomputed from all their runs (medians are not
//! additive) and its total. Only the evaluation's `seconds` differ: a world's is the work of its
//! runs, as unsharded; the total's is the longest shard's (shards run side by side).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::experiment::eval::{self, RunSummary, TotalSummary, WorldSummary};

/// `K/N`: the `K`-th (from 1) of `N` parts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub shard: usize,
    pub of: usize,
}

/// The most shards one run may be cut into (a Slurm array is at most a few 10^4 tasks).
pub const MAX_SHARDS: usize = 100_000;

impl Shard {
    /// Parse `K/N` (1 ≤ K ≤ N); the error says what to write (a usage error).
    pub fn parse(spec: &str) -> Result<Shard, String> {
        let bad = || {
            format!(
                "`{spec}` is not `K/N` (e.g. `3/10`: the third of ten shards; with Slurm, \
                 `$((SLURM_ARRAY_TASK_ID + 1))/$SLURM_ARRAY_TASK_COUNT`)"
            )
        };
        let (k, n) = spec.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || n > MAX_SHARDS {
            return Err(format!(
                "`{spec}`: the number of shards must be from 1 to {MAX_SHARDS}"
            ));
        }
        if k == 0 || k > n {
            return Err(format!(
                "`{spec}`: the shard must be from 1 to {n} (shards are counted from 1)"
            ));
        }
        Ok(Shard { shard: k, of: n })
    }

    /// This shard's items, dealt round robin: item `i` belongs to shard `i % N + 1`.
    pub fn select<T: Clone>(self, items: &[T]) -> Vec<T> {
        items
            .iter()
            .skip(self.shard - 1)
            .step_by(self.of)
            .cloned()
            .collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.shard, self.of)
    }
}

/// The first line a shard prints: which part of which run it holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always `shard`, so that an evaluation's header reads like its other lines.
    #[serde(rename = "type")]
    pub kind: String,
    /// `sweep` or `eval`.
    pub command: String,
    pub shard: usize,
    pub of: usize,
    /// What the whole run is, e.g. the scenario and `--vary` axes or the worlds and seeds:
    /// shards of different runs are refused.
    pub run: String,
    /// How many items (sweep points or seeds) the whole run has.
    pub items: usize,
    /// How many of them this shard ran.
    pub ran: usize,
}

impl Header {
    pub fn new(command: &str, shard: Shard, run: String, items: usize, ran: usize) -> Header {
        Header {
            kind: "shard".into(),
            command: command.into(),
            shard: shard.shard,
            of: shard.of,
            run,
            items,
            ran,
        }
    }

    pub fn to_line(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
}

/// Why shard files cannot be merged: always a diagnostic naming the file.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum MergeError {
    #[error("`{file}` line {line} is not a shard's JSON line: {reason}")]
    #[diagnostic(
        code(dps::merge::format),
        help("give the files printed by `dps sweep --shard K/N` or `dps eval --shard K/N`")
    )]
    Format {
        file: String,
        line: usize,
        reason: String,
    },
    #[error("the shards do not make up one run: {reason}")]
    #[diagnostic(
        code(dps::merge::shards),
        help(
            "give each shard `1/N` … `N/N` of the same command exactly once (a shard that failed \
             can be run again alone)"
        )
    )]
    Shards { reason: String },
}

/// One shard's output: its header and its other lines.
#[derive(Clone, Debug)]
pub struct ShardOutput {
    /// Where it came from, for messages.
    pub file: String,
    pub header: Header,
    pub lines: Vec<serde_json::Value>,
    /// The same lines as printed (a sweep's are passed on byte for byte).
    pub raw: Vec<String>,
}

/// Read one shard's printed text (`file` names it in errors).
pub fn read(file: &str, text: &str) -> Result<ShardOutput, MergeError> {
    let mut header = None;
    let mut lines = Vec::new();
    let mut raw = Vec::new();
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let fail = |reason: String| MergeError::Format {
            file: file.into(),
            line: i + 1,
            reason,
        };
        let value: serde_json::Value =
            serde_json::from_str(line).map_err(|e| fail(e.to_string()))?;
        if header.is_none() {
            header = Some(
                serde_json::from_value::<Header>(value)
                    .ok()
                    .filter(|h| h.kind == "shard")
                    .ok_or_else(|| {
                        fail("the first line is not a shard header (`\"type\":\"shard\"`)".into())
                    })?,
            );
        } else {
            lines.push(value);
            raw.push(line.to_string());
        }
    }
    let header = header.ok_or_else(|| MergeError::Format {
        file: file.into(),
        line: 1,
        reason: "the file is empty".into(),
    })?;
    Ok(ShardOutput {
        file: file.into(),
        header,
        lines,
        raw,
    })
}

/// What merged shards make up: what the unsharded run would have computed.
#[derive(Clone, Debug, PartialEq)]
pub enum Merged {
    /// A sweep's `--json` lines, one per point in grid order.
    Sweep(Vec<String>),
    /// An evaluation, printed as `dps eval` prints it.
    Eval(eval::Evaluation),
}

/// Merge the shards `1..=N` of one run into what the unsharded run computes.
pub fn merge(mut shards: Vec<ShardOutput>) -> Result<Merged, MergeError> {
    let fail = |reason: String| MergeError::Shards { reason };
    let first = shards
        .first()
        .map(|s| s.header.clone())
        .ok_or_else(|| fail("no shard files were given".into()))?;
    for s in &shards {
        let h = &s.header;
        if (h.command.as_str(), h.of, h.run.as_str(), h.items)
            != (
                first.command.as_str(),
                first.of,
                first.run.as_str(),
                first.items,
            )
        {
            return Err(fail(format!(
                "`{}` is shard {}/{} of `dps {} {}`, but `{}` is shard {}/{} of `dps {} {}`",
                s.file,
                h.shard,
                h.of,
                h.command,
                h.run,
                shards[0].file,
                first.shard,
                first.of,
                first.command,
                first.run
            )));
        }
    }
    shards.sort_by_key(|s| s.header.shard);
    for pair in shards.windows(2) {
        if pair[0].header.shard == pair[1].header.shard {
            return Err(fail(format!(
                "shard {}/{} is given twice (`{}` and `{}`)",
                pair[0].header.shard, first.of, pair[0].file, pair[1].file
            )));
        }
    }
    let missing: Vec<String> = (1..=first.of)
        .filter(|k| !shards.iter().any(|s| s.header.shard == *k))
        .map(|k| format!("{k}/{}", first.of))
        .collect();
    if !missing.is_empty() {
        return Err(fail(format!("missing shards {}", missing.join(", "))));
    }
    for s in &shards {
        let k = Shard {
            shard: s.header.shard,
            of: s.header.of,
        };
        let expected = k.select(&vec![(); s.header.items]).len();
        if s.header.ran != expected {
            return Err(fail(format!(
                "`{}` says it ran {} of its {expected} items: it is incomplete",
                s.file, s.header.ran
            )));
        }
    }
    match first.command.as_str() {
        "sweep" => merge_sweep(&shards).map(Merged::Sweep),
        "eval" => merge_eval(&shards).map(Merged::Eval),
        other => Err(fail(format!("`{other}` output cannot be merged"))),
    }
}

/// A sweep's points back in grid order: point `i` is shard `i % N`'s `i / N`-th line.
fn merge_sweep(shards: &[ShardOutput]) -> Result<Vec<String>, MergeError> {
    let n = shards.len();
    let items = shards.first().map_or(0, |s| s.header.items);
    let mut out = Vec::with_capacity(items);
    for i in 0..items {
        let s = &shards[i % n];
        let line = s.raw.get(i / n).ok_or_else(|| MergeError::Shards {
            reason: format!("`{}` has fewer points than its header says", s.file),
        })?;
        out.push(line.clone());
    }
    if shards.iter().map(|s| s.lines.len()).sum::<usize>() != items {
        return Err(MergeError::Shards {
            reason: "the shards have more points than their headers say".into(),
        });
    }
    Ok(out)
}

fn parse<T: for<'de> Deserialize<'de>>(
    s: &ShardOutput,
    value: &serde_json::Value,
) -> Result<T, MergeError> {
    serde_json::from_value(value.clone()).map_err(|e| MergeError::Format {
        file: s.file.clone(),
        line: 0,
        reason: format!("{e} in {value}"),
    })
}

/// An evaluation's worlds recomputed from the runs of every shard, in the unsharded order
/// (worlds and variants as the first shard lists them, runs by seed), then the total.
fn merge_eval(shards: &[ShardOutput]) -> Result<eval::Evaluation, MergeError> {
    let mut order: Vec<(String, String)> = Vec::new();
    let mut known: BTreeMap<(String, String), WorldSummary> = BTreeMap::new();
    let mut runs: BTreeMap<(String, String), Vec<RunSummary>> = BTreeMap::new();
    let mut seconds: f64 = 0.0;
    for s in shards {
        for value in &s.lines {
            match value["type"].as_str() {
                Some("world") => {
                    let w: WorldSummary = parse(s, value)?;
                    let key = (w.file.clone(), w.vary.clone());
                    if let std::collections::btree_map::Entry::Vacant(e) = known.entry(key) {
                        order.push(e.key().clone());
                        e.insert(w);
                    }
                }
                Some("run") => {
                    let r: RunSummary = parse(s, value)?;
                    runs.entry((r.file.clone(), r.vary.clone()))
                        .or_default()
                        .push(r);
                }
                Some("total") => {
                    let t: TotalSummary = parse(s, value)?;
                    seconds = seconds.max(t.seconds);
                }
                _ => {
                    return Err(MergeError::Format {
                        file: s.file.clone(),
                        line: 0,
                        reason: format!("a line of unknown type: {value}"),
                    });
                }
            }
        }
    }
    let mut worlds = Vec::new();
    let mut all_runs = Vec::new();
    for key in &order {
        let mut these = runs.remove(key).unwrap_or_default();
        these.sort_by_key(|r| r.seed);
        if let Some(w) = known.get(key) {
            worlds.push(eval::summarise_runs(w, &these));
        }
        all_runs.extend(these);
    }
    if let Some(((file, _), _)) = runs.into_iter().next() {
        return Err(MergeError::Shards {
            reason: format!("runs of `{file}` have no world line"),
        });
    }
    Ok(eval::Evaluation {
        total: eval::total(&worlds, seconds),
        runs: all_runs,
        worlds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_from_one() {
        assert_eq!(Shard::parse("1/4"), Ok(Shard { shard: 1, of: 4 }));
        assert_eq!(Shard::parse(" 4 / 4 "), Ok(Shard { shard: 4, of: 4 }));
        for bad in ["0/4", "5/4", "1/0", "1", "a/b", "-1/2", "1/1000000"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn items_are_dealt_round_robin_and_every_item_once() {
        let items: Vec<u32> = (0..7).collect();
        let parts: Vec<Vec<u32>> = (1..=3)
            .map(|k| Shard { shard: k, of: 3 }.select(&items))
            .collect();
        assert_eq!(parts, [vec![0, 3, 6], vec![1, 4], vec![2, 5]]);
        // More shards than items: the last ones are empty.
        assert_eq!(Shard { shard: 9, of: 9 }.select(&items), Vec::<u32>::new());
    }

    fn sweep_shard(k: usize, n: usize, items: usize, points: &[&str]) -> ShardOutput {
        let header = Header::new(
            "sweep",
            Shard { shard: k, of: n },
            "s.dps".into(),
            items,
            points.len(),
        );
        let mut text = header.to_line();
        for p in points {
            text.push('\n');
            text.push_str(&serde_json::json!({ "point": p }).to_string());
        }
        read(&format!("{k}.jsonl"), &text).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn sweep_points_come_back_in_grid_order() {
        let merged = match merge(vec![
            sweep_shard(2, 2, 5, &["b", "d"]),
            sweep_shard(1, 2, 5, &["a", "c", "e"]),
        ]) {
            Ok(Merged::Sweep(lines)) => lines,
            other => panic!("{other:?}"),
        };
        let points: Vec<String> = merged
            .iter()
            .map(|l| {
                serde_json::from_str::<serde_json::Value>(l).unwrap_or_default()["point"]
                    .to_string()
            })
            .collect();
        assert_eq!(points, ["\"a\"", "\"b\"", "\"c\"", "\"d\"", "\"e\""]);
    }

    #[test]
    fn missing_doubled_or_foreign_shards_are_refused() {
        let missing = merge(vec![sweep_shard(1, 2, 2, &["a"])]);
        assert!(
            matches!(&missing, Err(MergeError::Shards { reason }) if reason.contains("missing shards 2/2")),
            "{missing:?}"
        );
        let twice = merge(vec![
            sweep_shard(1, 2, 2, &["a"]),
            sweep_shard(1, 2, 2, &["a"]),
        ]);
        assert!(
            matches!(&twice, Err(MergeError::Shards { reason }) if reason.contains("given twice")),
            "{twice:?}"
        );
        let mut other = sweep_shard(2, 2, 2, &["b"]);
        other.header.run = "other.dps".into();
        let foreign = merge(vec![sweep_shard(1, 2, 2, &["a"]), other]);
        assert!(
            matches!(&foreign, Err(MergeError::Shards { reason }) if reason.contains("other.dps")),
            "{foreign:?}"
        );
        let short = merge(vec![
            sweep_shard(1, 2, 3, &["a"]),
            sweep_shard(2, 2, 3, &["b"]),
        ]);
        assert!(
            matches!(&short, Err(MergeError::Shards { reason }) if reason.contains("incomplete")),
            "{short:?}"
        );
        assert!(matches!(
            read("x", "{\"point\":1}"),
            Err(MergeError::Format { line: 1, .. })
        ));
        assert!(matches!(read("x", ""), Err(MergeError::Format { .. })));
    }
}
