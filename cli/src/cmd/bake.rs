//! `kiln bake <asset.bake.toml|folder>... [--jobs N] [--force] [--out DIR]`: the build step.
//!
//! Every asset found (a file as given, `*.bake.toml` below a folder) is resolved first — a bad
//! config stops the run with exit 2 before anything is baked — then baked in parallel (assets on
//! a rayon pool of `--jobs` threads; the stages parallelise inside an asset on the same pool):
//! atlas → bakes → dilate → mips → compress → write. An asset whose input hash matches the stamp
//! beside its outputs is skipped (`--force` rebakes).
//!
//! Outputs of an asset are computed in memory, then written one by one atomically, then the JSON
//! report, `report.html` and last the stamp: killing a bake while it computes leaves the previous
//! outputs untouched, and killing it while it writes leaves whole files and an old stamp, so the
//! next run rebakes.

use crate::asset_report::{AssetReport, InputGeometry, HTML_FILE, REPORT_FILE};
use crate::cmd::common::{CommonArgs, MemoryArgs};
use crate::config::{find_assets, load_asset, Asset};
use crate::error::CliError;
use crate::geometry;
use crate::incremental;
use crate::pipeline::{self, Baked};
use indicatif::{MultiProgress, ProgressDrawTarget};
use rayon::prelude::*;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// --max-memory (per asset).
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// --quiet, --json, --report (the run's summary, one entry per asset).
    #[command(flatten)]
    pub common: CommonArgs,
}

/// What happened to one asset.
#[derive(Debug, Clone, Serialize)]
pub struct AssetSummary {
    /// Asset name.
    pub asset: String,
    /// The config file.
    pub config: String,
    /// `baked`, `skipped` (unchanged) or `failed`.
    pub status: &'static str,
    /// Output folder.
    pub out_dir: String,
    /// The JSON report.
    pub report: String,
    /// The HTML report.
    pub html: String,
    /// Bake time (0 when skipped).
    pub seconds: f64,
    /// Gates that failed at bake time.
    pub gates_failed: usize,
    /// The error, when failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The run's summary (`--report`).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// kiln's version.
    pub kiln_version: &'static str,
    /// Assets baked.
    pub baked: usize,
    /// Assets skipped as unchanged.
    pub skipped: usize,
    /// Assets that failed.
    pub failed: usize,
    /// Wall time of the run.
    pub seconds: f64,
    /// Per asset, in the order found.
    pub assets: Vec<AssetSummary>,
}

