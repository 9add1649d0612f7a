//! The per-asset bake report (`<out>/<name>/report.json`): what was baked, the measured figures
//! and the gate results. `kiln check <report.json>` reads it back; `report.html` renders it.
//! Fields are snake_case; times in seconds, sizes in texels, angles in degrees, PSNR in dB.

use crate::config::resolved::Gates;
use crate::error::Error;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Writes `value` as pretty JSON (with a final newline) to `path` atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    kiln_bake::io::write_atomic(path, json_text(path, value)?.as_bytes())?;
    Ok(())
}

/// `value` as pretty JSON with a final newline; `path` names it in the error.
pub fn json_text<T: Serialize>(path: &Path, value: &T) -> Result<String, Error> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::file(path, format!("cannot serialise report: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// File name of the JSON report inside an asset's output folder.
pub const REPORT_FILE: &str = "report.json";
/// File name of the HTML report inside an asset's output folder.
pub const HTML_FILE: &str = "report.html";

/// Everything one bake of one asset produced.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct AssetReport {
    /// kiln's version.
    pub kiln_version: String,
    /// Asset name.
    pub asset: String,
    /// The asset's config file, as given.
    pub config: String,
    /// Hex BLAKE3 of inputs, config and version.
    pub input_hash: String,
    /// Wall time of the whole bake (without writing files).
    pub bake_seconds: f64,
    /// Wall time per pipeline stage, in order.
    pub stages: Vec<StageTime>,
    /// The low mesh as written with its UVs.
    pub mesh: Option<MeshReport>,
    /// The atlas.
    pub atlas: Option<AtlasReport>,
    /// Baked maps.
    pub maps: Vec<MapReport>,
    /// Processed textures.
    pub textures: Vec<TextureReport>,
    /// Geometry problems of the input meshes: what the bakers skipped (zero-area triangles) or
    /// baked through (open, non-manifold, inconsistently wound edges).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<InputGeometry>,
    /// Non-fatal problems, one line each.
    pub warnings: Vec<String>,
    /// The resolved `[gates]` of the config at bake time (what `kiln check <report.json>` applies).
    pub gate_config: Option<Gates>,
    /// Gate results at bake time (`kiln check` re-evaluates them from the files).
    pub gates: Vec<GateResult>,
}

/// [`kiln_bake::weld::survey`] counts of each input mesh.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct InputGeometry {
    /// The low mesh as read (before the atlas).
    pub low: kiln_bake::weld::Topology,
    /// The high mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high: Option<kiln_bake::weld::Topology>,
    /// The occluders, summed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub occluders: Option<kiln_bake::weld::Topology>,
}

/// Time of one stage.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct StageTime {
    /// Stage name (`load`, `atlas`, `ao`, `normal`, `dilate`, `mips`, `compress`).
    pub stage: String,
    /// Seconds.
    pub seconds: f64,
}

/// The output mesh.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct MeshReport {
    /// File name in the output folder.
    pub file: String,
    /// Vertex count (after atlas seams are split).
    pub vertices: u64,
    /// Triangle count.
    pub triangles: u64,
}

/// Atlas figures.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct AtlasReport {
    /// Whether kiln generated the atlas (false: the input's UVs were kept).
    pub generated: bool,
    /// Atlas size in texels.
    pub resolution: u32,
    /// Requested padding in texels.
    pub padding: u32,
    /// Number of charts.
    pub charts: Option<u64>,
    /// Fraction of the atlas's texels covered by charts.
    pub utilization: Option<f64>,
    /// Area-weighted L2 stretch.
    pub stretch_l2: Option<f64>,
    /// Largest L∞ stretch.
    pub stretch_linf: Option<f64>,
    /// 3D length of UV-seam edges over that of all mesh edges.
    pub seam_ratio: Option<f64>,
    /// Vertices of the output mesh.
    pub vertices: Option<u64>,
    /// Output vertices over input vertices (what the seams cost in duplicated vertices).
    pub vertex_ratio: Option<f64>,
    /// Overlapping triangle pairs.
    pub overlaps: Option<u64>,
    /// Smallest distance in texels between two charts or a chart and the border.
    pub min_padding: Option<f64>,
    /// Layout picture in the output folder.
    pub preview: Option<String>,
}

/// One baked map.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct MapReport {
    /// `ao`, `normal` or `height`.
    pub name: String,
    /// Size in texels.
    pub resolution: u32,
    /// Uncompressed PNG in the output folder.
    pub png: Option<String>,
    /// Texels that are NaN before encoding.
    pub nan_texels: u64,
    /// Fraction of texels inside a chart.
    pub coverage: f64,
    /// Percentage of texels whose rays missed the high mesh (normal and height maps).
    pub miss_percent: Option<f64>,
    /// Rays traced (AO), or samples traced (normal and height maps).
    pub rays: Option<u64>,
    /// Normal and height maps: the ray window in front of the low surface, world units.
    pub max_front: Option<f64>,
    /// Normal and height maps: the ray window behind the low surface, world units.
    pub max_back: Option<f64>,
    /// Height maps: a stored value `v` means the signed distance `(2v - 1) * height_window`
    /// world units from the low surface to the high one along the low normal (+ outward).
    pub height_window: Option<f64>,
    /// The baker's own time (without file IO).
    pub bake_seconds: f64,
    /// The compressed texture.
    pub texture: Option<TextureOutput>,
}

/// One processed input texture.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct TextureReport {
    /// Output name.
    pub name: String,
    /// Role.
    pub role: String,
    /// Source file, relative to the asset file.
    pub source: String,
    /// Colour space the role fixes.
    pub color_space: String,
    /// Colour space the file declares, if it declares one.
    pub declared_color_space: Option<String>,
    /// The compressed texture.
    pub texture: Option<TextureOutput>,
}

/// A compressed, mipped texture file.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct TextureOutput {
    /// File name in the output folder.
    pub file: String,
    /// BC format (`bc1` … `bc7`).
    pub format: String,
    /// Whether the format is an sRGB one.
    pub srgb: bool,
    /// Level 0 width.
    pub width: u32,
    /// Level 0 height.
    pub height: u32,
    /// Mip levels stored.
    pub levels: u32,
    /// PSNR of level 0 against the uncompressed source, in dB (over the format's channels).
    pub psnr_db: Option<f64>,
    /// Mean angular error of a decoded normal map against the source, degrees.
    pub angular_error_deg: Option<f64>,
    /// Mip generation time.
    pub mips_seconds: f64,
    /// Encoder time.
    pub encode_seconds: f64,
}

/// One gate's outcome.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct GateResult {
    /// Asset name.
    pub asset: String,
    /// Gate name as in `--gate` (`atlas.min_utilization`).
    pub gate: String,
    /// What it was measured on (`atlas`, a map or texture name, a file).
    pub subject: String,
    /// The measured value, as text.
    pub value: String,
    /// The limit, as text (`>= 0.6`).
    pub limit: String,
    /// Whether it passed.
    pub passed: bool,
}
