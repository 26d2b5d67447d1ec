//! `dps eval`: run worlds over many seeds (and `--vary` points) and say how often and how fast
//! play reaches each world's goal and the exploit stage reaches it again.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use serde::Serialize;

use super::prepare::{self, Prepared};
use super::run::OutputError;
use super::{AgentArgs, CmdResult, EvalArgs, Failure};
use crate::experiment::axes;
use crate::experiment::eval::{
    self, EXPLOIT_SLACK, EvalWorld, RunSummary, Spread, TotalSummary, Variant, WorldSummary,
};
use crate::experiment::shard::Header;
use crate::output::eval_plot;

/// The most runs one evaluation may ask for: beyond this a typo (`1..1000000`) is likelier
/// than an intent, and the summaries would not fit in memory.
const MAX_RUNS: usize = 1_000_000;

/// `--seeds A..B` (inclusive) or `--seeds N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SeedRange {
    pub first: u64,
    pub last: u64,
}

impl SeedRange {
    pub fn seeds(self) -> Vec<u64> {
        (self.first..=self.last).collect()
    }
}

/// Parse `--seeds`; an error here is a usage error (exit 2) that says what to write.
pub fn parse_seeds(spec: &str) -> Result<SeedRange, String> {
    let bad = || format!("`{spec}` is not `A..B` or `N` (e.g. `1..20`: seeds 1 to 20)");
    let number = |s: &str| s.trim().parse::<u64>().map_err(|_| bad());
    let range = match spec.split_once("..") {
        Some((a, b)) => SeedRange {
            first: number(a)?,
            last: number(b.strip_prefix('=').unwrap_or(b))?,
        },
        None => {
            let n = number(spec)?;
            SeedRange { first: n, last: n }
        }
    };
    if range.last < range.first {
        return Err(format!(
            "`{spec}` is empty: the last seed must be at least the first"
        ));
    }
    if range.last - range.first >= MAX_RUNS as u64 {
        return Err(format!("`{spec}` has more than {MAX_RUNS} seeds"));
    }
    Ok(range)
}

pub fn run(args: &EvalArgs) -> CmdResult {
    let evaluation = evaluate(args)?;
    let seeds = args.seeds.seeds();
    if let Some(path) = &args.plot {
        let svg = eval_plot::render_svg(&evaluation.worlds, &plot_title(&args.files, &seeds))?;
        std::fs::write(path, svg).map_err(|e| OutputError::new(path, e))?;
    }
    let mut out = std::io::stdout().lock();
    let text = if args.json || args.shard.is_some() {
        json_output(args, &evaluation)
    } else {
        table(&evaluation.worlds, &evaluation.total)
    };
    let _ = write!(out, "{text}");
    Ok(())
}

/// What `dps eval` computes for these arguments (its `--shard` only), printing nothing but a
/// progress bar on a terminal; the Python bindings call it too.
pub fn evaluate(args: &EvalArgs) -> Result<eval::Evaluation, Failure> {
    let files = super::check::expand(&args.files);
    let mut parsed = Vec::new();
    for v in &args.vary {
        parsed.push(axes::parse_axis(v).map_err(|e| Failure::Usage(format!("--vary: {e}")))?);
    }
    let agent = AgentArgs {
        seed: 0,
        weights: args.weights.clone(),
        excitation: args.excitation.clone(),
        set: args.set.clone(),
        memory_in: None,
        accept_mismatched_memory: false,
    };
    let mut worlds = Vec::new();
    let mut problems: Vec<miette::Report> = Vec::new();
    for file in &files {
        match prepare::prepare(file, &agent) {
            Ok(Prepared {
                scenario, config, ..
            }) => {
                let configs = axes::grid(&config, &parsed)
                    .map_err(|e| Failure::Usage(format!("--vary: {e}")))?;
                let variants = configs
                    .into_iter()
                    .map(|config| Variant {
                        label: axes::label(&config, &parsed),
                        config,
                    })
                    .collect();
                worlds.push(EvalWorld {
                    file: file.display().to_string(),
                    scenario,
                    variants,
                });
            }
            Err(Failure::Diagnostics(d)) => problems.extend(d),
            Err(usage) => return Err(usage),
        }
    }
    // Every world's problems at once, as `dps check` reports them, before anything runs.
    if !problems.is_empty() {
        return Err(Failure::Diagnostics(problems));
    }
    let seeds = args.seeds.seeds();
    let seeds = match args.shard {
        Some(shard) => shard.select(&seeds),
        None => seeds,
    };
    let total_runs: usize = worlds.iter().map(|w| w.variants.len()).sum::<usize>() * seeds.len();
    if total_runs > MAX_RUNS {
        return Err(Failure::Usage(format!(
            "{total_runs} runs asked for; at most {MAX_RUNS} (fewer seeds or `--vary` points)"
        )));
    }
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(total_runs as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let tick = || {
        if let Some(b) = &bar {
            b.inc(1);
        }
    };
    let evaluation = match args.jobs {
        Some(0) => return Err(Failure::Usage("--jobs: must be at least 1".into())),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| Failure::Usage(format!("--jobs: {e}")))?
            .install(|| eval::evaluate(&worlds, &seeds, &tick)),
        None => eval::evaluate(&worlds, &seeds, &tick),
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(evaluation)
}

/// The `--json` lines, after a shard header with `--shard` (what `dps merge` reads).
pub fn json_output(args: &EvalArgs, evaluation: &eval::Evaluation) -> String {
    let mut out = String::new();
    if let Some(shard) = args.shard {
        let seeds = args.seeds.seeds();
        let run = format!(
            "eval {} --seeds {}..{} --weights {:?} --excitation {:?} --set {:?} --vary {:?}",
            args.files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(" "),
            args.seeds.first,
            args.seeds.last,
            args.weights,
            args.excitation,
            args.set,
            args.vary
        );
        let ran = shard.select(&seeds).len();
        out.push_str(&Header::new("eval", shard, run, seeds.len(), ran).to_line());
        out.push('\n');
    }
    out.push_str(&json_lines(evaluation));
    out
}

fn plot_title(files: &[PathBuf], seeds: &[u64]) -> String {
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let seeds = match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if a != b => format!("seeds {a}..{b}"),
        (Some(a), _) => format!("seed {a}"),
        _ => String::new(),
    };
    format!("dps eval {} — {seeds}", names.join(" "))
}

