//! YARP without the YARP library: the wire protocol, spoken directly.
//!
//! No YARP crate exists, and the iCub's modules only need a little of YARP: the name server
//! ([`NameServer`]: where ports are), Bottles ([`Bottle`]: the messages), RPC calls and
//! streamed messages over the text carrier ([`RpcClient`], [`Subscriber`]), and our own ports
//! ([`Port`]) that answer the text and binary `tcp` carriers, so that `yarp rpc` and any YARP
//! module can talk to `dps serve`. `docs/hardware.md` shows it at work;
//! `/work/shared/reference/yarp-protocol.md` records the bytes as a real yarpserver sent them.

pub mod bottle;
pub mod client;
pub mod error;
pub mod name;
pub mod server;
mod wire;

pub use bottle::{Bottle, BottleError, Value};
pub use client::{RpcClient, Subscriber, Timeouts};
pub use error::YarpError;
pub use name::{Contact, NameServer};
pub use server::{Handler, Port};

use std::sync::atomic::{AtomicBool, Ordering};

/// Set when the user interrupts dps (Ctrl-C, SIGTERM): every wait for a port ends soon after,
/// as "interrupted" rather than running on to its timeout.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Make every wait for a port end (called from the Ctrl-C / SIGTERM handler).
pub fn interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Whether [`interrupt`] was called.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// How often a long wait looks whether it was interrupted.
pub(crate) const INTERRUPT_POLL: std::time::Duration = std::time::Duration::from_millis(100);
