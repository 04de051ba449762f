//! Mapping of errors to exit codes.

/// An error caused by the user's input (a file, a column, a field): exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

/// A simulation that was stopped by a diagnosis (blow-up): exit code 3.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SimulationStopped(pub String);

/// Exit code for an error chain: 2 when any cause is an input error, 3 for a stopped simulation.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    for cause in err.chain() {
        if cause.is::<InputError>() {
            return 2;
        }
        if cause.is::<SimulationStopped>() {
            return 3;
        }
    }
    1
}

/// Shorthand: an `anyhow::Error` that exits with code 2.
pub fn input(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}
