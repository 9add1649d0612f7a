//! CI gates: thresholds from `[gates]` (overridable with `--gate`) checked against what a bake
//! produced. Each gate yields one row per subject (the atlas, a map, a texture, a file).
//!
//! A gate with a default (`atlas.max_overlaps = 0`, `maps.max_nan = 0`, the texture structure
//! gates) is checked whenever its figure was measured; a gate the config sets explicitly and whose
//! figure is missing fails as "not measured", so a CI threshold is never skipped in silence.
//!
//! Golden regression compares each map's PNG with the PNG of the same name in `gates.golden.dir`:
//! PSNR over all channels for scalar maps, mean angular error of the decoded vectors for normal
//! maps.

use crate::config::resolved::Gates;
use crate::config::Asset;
use crate::report::{AssetReport, GateResult, TextureOutput};
use kiln_bake::io::image::read_image;
use kiln_bake::metrics;
use kiln_bake::ColorSpace;
use std::path::Path;

struct Rows<'a> {
    asset: &'a str,
    rows: Vec<GateResult>,
}

impl Rows<'_> {
    fn push(&mut self, gate: &str, subject: &str, value: String, limit: String, passed: bool) {
        self.rows.push(GateResult {
            asset: self.asset.to_string(),
            gate: gate.to_string(),
            subject: subject.to_string(),
            value,
            limit,
            passed,
        });
    }

    /// One row comparing `value` with `limit` (no row without a limit); a missing value fails
    /// as "not measured" when the gate is `required`.
    fn compare(
        &mut self,
        bound: Bound,
        gate: &str,
        subject: &str,
        value: Option<f64>,
        limit: Option<f64>,
        required: bool,
    ) {
        let (op, ok) = match bound {
            Bound::AtMost => ("<=", value.zip(limit).is_some_and(|(v, l)| v <= l)),
            Bound::AtLeast => (">=", value.zip(limit).is_some_and(|(v, l)| v >= l)),
        };
        let Some(limit) = limit else { return };
        match value {
            Some(v) => self.push(gate, subject, fmt(v), format!("{op} {}", fmt(limit)), ok),
            None if required => {
                self.push(gate, subject, "not measured".into(), format!("{op} {}", fmt(limit)), false)
            }
            None => {}
        }
    }
}

/// Which side of its limit a gate's figure must stay on.
#[derive(Clone, Copy)]
enum Bound {
    AtMost,
    AtLeast,
}

/// Every compressed texture of a report (of baked maps, then of input textures) with its name.
fn texture_outputs(report: &AssetReport) -> impl Iterator<Item = (&str, &TextureOutput)> {
    let maps = report.maps.iter().filter_map(|m| m.texture.as_ref().map(|t| (m.name.as_str(), t)));
    maps.chain(report.textures.iter().filter_map(|t| t.texture.as_ref().map(|x| (t.name.as_str(), x))))
}

fn fmt(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v:.4}")
    }
}

/// The gates that a report alone decides (atlas and map figures, texture figures as recorded).
pub fn evaluate_report(g: &Gates, report: &AssetReport) -> Vec<GateResult> {
    let mut rows = Rows { asset: &report.asset, rows: Vec::new() };
    if let Some(a) = &report.atlas {
        rows.compare(
            Bound::AtMost,
            "atlas.max_overlaps",
            "atlas",
            a.overlaps.map(|v| v as f64),
            Some(g.atlas.max_overlaps as f64),
            false,
        );
        rows.compare(
            Bound::AtLeast,
            "atlas.min_utilization",
            "atlas",
            a.utilization,
            g.atlas.min_utilization.map(f64::from),
            true,
        );
        rows.compare(
            Bound::AtMost,
            "atlas.max_stretch",
            "atlas",
            a.stretch_linf,
            g.atlas.max_stretch.map(f64::from),
            true,
        );
        rows.compare(
            Bound::AtMost,
            "atlas.max_seam_ratio",
            "atlas",
            a.seam_ratio,
            g.atlas.max_seam_ratio.map(f64::from),
            true,
        );
        rows.compare(
            Bound::AtMost,
            "atlas.max_vertex_ratio",
            "atlas",
            a.vertex_ratio,
            g.atlas.max_vertex_ratio.map(f64::from),
            true,
        );
        rows.compare(
            Bound::AtLeast,
            "atlas.min_padding",
            "atlas",
            a.min_padding,
            g.atlas.min_padding.map(f64::from),
            true,
        );
    }
    for m in &report.maps {
        rows.compare(
            Bound::AtMost,
            "maps.max_nan",
            &m.name,
            Some(m.nan_texels as f64),
            Some(g.maps.max_nan as f64),
            false,
        );
        if m.name != "ao" {
            let limit = g.maps.max_miss_percent.map(f64::from);
            rows.compare(Bound::AtMost, "maps.max_miss_percent", &m.name, m.miss_percent, limit, true);
        }
    }
    let outputs = texture_outputs(report);
    for (name, t) in outputs {
        if g.textures.block_compatible {
            let ok = t.width % 4 == 0 && t.height % 4 == 0;
            rows.push(
                "textures.block_compatible",
                name,
                format!("{}x{}", t.width, t.height),
                "multiple of 4".into(),
                ok,
            );
        }
        rows.compare(
            Bound::AtLeast,
            "textures.min_psnr",
            name,
            t.psnr_db,
            g.textures.min_psnr.map(f64::from),
            true,
        );
    }
    rows.rows
}