/// Runs `kiln bake`.
pub fn run(args: Args) -> Result<(), CliError> {
    let start = Instant::now();
    let max_memory = args.memory.limit()?;
    let files = find_assets(&args.inputs)?;
    let assets = files.iter().map(|f| load_asset(f, &[])).collect::<Result<Vec<Asset>, _>>()?;
    let out_dirs: Vec<PathBuf> = assets.iter().map(|a| a.out_dir(args.out.as_deref())).collect();
    for (i, d) in out_dirs.iter().enumerate() {
        if let Some(j) = out_dirs[..i].iter().position(|e| e == d) {
            return Err(CliError::file(
                &assets[i].file,
                format!(
                    "writes to {}, as {} does; give one of them another `name`",
                    d.display(),
                    assets[j].file.display()
                ),
            ));
        }
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.jobs {
        if n == 0 {
            return Err(CliError::Usage("--jobs: must be at least 1".into()));
        }
        pool = pool.num_threads(n);
    }
    let pool =
        pool.build().map_err(|e| CliError::Usage(format!("cannot start {:?} threads: {e}", args.jobs)))?;
    let multi = if args.common.no_progress() || !std::io::stderr().is_terminal() {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    } else {
        MultiProgress::new()
    };
    let results: Vec<Result<AssetSummary, CliError>> = pool.install(|| {
        assets
            .par_iter()
            .zip(out_dirs.par_iter())
            .map(|(asset, out_dir)| bake_one(asset, out_dir, args.force, max_memory, &multi))
            .collect()
    });
    let _ = multi.clear();

    let mut summaries = Vec::new();
    let mut first_error = None;
    for (asset, result) in assets.iter().zip(results) {
        match result {
            Ok(s) => summaries.push(s),
            Err(e) => {
                summaries.push(AssetSummary {
                    asset: asset.config.name.clone(),
                    config: asset.file.display().to_string(),
                    status: "failed",
                    out_dir: String::new(),
                    report: String::new(),
                    html: String::new(),
                    seconds: 0.0,
                    gates_failed: 0,
                    error: Some(e.to_string()),
                });
                first_error.get_or_insert(e);
            }
        }
    }
    let summary = Summary {
        kiln_version: env!("CARGO_PKG_VERSION"),
        baked: summaries.iter().filter(|s| s.status == "baked").count(),
        skipped: summaries.iter().filter(|s| s.status == "skipped").count(),
        failed: summaries.iter().filter(|s| s.status == "failed").count(),
        seconds: start.elapsed().as_secs_f64(),
        assets: summaries,
    };
    // The first failure is returned (and printed by main); the others are printed here.
    for s in summary.assets.iter().filter(|s| s.status == "failed").skip(1) {
        eprintln!("kiln: {}", s.error.as_deref().unwrap_or("failed"));
    }
    args.common.finish(&summary, || print_text(&summary))?;
    match first_error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The text summary: one line per baked or skipped asset, then the totals.
fn print_text(summary: &Summary) {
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

fn bake_one(
    asset: &Asset,
    out_dir: &Path,
    force: bool,
    max_memory: u64,
    multi: &MultiProgress,
) -> Result<AssetSummary, CliError> {
    let hash = incremental::input_hash(asset)?;
    let report_path = out_dir.join(REPORT_FILE);
    let html_path = out_dir.join(HTML_FILE);
    let mut summary = AssetSummary {
        asset: asset.config.name.clone(),
        config: asset.file.display().to_string(),
        status: "skipped",
        out_dir: out_dir.display().to_string(),
        report: report_path.display().to_string(),
        html: html_path.display().to_string(),
        seconds: 0.0,
        gates_failed: 0,
        error: None,
    };
    if !force && incremental::is_up_to_date(out_dir, &hash) {
        return Ok(summary);
    }
    let geometry = preflight(asset, max_memory)?;
    let bar = multi.add(crate::progress::bar(pipeline::stage_count(asset), &asset.config.name, false));
    let start = Instant::now();
    let Baked { files, mut report, pictures } = pipeline::bake(asset, &bar)?;
    report.geometry = Some(geometry);
    report.input_hash = hash.clone();
    report.bake_seconds = start.elapsed().as_secs_f64();
    report.gate_config = Some(asset.config.gates.clone());
    bar.finish_and_clear();

    std::fs::create_dir_all(out_dir).map_err(|e| CliError::file(out_dir, e))?;
    let mut written = Vec::new();
    for (name, bytes) in &files {
        let path = out_dir.join(name);
        kiln_bake::io::write_atomic(&path, bytes)?;
        written.push((path, incremental::hash_bytes(bytes)));
    }
    // Gates judge the files as written (and the golden comparison reads the PNGs).
    report.gates = crate::gates::evaluate_all(asset, &report, out_dir);
    let json = report_json(&report, &report_path)?;
    kiln_bake::io::write_atomic(&report_path, json.as_bytes())?;
    written.push((report_path, incremental::hash_bytes(json.as_bytes())));
    let html = crate::html::render(&report, &pictures);
    kiln_bake::io::write_atomic(&html_path, html.as_bytes())?;
    written.push((html_path, incremental::hash_bytes(html.as_bytes())));
    incremental::write_stamp(out_dir, &hash, &written)?;

    summary.status = "baked";
    summary.seconds = report.bake_seconds;
    summary.gates_failed = report.gates.iter().filter(|g| !g.passed).count();
    Ok(summary)
}

/// Reads the asset's meshes once before baking: refuses the asset when its estimated peak memory
/// ([`crate::memory::asset`]) is over `max_memory`, and returns the meshes' geometry counts for
/// the report. (The pipeline reads them again; reading is small next to baking.)
fn preflight(asset: &Asset, max_memory: u64) -> Result<InputGeometry, CliError> {
    use kiln_bake::io::mesh::read_mesh;
    let c = &asset.config;
    let low = read_mesh(&asset.path(&c.inputs.low))?;
    let high = c.inputs.high.as_ref().map(|p| read_mesh(&asset.path(p))).transpose()?;
    let occluders =
        c.inputs.occluders.iter().map(|p| read_mesh(&asset.path(p))).collect::<Result<Vec<_>, _>>()?;
    let textures = c
        .textures
        .iter()
        .map(|t| crate::memory::image_size(&asset.path(&t.file)))
        .collect::<Result<Vec<_>, _>>()?;
    let inputs =
        crate::memory::AssetInputs { low: &low, high: high.as_ref(), occluders: &occluders, textures };
    let need = crate::memory::asset(c, &inputs);
    crate::memory::check(&asset.file, &format!("asset `{}`", c.name), need, max_memory)?;
    Ok(InputGeometry {
        low: geometry::survey(&low),
        high: high.as_ref().map(geometry::survey),
        occluders: (!occluders.is_empty()).then(|| geometry::total(occluders.iter().map(geometry::survey))),
    })
}

fn report_json(report: &AssetReport, path: &Path) -> Result<String, CliError> {
    let mut text = serde_json::to_string_pretty(report)
        .map_err(|e| CliError::file(path, format!("cannot serialise report: {e}")))?;
    text.push('\n');
    Ok(text)
}
