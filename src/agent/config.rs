//! The agent block of a scenario, as the agent uses it (checked by `crate::model`).

use serde::{Deserialize, Serialize};

use crate::body::{ActionCall, Observation};

/// The four weights of the excitation (eqs. 6 and 8): ω1..ω4.
///
/// Changing them simulates different infants (section 2.1.4); the checker guarantees
/// `similarity + novelty == 1` and `object + schema == 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// ω1: preference for what resembles past experience.
    pub similarity: f64,
    /// ω2: preference for novel, less habituated objects.
    pub novelty: f64,
    /// ω3: weight of the object part of the excitation.
    pub object: f64,
    /// ω4: weight of the schema's own reliability λ (eq. 7).
    pub schema: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            similarity: 0.5,
            novelty: 0.5,
            object: 0.6,
            schema: 0.4,
        }
    }
}

/// Which formulas score schemas and chains (see `docs/model.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExcitationModel {
    /// Equations 1–8 of the paper, each schema scored by the object(s) its action aims at.
    #[default]
    Paper,
    /// The formulas of the authors' own implementation.
    Authors,
}

impl ExcitationModel {
    pub const NAMES: [&'static str; 2] = ["paper", "authors"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(ExcitationModel::Paper),
            "authors" => Some(ExcitationModel::Authors),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ExcitationModel::Paper => "paper",
            ExcitationModel::Authors => "authors",
        }
    }
}

/// A schema the agent starts with: an action with no preconditions, and optionally what it is
/// expected to produce (the bootstrap reach predicts only the hand's new position).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BootstrapSchema {
    pub action: ActionCall,
    #[serde(default)]
    pub post: Vec<Observation>,
}

/// When a chain turns from a chain reflex into a motor program (section 2.2.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorProgramThreshold {
    /// At least this many successful runs (the paper: four).
    pub min_successes: u32,
    /// And a success rate above this (the paper: 80 %).
    pub min_rate: f64,
}

impl Default for MotorProgramThreshold {
    fn default() -> Self {
        MotorProgramThreshold {
            min_successes: 4,
            min_rate: 0.8,
        }
    }
}

/// Everything the agent block configures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentConfig {
    pub weights: Weights,
    pub excitation: ExcitationModel,
    /// Concrete bootstrap schemas (the checker expands "reach over every cell").
    pub bootstrap: Vec<BootstrapSchema>,
    /// The longest chain, in schemas (the paper: 5).
    pub chain_limit: usize,
    pub motor_program: MotorProgramThreshold,
    /// Numeric values within this fraction of their range match exactly (the iCub run: 0.10).
    pub tolerance: f64,
    /// How many candidates each [`crate::agent::Step`] lists, most excited first (`None`: all).
    #[serde(default)]
    pub trace_candidates: Option<usize>,
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            weights: Weights::default(),
            excitation: ExcitationModel::default(),
            bootstrap: Vec::new(),
            chain_limit: 5,
            motor_program: MotorProgramThreshold::default(),
            tolerance: 0.0,
            trace_candidates: None,
        }
    }
}
