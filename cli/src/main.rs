//! The `kiln` command-line tool. It parses arguments, calls the library (the package `kiln` and
//! the crates it re-exports), prints and sets the exit code; it holds no algorithm of its own.
//!
//! Exit codes: 0 success, 1 a `check` gate failed, 2 bad input or usage.

mod cmd;
mod error;
mod progress;
mod report;

use clap::{Parser, Subcommand};
use error::CliError;

/// kiln: asset baking for game pipelines.
#[derive(Parser)]
#[command(name = "kiln", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a mesh or image file: counts, bounds, attributes, topology problems.
    Info(cmd::info::Args),
    /// Build a mip chain in linear light: .ktx2/.dds (uncompressed) or a folder of PNG levels.
    Mips(cmd::mips::Args),
    /// Print the fully resolved config of an asset (defaults and overrides applied).
    Config(cmd::config::Args),
    /// Bake assets from their *.bake.toml configs: atlas, maps, mips, compression; incremental.
    Bake(cmd::bake::Args),
    /// CI gates on baked assets (exit 1 with a table when a gate fails).
    Check(cmd::check::Args),
    /// Bake ambient occlusion (Cycles' definition) into a texture or per-vertex colours.
    Ao(cmd::ao::Args),
    /// Unwrap a mesh into a texture atlas and write it with the new UVs.
    Atlas(cmd::atlas::Args),
    /// Block-compress an image (and optionally its mips) into a DDS or KTX2 file.
    Compress(cmd::compress::Args),
    /// Decode one level of a DDS or KTX2 texture to PNG or EXR.
    Decode(cmd::decode::Args),
    /// Bake a tangent-space normal map from a high-poly mesh onto a low-poly mesh's UVs.
    Normal(cmd::normal::Args),
}

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            std::process::exit(0);
        }
        Err(e) => {
            eprint!("{}", usage_error(&e));
            std::process::exit(2);
        }
    };
    let result = match cli.command {
        Command::Info(args) => cmd::info::run(args),
        Command::Mips(args) => cmd::mips::run(args),
        Command::Config(args) => cmd::config::run(args),
        Command::Bake(args) => cmd::bake::run(args),
        Command::Check(args) => cmd::check::run(args),
        Command::Ao(args) => cmd::ao::run(args),
        Command::Atlas(args) => cmd::atlas::run(args),
        Command::Compress(args) => cmd::compress::run(args),
        Command::Decode(args) => cmd::decode::run(args),
        Command::Normal(args) => cmd::normal::run(args),
    };
    match result {
        Ok(()) => {}
        Err(CliError::CheckFailed) => std::process::exit(1),
        Err(CliError::Reported) => std::process::exit(2),
        Err(e) => {
            eprintln!("kiln: {e}");
            std::process::exit(2);
        }
    }
}

/// A parser error in kiln's `kiln: <what>: <problem>` form: `<what>` is the subcommand (or
/// `kiln`), the problem clap's first line without its `error: ` prefix; clap's usage lines and
/// hint follow.
fn usage_error(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let mut lines = rendered.lines();
    let first = lines.next().unwrap_or_default();
    let problem = first.strip_prefix("error: ").unwrap_or(first);
    let subcommand = std::env::args()
        .nth(1)
        .filter(|a| <Cli as clap::CommandFactory>::command().find_subcommand(a).is_some());
    let what = subcommand.map_or_else(|| "kiln".to_string(), |s| format!("kiln {s}"));
    let mut out = format!("kiln: {what}: {problem}\n");
    for l in lines {
        out.push_str(l);
        out.push('\n');
    }
    out
}
