//! The fully resolved configuration of one asset: every default applied, every path relative to
//! the asset's own `*.bake.toml` folder (or absolute). This is what `kiln config` prints, what
//! the content hash covers and what `kiln bake` runs.

use super::schema::{Container, HitSelection, MeshFormat, Quality, RayNormals, Role, TextureFormat};
use kiln_bake::mip::MipOptions;
use kiln_bake::ColorSpace;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One asset's settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct AssetConfig {
    /// Schema version (1).
    pub schema: u32,
    /// Asset name.
    pub name: String,
    /// Input files.
    pub inputs: Inputs,
    /// Atlas settings.
    pub atlas: Atlas,
    /// Baked maps.
    pub maps: Maps,
    /// Processed textures.
    pub textures: Vec<Texture>,
    /// Output layout.
    pub output: Output,
    /// The glb's material slots.
    pub material: Material,
    /// CI gates.
    pub gates: Gates,
}

/// `[material]`: per slot the map or texture name that fills it, `None` for the role default,
/// `Some("none")` for an empty slot (names checked against the maps and textures).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Material {
    /// Material name.
    pub name: String,
    /// `baseColorTexture`.
    pub base_color: Option<String>,
    /// `metallicRoughnessTexture`.
    pub metallic_roughness: Option<String>,
    /// `normalTexture`.
    pub normal: Option<String>,
    /// `occlusionTexture`.
    pub occlusion: Option<String>,
    /// `emissiveTexture`.
    pub emissive: Option<String>,
}

/// `[inputs]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Inputs {
    /// Low-poly mesh.
    pub low: PathBuf,
    /// High-poly mesh, when normal or height maps are baked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high: Option<PathBuf>,
    /// Extra AO occluders.
    pub occluders: Vec<PathBuf>,
    /// Cage for the normal/height rays.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cage: Option<PathBuf>,
}

/// `[atlas]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Atlas {
    /// Keep the low mesh's UVs.
    pub use_existing_uvs: bool,
    /// Atlas size in texels.
    pub resolution: u32,
    /// Padding in texels.
    pub padding: u32,
    /// Texel density (None: fill the resolution).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub texels_per_unit: Option<f32>,
    /// 4×4 block alignment.
    pub block_align: bool,
}

/// `[maps]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Maps {
    /// AO, when baked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ao: Option<AoMap>,
    /// Normal map, when baked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal: Option<NormalMap>,
    /// Height map, when baked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<HeightMap>,
}

/// `[maps.ao]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct AoMap {
    /// Size in texels.
    pub resolution: u32,
    /// Rays per texel (the maximum with adaptive sampling).
    pub samples: u32,
    /// Adaptive sampling's threshold (0 = off).
    pub noise_threshold: f32,
    /// Shadow-terminator offset's cutoff (0 = off).
    pub terminator_offset: f32,
    /// Traced from the high mesh or the low one.
    pub from: kiln_bake::ao::AoSource,
    /// Occlusion distance (None: the baker's default from the bounds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_distance: Option<f32>,
    /// Dilation in texels.
    pub dilate: u32,
    /// Compression and mips.
    #[serde(flatten)]
    pub encode: Encode,
}

/// `[maps.normal]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct NormalMap {
    /// Size in texels.
    pub resolution: u32,
    /// Front ray window (None: the baker's default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_front: Option<f32>,
    /// Back ray window (None: the baker's default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_back: Option<f32>,
    /// DirectX green-down convention.
    pub y_down: bool,
    /// Supersamples per texel.
    pub samples_per_texel: u32,
    /// Match low and high objects by name.
    pub match_by_name: bool,
    /// Ignore back faces of the high mesh.
    pub ignore_backfaces: bool,
    /// Hit selection rule.
    pub hit: HitSelection,
    /// Which low normal the rays follow.
    pub ray_normals: RayNormals,
    /// Dilation in texels.
    pub dilate: u32,
    /// Compression and mips.
    #[serde(flatten)]
    pub encode: Encode,
}

/// `[maps.height]`: baked from the normal baker's rays, so it shares the normal map's
/// resolution and ray window (the defaults of `[maps.normal]` when that table is absent).
/// Stored as `0.5 + 0.5 * h / window` (h the signed distance in world units, + outward; window =
/// the larger of the front and back distances), so 0.5 is the low surface.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct HeightMap {
    /// Size in texels (the normal map's).
    pub resolution: u32,
    /// Compression and mips.
    #[serde(flatten)]
    pub encode: Encode,
}

/// `[[textures]]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Texture {
    /// Output name.
    pub name: String,
    /// Source image.
    pub file: PathBuf,
    /// Role.
    pub role: Role,
    /// Compression and mips.
    #[serde(flatten)]
    pub encode: Encode,
}

/// How one map or texture is encoded: colour space (from the role), format, quality, mips.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Encode {
    /// Transfer function, fixed by the role.
    pub color_space: Space,
    /// BC format.
    pub format: TextureFormat,
    /// Encoder quality.
    pub quality: Quality,
    /// Mip chain (`levels = 1`: none).
    pub mips: MipOptions,
}

/// Serialisable colour space.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Space {
    /// sRGB transfer.
    Srgb,
    /// Linear data.
    Linear,
}

impl Space {
    /// The library's colour space.
    pub fn color_space(self) -> ColorSpace {
        match self {
            Space::Srgb => ColorSpace::Srgb,
            Space::Linear => ColorSpace::Linear,
        }
    }
}

/// `[output]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Output {
    /// Outputs go to `<dir>/<name>/`.
    pub dir: PathBuf,
    /// File name pattern.
    pub naming: String,
    /// Texture container.
    pub container: Container,
    /// Mesh format.
    pub mesh: MeshFormat,
    /// Uncompressed PNGs of the baked maps.
    pub png: bool,
    /// PNG bits per channel.
    pub bits: u32,
}

/// `[gates]`, with defaults applied.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Gates {
    /// Atlas gates.
    pub atlas: AtlasGates,
    /// Map gates.
    pub maps: MapGates,
    /// Texture gates.
    pub textures: TextureGates,
    /// Golden regression gates.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub golden: Option<GoldenGates>,
}

/// Resolved `[gates.atlas]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct AtlasGates {
    /// Most overlaps.
    pub max_overlaps: u64,
    /// Least utilization.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_utilization: Option<f32>,
    /// Largest L∞ stretch.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_stretch: Option<f32>,
    /// Least padding in texels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_padding: Option<u32>,
    /// Largest seam ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_seam_ratio: Option<f32>,
    /// Largest output/input vertex ratio.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_vertex_ratio: Option<f32>,
}

/// Resolved `[gates.maps]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct MapGates {
    /// Most NaN texels.
    pub max_nan: u64,
    /// Largest miss percentage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_miss_percent: Option<f32>,
}

/// Resolved `[gates.textures]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TextureGates {
    /// Format matches the config.
    pub format: bool,
    /// Complete mip chains.
    pub complete_mips: bool,
    /// Block-compatible sizes.
    pub block_compatible: bool,
    /// Least PSNR in dB.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_psnr: Option<f32>,
}

/// Resolved `[gates.golden]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct GoldenGates {
    /// Golden folder.
    pub dir: PathBuf,
    /// Least PSNR in dB.
    pub min_psnr: f32,
    /// Largest mean angular error in degrees for normal maps.
    pub max_angular_error: f32,
}
