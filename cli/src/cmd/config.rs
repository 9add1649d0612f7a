//! `kiln config <asset.bake.toml> [--json]`: print the fully resolved config of one asset, with
//! every `kiln.toml` default and the asset's overrides applied, paths relative to the asset file.

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
use kiln::config;
use std::path::PathBuf;

/// Arguments of `kiln config`.
#[derive(clap::Args)]
pub struct Args {
    /// The asset config (`*.bake.toml`).
    pub file: PathBuf,
    /// Override a gate, as `kiln check` does (`--gate atlas.min_utilization=0.6`).
    #[arg(long = "gate", value_name = "NAME=VALUE")]
    pub gates: Vec<String>,
    /// --quiet, --json (the config as JSON instead of TOML), --report.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln config`.
pub fn run(args: Args) -> Result<(), CliError> {
    let asset = config::load_asset(&args.file, &args.gates)?;
    let text = toml::to_string_pretty(&asset.config)
        .map_err(|e| CliError::file(&args.file, format!("cannot serialise: {e}")))?;
    args.common.finish(&asset.config, || {
        println!("# Resolved config of {}", asset.file.display());
        for d in &asset.defaults {
            println!("# defaults from {}", d.display());
        }
        println!("# paths are relative to {}", asset.dir.display());
        print!("{text}");
    })
}
