//! `kiln bake` as a library call: every asset found is resolved first (a bad config stops the run
//! before anything is baked), then baked in parallel (assets on a rayon pool of `jobs` threads;
//! the stages parallelise inside an asset on the same pool): atlas → bakes → dilate → mips →
//! compress → write. An asset whose input hash matches the stamp beside its outputs is skipped
//! (`force` rebakes). A confined run (`confine`) refuses, before anything is baked, an asset whose
//! config names a path outside the confining folder.
//!
//! Outputs of an asset are computed in memory, then staged whole — outputs, the JSON report,
//! `report.html`, the stamp — and renamed into place under the folder's lock, the stamp last
//! ([`staging`], [`lock`]): a failed write (full disk) leaves the previous outputs and stamp
//! exactly as they were, two bakes of one folder never interleave, and killing a bake while it
//! renames leaves whole files and an old stamp, so the next run rebakes.

use crate::config::{confine, find_assets, load_asset, Asset};
use crate::error::Error;
use crate::html::Picture;
use crate::incremental;
use crate::pipeline::{self, Baked, Progress};
use crate::report::{json_text, AssetReport, HTML_FILE, REPORT_FILE};
use rayon::prelude::*;
use serde::Serialize;
use staging::Staging;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub mod lock;
pub mod staging;

/// How to bake a set of assets.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Threads (None: all cores).
    pub jobs: Option<usize>,
    /// Rebake even when the inputs are unchanged.
    pub force: bool,
    /// Write every asset into `out/<name>/` instead of its configured output folder.
    pub out: Option<PathBuf>,
    /// Refuse assets whose estimated peak memory exceeds this many bytes.
    pub max_memory: u64,
    /// Confine every asset to this folder (`--confine`): each path of its config and its output
    /// folder must resolve inside, and its meshes' references too ([`crate::config::confine`]).
    pub confine: Option<PathBuf>,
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
    /// The bake's warnings (also in its report), which the CLI prints on stderr.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// The run's summary (`kiln bake --report`).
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

/// A finished run: the summary, and the errors of the assets that failed, in the order found.
#[derive(Debug)]
pub struct Outcome {
    /// What happened to each asset.
    pub summary: Summary,
    /// One error per failed asset.
    pub errors: Vec<Error>,
}

/// Bakes the assets named by `inputs` (config files, or folders searched for them). Errors that
/// stop the run before any bake (a bad config, two assets writing to one folder, a bad thread
/// count) are returned as `Err`; an asset that fails is recorded in the [`Outcome`] and the
/// others still bake.
pub fn run(inputs: &[PathBuf], options: &Options, progress: &dyn Progress) -> Result<Outcome, Error> {
    let start = Instant::now();
    let files = find_assets(inputs)?;
    let mut assets = files.iter().map(|f| load_asset(f, &[])).collect::<Result<Vec<Asset>, _>>()?;
    let out_dirs: Vec<PathBuf> = assets.iter().map(|a| a.out_dir(options.out.as_deref())).collect();
    if let Some(dir) = &options.confine {
        let root = confine::confining_folder(dir)?;
        for asset in &mut assets {
            asset.confine = Some(root.clone());
        }
    }
    let out_key = if options.out.is_some() { "--out" } else { "output.dir" };
    for (asset, out_dir) in assets.iter().zip(&out_dirs) {
        if let Some(root) = &asset.confine {
            confine::check_asset(asset, root, out_dir, out_key)?;
        }
    }
    for (i, d) in out_dirs.iter().enumerate() {
        if let Some(j) = out_dirs[..i].iter().position(|e| e == d) {
            return Err(Error::file(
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
    if let Some(n) = options.jobs {
        if n == 0 {
            return Err(Error::Input("--jobs: must be at least 1".into()));
        }
        pool = pool.num_threads(n);
    }
    let pool =
        pool.build().map_err(|e| Error::Input(format!("cannot start {:?} threads: {e}", options.jobs)))?;
    let results: Vec<Result<AssetSummary, Error>> = pool.install(|| {
        assets
            .par_iter()
            .zip(out_dirs.par_iter())
            .map(|(asset, out_dir)| bake_asset(asset, out_dir, options, progress))
            .collect()
    });

    let mut summaries = Vec::new();
    let mut errors = Vec::new();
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
                    warnings: Vec::new(),
                });
                errors.push(e);
            }
        }
    }
    let count = |status: &str| summaries.iter().filter(|s| s.status == status).count();
    let summary = Summary {
        kiln_version: env!("CARGO_PKG_VERSION"),
        baked: count("baked"),
        skipped: count("skipped"),
        failed: count("failed"),
        seconds: start.elapsed().as_secs_f64(),
        assets: summaries,
    };
    Ok(Outcome { summary, errors })
}

