//! What one TOML file may contain: a *layer* of settings. Every field is optional here, because a
//! `kiln.toml` holds defaults for a folder and a `*.bake.toml` overrides them; required fields are
//! checked after the layers are merged (`resolve`).
//!
//! Unknown keys are rejected (`deny_unknown_fields`) so a typo is an error with its line and
//! column, never a setting silently ignored. Value ranges are checked while deserialising (the
//! `deserialize_with` helpers below), so a bad value is reported at its own line and column too.
//!
//! Names follow the CLI: a TOML key is the flag of the matching subcommand with `-` → `_`
//! (`--max-distance` ↔ `max_distance`, `--samples-per-texel` ↔ `samples_per_texel`), and the
//! values of an enum key are the library's own enums (the ones the CLI's flags parse too), so
//! each setting's spellings are written once.

pub use kiln_bake::ao::AoSource;
pub use kiln_bake::bc::Quality;
pub use kiln_bake::mip::{AlphaMode, MipFilter, MipOptions, WrapMode};
pub use kiln_bake::normal::{HitSelection, RayNormals};
pub use kiln_bake::texture::TextureFormat;
use serde::{Deserialize, Deserializer, Serialize};
use std::path::PathBuf;

/// The only schema version this kiln reads.
pub const SCHEMA_VERSION: u32 = 1;

/// One file: `kiln.toml` (folder defaults) or `<asset>.bake.toml`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layer {
    /// Schema version; must be 1.
    #[serde(deserialize_with = "schema_version", default)]
    pub schema: Option<u32>,
    /// In a `kiln.toml`: stop looking for further `kiln.toml` files in parent folders.
    pub root: Option<bool>,
    /// In a `kiln.toml` with `root = true`: every path of every asset below must resolve inside
    /// this file's folder (as `kiln bake --confine`).
    pub confine: Option<bool>,
    /// Asset name (default: the file name without `.bake.toml`); names the outputs.
    pub name: Option<String>,
    /// Input files.
    pub inputs: Option<InputsLayer>,
    /// UV atlas generation (or `use_existing_uvs`).
    pub atlas: Option<AtlasLayer>,
    /// Maps baked from the geometry.
    pub maps: Option<MapsLayer>,
    /// Existing textures to process (mips + compression), each with a role.
    pub textures: Option<Vec<TextureLayer>>,
    /// Mip chain defaults for every map and texture.
    pub mips: Option<MipsLayer>,
    /// Output folder, naming and container.
    pub output: Option<OutputLayer>,
    /// The glTF material written with the mesh: which map or texture fills which slot.
    pub material: Option<MaterialLayer>,
    /// CI gates evaluated by `kiln check`.
    pub gates: Option<GatesLayer>,
}

/// `[material]`: the glTF 2.0 material of the baked glb. Each slot names a baked map (`ao`,
/// `normal`) or a `[[textures]]` entry by its name, or `"none"`; unset slots take the texture of
/// the matching role (see docs/config.md).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialLayer {
    /// Material name (default: the asset name).
    pub name: Option<String>,
    /// `baseColorTexture` (default: the first `albedo` texture).
    pub base_color: Option<String>,
    /// `metallicRoughnessTexture` (default: the first `orm` texture, else roughness and metallic
    /// textures packed into one ORM PNG).
    pub metallic_roughness: Option<String>,
    /// `normalTexture` (default: the baked normal map, else the first `normal` texture).
    pub normal: Option<String>,
    /// `occlusionTexture` (default: the baked AO map, else the first `ao` texture, else the ORM).
    pub occlusion: Option<String>,
    /// `emissiveTexture` (default: the first `emissive` texture).
    pub emissive: Option<String>,
}

