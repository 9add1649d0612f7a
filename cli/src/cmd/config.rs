//! `kiln config <asset.bake.toml> [--json]`: print the fully resolved config of one asset, with
//! every `kiln.toml` default and the asset's overrides applied, paths relative to the asset file.

use crate::error::CliError;
use kiln::config;
use std::path::PathBuf;

/// Arguments of `kiln config`.
#[derive(clap::Args)]
pub struct Args {
    /// The asset config (`*.bake.toml`).
    pub file: PathBuf,
    /// Print JSON instead of TOML.
    #[arg(long)]
    pub json: bool,
    /// Override a gate, as `kiln check` does (`--gate atlas.min_utilization=0.6`).
    #[arg(long = "gate", value_name = "NAME=VALUE")]
    pub gates: Vec<String>,
}

/// Runs `kiln config`.
pub fn run(args: Args) -> Result<(), CliError> {
    let asset = config::load_asset(&args.file, &args.gates)?;
    if args.json {
        let text = serde_json::to_string_pretty(&asset.config)
            .map_err(|e| CliError::file(&args.file, format!("cannot serialise: {e}")))?;
        println!("{text}");
        return Ok(());
    }
    let text = toml::to_string_pretty(&asset.config)
        .map_err(|e| CliError::file(&args.file, format!("cannot serialise: {e}")))?;
    println!("# Resolved config of {}", asset.file.display());
    for d in &asset.defaults {
        println!("# defaults from {}", d.display());
    }
    println!("# paths are relative to {}", asset.dir.display());
    print!("{text}");
    Ok(())
}