/// Bakes one asset into `out_dir` (or skips it when its stamp is current and `force` is off).
pub fn bake_asset(
    asset: &Asset,
    out_dir: &Path,
    options: &Options,
    progress: &dyn Progress,
) -> Result<AssetSummary, Error> {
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
        warnings: Vec::new(),
    };
    if !options.force && incremental::is_up_to_date(out_dir, &hash) {
        return Ok(summary);
    }
    let name = &asset.config.name;
    progress.start(name, pipeline::stage_count(asset));
    let start = Instant::now();
    let baked = pipeline::load(asset).and_then(|inputs| {
        check_memory(asset, &inputs, options.max_memory)?;
        let geometry = inputs.geometry();
        pipeline::bake(asset, inputs, progress).map(|b| (b, geometry))
    });
    progress.finish(name);
    let (Baked { files, mut report, pictures }, geometry) = baked?;
    report.geometry = Some(geometry);
    report.input_hash = hash.clone();
    report.bake_seconds = start.elapsed().as_secs_f64();
    report.gate_config = Some(asset.config.gates.clone());

    write_outputs(asset, out_dir, &hash, &files, &mut report, &pictures)?;

    summary.status = "baked";
    summary.seconds = report.bake_seconds;
    summary.gates_failed = report.gates.iter().filter(|g| !g.passed).count();
    summary.warnings = report.warnings.clone();
    Ok(summary)
}

/// Writes an asset's outputs, `report.json`, `report.html` and its stamp into `out_dir`, all
/// staged first and then renamed into place under the folder's lock ([`staging`]): a failure
/// leaves the folder as it was (and removes it when this call created it).
fn write_outputs(
    asset: &Asset,
    out_dir: &Path,
    hash: &str,
    files: &[(String, Vec<u8>)],
    report: &mut AssetReport,
    pictures: &[Picture],
) -> Result<(), Error> {
    let created = !out_dir.exists();
    std::fs::create_dir_all(out_dir).map_err(|e| Error::file(out_dir, e))?;
    let result = (|| {
        let mut staged = Staging::new(out_dir)?;
        let mut written = Vec::new();
        let mut stage = |staged: &mut Staging, name: &str, bytes: &[u8]| -> Result<(), Error> {
            staged.write(name, bytes)?;
            written.push((out_dir.join(name), incremental::hash_bytes(bytes)));
            Ok(())
        };
        for (name, bytes) in files {
            stage(&mut staged, name, bytes)?;
        }
        // Gates judge the files as written (and the golden comparison reads the PNGs).
        report.gates = crate::gates::evaluate_all(asset, report, staged.dir());
        let json = json_text(&out_dir.join(REPORT_FILE), report)?;
        stage(&mut staged, REPORT_FILE, json.as_bytes())?;
        stage(&mut staged, HTML_FILE, crate::html::render(report, pictures).as_bytes())?;
        let stamp_path = out_dir.join(incremental::STAMP_FILE);
        let stamp = json_text(&stamp_path, &incremental::stamp(hash, &written))?;
        staged.write(incremental::STAMP_FILE, stamp.as_bytes())?;
        staged.commit()
    })();
    if result.is_err() && created {
        let _ = std::fs::remove_dir(out_dir);
    }
    result
}

/// Refuses the asset when its estimated peak memory ([`crate::memory::asset`]) is over
/// `max_memory`, before any stage runs.
fn check_memory(asset: &Asset, inputs: &pipeline::Inputs, max_memory: u64) -> Result<(), Error> {
    let c = &asset.config;
    let textures = c
        .textures
        .iter()
        .map(|t| crate::memory::image_size(&asset.path(&t.file)))
        .collect::<Result<Vec<_>, _>>()?;
    let sizes = crate::memory::AssetInputs {
        low: &inputs.low,
        high: inputs.high.as_ref(),
        occluders: &inputs.occluders,
        textures,
    };
    let need = crate::memory::asset(c, &sizes);
    crate::memory::check(&asset.file, &format!("asset `{}`", c.name), need, max_memory)
}