/// `[inputs]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputsLayer {
    /// The low-poly mesh (OBJ, glTF, glb): what the engine renders.
    pub low: Option<PathBuf>,
    /// The high-poly source the normal and height maps are baked from.
    pub high: Option<PathBuf>,
    /// Extra meshes that occlude AO rays but receive nothing.
    pub occluders: Option<Vec<PathBuf>>,
    /// A cage for the normal/height rays (`kiln normal --cage`): the low mesh pushed outward,
    /// same triangles in the same order; rays start on it toward the low surface.
    pub cage: Option<PathBuf>,
}

/// `[atlas]`: the options of `kiln atlas`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtlasLayer {
    /// Keep the low mesh's TEXCOORD_0 instead of generating an atlas.
    pub use_existing_uvs: Option<bool>,
    /// Atlas size in texels (square).
    #[serde(deserialize_with = "resolution", default)]
    pub resolution: Option<u32>,
    /// Texels between charts and to the border.
    #[serde(deserialize_with = "padding", default)]
    pub padding: Option<u32>,
    /// Texel density; default: derived so the atlas fills `resolution`.
    #[serde(deserialize_with = "positive_f32", default)]
    pub texels_per_unit: Option<f32>,
    /// Align charts to 4×4 texel blocks so BC blocks never straddle charts.
    pub block_align: Option<bool>,
}

/// `[maps]`: one sub-table per baked map; a map is baked when its table is present (and
/// `enabled` is not false).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapsLayer {
    /// Default resolution of every baked map (default: the atlas resolution).
    #[serde(deserialize_with = "resolution", default)]
    pub resolution: Option<u32>,
    /// Ambient occlusion (`kiln ao`).
    pub ao: Option<AoLayer>,
    /// Tangent-space normal map from the high-poly (`kiln normal`).
    pub normal: Option<NormalLayer>,
    /// Height (signed distance low → high along the normal), from the normal baker's rays.
    pub height: Option<HeightLayer>,
}

/// `[maps.ao]`: the options of `kiln ao`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AoLayer {
    /// Set false to switch off a map enabled by a `kiln.toml`.
    pub enabled: Option<bool>,
    /// Map size in texels (square).
    #[serde(deserialize_with = "resolution", default)]
    pub resolution: Option<u32>,
    /// Rays per texel.
    #[serde(deserialize_with = "samples", default)]
    pub samples: Option<u32>,
    /// Occlusion distance in world units (default: the baker's fraction of the bounding box).
    #[serde(deserialize_with = "positive_f32", default)]
    pub max_distance: Option<f32>,
    /// Adaptive sampling: a texel stops once its estimated RMS error is at most this (0 = off;
    /// default: the baker's).
    #[serde(deserialize_with = "noise_threshold", default)]
    pub noise_threshold: Option<f32>,
    /// Shadow-terminator offset: the cutoff below which grazing rays of smooth-shaded triangles
    /// start from the smooth surface (0 = off; default: Cycles' 0.1).
    #[serde(deserialize_with = "terminator_offset", default)]
    pub terminator_offset: Option<f32>,
    /// Trace from the high mesh (at the points the normal-bake rays find) or from the low mesh
    /// alone (default: `high` when `inputs.high` is given).
    pub from: Option<AoSource>,
    /// Texels of dilation into the padding.
    #[serde(deserialize_with = "padding", default)]
    pub dilate: Option<u32>,
    /// Compressed format (default: bc4).
    #[serde(deserialize_with = "block_format", default)]
    pub format: Option<TextureFormat>,
    /// Encoder quality.
    pub quality: Option<Quality>,
    /// Mip settings for this map (default: `[mips]`).
    pub mips: Option<MipsLayer>,
}

