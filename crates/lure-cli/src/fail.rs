//! Exit codes: 2 for bad input (one line on stderr naming the field), 1 for internal failures.

use std::fmt;

/// A failure with its exit code.
#[derive(Debug)]
pub struct Failure {
    /// 1 (internal) or 2 (bad input).
    pub code: i32,
    /// One line for stderr.
    pub message: String,
}

impl Failure {
    /// Bad input (exit 2).
    pub fn input(message: impl fmt::Display) -> Self {
        Failure { code: 2, message: one_line(&message.to_string()) }
    }

    /// Internal failure (exit 1).
    pub fn internal(message: impl fmt::Display) -> Self {
        Failure { code: 1, message: one_line(&message.to_string()) }
    }
}

impl From<lure::Error> for Failure {
    fn from(e: lure::Error) -> Self {
        if e.is_input() {
            Failure::input(e)
        } else {
            Failure::internal(e)
        }
    }
}

impl From<lure::io::IoError> for Failure {
    fn from(e: lure::io::IoError) -> Self {
        lure::Error::from(e).into()
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Result of a subcommand.
pub type Outcome<T> = Result<T, Failure>;
