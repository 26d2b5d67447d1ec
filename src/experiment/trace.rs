//! The records of a run, as `dps run --trace` writes them (one JSON object per line).
//!
//! Field names and order are part of the interface: researchers load these files with
//! `pandas.read_json(path, lines=True)`. `world` and `candidates` are maps/lists with a stable
//! order so that the same run gives a byte-identical file.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// One line of a trace.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Record {
    Step(StepRecord),
    StageEnd(StageEnd),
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
    /// The simulator's true state after the execution: entity → property → value.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub world: BTreeMap<String, BTreeMap<String, serde_json::Value>>,
    /// Every schema and chain scored in this step, best first.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub candidates: Vec<CandidateRecord>,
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