/// One JSON object per line, tagged by `type`.
#[derive(Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum Line<'a> {
    World(&'a WorldSummary),
    Run(&'a RunSummary),
    Total(&'a TotalSummary),
}

/// Each world (and vary point) line followed by its runs' lines, then the total.
pub fn json_lines(e: &eval::Evaluation) -> String {
    let mut out = String::new();
    let mut push = |line: Line| {
        out.push_str(&serde_json::to_string(&line).unwrap_or_default());
        out.push('\n');
    };
    for w in &e.worlds {
        push(Line::World(w));
        for r in e
            .runs
            .iter()
            .filter(|r| r.file == w.file && r.vary == w.vary)
        {
            push(Line::Run(r));
        }
    }
    push(Line::Total(&e.total));
    out
}

fn num(x: Option<f64>) -> String {
    match x {
        Some(v) if v.fract() == 0.0 => format!("{v:.0}"),
        Some(v) => format!("{v:.1}"),
        None => "-".into(),
    }
}

fn spread(s: &Spread) -> String {
    format!("{}/{}", num(s.median), num(s.p90))
}

fn rate(a: usize, b: usize) -> String {
    if b == 0 {
        format!("{a}/{b}")
    } else {
        format!("{a}/{b} ({:.0}%)", 100.0 * a as f64 / b as f64)
    }
}

/// A count, or `-` where the world has no goal to count against.
fn measured(goal: bool, text: String) -> String {
    if goal { text } else { "-".into() }
}

/// The terminal table: one row per world (and vary point), then the suite's rates.
pub fn table(worlds: &[WorldSummary], total: &TotalSummary) -> String {
    let name = |w: &WorldSummary| {
        let file = std::path::Path::new(&w.file)
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_else(|| w.file.clone());
        if w.vary.is_empty() {
            file
        } else {
            format!("{file} [{}]", w.vary)
        }
    };
    let width = worlds
        .iter()
        .map(|w| name(w).chars().count())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut out = format!(
        "{:<width$}  {:>4}  {:>12}  {:>9}  {:>12}  {:>9}  {:>14}  {:>6}  {:>7}  {:>7}  {:>6}  {:>5}  {:>6}\n",
        "world",
        "runs",
        "play",
        "exec m/90",
        "exploit",
        "acts m/90",
        format!("<=fewest+{EXPLOIT_SLACK}"),
        "fewest",
        "chain 1",
        "schemas",
        "chains",
        "motor",
        "s"
    );
    for w in worlds {
        out.push_str(&format!(
            "{:<width$}  {:>4}  {:>12}  {:>9}  {:>12}  {:>9}  {:>14}  {:>6}  {:>7}  {:>7.1}  {:>6.1}  {:>5.1}  {:>6.1}\n",
            name(w),
            w.runs,
            measured(w.play_goal, rate(w.play_reached, w.runs)),
            spread(&w.play_executions),
            measured(w.exploit_goal, rate(w.exploit_reached, w.runs)),
            spread(&w.exploit_actions),
            measured(
                w.play_goal && w.exploit_goal,
                rate(w.exploit_within_fewest_plus_2, w.play_reached)
            ),
            w.fewest_actions.map_or("?".into(), |f| f.to_string()),
            w.first_exploit_chain,
            w.schemas,
            w.chains,
            w.motor_programs,
            w.seconds
        ));
    }
    out.push_str(&format!(
        "total: {} worlds, {} runs; play reached the goal in {}; exploit reached it again within fewest + {EXPLOIT_SLACK} actions in {} of those; {:.1} s\n",
        total.worlds,
        total.runs,
        rate(total.play_reached, total.goal_runs),
        rate(total.exploit_within_fewest_plus_2, total.play_reached),
        total.seconds
    ));
    for w in worlds.iter().filter(|w| w.note.is_some() || w.errors > 0) {
        let mut notes: Vec<String> = w.note.iter().cloned().collect();
        if w.errors > 0 {
            notes.push(format!(
                "{} runs stopped on an error (see `--json`)",
                w.errors
            ));
        }
        out.push_str(&format!("note: {}: {}\n", name(w), notes.join("; ")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_a_range_or_one_number() {
        assert_eq!(parse_seeds("1..3").map(SeedRange::seeds), Ok(vec![1, 2, 3]));
        assert_eq!(parse_seeds("1..=2").map(SeedRange::seeds), Ok(vec![1, 2]));
        assert_eq!(parse_seeds("7").map(SeedRange::seeds), Ok(vec![7]));
        assert!(parse_seeds("3..1").is_err());
        assert!(parse_seeds("a..b").is_err());
        assert!(parse_seeds("-1").is_err());
        assert!(parse_seeds("0..5000000").is_err());
    }
}
