//! `dps sweep`.

use super::{CmdResult, Failure};

pub fn run(args: &super::SweepArgs) -> CmdResult {
    let _ = args;
    Err(Failure::Usage("`dps sweep` is not built yet".into()))
}
