//! The records of a run, as `dps run --trace` writes them (one JSON object per line).
//!
//! Field names and order are part of the interface: researchers load these files with
//! `pandas.read_json(path, lines=True)`. `world` and `candidates` are maps/lists with a stable
//! order so that the same run gives a byte-identical file. `docs/trace.md` documents every
//! field; [`TRACE_VERSION`] says which version of that document a file follows.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The version of the trace format `dps run --trace` writes (the header's `version`).
/// Version 1 (no header record, no `before`/`members`) is what `dps` wrote before.
pub const TRACE_VERSION: u32 = 2;

/// The header's `format`: what the file is, for a reader that finds it without its name.
pub const TRACE_FORMAT: &str = "dps-trace";

/// One line of a trace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Record {
    /// The first line: how the run was set up.
    Header(Header),
    Step(StepRecord),
    StageEnd(StageEnd),
}

/// How a run was set up: everything needed to read its scores (the weights and readings
/// they were computed with) and to run it again (scenario, seed, stages).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always [`TRACE_FORMAT`].
    pub format: String,
    /// [`TRACE_VERSION`] when written.
    pub version: u32,
    /// The `dps` that wrote it.
    pub dps: String,
    /// The scenario file, as given on the command line.
    pub scenario: String,
    /// `simulator`, `hardware NAME` or `dry run NAME`.
    pub body: String,
    /// The excitation preset the readings started from.
    pub preset: String,
    /// Every reading (switch) in effect, name → value.
    pub readings: BTreeMap<String, String>,
    /// The readings that differ from the preset's (set by `model { }` or `--set`).
    pub switched: BTreeMap<String, String>,
    /// ω1..ω4.
    pub weights: HeaderWeights,
    /// The `adapt` rules, as written (`novelty: decay 0.01 toward 0.2`); absent without rules.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub adapt: Vec<String>,
    pub seed: u64,
    /// The longest chain, in schemas.
    pub chain_limit: usize,
    /// When a chain becomes a motor program: at least this many successes, and a rate above.
    pub motor_program: (u32, f64),
    /// The memory the run started from (`--memory-in`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub memory_in: Option<String>,
    /// Executions already in that memory: the first step record is `start + 1`.
    pub start: u64,
    /// The stages that were run, in order.
    pub stages: Vec<StageInfo>,
}

/// The four weights, rounded to 12 decimals (so `0.3` is written `0.3`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeaderWeights {
    pub similarity: f64,
    pub novelty: f64,
    pub object: f64,
    pub schema: f64,
}

/// One stage as the scenario declares it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageInfo {
    pub name: String,
    /// `at most N`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<u32>,
    /// The `until` condition, as written.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until: Option<String>,
    /// What is done to the world when it starts (`reset`, `add ball`, …).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub on_start: Vec<String>,
    /// What is done after each execution.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub after_each: Vec<String>,
}

/// One execution: a schema or a whole chain (a chain is one time step, section 2.2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub stage: String,
    /// Executions counted from the start of the experiment (the paper's time steps), from 1.
    pub step: u32,
    /// `schema` or `chain`.
    pub kind: String,
    pub id: String,
    pub actions: Vec<String>,
    /// `single`, `reflex` (chain checked after every schema) or `motor` (motor program).
    pub mode: String,
    pub excitation: f64,
    pub success: bool,
    /// Ids of the schemas and chains learned in this execution.
    pub learned: Vec<String>,
    /// ω1..ω4 in force when this execution was chosen; written only when the agent block has
    /// `adapt` rules (the weights then change from step to step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<HeaderWeights>,
    /// A chain's members in order and what became of each (empty for a schema).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub members: Vec<MemberRecord>,
    /// The simulator's true state before the execution (after any stage operation), as
    /// `world`; written with the candidates.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub before: BTreeMap<String, BTreeMap<String, serde_json::Value>>,
    /// The simulator's true state after the execution: entity → property → value.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub world: BTreeMap<String, BTreeMap<String, serde_json::Value>>,
    /// Every schema and chain scored in this step, best first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub candidates: Vec<CandidateRecord>,
}

/// One member of an executed chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MemberRecord {
    pub id: String,
    /// Its action was sent (a chain reflex stops at the first member that fails).
    pub ran: bool,
    /// Its postconditions matched; `null` when they were not looked at (a motor program's
    /// inner members) or it did not run.
    pub success: Option<bool>,
}

/// How one schema or chain was scored in one step (the terms of eqs. 1–8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateRecord {
    pub id: String,
    pub kind: String,
    pub actions: Vec<String>,
    pub excitation: f64,
    pub similarity: f64,
    pub novelty: f64,
    pub habituation: f64,
    pub lambda: f64,
}

/// Why a stage ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Its `until` condition held.
    Condition,
    /// It ran its number of executions.
    Limit,
}

