//! `kiln check <asset.bake.toml|folder>... [--out DIR] [--gate NAME=VALUE]... | --report r.json`:
//! CI gates on baked outputs. Exit 0 when every gate passes, 1 with a table of what failed, 2 when
//! an asset is not baked or its config is bad.
//!
//! With configs, the gates come from each config's `[gates]` (plus `--gate` overrides) and are
//! checked against the asset's `report.json` and the files beside it (golden regression reads
//! the map PNGs). Outputs older than their inputs fail `outputs.up_to_date`, so CI never gates
//! on a stale bake. With `--report`, the gates recorded in that report (plus `--gate`) are checked
//! against its figures alone. The work is [`kiln::gates::check_assets`] and
//! [`kiln::gates::check_report`].

use crate::error::CliError;
use kiln::gates::{self, CheckedRow};
use std::path::PathBuf;

/// Arguments of `kiln check`.
#[derive(clap::Args)]
pub struct Args {
    /// Asset configs (`*.bake.toml`) or folders to search for them.
    #[arg(required_unless_present = "report", conflicts_with = "report")]
    pub inputs: Vec<PathBuf>,
    /// Where the assets were baked (`kiln bake --out DIR`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a gate: `--gate atlas.min_utilization=0.6` (repeatable).
    #[arg(long = "gate", value_name = "NAME=VALUE")]
    pub gates: Vec<String>,
    /// Check one asset report instead of configs.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Print the results as JSON (one object per gate row, with the config file for annotations).
    #[arg(long)]
    pub json: bool,
}

/// Runs `kiln check`.
pub fn run(args: Args) -> Result<(), CliError> {
    let checked = match &args.report {
        Some(path) => gates::check_report(path, &args.gates)?,
        None => gates::check_assets(&args.inputs, args.out.as_deref(), &args.gates)?,
    };
    if args.json {
        let text = serde_json::to_string_pretty(&checked.rows).map_err(|e| CliError::Usage(e.to_string()))?;
        println!("{text}");
    } else {
        print_table(&checked.rows);
        println!("kiln check: {} gate(s) passed, {} failed", checked.passed(), checked.failed);
    }
    if checked.failed > 0 {
        Err(CliError::CheckFailed)
    } else {
        Ok(())
    }
}

fn print_table(rows: &[CheckedRow]) {
    let header = ["asset", "gate", "subject", "value", "limit", "result"];
    let cells: Vec<[String; 6]> = rows
        .iter()
        .map(|r| {
            let g = &r.result;
            [
                g.asset.clone(),
                g.gate.clone(),
                g.subject.clone(),
                g.value.clone(),
                g.limit.clone(),
                if g.passed { "pass".into() } else { "FAIL".into() },
            ]
        })
        .collect();
    let mut width = header.map(|h| h.chars().count());
    for row in &cells {
        for (w, c) in width.iter_mut().zip(row) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |row: &[String]| {
        let parts: Vec<String> = row.iter().zip(width).map(|(c, w)| format!("{c:<w$}")).collect();
        println!("{}", parts.join("  ").trim_end());
    };
    line(&header.map(String::from));
    for row in &cells {
        line(row);
    }
}
