//! The `dps` command line: argument parsing, dispatch, and how failures are reported.
//!
//! Exit codes: 0 success, 1 diagnostics (the user's input or the body failed), 2 usage errors.
//! A panic is caught and reported as an internal error with exit 1, never 101.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

pub mod check;
pub mod eval;
pub mod explain;
pub mod fmt;
pub mod graph;
pub mod lsp;
pub mod merge;
pub mod plan;
pub mod prepare;
pub mod report;
pub mod run;
pub mod serve;
pub mod simulate;
pub mod sweep;

/// Dev-PSchema: a schema-based play generator for artificial agents.
#[derive(Debug, Parser)]
#[command(name = "dps", version, about, propagate_version = true)]
pub struct Cli {
    /// How diagnostics are printed.
    #[arg(long, global = true, value_enum, default_value_t = ErrorFormat::Human)]
    pub error_format: ErrorFormat,
    /// Print at most this many diagnostics (then say how many more there are); 0: all.
    #[arg(long, global = true, value_name = "N", default_value_t = DEFAULT_MAX_DIAGNOSTICS)]
    pub max_diagnostics: usize,
    #[command(subcommand)]
    pub command: Command,
}

/// How many diagnostics are printed unless `--max-diagnostics` says otherwise: enough to fix
/// a file from, few enough that 10^5 problems do not flood the terminal.
pub const DEFAULT_MAX_DIAGNOSTICS: usize = 50;

/// `human`: rendered with source snippets; `plain`: the same without colour; `json`: one JSON
/// object per diagnostic, for editors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ErrorFormat {
    Human,
    Plain,
    Json,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Parse and check scenario files; print every problem found.
    Check(CheckArgs),
    /// Run actions on a scenario's world by hand, with no agent, printing what happens.
    Simulate(SimulateArgs),
    /// Run a scenario's experiment stages with the agent.
    Run(RunArgs),
    /// Run a scenario once per point of a weight sweep.
    Sweep(SweepArgs),
    /// Print the learned schema graph (DOT or JSON).
    Graph(GraphArgs),
    /// Serve a scenario's simulated world as a YARP robot.
    Serve(ServeArgs),
    /// Run worlds over many seeds: how often play reaches each goal, and exploit again.
    Eval(EvalArgs),
    /// Format `.dps` files in place (`--check`: only list those that would change).
    Fmt(FmtArgs),
    /// Run the language server (LSP over stdio), for editors.
    Lsp,
    /// Merge the outputs of `dps sweep --shard` or `dps eval --shard` into one run's output.
    Merge(MergeArgs),
    /// Explain executions of a trace: every candidate's terms, and why the winner won.
    Explain(ExplainArgs),
    /// One self-contained HTML page of a trace (or of `dps eval`/`dps sweep` JSON output).
    Report(ReportArgs),
    /// Print the plan the agent would follow to a goal, from what it learned.
    Plan(PlanArgs),
}

