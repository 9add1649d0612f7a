//! The error type of kiln-bake. Every variant names the file (or the input) it is about, so the
//! CLI can print `kiln: <file>: <problem>` without more context.

use std::path::{Path, PathBuf};

/// Errors from loading, validating, baking and writing.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system refused a read or write.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file was read but its content is malformed or unsupported.
    #[error("{}: {message}", path.display())]
    Format {
        /// The file concerned.
        path: PathBuf,
        /// What is wrong, in one line.
        message: String,
    },
    /// Input data (not tied to one file) is unusable, e.g. parameters out of range.
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// A [`Error::Format`] for `path`. Control characters in the message (a name or URI read
    /// from the file may hold a newline) are escaped, so the error stays one line.
    pub fn format(path: &Path, message: impl Into<String>) -> Error {
        Error::Format { path: path.to_path_buf(), message: escape_controls(&message.into()) }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Error {
        Error::Io { path: path.to_path_buf(), source }
    }
}

/// `text` from a file, for an error message: control characters escaped and cut to 120
/// characters (a fuzzed URI can be megabytes long).
pub(crate) fn quoted(text: &str) -> String {
    const MAX: usize = 120;
    let escaped = escape_controls(text);
    if escaped.chars().count() > MAX {
        format!("'{}…'", escaped.chars().take(MAX).collect::<String>())
    } else {
        format!("'{escaped}'")
    }
}

/// `text` with every control character written as its Rust escape (`\n`, `\u{1b}`), so a
/// message holding text read from a file stays on one line.
pub fn escape_controls(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
