//! `dps simulate`.

use super::{CmdResult, Failure};

pub fn run(args: &super::SimulateArgs) -> CmdResult {
    let _ = args;
    Err(Failure::Usage("`dps simulate` is not built yet".into()))
}