/// `[maps.normal]`: the options of `kiln normal`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalLayer {
    /// Set false to switch off a map enabled by a `kiln.toml`.
    pub enabled: Option<bool>,
    /// Map size in texels (square).
    #[serde(deserialize_with = "resolution", default)]
    pub resolution: Option<u32>,
    /// Ray window outside the low surface, world units (default: derived from the bounds).
    #[serde(deserialize_with = "positive_f32", default)]
    pub max_front: Option<f32>,
    /// Ray window inside the low surface, world units (default: derived from the bounds).
    #[serde(deserialize_with = "positive_f32", default)]
    pub max_back: Option<f32>,
    /// DirectX convention (green down) instead of OpenGL.
    pub y_down: Option<bool>,
    /// Supersamples per texel: 1, 4 or 9.
    #[serde(deserialize_with = "samples_per_texel", default)]
    pub samples_per_texel: Option<u32>,
    /// Low objects only see high objects of the same base name (`bolt_low` ↔ `bolt_high`).
    pub match_by_name: Option<bool>,
    /// Rays ignore back faces of the high mesh.
    pub ignore_backfaces: Option<bool>,
    /// Which hit a ray keeps: `first_from_cage` (default; Blender's rule) or `nearest`.
    pub hit: Option<HitSelection>,
    /// Which low normal the rays follow: `interpolated` (default) or `averaged` (continuous
    /// rays across hard edges); no effect with a cage.
    pub ray_normals: Option<RayNormals>,
    /// Texels of dilation into the padding.
    #[serde(deserialize_with = "padding", default)]
    pub dilate: Option<u32>,
    /// Compressed format (default: bc5).
    #[serde(deserialize_with = "block_format", default)]
    pub format: Option<TextureFormat>,
    /// Encoder quality.
    pub quality: Option<Quality>,
    /// Mip settings for this map (default: `[mips]`).
    pub mips: Option<MipsLayer>,
}

/// `[maps.height]`: written from the normal baker's rays.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeightLayer {
    /// Set false to switch off a map enabled by a `kiln.toml`.
    pub enabled: Option<bool>,
    /// Compressed format (default: bc4).
    #[serde(deserialize_with = "block_format", default)]
    pub format: Option<TextureFormat>,
    /// Encoder quality.
    pub quality: Option<Quality>,
    /// Mip settings for this map (default: `[mips]`).
    pub mips: Option<MipsLayer>,
}

/// `[[textures]]`: an existing texture, processed by role.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextureLayer {
    /// Output name (default: the file stem).
    pub name: Option<String>,
    /// The source image (PNG, JPEG, EXR), relative to the file naming it.
    pub file: Option<PathBuf>,
    /// What the texture is; fixes its colour space, mip filter and default format.
    pub role: Option<Role>,
    /// Compressed format (default: from the role).
    #[serde(deserialize_with = "block_format", default)]
    pub format: Option<TextureFormat>,
    /// Encoder quality.
    pub quality: Option<Quality>,
    /// Mip settings for this texture (default: `[mips]`, then the role).
    pub mips: Option<MipsLayer>,
}

/// `[mips]`: the options of `kiln mips`, key for key the fields of
/// [`kiln_bake::mip::MipOptions`] (`normal_map` comes from the texture's role).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MipsLayer {
    /// Downsampling filter: box, kaiser, lanczos or mitchell.
    pub filter: Option<MipFilter>,
    /// Edge handling of the filter taps on both axes: repeat, clamp or mirror.
    pub wrap: Option<WrapMode>,
    /// Edge handling along u, overriding `wrap`.
    pub wrap_u: Option<WrapMode>,
    /// Edge handling along v, overriding `wrap`.
    pub wrap_v: Option<WrapMode>,
    /// Keep the alpha-test coverage at this threshold constant across levels.
    #[serde(deserialize_with = "unit_f32", default)]
    pub alpha_coverage: Option<f32>,
    /// Normal maps: store the pre-normalisation length in alpha (Toksvig).
    pub normal_length: Option<bool>,
    /// What alpha is: transparency or data.
    pub alpha: Option<AlphaMode>,
    /// At most this many levels, level 0 included (1: no mips; default: down to 1×1).
    #[serde(deserialize_with = "levels", default)]
    pub levels: Option<u32>,
}

