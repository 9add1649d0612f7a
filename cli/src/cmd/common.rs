//! The flags every subcommand takes, flattened into each one's `Args` so they are defined once:
//! `--quiet`, `--json` and `--report FILE` ([`CommonArgs`]), and `--max-memory` for the
//! subcommands that bake ([`MemoryArgs`]).
//!
//! A subcommand builds one summary value (the object `--json` prints and `--report` writes) and
//! hands it to [`CommonArgs::finish`] with the closure that prints its text form.

use crate::error::CliError;
use crate::report::write_report;
use serde::Serialize;
use std::io::Write as _;
use std::path::PathBuf;

/// Output flags shared by every subcommand.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct CommonArgs {
    /// Print nothing on stdout (no summary, no progress bar); with --json, only the JSON.
    #[arg(long)]
    pub quiet: bool,
    /// Print the summary as one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write the summary as a JSON file here.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
}

impl CommonArgs {
    /// Writes `summary` to `--report`, then prints it as JSON (`--json`), or runs `print_text`
    /// unless `--quiet`.
    pub fn finish<T: Serialize>(&self, summary: &T, print_text: impl FnOnce()) -> Result<(), CliError> {
        if let Some(path) = &self.report {
            write_report(path, summary)?;
        }
        if self.json {
            let text = serde_json::to_string_pretty(summary)
                .map_err(|e| CliError::Usage(format!("cannot serialise the summary: {e}")))?;
            // A reader that stops early (`| head`) is not an error of ours; `println!` would panic.
            let _ = writeln!(std::io::stdout(), "{text}");
        } else if !self.quiet {
            print_text();
        }
        Ok(())
    }

    /// Whether progress bars stay hidden.
    pub fn no_progress(&self) -> bool {
        self.quiet || self.json
    }
}

/// `--max-memory`, for the subcommands that bake.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct MemoryArgs {
    /// Refuse bakes whose estimated peak memory exceeds this (bytes, or with a K/M/G suffix);
    /// default: 3/4 of the machine's available memory.
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
}

impl MemoryArgs {
    /// The limit in bytes: `--max-memory`, or the machine's default.
    pub fn limit(&self) -> Result<u64, CliError> {
        Ok(kiln::memory::limit(self.max_memory.as_deref())?)
    }
}
