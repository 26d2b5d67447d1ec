//! The standard modules (`use std::name`), embedded in the binary so that `dps` works from any
//! folder.

/// Every standard module: its name and text.
pub const MODULES: &[(&str, &str)] = &[
    ("entities", include_str!("../../stdlib/entities.dps")),
    ("grid", include_str!("../../stdlib/grid.dps")),
    ("senses", include_str!("../../stdlib/senses.dps")),
    ("press", include_str!("../../stdlib/press.dps")),
    ("icub", include_str!("../../stdlib/icub.dps")),
    ("sandbox", include_str!("../../stdlib/sandbox.dps")),
    ("icub-are", include_str!("../../stdlib/icub-are.dps")),
];

/// The text of a standard module.
pub fn module(name: &str) -> Option<&'static str> {
    MODULES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