/// Every gate for an asset baked into `out_dir`: the report's figures, the texture files'
/// structure and the golden regression.
pub fn evaluate_all(asset: &Asset, report: &AssetReport, out_dir: &Path) -> Vec<GateResult> {
    evaluate_report(&asset.config.gates, report)
        .into_iter()
        .filter(|r| !r.gate.starts_with("textures.") || r.gate == "textures.min_psnr")
        .chain(evaluate_files(asset, report, out_dir))
        .chain(evaluate_golden(asset, report, out_dir))
        .collect()
}

/// The structure gates read from the texture files themselves: format (and sRGB-ness) as
/// configured, a complete mip chain, block-compatible level-0 size.
pub fn evaluate_files(asset: &Asset, report: &AssetReport, out_dir: &Path) -> Vec<GateResult> {
    let c = &asset.config;
    let g = &c.gates.textures;
    let mut rows = Rows { asset: &c.name, rows: Vec::new() };
    let mut expected: Vec<(&str, &crate::config::resolved::Encode)> = Vec::new();
    if let Some(m) = &c.maps.ao {
        expected.push(("ao", &m.encode));
    }
    if let Some(m) = &c.maps.normal {
        expected.push(("normal", &m.encode));
    }
    if let Some(m) = &c.maps.height {
        expected.push(("height", &m.encode));
    }
    expected.extend(c.textures.iter().map(|t| (t.name.as_str(), &t.encode)));
    let outputs = texture_outputs(report);
    for (name, out) in outputs {
        let path = out_dir.join(&out.file);
        let tex = match kiln_bake::texture::Texture::read(&path) {
            Ok(t) => t,
            Err(e) => {
                rows.push(
                    "textures.format",
                    &out.file,
                    format!("unreadable: {e}"),
                    "a KTX2 or DDS file".into(),
                    false,
                );
                continue;
            }
        };
        let Some((_, enc)) = expected.iter().find(|(n, _)| *n == name) else { continue };
        if g.format {
            let srgb = enc.color_space == crate::config::resolved::Space::Srgb
                && matches!(
                    enc.format,
                    kiln_bake::texture::TextureFormat::Bc1
                        | kiln_bake::texture::TextureFormat::Bc3
                        | kiln_bake::texture::TextureFormat::Bc7
                );
            let want = format!("{}{}", enc.format.name(), if srgb { " srgb" } else { "" });
            let got = format!("{}{}", tex.format.name(), if tex.srgb { " srgb" } else { "" });
            rows.push("textures.format", &out.file, got.clone(), format!("= {want}"), got == want);
        }
        if g.complete_mips {
            let full = kiln_bake::texture::full_chain_len(tex.width, tex.height);
            let want = enc.mips.levels.map_or(full, |l| (l as usize).min(full));
            rows.push(
                "textures.complete_mips",
                &out.file,
                format!("{} levels", tex.levels.len()),
                format!("= {want} levels"),
                tex.levels.len() == want,
            );
        }
        if g.block_compatible {
            let ok = tex.width % 4 == 0 && tex.height % 4 == 0;
            rows.push(
                "textures.block_compatible",
                &out.file,
                format!("{}x{}", tex.width, tex.height),
                "multiple of 4".into(),
                ok,
            );
        }
    }
    rows.rows
}

/// Golden regression of each map PNG in `out_dir` against `gates.golden.dir`.
pub fn evaluate_golden(asset: &Asset, report: &AssetReport, out_dir: &Path) -> Vec<GateResult> {
    let Some(golden) = &asset.config.gates.golden else { return Vec::new() };
    let dir = asset.path(&golden.dir);
    let mut rows = Rows { asset: &asset.config.name, rows: Vec::new() };
    for m in &report.maps {
        let Some(png) = &m.png else { continue };
        let (gate, limit) = if m.name == "normal" {
            ("golden.max_angular_error", format!("<= {}", fmt(golden.max_angular_error as f64)))
        } else {
            ("golden.min_psnr", format!(">= {}", fmt(golden.min_psnr as f64)))
        };
        let ours = read_image(&out_dir.join(png), ColorSpace::Linear);
        let theirs = read_image(&dir.join(png), ColorSpace::Linear);
        let (ours, theirs) = match (ours, theirs) {
            (Ok((a, _)), Ok((b, _))) => (a, b),
            (Err(e), _) | (_, Err(e)) => {
                rows.push(gate, png, format!("unreadable: {e}"), limit, false);
                continue;
            }
        };
        let value = if m.name == "normal" {
            metrics::mean_angular_error(&ours, &theirs)
        } else {
            metrics::psnr(&ours, &theirs)
        };
        match value {
            None => rows.push(
                gate,
                png,
                format!(
                    "{}x{}x{} vs golden {}x{}x{}",
                    ours.width, ours.height, ours.channels, theirs.width, theirs.height, theirs.channels
                ),
                limit,
                false,
            ),
            Some(v) if m.name == "normal" => {
                rows.compare(Bound::AtMost, gate, png, Some(v), Some(golden.max_angular_error as f64), true)
            }
            Some(v) => rows.compare(Bound::AtLeast, gate, png, Some(v), Some(golden.min_psnr as f64), true),
        }
    }
    rows.rows
}

