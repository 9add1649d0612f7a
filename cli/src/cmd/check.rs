//! `kiln check <asset.bake.toml|folder|report.json>... [--out DIR] [--gate NAME=VALUE]...`:
//! CI gates on baked outputs. Exit 0 when every gate passes, 1 with a table of what failed, 2 when
//! an asset is not baked or its config is bad.
//!
//! With configs, the gates come from each config's `[gates]` (plus `--gate` overrides) and are
//! checked against the asset's `report.json` and the files beside it (golden regression reads
//! the map PNGs). Outputs older than their inputs fail `outputs.up_to_date`, so CI never gates
//! on a stale bake. An input ending in `.json` is an asset report: the gates recorded in it
//! (plus `--gate`) are checked against its figures alone.

use crate::asset_report::{AssetReport, GateResult, REPORT_FILE};
use crate::cmd::common::CommonArgs;
use crate::config::{self, find_assets, load_asset};
use crate::error::CliError;
use crate::gates;
use crate::incremental;
use std::path::PathBuf;

/// Arguments of `kiln check`.
#[derive(clap::Args)]
pub struct Args {
    /// Asset configs (`*.bake.toml`), folders to search for them, or asset reports
    /// (`report.json`, checked against the gates they record).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Where the assets were baked (`kiln bake --out DIR`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a gate: `--gate atlas.min_utilization=0.6` (repeatable).
    #[arg(long = "gate", value_name = "NAME=VALUE")]
    pub gates: Vec<String>,
    /// --quiet, --json, --report (the summary holds one row per gate, with the file it is about
    /// for CI annotations).
    #[command(flatten)]
    pub common: CommonArgs,
}

/// What `--json` prints and `--report` writes.
#[derive(serde::Serialize)]
struct Summary {
    /// Gates that passed.
    passed: usize,
    /// Gates that failed.
    failed: usize,
    /// Every gate, in the order checked.
    gates: Vec<Row>,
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
    let (reports, configs): (Vec<&PathBuf>, Vec<&PathBuf>) =
        args.inputs.iter().partition(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")));
    for path in reports {
        let report = read_report(path)?;
        let base = report.gate_config.clone().ok_or_else(|| {
            CliError::file(path, "this report records no gate config (was it written by `kiln bake`?)")
        })?;
        let gates = config::override_gates(base, &args.gates, path)?;
        for r in gates::evaluate_report(&gates, &report) {
            rows.push(Row { file: path.display().to_string(), result: r });
        }
    }
    let configs: Vec<PathBuf> = configs.into_iter().cloned().collect();
    if !configs.is_empty() {
        for file in find_assets(&configs)? {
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
    let summary = Summary { passed: rows.len() - failed, failed, gates: rows };
    args.common.finish(&summary, || {
        print_table(&summary.gates);
        println!("kiln check: {} gate(s) passed, {failed} failed", summary.passed);
    })?;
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
