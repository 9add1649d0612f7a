//! `kiln check <asset.bake.toml|folder>... [--out DIR] [--gate NAME=VALUE]... | --report r.json`:
//! CI gates on baked outputs. Exit 0 when every gate passes, 1 with a table of what failed, 2 when
//! an asset is not baked or its config is bad.
//!
//! With configs, the gates come from each config's `[gates]` (plus `--gate` overrides) and are
//! checked against the asset's `report.json` and the files beside it (golden regression reads
//! the map PNGs). Outputs older than their inputs fail `outputs.up_to_date`, so CI never gates
//! on a stale bake. With `--report`, the gates recorded in that report (plus `--gate`) are checked
//! against its figures alone.

use crate::error::CliError;
use kiln::config::{self, find_assets, load_asset};
use kiln::gates;
use kiln::incremental;
use kiln::report::{AssetReport, GateResult, REPORT_FILE};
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

/// One printed row: the gate result and the file it is about.
#[derive(serde::Serialize)]
struct Row {
    file: String,
    #[serde(flatten)]
    result: GateResult,
}

/// Runs `kiln check`.
pub fn run(args: Args) -> Result<(), CliError> {
    let mut rows = Vec::new();
    if let Some(path) = &args.report {
        let report = read_report(path)?;
        let base = report.gate_config.clone().ok_or_else(|| {
            CliError::file(path, "this report records no gate config (was it written by `kiln bake`?)")
        })?;
        let gates = config::override_gates(base, &args.gates, path)?;
        for r in gates::evaluate_report(&gates, &report) {
            rows.push(Row { file: path.display().to_string(), result: r });
        }
    } else {
        for file in find_assets(&args.inputs)? {
            let asset = load_asset(&file, &args.gates)?;
            let out_dir = asset.out_dir(args.out.as_deref());
            let report_path = out_dir.join(REPORT_FILE);
            if !report_path.is_file() {
                return Err(CliError::file(
                    &asset.file,
                    format!("not baked: {} does not exist (run `kiln bake` first)", report_path.display()),
                ));
            }
            let report = read_report(&report_path)?;
            let shown = asset.file.display().to_string();
            // Freshness against the config as written: `--gate` overrides change what is
            // checked, not what was baked.
            let hash = if args.gates.is_empty() {
                incremental::input_hash(&asset)?
            } else {
                incremental::input_hash(&load_asset(&file, &[])?)?
            };
            let fresh = incremental::is_up_to_date(&out_dir, &hash);
            let stale = GateResult {
                asset: asset.config.name.clone(),
                gate: "outputs.up_to_date".into(),
                subject: out_dir.display().to_string(),
                value: if fresh { "current".into() } else { "stale or modified".into() },
                limit: "baked from the current inputs".into(),
                passed: fresh,
            };
            rows.push(Row { file: shown.clone(), result: stale });
            for r in gates::evaluate_all(&asset, &report, &out_dir) {
                rows.push(Row { file: shown.clone(), result: r });
            }
        }
    }
    let failed = rows.iter().filter(|r| !r.result.passed).count();
    if args.json {
        let text = serde_json::to_string_pretty(&rows).map_err(|e| CliError::Usage(e.to_string()))?;
        println!("{text}");
    } else {
        print_table(&rows);
        println!("kiln check: {} gate(s) passed, {failed} failed", rows.len() - failed);
    }
    if failed > 0 {
        Err(CliError::CheckFailed)
    } else {
        Ok(())
    }
}

fn read_report(path: &std::path::Path) -> Result<AssetReport, CliError> {
    let bytes = kiln_bake::io::read_file(path)?;
    serde_json::from_slice(&bytes).map_err(|e| CliError::file(path, format!("not a kiln asset report: {e}")))
}

fn print_table(rows: &[Row]) {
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
