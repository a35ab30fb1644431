//! What went wrong in a deck, and where: errors stop the parse, warnings do not.

use std::fmt;

/// A deck that cannot be used, located to the offending token.
///
/// `line` and `column` are 1-based (column counts characters, not bytes, so a `ˆ` earlier on
/// the line counts once). `line == 0` means the deck as a whole (e.g. a missing section); the
/// column is then 0 too.
#[derive(Debug, Clone, PartialEq)]
pub struct DeckError {
    /// 1-based line number in the deck text; 0 for the deck as a whole.
    pub line: usize,
    /// 1-based character column of `token`; 0 when there is no token to point at.
    pub column: usize,
    /// The offending text as written (empty when something is missing).
    pub token: String,
    /// What was expected, in words, e.g. "expected a number for 'X'".
    pub message: String,
}

impl DeckError {
    /// An error at `line`, `column` about `token`.
    pub(crate) fn at(line: usize, column: usize, token: &str, message: impl Into<String>) -> Self {
        DeckError {
            line,
            column,
            token: token.to_string(),
            message: message.into(),
        }
    }

    /// An error about the deck as a whole (no line to point at).
    pub(crate) fn whole(message: impl Into<String>) -> Self {
        DeckError::at(0, 0, "", message)
    }
}

impl fmt::Display for DeckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "deck: {}", self.message)?;
        } else {
            write!(
                f,
                "deck line {}, column {}: {}",
                self.line, self.column, self.message
            )?;
        }
        if !self.token.is_empty() {
            write!(f, ", found '{}'", self.token)?;
        }
        Ok(())
    }
}

impl std::error::Error for DeckError {}

/// Something in the deck that msqs accepts but ignores or doubts (an unknown flag, a
/// PETSc-only option, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct DeckWarning {
    /// 1-based line number in the deck text.
    pub line: usize,
    /// 1-based character column of the word the warning is about.
    pub column: usize,
    /// What was noticed and what msqs does about it.
    pub message: String,
}

impl DeckWarning {
    pub(crate) fn at(line: usize, column: usize, message: impl Into<String>) -> Self {
        DeckWarning {
            line,
            column,
            message: message.into(),
        }
    }
}

impl fmt::Display for DeckWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "deck line {}, column {}: warning: {}",
            self.line, self.column, self.message
        )
    }
}
