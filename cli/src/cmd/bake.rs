//! `kiln bake <asset.bake.toml|folder>... [--jobs N] [--force] [--out DIR] [--confine DIR]`: the
//! build step.
//!
//! Every asset found (a file as given, `*.bake.toml` below a folder) is baked by
//! [`kiln::build::run`] (resolved first — a bad config exits 2 before anything is baked — then
//! baked in parallel, incrementally); this module prints one line per asset and the summary.

use crate::cmd::common::{CommonArgs, MemoryArgs};
use crate::error::CliError;
use crate::progress::AssetBars;
use std::path::PathBuf;

/// Arguments of `kiln bake`.
#[derive(clap::Args)]
pub struct Args {
    /// Asset configs (`*.bake.toml`) or folders to search for them.
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Rebake even when the inputs are unchanged.
    #[arg(long)]
    pub force: bool,
    /// Write every asset into `DIR/<name>/` instead of its configured output folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Refuse any config input or output folder that resolves outside DIR, and read the files
    /// meshes refer to only inside DIR (for asset packs from outside).
    #[arg(long, value_name = "DIR")]
    pub confine: Option<PathBuf>,
    /// --max-memory (per asset).
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// --quiet, --json, --report (the run's summary, one entry per asset).
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln bake`.
pub fn run(args: Args) -> Result<(), CliError> {
    let options = kiln::build::Options {
        jobs: args.jobs,
        force: args.force,
        out: args.out.clone(),
        max_memory: args.memory.limit()?,
        confine: args.confine.clone(),
    };
    let bars = AssetBars::new(args.common.no_progress());
    let outcome = kiln::build::run(&args.inputs, &options, &bars);
    bars.clear();
    let kiln::build::Outcome { summary, errors } = outcome?;
    if !args.common.quiet {
        for s in &summary.assets {
            for w in &s.warnings {
                eprintln!("kiln: warning: {}: {w}", s.asset);
            }
        }
    }
    // Every failure is printed before the summary, so the summary is the last thing shown.
    for e in &errors {
        eprintln!("kiln: {e}");
    }
    args.common.finish(&summary, || print_text(&summary))?;
    if errors.is_empty() {
        Ok(())
    } else {
        Err(CliError::Reported)
    }
}

/// The text summary: one line per baked or skipped asset, then the totals.
fn print_text(summary: &kiln::build::Summary) {
    for s in &summary.assets {
        match s.status {
            "baked" => println!(
                "{}: baked in {:.2} s -> {}{} (report: {})",
                s.asset,
                s.seconds,
                s.out_dir,
                if s.gates_failed > 0 {
                    format!(", {} gate(s) failed", s.gates_failed)
                } else {
                    String::new()
                },
                s.html
            ),
            "skipped" => println!("{}: unchanged, skipped ({}; --force rebakes)", s.asset, s.out_dir),
            _ => {}
        }
    }
    println!(
        "kiln bake: {} baked, {} skipped (unchanged), {} failed in {:.2} s",
        summary.baked, summary.skipped, summary.failed, summary.seconds
    );
}
