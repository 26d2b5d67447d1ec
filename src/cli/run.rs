//! `dps run`.

use super::{CmdResult, Failure};

pub fn run(args: &super::RunArgs) -> CmdResult {
    let _ = args;
    Err(Failure::Usage("`dps run` is not built yet".into()))
}