impl MipsLayer {
    /// `base` with every key this table sets applied over it — the one override rule shared by
    /// `[mips]` tables layered over each other and by the `kiln mips` / `kiln compress --mips`
    /// flags over a config: an explicit `wrap` also clears the per-axis values it inherits.
    pub fn apply(&self, base: &MipOptions) -> MipOptions {
        let mut o = base.clone();
        if let Some(f) = self.filter {
            o.filter = f;
        }
        if let Some(w) = self.wrap {
            o.wrap = w;
            o.wrap_u = None;
            o.wrap_v = None;
        }
        o.wrap_u = self.wrap_u.or(o.wrap_u);
        o.wrap_v = self.wrap_v.or(o.wrap_v);
        o.alpha_coverage = self.alpha_coverage.or(o.alpha_coverage);
        o.normal_length = self.normal_length.unwrap_or(o.normal_length);
        o.alpha = self.alpha.unwrap_or(o.alpha);
        o.levels = self.levels.or(o.levels);
        o
    }
}

/// `[output]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputLayer {
    /// Folder the asset's folder `<dir>/<name>/` is created in (default: `out`).
    pub dir: Option<PathBuf>,
    /// File name pattern without extension; `{name}` is the asset, `{map}` the map or texture.
    pub naming: Option<String>,
    /// Texture container.
    pub container: Option<Container>,
    /// Format of the mesh written with the atlas UVs.
    pub mesh: Option<MeshFormat>,
    /// Also write every baked map uncompressed as PNG (what golden comparisons read).
    pub png: Option<bool>,
    /// Bits per channel of those PNGs: 8 or 16.
    #[serde(deserialize_with = "bits", default)]
    pub bits: Option<u32>,
}

/// `[gates]`: CI thresholds; each can be overridden on the command line with
/// `kiln check --gate section.key=value`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GatesLayer {
    /// Gates on the atlas.
    pub atlas: Option<AtlasGates>,
    /// Gates on baked maps.
    pub maps: Option<MapGates>,
    /// Gates on compressed textures.
    pub textures: Option<TextureGates>,
    /// Regression against golden outputs.
    pub golden: Option<GoldenGates>,
}

/// `[gates.atlas]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AtlasGates {
    /// Most overlapping triangle pairs allowed (default 0).
    pub max_overlaps: Option<u64>,
    /// Least fraction of the atlas covered by charts.
    #[serde(deserialize_with = "unit_f32", default)]
    pub min_utilization: Option<f32>,
    /// Largest L∞ stretch allowed.
    #[serde(deserialize_with = "positive_f32", default)]
    pub max_stretch: Option<f32>,
    /// Least padding in texels between charts and to the border.
    pub min_padding: Option<u32>,
    /// Largest seam ratio (UV-seam edge length over all edge length).
    #[serde(deserialize_with = "unit_f32", default)]
    pub max_seam_ratio: Option<f32>,
    /// Largest ratio of output to input vertices.
    #[serde(deserialize_with = "positive_f32", default)]
    pub max_vertex_ratio: Option<f32>,
}

/// `[gates.maps]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MapGates {
    /// Most NaN texels allowed in a baked map (default 0).
    pub max_nan: Option<u64>,
    /// Largest percentage of normal-map rays allowed to miss the high mesh.
    #[serde(deserialize_with = "percent", default)]
    pub max_miss_percent: Option<f32>,
}

/// `[gates.textures]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TextureGates {
    /// Each container holds the configured format (default true).
    pub format: Option<bool>,
    /// Each container holds a complete mip chain down to 1×1 when mips are enabled (default true).
    pub complete_mips: Option<bool>,
    /// Level 0 sizes are multiples of 4 (BC blocks; default true).
    pub block_compatible: Option<bool>,
    /// Least PSNR in dB of level 0 against the uncompressed source.
    #[serde(deserialize_with = "positive_f32", default)]
    pub min_psnr: Option<f32>,
}

