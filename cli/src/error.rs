//! CLI errors and their exit codes.

/// Everything a subcommand can fail with.
#[allow(dead_code)] // `Usage` and `CheckFailed` are produced by subcommands that land in parallel
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input from the library (the message already names the file): exit 2.
    #[error(transparent)]
    Bake(#[from] kiln_bake::Error),
    /// Bad input or settings found by the pipeline (the message names the file): exit 2.
    #[error(transparent)]
    Kiln(#[from] kiln::Error),
    /// Bad usage or input detected by the CLI itself: exit 2. The message names the file or flag.
    #[error("{0}")]
    Usage(String),
    /// A `kiln check` gate failed (the table was already printed): exit 1.
    #[error("a check failed")]
    CheckFailed,
    /// Bad input whose messages were already printed (before a summary): exit 2.
    #[error("failed (reported above)")]
    Reported,
}

impl CliError {
    /// A usage error about `path`.
    #[allow(dead_code)]
    pub fn file(path: &std::path::Path, message: impl std::fmt::Display) -> CliError {
        CliError::Usage(format!("{}: {message}", path.display()))
    }
}
