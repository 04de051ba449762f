//! Errors of a campaign. Input errors name the field, the value and what is allowed, so that a
//! command line can print them as they are (and exit with code 2).

use std::path::{Path, PathBuf};

/// Everything that can go wrong in a campaign.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A campaign field (or a command-line value) outside its allowed range.
    #[error("{field} = `{value}` is invalid: {allowed}")]
    Invalid {
        /// Dotted name of the field, e.g. `factors[2].low`.
        field: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The campaign or scenario file is not valid TOML, has an unknown key or a wrong type.
    #[error("{path}: {message}")]
    Parse {
        /// File that failed to parse.
        path: PathBuf,
        /// The parser's message (it names the key and the line).
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The statistics (tilth-doe) refused the data or the request.
    #[error("{context}: {source}")]
    Doe {
        /// Which stage or step.
        context: String,
        /// The library's error.
        source: tilth_doe::DoeError,
    },
    /// A chart could not be drawn.
    #[error("plot {path}: {source}")]
    Plot {
        /// The picture file.
        path: PathBuf,
        /// The plotting library's error.
        source: tilth_plot::PlotError,
    },
    /// An external command (the simulator, `sbatch`) could not be started.
    #[error("cannot start `{command}`: {source}")]
    Spawn {
        /// The program.
        command: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The campaign directory belongs to another campaign file.
    #[error("{0}")]
    Conflict(String),
    /// Another live process holds the lock of the campaign directory or of a run directory.
    #[error(
        "{what} is in use: the lock file {path} is held by {holder}; wait for it to finish, \
         or remove the lock file if that process is gone"
    )]
    Locked {
        /// The lock file.
        path: PathBuf,
        /// What is locked, e.g. `campaign directory /x/c`.
        what: String,
        /// Who holds it, in words (command, pid, host, start time).
        holder: String,
    },
}

impl CampaignError {
    /// Shorthand for [`CampaignError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        CampaignError::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CampaignError + '_ {
        move |source| CampaignError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A statistics error in `context`.
    pub fn doe(context: impl Into<String>) -> impl FnOnce(tilth_doe::DoeError) -> CampaignError {
        let context = context.into();
        move |source| CampaignError::Doe { context, source }
    }

    /// Whether the error is caused by the user's input (a file, a field, a value): exit code 2.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            CampaignError::Invalid { .. }
                | CampaignError::Parse { .. }
                | CampaignError::Conflict(_)
                | CampaignError::Doe { .. }
        )
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, CampaignError>;
