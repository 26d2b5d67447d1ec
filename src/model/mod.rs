//! The checked model: imports resolved, names resolved, types and ranges checked.
//!
//! [`load`] reads a scenario and everything it imports, and gives back
//! either a [`Scenario`] or every problem found
//! ([`Diagnostics`]), never only the first.

// Problems carry their source text so that they render on their own; they are built rarely.
#![allow(clippy::result_large_err)]

mod check;
pub mod hardware;
mod loader;
pub mod stdlib;
pub mod types;

use std::path::{Path, PathBuf};

pub use crate::syntax::{Diagnostics, Problem, Sources};
pub use hardware::*;
pub use types::*;

/// The closest of `names` to `name`, when one is close enough to be a typo (for "did you mean").
pub fn closest_name<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    check::closest(name, names)
}

use crate::agent::config::AgentConfig;

/// A checked scenario: the world, the agent's configuration, the experiment and the robot
/// profiles, plus the sources it came from (for diagnostics at run time).
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The file it was loaded from (or the name given to [`load_str`]).
    pub path: PathBuf,
    pub sources: Sources,
    pub world: WorldModel,
    pub agent: AgentConfig,
    /// The experiment's stages, in order (empty when there is no `experiment` block).
    pub stages: Vec<Stage>,
    pub hardware: Vec<HardwareProfile>,
    /// The `dps N` header of the root file, if present.
    pub version: Option<String>,
}

impl Scenario {
    /// The hardware profile of this name.
    pub fn hardware_profile(&self, name: &str) -> Option<&HardwareProfile> {
        self.hardware.iter().find(|h| h.name == name)
    }
}

/// The language version this build understands (`dps 1`).
pub const LANGUAGE_VERSION: &str = "1";

/// Load and check a scenario file and its imports.
pub fn load(path: &Path) -> Result<Scenario, Diagnostics> {
    loader::load(loader::Root::Path(path))
}

/// Check an editor's text of the file at `path` (imports resolved from its folder, as
/// [`load`] does); the problems keep their spans as found, with the sources they point into.
pub fn load_text_at(path: &Path, source: &str) -> Result<Scenario, (Vec<Problem>, Sources)> {
    loader::load_unresolved(loader::Root::TextAt(path, source))
}

/// Load and check a scenario from text; `name` is shown in diagnostics, and relative imports
/// are resolved from the current directory.
pub fn load_str(name: &str, source: &str) -> Result<Scenario, Diagnostics> {
    loader::load(loader::Root::Text(name, source))
}

/// A condition written apart from the scenario (`dps plan --goal "gone(cube)"`), parsed and
/// checked against the scenario's world; the text joins the scenario's sources as `name`, so
/// that its diagnostics point into it.
pub fn condition(
    scenario: &mut Scenario,
    name: &str,
    text: &str,
) -> Result<Condition, Diagnostics> {
    let file = scenario.sources.add(name, text);
    let span = crate::syntax::Span::new(file, 0, text.len());
    let problems = match crate::syntax::parse_condition(file, text) {
        Ok(clauses) => match check::check_condition(scenario, &clauses, span) {
            Ok(c) => return Ok(c),
            Err(p) => p,
        },
        Err(p) => vec![p],
    };
    Err(Diagnostics {
        problems: problems
            .into_iter()
            .map(|p| p.resolve(&scenario.sources))
            .collect(),
    })
}
