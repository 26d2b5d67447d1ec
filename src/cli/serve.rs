//! `dps serve`.

use super::{CmdResult, Failure};

pub fn run(args: &super::ServeArgs) -> CmdResult {
    let _ = args;
    Err(Failure::Usage("`dps serve` is not built yet".into()))
}
