//! The error of the report functions.

use crate::io::IoError;
use thiserror::Error;

/// Why a report could not be made: the input is refused ([`Error::is_input`]) or a computation
/// failed. The message is one line.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// The input file or text is refused.
    #[error(transparent)]
    Io(#[from] IoError),
    /// An option or a combination of inputs that the analysis refuses (the message names it).
    #[error("{0}")]
    Input(String),
    /// A computation failed (a bounded iteration that did not converge, a non-finite result).
    #[error("{0}")]
    Internal(String),
}

impl Error {
    /// Whether the input is at fault (the command line exits with status 2, else 1).
    pub fn is_input(&self) -> bool {
        match self {
            Error::Io(e) => e.is_input(),
            Error::Input(_) => true,
            Error::Internal(_) => false,
        }
    }

    pub(crate) fn input(message: impl std::fmt::Display) -> Self {
        Error::Input(message.to_string())
    }

    pub(crate) fn internal(message: impl std::fmt::Display) -> Self {
        Error::Internal(message.to_string())
    }
}

/// Result of a report function.
pub type Result<T> = std::result::Result<T, Error>;