#[derive(Debug, Args)]
pub struct FmtArgs {
    /// The `.dps` files (or folders of them) to format; `-` formats standard input to
    /// standard output.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Change nothing: list the files that would change, and exit 1 if there are any.
    #[arg(long)]
    pub check: bool,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A trace (`dps run --trace`), or the JSON lines of `dps eval --json` or `dps sweep --json`.
    pub input: PathBuf,
    /// The memory the run saved (`--memory-out`): the learned graph, each chain's exact Diff.
    #[arg(long, value_name = "FILE")]
    pub memory: Option<PathBuf>,
    /// The page to write (default: the input with `.html`).
    #[arg(long, short, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ExplainArgs {
    /// A trace written by `dps run --trace`.
    pub trace: PathBuf,
    /// The execution to explain, `N`, or a range `A..B` (both included); default: every one.
    #[arg(long, value_name = "N|A..B", value_parser = explain::parse_steps)]
    pub step: Option<explain::StepRange>,
    /// The memory the run saved (`--memory-out`): each chain's exact Diff.
    #[arg(long, value_name = "FILE")]
    pub memory: Option<PathBuf>,
    /// One JSON object per execution instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The `.dps` files to check.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    pub file: PathBuf,
    /// An action to run, e.g. `--do "reach 2 2"`; repeat for a sequence.
    #[arg(long = "do", value_name = "ACTION")]
    pub actions: Vec<String>,
    /// Seed for sensor noise; same seed, same readings.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Options shared by every command that runs the agent.
#[derive(Debug, Args, Clone)]
pub struct AgentArgs {
    /// Seed for everything random (sensor noise); same seed, same trace.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Override weights, e.g. `similarity=0.6,object=0.5` (partners follow to keep sums at 1).
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub weights: Option<String>,
    /// Excitation preset: `play` (the default), `paper` (eqs. 1–8 as written) or `authors`
    /// (the authors' code); `--set` then changes single readings.
    #[arg(long, value_name = "NAME")]
    pub excitation: Option<String>,
    /// Set one reading of the paper, e.g. `--set keys=pair --set ties=random`
    /// (docs/model.md lists them), or an adapt rule: `--set adapt.novelty.rate=0.02`.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Start from a memory saved by `--memory-out`.
    #[arg(long, value_name = "FILE")]
    pub memory_in: Option<PathBuf>,
    /// Use the `--memory-in` memory even if it was learned with another body or other
    /// bootstrap schemas than the scenario's (it is then not checked against the scenario).
    #[arg(long, requires = "memory_in")]
    pub accept_mismatched_memory: bool,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    pub file: PathBuf,
    #[command(flatten)]
    pub agent: AgentArgs,
    /// Write one JSON record per execution and per stage end.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// Save the learned memory as JSON.
    #[arg(long, value_name = "FILE")]
    pub memory_out: Option<PathBuf>,
    /// Plot every schema's and chain's excitation at each execution as SVG.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write a self-contained HTML report of the run (timeline, executions, why, graph).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Run on the robot of this `hardware` profile instead of the simulator.
    #[arg(long, value_name = "NAME")]
    pub hardware: Option<String>,
    /// With `--hardware`: the robot's port-name prefix, e.g. `/sim` for `dps serve --yarp /sim`
    /// (default: the profile's own, e.g. `/sandbox`).
    #[arg(long, value_name = "PREFIX", requires = "hardware")]
    pub yarp: Option<String>,
    /// With `--hardware`: print the Bottles that would be sent, without a robot.
    #[arg(long, requires = "hardware")]
    pub dry_run: bool,
    /// Run only these stages (repeatable), e.g. `--stage exploit --memory-in play.json` to
    /// run the second stage in a second invocation.
    #[arg(long = "stage", value_name = "NAME")]
    pub stages: Vec<String>,
    /// Print only the summary.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    pub file: PathBuf,
    /// A weight range, e.g. `similarity=0.5:0.9:0.1`, readings (`ties=age,random`) or an adapt
    /// rule's parameter (`adapt.novelty.rate=0.01:0.05:0.01`); repeat to sweep a grid.
    #[arg(long, value_name = "NAME=START:STOP:STEP", required = true)]
    pub vary: Vec<String>,
    /// One JSON line per point (every step, and how each stage ended) instead of the table
    /// (per stage: goal reached and after how many executions, runs, switches, chains, first
    /// choice).
    #[arg(long)]
    pub json: bool,
    /// Include every candidate's scores in the JSON step records.
    #[arg(long)]
    pub candidates: bool,
    /// Plot the excitations of the choices across the sweep as SVG.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub agent: AgentArgs,
    /// Run only the K-th of N parts of the grid and print it as JSON lines for `dps merge`.
    #[arg(long, value_name = "K/N", value_parser = crate::experiment::shard::Shard::parse)]
    pub shard: Option<crate::experiment::shard::Shard>,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The worlds: `.dps` files, or folders (every `.dps` file in them, sorted).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The seeds to run each world with: `A..B` (both included) or one `N`.
    #[arg(long, value_name = "A..B", default_value = "1..20", value_parser = eval::parse_seeds)]
    pub seeds: eval::SeedRange,
    /// Override weights in every world, e.g. `similarity=0.6,object=0.5`.
    #[arg(long, value_name = "NAME=VALUE,...")]
    pub weights: Option<String>,
    /// Excitation preset in every world: `play` (the default), `paper` or `authors`.
    #[arg(long, value_name = "NAME")]
    pub excitation: Option<String>,
    /// Set one reading of the paper in every world, e.g. `--set ties=random` (repeatable;
    /// docs/model.md lists them).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// An axis to evaluate across: a weight range (`similarity=0.5:0.9:0.1`), readings
    /// (`ties=age,random`) or an adapt rule's parameter (`adapt.novelty.rate=0.01,0.05`);
    /// repeat for a grid.
    #[arg(long, value_name = "AXIS")]
    pub vary: Vec<String>,
    /// JSON lines (one per world, one per run, and a total) instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Draw each world's play and exploit rates as an SVG bar chart.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// How many runs at once (default: one per core).
    #[arg(long, short, value_name = "N")]
    pub jobs: Option<usize>,
    /// Run only the K-th of N parts of the seeds and print it as JSON lines for `dps merge`.
    #[arg(long, value_name = "K/N", value_parser = crate::experiment::shard::Shard::parse)]
    pub shard: Option<crate::experiment::shard::Shard>,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The files printed by the shards `1/N` … `N/N` of one `dps sweep` or `dps eval --shard`.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Print an evaluation as JSON lines (a sweep is always printed as its `--json` lines).
    #[arg(long)]
    pub json: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GraphFormat {
    Dot,
    Json,
    /// The learned schemas as a STRIPS domain (to stdout or `--domain`), the world and
    /// `--goal` as a problem (`--problem`).
    Pddl,
}

#[derive(Debug, Args)]
pub struct GraphArgs {
    pub file: PathBuf,
    #[arg(long, value_enum, default_value_t = GraphFormat::Dot)]
    pub format: GraphFormat,
    /// Also show bootstrap schemas that were never executed.
    #[arg(long)]
    pub all: bool,
    /// With `--format pddl`: the goal of the problem, e.g. `--goal "gone(cube)"`.
    #[arg(long, value_name = "CONDITION")]
    pub goal: Option<String>,
    /// With `--format pddl`: write the problem (the world now and the goal) here.
    #[arg(long, value_name = "FILE")]
    pub problem: Option<PathBuf>,
    /// With `--format pddl`: write the domain here instead of to stdout.
    #[arg(long, value_name = "FILE")]
    pub domain: Option<PathBuf>,
    #[command(flatten)]
    pub agent: AgentArgs,
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    pub file: PathBuf,
    /// The condition to reach, e.g. `--goal "gone(cube)"` (as a stage's `until`).
    #[arg(long, value_name = "CONDITION")]
    pub goal: String,
    /// Carry out these actions in the world first and plan from there (repeatable).
    #[arg(long = "do", value_name = "ACTION")]
    pub actions: Vec<String>,
    /// Print the plan as JSON: `{"actions": [...], "schemas": [...], "expected": {...}}`.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub agent: AgentArgs,
}

#[derive(Debug, Args)]
pub struct ServeArgs {
    pub file: PathBuf,
    /// Port-name prefix to serve under, e.g. `/sandbox`.
    #[arg(long, value_name = "PREFIX")]
    pub yarp: String,
    /// The hardware profile whose protocol to speak (default: the scenario's first).
    #[arg(long, value_name = "NAME")]
    pub hardware: Option<String>,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Why a command did not succeed.
pub enum Failure {
    /// Problems in what the user wrote or what a body did: exit 1.
    Diagnostics(Vec<miette::Report>),
    /// The command line itself is wrong: exit 2.
    Usage(String),
}

impl<E: miette::Diagnostic + Send + Sync + 'static> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Diagnostics(vec![miette::Report::new(e)])
    }
}

pub type CmdResult = Result<(), Failure>;

/// Entry point of the binary; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let format = cli.error_format;
    let max = cli.max_diagnostics;
    std::panic::set_hook(Box::new(|_| {}));
    let outcome = std::panic::catch_unwind(|| dispatch(cli));
    match outcome {
        Ok(Ok(())) => 0,
        Ok(Err(Failure::Usage(msg))) => {
            eprintln!("error: {}", crate::syntax::source::defuse_bidi(&msg));
            2
        }
        Ok(Err(Failure::Diagnostics(reports))) => {
            report_at_most(&reports, format, max);
            1
        }
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            // `dps run … | head`: the reader went away; stop quietly as Unix tools do.
            if msg.contains("failed printing to stdout") {
                return 0;
            }
            eprintln!(
                "error[dps::internal]: internal error: {msg}\n  help: this is a bug in dps; please report it with the input that caused it"
            );
            1
        }
    }
}

