//! `kiln check <asset.bake.toml|folder|report.json>... [--out DIR] [--gate NAME=VALUE]...`:
//! CI gates on baked outputs. Exit 0 when every gate passes, 1 with a table of what failed, 2 when
//! an asset is not baked or its config is bad.
//!
//! With configs, the gates come from each config's `[gates]` (plus `--gate` overrides) and are
//! checked against the asset's `report.json` and the files beside it (golden regression reads
//! the map PNGs). Outputs older than their inputs fail `outputs.up_to_date`, so CI never gates
//! on a stale bake. An input ending in `.json` is an asset report: the gates recorded in it
//! (plus `--gate`) are checked against its figures alone. The work is [`kiln::gates::check_assets`] and
//! [`kiln::gates::check_report`].

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
use kiln::gates::{self, CheckedRow};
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
    gates: Vec<CheckedRow>,
}

/// Runs `kiln check`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (reports, configs): (Vec<PathBuf>, Vec<PathBuf>) = args
        .inputs
        .iter()
        .cloned()
        .partition(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")));
    let mut rows = Vec::new();
    for path in &reports {
        rows.extend(gates::check_report(path, &args.gates)?.rows);
    }
    if !configs.is_empty() {
        rows.extend(gates::check_assets(&configs, args.out.as_deref(), &args.gates)?.rows);
    }
    let checked = gates::Checked::from_rows(rows);
    let summary = Summary { passed: checked.passed(), failed: checked.failed, gates: checked.rows };
    args.common.finish(&summary, || {
        print_table(&summary.gates);
        println!("kiln check: {} gate(s) passed, {} failed", summary.passed, summary.failed);
    })?;
    if summary.failed > 0 {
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