/// One row of `kiln check`: a gate result and the file it is about (a config, or a report).
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckedRow {
    /// The config (or report) file the row belongs to.
    pub file: String,
    /// The gate's outcome.
    #[serde(flatten)]
    pub result: GateResult,
}

/// The outcome of `kiln check`: every row, and how many failed.
#[derive(Debug, Clone)]
pub struct Checked {
    /// Every gate row, in order.
    pub rows: Vec<CheckedRow>,
    /// Rows that failed.
    pub failed: usize,
}

impl Checked {
    /// The outcome of these rows (e.g. those of several reports and configs together).
    pub fn from_rows(rows: Vec<CheckedRow>) -> Checked {
        let failed = rows.iter().filter(|r| !r.result.passed).count();
        Checked { rows, failed }
    }

    /// Rows that passed.
    pub fn passed(&self) -> usize {
        self.rows.len() - self.failed
    }
}

/// Reads an asset report (`report.json`).
pub fn read_report(path: &Path) -> Result<AssetReport, crate::Error> {
    let bytes = kiln_bake::io::read_file(path)?;
    serde_json::from_slice(&bytes)
        .map_err(|e| crate::Error::file(path, format!("not a kiln asset report: {e}")))
}

/// The gates recorded in the report at `path` (with `overrides`, `--gate NAME=VALUE`) checked
/// against its figures alone.
pub fn check_report(path: &Path, overrides: &[String]) -> Result<Checked, crate::Error> {
    let report = read_report(path)?;
    let base = report.gate_config.clone().ok_or_else(|| {
        crate::Error::file(path, "this report records no gate config (was it written by `kiln bake`?)")
    })?;
    let gates = crate::config::override_gates(base, overrides, path)?;
    let file = path.display().to_string();
    let rows =
        evaluate_report(&gates, &report).into_iter().map(|r| CheckedRow { file: file.clone(), result: r });
    Ok(Checked::from_rows(rows.collect()))
}

/// Every gate of the assets named by `inputs` (configs, or folders searched for them), baked
/// into their output folders (or `out/<name>/`), with `overrides` over their `[gates]`. Outputs
/// older than their inputs fail `outputs.up_to_date`, so CI never gates on a stale bake; an
/// asset that was never baked is an error.
pub fn check_assets(
    inputs: &[std::path::PathBuf],
    out: Option<&Path>,
    overrides: &[String],
) -> Result<Checked, crate::Error> {
    use crate::config::{find_assets, load_asset};
    let mut rows = Vec::new();
    for file in find_assets(inputs)? {
        let asset = load_asset(&file, overrides)?;
        let out_dir = asset.out_dir(out);
        let report_path = out_dir.join(crate::report::REPORT_FILE);
        if !report_path.is_file() {
            return Err(crate::Error::file(
                &asset.file,
                format!("not baked: {} does not exist (run `kiln bake` first)", report_path.display()),
            ));
        }
        let report = read_report(&report_path)?;
        let shown = asset.file.display().to_string();
        // Freshness against the config as written: `--gate` overrides change what is checked,
        // not what was baked.
        let hash = if overrides.is_empty() {
            crate::incremental::input_hash(&asset)?
        } else {
            crate::incremental::input_hash(&load_asset(&file, &[])?)?
        };
        let fresh = crate::incremental::is_up_to_date(&out_dir, &hash);
        let stale = GateResult {
            asset: asset.config.name.clone(),
            gate: "outputs.up_to_date".into(),
            subject: out_dir.display().to_string(),
            value: if fresh { "current".into() } else { "stale or modified".into() },
            limit: "baked from the current inputs".into(),
            passed: fresh,
        };
        rows.push(CheckedRow { file: shown.clone(), result: stale });
        for r in evaluate_all(&asset, &report, &out_dir) {
            rows.push(CheckedRow { file: shown.clone(), result: r });
        }
    }
    Ok(Checked::from_rows(rows))
}