fn dispatch(cli: Cli) -> CmdResult {
    match cli.command {
        Command::Check(a) => check::run(&a, cli.error_format),
        Command::Simulate(a) => simulate::run(&a),
        Command::Run(a) => run::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Graph(a) => graph::run(&a),
        Command::Serve(a) => serve::run(&a),
        Command::Eval(a) => eval::run(&a),
        Command::Fmt(a) => fmt::run(&a),
        Command::Lsp => lsp::run(),
        Command::Merge(a) => merge::run(&a),
        Command::Explain(a) => explain::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Plan(a) => plan::run(&a),
    }
}

/// Print diagnostics to stderr in the chosen format.
pub fn report(reports: &[miette::Report], format: ErrorFormat) {
    report_at_most(reports, format, 0);
}

/// Print the first `max` diagnostics (all when `max` is 0), then how many were left out: as a
/// line of text, or in JSON as one more object with the code `dps::more`.
pub fn report_at_most(reports: &[miette::Report], format: ErrorFormat, max: usize) {
    use std::io::{IsTerminal, Write};
    let shown = if max == 0 { reports.len() } else { max };
    let colour = std::io::stderr().is_terminal();
    let mut err = std::io::stderr().lock();
    for r in reports.iter().take(shown) {
        let _ = write!(err, "{}", render(r.as_ref(), format, colour, 100));
    }
    let more = reports.len().saturating_sub(shown);
    if more > 0 {
        let text = format!(
            "and {more} more problem{} ({} in all; `--max-diagnostics 0` prints every one)",
            if more == 1 { "" } else { "s" },
            reports.len()
        );
        let _ = match format {
            ErrorFormat::Json => writeln!(
                err,
                "{}",
                serde_json::json!({"code": "dps::more", "severity": "advice", "message": text, "more": more})
            ),
            _ => writeln!(err, "{text}"),
        };
    }
}

/// Render one diagnostic to text; shared by the CLI and the golden tests.
pub fn render(
    diag: &dyn miette::Diagnostic,
    format: ErrorFormat,
    colour: bool,
    width: usize,
) -> String {
    use miette::{GraphicalReportHandler, GraphicalTheme, JSONReportHandler};
    let mut out = String::new();
    match format {
        ErrorFormat::Json => {
            let _ = JSONReportHandler::new().render_report(&mut out, diag);
            out.push('\n');
        }
        ErrorFormat::Human | ErrorFormat::Plain => {
            let theme = if colour && format == ErrorFormat::Human {
                GraphicalTheme::unicode()
            } else {
                GraphicalTheme::unicode_nocolor()
            };
            let _ = GraphicalReportHandler::new_themed(theme)
                .with_width(width)
                .render_report(&mut out, diag);
        }
    }
    // Whatever a diagnostic quotes (a reply from a port, a memory file), a bidirectional
    // control never reaches the terminal raw.
    crate::syntax::source::defuse_bidi(&out).into_owned()
}