/// `[gates.golden]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GoldenGates {
    /// Folder with golden PNGs named like the asset's PNG outputs.
    pub dir: Option<PathBuf>,
    /// Least PSNR in dB of each output against its golden.
    #[serde(deserialize_with = "positive_f32", default)]
    pub min_psnr: Option<f32>,
    /// Largest mean angular error in degrees of a normal map against its golden.
    #[serde(deserialize_with = "positive_f32", default)]
    pub max_angular_error: Option<f32>,
}

/// What a texture is. The role fixes the transfer function (albedo and emissive are sRGB,
/// everything else is data and linear), the mip filtering (normal maps renormalise) and the
/// default compressed format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Base colour, sRGB → BC7 sRGB.
    Albedo,
    /// Emitted colour, sRGB → BC7 sRGB.
    Emissive,
    /// Tangent-space normal map, linear → BC5 (X, Y; Z reconstructed), renormalised mips.
    Normal,
    /// Occlusion/roughness/metallic packed in R/G/B, linear → BC7.
    Orm,
    /// Single-channel mask, linear → BC4.
    Mask,
    /// Height/displacement, linear → BC4.
    Height,
    /// Ambient occlusion, linear → BC4.
    Ao,
    /// Roughness, linear → BC4.
    Roughness,
    /// Metallic, linear → BC4.
    Metallic,
    /// HDR colour (environment, light or emission maps; EXR), linear → BC6H unsigned.
    Hdr,
}

/// Texture container.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Container {
    /// Khronos KTX2.
    Ktx2,
    /// DirectDraw Surface.
    Dds,
}

/// Mesh output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshFormat {
    /// Binary glTF.
    Glb,
    /// Wavefront OBJ.
    Obj,
}

fn checked<'de, D, T>(d: D, ok: impl Fn(&T) -> bool, expected: &str) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de> + std::fmt::Display,
{
    let v = T::deserialize(d)?;
    if ok(&v) {
        Ok(Some(v))
    } else {
        Err(serde::de::Error::custom(format!("invalid value {v}: expected {expected}")))
    }
}

/// A block-compressed [`TextureFormat`] by name (`bc1` … `bc7`); the uncompressed ones are not
/// a `format` a config can ask for.
fn block_format<'de, D: Deserializer<'de>>(d: D) -> Result<Option<TextureFormat>, D::Error> {
    let name = String::deserialize(d)?;
    TextureFormat::from_name(&name).filter(|f| f.is_block_compressed()).map(Some).ok_or_else(|| {
        let names: Vec<&str> =
            TextureFormat::ALL.iter().filter(|f| f.is_block_compressed()).map(|f| f.name()).collect();
        serde::de::Error::custom(format!("unknown format `{name}`, expected one of {}", names.join(", ")))
    })
}

fn schema_version<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    checked(d, |v: &u32| *v == SCHEMA_VERSION, "schema = 1 (the only version this kiln reads)")
}

fn resolution<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    checked(d, |v: &u32| (1..=16384).contains(v), "a size in texels from 1 to 16384")
}

fn padding<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    checked(d, |v: &u32| *v <= 256, "0 to 256 texels")
}

fn samples<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    checked(d, |v: &u32| (1..=65536).contains(v), "1 to 65536 rays per texel")
}

fn noise_threshold<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    checked(d, |v: &f32| v.is_finite() && (0.0..1.0).contains(v), "0 (off) or an RMS error below 1")
}

fn terminator_offset<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    checked(d, |v: &f32| (0.0..=1.0).contains(v), "0 (off) to 1")
}

fn samples_per_texel<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    checked(d, |v: &u32| matches!(v, 1 | 4 | 9), "1, 4 or 9")
}

fn levels<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    checked(d, |v: &u32| (1..=15).contains(v), "1 to 15 levels")
}

fn bits<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    checked(d, |v: &u32| matches!(v, 8 | 16), "8 or 16")
}

