//! `dps check`.

use super::{CmdResult, Failure};

pub fn run(args: &super::CheckArgs, _format: super::ErrorFormat) -> CmdResult {
    let _ = args;
    Err(Failure::Usage("`dps check` is not built yet".into()))
}
