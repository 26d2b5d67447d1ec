//! What can go wrong talking YARP, each with a code and advice for the user.

use std::net::SocketAddr;
use std::time::Duration;

/// A failure of the YARP connection: the name server, a port, or what came back.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum YarpError {
    #[error("cannot reach the yarp name server at {addr}: {reason}")]
    #[diagnostic(
        code(dps::yarp::name_server_down),
        help(
            "start it with `yarpserver` (or `bash .ci/yarp/start.sh` here); dps looks for its \
             address in `$YARP_CONFIG_HOME/yarp.conf`, the file `yarp conf` prints"
        )
    )]
    NameServerDown { addr: SocketAddr, reason: String },

    #[error("the yarp name server at {addr} answered `{reply}` to `{request}`")]
    #[diagnostic(
        code(dps::yarp::name_server_reply),
        help("is something else listening on that address? `yarp where` shows the name server")
    )]
    NameServerReply {
        addr: SocketAddr,
        request: String,
        reply: String,
    },

    #[error("cannot read the yarp configuration `{path}`: {reason}")]
    #[diagnostic(
        code(dps::yarp::config),
        help("the file holds one line `HOST PORT yarp`, e.g. `127.0.0.1 10000 yarp`")
    )]
    Config { path: String, reason: String },

    #[error("no port `{port}` is registered with the yarp name server")]
    #[diagnostic(
        code(dps::yarp::no_such_port),
        help(
            "start the module that owns it (for a simulated robot: `dps serve`), and check its name with `yarp name list`"
        )
    )]
    NoSuchPort { port: String },

    #[error("cannot connect to port `{port}` at {addr}: {reason}")]
    #[diagnostic(
        code(dps::yarp::port_unreachable),
        help(
            "the port is registered but nothing answers there: its module may have crashed; `yarp clean` removes stale registrations"
        )
    )]
    PortUnreachable {
        port: String,
        addr: String,
        reason: String,
    },

    #[error("interrupted while waiting on `{port}` for {what}")]
    #[diagnostic(
        code(dps::yarp::interrupted),
        help("the robot may still be carrying the command out; what was learned is saved")
    )]
    Interrupted { port: String, what: String },

    #[error("port `{port}` sent no reply to `{request}` within {}", secs(timeout))]
    #[diagnostic(
        code(dps::yarp::timeout),
        help(
            "the robot may still be moving, or be stuck; raise the timeout in the hardware profile if its movements take longer"
        )
    )]
    Timeout {
        port: String,
        request: String,
        timeout: Duration,
    },

    #[error("port `{port}` closed the connection {during}")]
    #[diagnostic(
        code(dps::yarp::disconnected),
        help(
            "its module stopped or restarted; the action may or may not have been carried out, so check the robot before running again"
        )
    )]
    Disconnected { port: String, during: String },

    #[error("port `{port}` sent a reply that is not a YARP message: `{reply}` ({reason})")]
    #[diagnostic(
        code(dps::yarp::garbage),
        help("is `{port}` the port you meant? `yarp name query {port}` shows who owns it")
    )]
    Garbage {
        port: String,
        reply: String,
        reason: String,
    },

    #[error("cannot serve port `{port}`: {reason}")]
    #[diagnostic(
        code(dps::yarp::serve),
        help(
            "another program may hold the name already; `yarp name list` shows the registered ports"
        )
    )]
    Serve { port: String, reason: String },

    #[error("`{name}` is not a yarp port name")]
    #[diagnostic(
        code(dps::yarp::port_name),
        help("port names start with `/` and have no spaces, e.g. `/sandbox/ActionsCommand:i`")
    )]
    BadPortName { name: String },
}

fn secs(d: &Duration) -> String {
    let s = d.as_secs_f64();
    if s >= 1.0 {
        format!("{s} s")
    } else {
        format!("{} ms", d.as_millis())
    }
}

/// Check that `name` can be a port name: it starts with `/` and has no whitespace.
pub fn check_port_name(name: &str) -> Result<(), YarpError> {
    if name.starts_with('/') && name.len() > 1 && !name.chars().any(char::is_whitespace) {
        Ok(())
    } else {
        Err(YarpError::BadPortName { name: name.into() })
    }
}
