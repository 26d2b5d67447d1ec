//! What can go wrong carrying out a hardware profile.

use crate::yarp::YarpError;

/// A failure of a hardware body or of `dps serve`.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum HardwareError {
    #[error("the scenario has no hardware profile `{name}`")]
    #[diagnostic(code(dps::hardware::unknown_profile), help("{help}"))]
    UnknownProfile { name: String, help: String },

    #[error("action `{action}` has no command in hardware profile `{profile}`")]
    #[diagnostic(
        code(dps::hardware::no_command),
        help("add `action {action} sends \"...\"` to the profile")
    )]
    NoCommand { profile: String, action: String },

    #[error("`{call}` does not fit the command template `{template}`")]
    #[diagnostic(
        code(dps::hardware::bad_call),
        help("the call's arguments must match the action's parameters in number and type")
    )]
    BadCall { call: String, template: String },

    #[error(
        "`{port}` answered `{reply}` to `{command}`, which is neither a success ({success}) nor a failure ({failure})"
    )]
    #[diagnostic(
        code(dps::hardware::unexpected_reply),
        help(
            "add the reply to the profile's `success` or `failure` lines if it is one, or check that `{port}` is the robot's command port"
        )
    )]
    UnexpectedReply {
        port: String,
        command: String,
        reply: String,
        success: String,
        failure: String,
    },

    #[error("the perception from `{port}` cannot be read: {reason}")]
    #[diagnostic(
        code(dps::hardware::bad_perception),
        help(
            "perceptions are `observation name <n> Self_flag <0|1> <prop> <value> ...`; the message was `{message}`"
        )
    )]
    BadPerception {
        port: String,
        reason: String,
        message: String,
    },

    /// The connection itself failed (its own code and advice).
    #[error(transparent)]
    #[diagnostic(transparent)]
    Yarp(#[from] YarpError),
}

impl HardwareError {
    /// As a body failure the agent reports and stops on (its memory is kept).
    pub fn into_body_error(self) -> crate::body::BodyError {
        let message = match &self {
            HardwareError::Yarp(y) => y.to_string(),
            other => other.to_string(),
        };
        match self {
            HardwareError::Yarp(y) => crate::body::BodyError::from_diagnostic(message, y),
            other => crate::body::BodyError::from_diagnostic(message, other),
        }
    }
}
