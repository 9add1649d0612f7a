//! `kiln bake <asset.bake.toml|folder>... [--jobs N] [--force] [--out DIR]`: the build step.
//!
//! Every asset found (a file as given, `*.bake.toml` below a folder) is baked by
//! [`kiln::build::run`] (resolved first — a bad config exits 2 before anything is baked — then
//! baked in parallel, incrementally); this module prints one line per asset and the summary.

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
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Write the run's summary as JSON.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Refuse assets whose estimated peak memory exceeds this (bytes, or with a K/M/G suffix);
    /// default: 3/4 of the machine's available memory (see `memory.rs`).
    #[arg(long)]
    pub max_memory: Option<String>,
}

/// Runs `kiln bake`.
pub fn run(args: Args) -> Result<(), CliError> {
    let options = kiln::build::Options {
        jobs: args.jobs,
        force: args.force,
        out: args.out.clone(),
        max_memory: kiln::memory::limit(args.max_memory.as_deref())?,
    };
    let bars = AssetBars::new(args.quiet);
    let outcome = kiln::build::run(&args.inputs, &options, &bars);
    bars.clear();
    let kiln::build::Outcome { summary, errors } = outcome?;
    let mut errors = errors.into_iter();
    // The first failure is returned (and printed by main); the others are printed here.
    let first_error = errors.next();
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
    for e in errors {
        eprintln!("kiln: {e}");
    }
    println!(
        "kiln bake: {} baked, {} skipped (unchanged), {} failed in {:.2} s",
        summary.baked, summary.skipped, summary.failed, summary.seconds
    );
    if let Some(path) = &args.report {
        crate::report::write_report(path, &summary)?;
    }
    match first_error {
        Some(e) => Err(e.into()),
        None => Ok(()),
    }
}