/// The end of a stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageEnd {
    pub stage: String,
    /// Executions in this stage.
    pub steps: u32,
    pub reason: EndReason,
}

/// Write records as JSON lines.
pub fn to_jsonl(records: &[Record]) -> String {
    let mut out = String::new();
    for r in records {
        // Serialising these plain data types cannot fail: no maps with non-string keys.
        if let Ok(line) = serde_json::to_string(r) {
            out.push_str(&line);
            out.push('\n');
        }
    }
    out
}

/// The header of a run of `scenario`'s stages (those left after `--stage`) by an agent with
/// `config`, starting after `start` executions (a resumed memory).
pub fn header(
    scenario: &crate::model::Scenario,
    config: &crate::agent::AgentConfig,
    body: &str,
    memory_in: Option<&std::path::Path>,
    start: u64,
) -> Header {
    let preset = config.excitation.readings();
    let readings: BTreeMap<String, String> = config
        .readings
        .pairs()
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    let switched = readings
        .iter()
        .filter(|(k, v)| preset.get(k).as_ref() != Some(*v))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    let w = config.weights;
    Header {
        format: TRACE_FORMAT.into(),
        version: TRACE_VERSION,
        dps: env!("CARGO_PKG_VERSION").into(),
        scenario: scenario.path.display().to_string(),
        body: body.into(),
        preset: config.excitation.name().into(),
        readings,
        switched,
        weights: HeaderWeights {
            similarity: round12(w.similarity),
            novelty: round12(w.novelty),
            object: round12(w.object),
            schema: round12(w.schema),
        },
        adapt: config
            .adapt
            .iter()
            .map(|r| format!("{}: {}", r.weight.name(), r.text()))
            .collect(),
        seed: config.seed,
        chain_limit: config.chain_limit,
        motor_program: (
            config.motor_program.min_successes,
            round12(config.motor_program.min_rate),
        ),
        memory_in: memory_in.map(|p| p.display().to_string()),
        start,
        stages: scenario
            .stages
            .iter()
            .map(|s| StageInfo {
                name: s.name.clone(),
                limit: s.limit,
                until: s
                    .until
                    .as_ref()
                    .map(|c| until_text(scenario.sources.text(c.span))),
                on_start: s.on_start.iter().map(op_text).collect(),
                after_each: s.after_each.iter().map(op_text).collect(),
            })
            .collect(),
    }
}

/// A condition as written, without the `until` keyword its span may start with.
fn until_text(text: &str) -> String {
    let t = text.trim();
    t.strip_prefix("until")
        .filter(|rest| rest.starts_with(char::is_whitespace))
        .map_or(t, str::trim_start)
        .to_string()
}

fn round12(x: f64) -> f64 {
    (x * 1e12).round() / 1e12
}

fn op_text(op: &crate::model::StageOp) -> String {
    use crate::model::StageOp;
    match op {
        StageOp::ResetWorld => "reset".into(),
        StageOp::ResetEntity(e) => format!("reset {e}"),
        StageOp::Add(e) => format!("add {}", e.name),
        StageOp::Remove(e) => format!("remove {e}"),
    }
}

/// The longest trace line read (a step with thousands of candidates is a few MB).
pub const MAX_LINE_BYTES: u64 = 64 * 1024 * 1024;

/// A trace line that is not a record of this format.
#[derive(Clone, Debug, PartialEq)]
pub struct LineError {
    /// From 1.
    pub line: usize,
    pub message: String,
}

/// Reads a trace one record at a time, so that a trace of 10^6 executions is never held
/// whole. Blank lines are skipped.
pub struct Reader<R> {
    inner: R,
    line: usize,
    buf: Vec<u8>,
}

impl<R: std::io::BufRead> Reader<R> {
    pub fn new(inner: R) -> Self {
        Reader {
            inner,
            line: 0,
            buf: Vec::new(),
        }
    }
}

impl<R: std::io::BufRead> Iterator for Reader<R> {
    type Item = Result<Record, LineError>;

    fn next(&mut self) -> Option<Self::Item> {
        use std::io::{BufRead, Read};
        loop {
            self.buf.clear();
            self.line += 1;
            let line = self.line;
            let fail = |message: String| Some(Err(LineError { line, message }));
            let mut limited = (&mut self.inner).take(MAX_LINE_BYTES + 1);
            match limited.read_until(b'\n', &mut self.buf) {
                Ok(0) => return None,
                Ok(_) => {}
                Err(e) => return fail(e.to_string()),
            }
            if self.buf.len() as u64 > MAX_LINE_BYTES {
                return fail(format!("the line is longer than {MAX_LINE_BYTES} bytes"));
            }
            let Ok(text) = std::str::from_utf8(&self.buf) else {
                return fail("the line is not UTF-8 text".into());
            };
            if text.trim().is_empty() {
                continue;
            }
            return Some(serde_json::from_str::<Record>(text).map_err(|e| LineError {
                line,
                message: e.to_string(),
            }));
        }
    }
}