fn positive_f32<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    checked(d, |v: &f32| v.is_finite() && *v > 0.0, "a finite number > 0")
}

fn unit_f32<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    checked(d, |v: &f32| (0.0..=1.0).contains(v), "a number from 0 to 1")
}

fn percent<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    checked(d, |v: &f32| (0.0..=100.0).contains(v), "a percentage from 0 to 100")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library enums are the values of the enum keys, with the spellings the schema has
    /// always read; a bad value names the allowed ones.
    #[test]
    fn enum_keys_read_the_library_enums() {
        let n: NormalLayer = toml::from_str("hit = \"nearest\"\nray_normals = \"averaged\"").unwrap();
        assert_eq!(n.hit, Some(HitSelection::NearestToSurface));
        assert_eq!(n.ray_normals, Some(RayNormals::Averaged));
        let n: NormalLayer = toml::from_str("hit = \"first_from_cage\"").unwrap();
        assert_eq!(n.hit, Some(HitSelection::FirstFromCage));
        let e = toml::from_str::<NormalLayer>("hit = \"closest\"").unwrap_err().to_string();
        assert!(e.contains("first_from_cage") && e.contains("nearest"), "{e}");

        let t: TextureLayer = toml::from_str("format = \"bc5\"\nquality = \"best\"").unwrap();
        assert_eq!((t.format, t.quality), (Some(TextureFormat::Bc5), Some(Quality::Best)));
        for bad in ["rgba8", "bc2"] {
            let e = toml::from_str::<TextureLayer>(&format!("format = \"{bad}\"")).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("bc1, bc3, bc4, bc5, bc6h, bc6h_sf16, bc7"), "{e}");
        }
        let e = toml::from_str::<TextureLayer>("quality = \"max\"").unwrap_err().to_string();
        assert!(e.contains("fast") && e.contains("best"), "{e}");
        // Serialised as read, so `kiln config` output reads back.
        let text =
            toml::to_string(&NormalLayer { hit: Some(HitSelection::NearestToSurface), ..Default::default() });
        assert_eq!(text.unwrap().trim(), "hit = \"nearest\"");
    }

    /// The example in `docs/config.md` is a valid layer (its commented-out keys too), and it shows
    /// every key of every table.
    #[test]
    fn the_documented_schema_is_the_schema() {
        let page = include_str!("../../docs/config.md");
        let start = page.find("```toml\n").expect("docs/config.md has a ```toml example") + 8;
        let end = start + page[start..].find("```").unwrap();
        let uncommented: String = page[start..end]
            .lines()
            .map(|l| match l.strip_prefix("# ") {
                Some(rest)
                    if rest
                        .split_once(" = ")
                        .is_some_and(|(k, _)| k.chars().all(|c| c.is_ascii_lowercase() || c == '_')) =>
                {
                    rest
                }
                _ => l,
            })
            .map(|l| format!("{l}\n"))
            .collect();
        let layer: Layer = toml::from_str(&uncommented).unwrap_or_else(|e| panic!("docs/config.md: {e}"));
        // Every key present, except in the per-map and per-texture `mips` overrides (the same
        // table as `[mips]`, shown in part).
        fn nulls(v: &serde_json::Value, path: &str, out: &mut Vec<String>) {
            match v {
                serde_json::Value::Null => out.push(path.to_string()),
                serde_json::Value::Object(m) => {
                    for (k, v) in m {
                        if k != "mips" || path.is_empty() {
                            nulls(v, &format!("{path}.{k}"), out);
                        }
                    }
                }
                serde_json::Value::Array(a) => a.iter().for_each(|v| nulls(v, path, out)),
                _ => {}
            }
        }
        let mut missing = Vec::new();
        nulls(&serde_json::to_value(&layer).unwrap(), "", &mut missing);
        assert!(missing.is_empty(), "docs/config.md's example lacks {missing:?}");
    }
}
