//! The pipeline's errors. Every message names the file it is about (a config, an input, an
//! output folder), so a caller can print it as it is.

/// Everything loading, baking or checking an asset can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input found by a library crate (the message already names the file).
    #[error(transparent)]
    Bake(#[from] kiln_bake::Error),
    /// Bad input or settings found by the pipeline; the message names the file or setting.
    #[error("{0}")]
    Input(String),
}

impl Error {
    /// An error about `path`.
    pub fn file(path: &std::path::Path, message: impl std::fmt::Display) -> Error {
        Error::Input(format!("{}: {message}", path.display()))
    }
}

/// A result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
