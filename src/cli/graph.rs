//! `dps graph`.

use super::{CmdResult, Failure};

pub fn run(args: &super::GraphArgs) -> CmdResult {
    let _ = args;
    Err(Failure::Usage("`dps graph` is not built yet".into()))
}
