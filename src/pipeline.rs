//! One asset's bake, in memory: load → atlas → bakes → dilate → mips → compress, producing the
//! output files' bytes, the report and the pictures of `report.html`. Writing is the caller's
//! ([`crate::build`]), so nothing touches the output folder until everything has been computed.
//!
//! Every stage is a call into the library crates (`kiln_atlas`, `kiln_bake`); this module only
//! maps config keys onto their option structs and collects figures. Data stays in its type: the
//! meshes are read once ([`load`]), 8-bit textures run the 8-bit mip chain and encoder without a
//! float copy, and the baked maps' coverage goes to the mip chain as the bakers give it.

use crate::config::resolved::Encode;
use crate::config::schema::Container;
use crate::config::Asset;
use crate::error::Error;
use crate::html::Picture;
use crate::report::*;
use kiln_bake::bc::EncodeOptions;
use kiln_bake::io::image::{encode_png, encode_png8, BitDepth, Pixels};
use kiln_bake::io::mesh::{load_mesh_with_policy, MeshExtras};
use kiln_bake::mesh::Mesh;
use kiln_bake::metrics;
use kiln_bake::mip::Coverage;
use kiln_bake::texture::Texture;
use kiln_bake::{Image, Image8};
use std::path::Path;
use std::time::Instant;

/// Told about an asset's stages as they run, e.g. to drive a progress bar. Every method has an
/// empty default; `()` is the silent implementation.
pub trait Progress: Sync {
    /// `asset`'s bake starts; it has `stages` stages ([`stage_count`]).
    fn start(&self, _asset: &str, _stages: u64) {}
    /// Stage `name` of `asset` starts.
    fn stage(&self, _asset: &str, _name: &str) {}
    /// A stage of `asset` finished.
    fn advance(&self, _asset: &str) {}
    /// `asset`'s bake finished (or failed).
    fn finish(&self, _asset: &str) {}
}

impl Progress for () {}

/// An asset's meshes, read once: what the memory estimate, the geometry survey and the bake
/// all take.
pub struct Inputs {
    /// The low mesh (`inputs.low`).
    pub low: Mesh,
    /// The high mesh (`inputs.high`).
    pub high: Option<Mesh>,
    /// The cage (`inputs.cage`), as many triangles as the low mesh.
    pub cage: Option<Mesh>,
    /// The AO occluders (`inputs.occluders`).
    pub occluders: Vec<Mesh>,
    /// The readers' warnings, naming the file.
    pub warnings: Vec<String>,
    /// Time spent reading.
    pub seconds: f64,
}

impl Inputs {
    /// The geometry survey of every input mesh (the low one as read, before the atlas).
    pub fn geometry(&self) -> InputGeometry {
        use kiln_bake::weld::{survey, Topology};
        InputGeometry {
            low: survey(&self.low),
            high: self.high.as_ref().map(survey),
            occluders: (!self.occluders.is_empty())
                .then(|| Topology::total(self.occluders.iter().map(survey))),
        }
    }
}

/// Reads an asset's meshes; refuses a cage whose triangles do not match the low mesh's.
pub fn load(asset: &Asset) -> Result<Inputs, Error> {
    let c = &asset.config;
    let start = Instant::now();
    let mut warnings = Vec::new();
    // A read error names the config and its key as well as the mesh file.
    let mut read = |path: &Path, what: &str, key: &str| -> Result<Mesh, Error> {
        let full = asset.path(path);
        let loaded = load_mesh_with_policy(&full, &asset.read_policy())
            .map_err(|e| Error::Input(format!("{e} (`{key}` of {})", asset.file.display())))?;
        warnings.extend(loaded.warnings.into_iter().map(|w| format!("{what} {}: {w}", full.display())));
        Ok(loaded.mesh)
    };
    let low = read(&c.inputs.low, "low mesh", "inputs.low")?;
    let high = c.inputs.high.as_ref().map(|p| read(p, "high mesh", "inputs.high")).transpose()?;
    let cage = c.inputs.cage.as_ref().map(|p| read(p, "cage", "inputs.cage")).transpose()?;
    let occluders = c
        .inputs
        .occluders
        .iter()
        .map(|p| read(p, "occluder", "inputs.occluders"))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(cage) = &cage {
        // The atlas keeps the faces and their corner order, so the cage matches the low mesh
        // triangle for triangle before and after it.
        if cage.indices.len() != low.indices.len() {
            return Err(Error::file(
                &asset.file,
                format!(
                    "`inputs.cage` has {} triangles but `inputs.low` has {}: a cage is the low mesh pushed outward",
                    cage.indices.len(),
                    low.indices.len()
                ),
            ));
        }
    }
    Ok(Inputs { low, high, cage, occluders, warnings, seconds: start.elapsed().as_secs_f64() })
}

/// The outputs of one asset, not yet written.
pub struct Baked {
    /// File name inside the output folder, and its bytes.
    pub files: Vec<(String, Vec<u8>)>,
    /// The report (gates and hash are filled in by the caller).
    pub report: AssetReport,
    /// Pictures for `report.html`.
    pub pictures: Vec<Picture>,
}

/// Number of progress steps of an asset: load, mesh, one per map and texture.
pub fn stage_count(asset: &Asset) -> u64 {
    let c = &asset.config;
    2 + !c.atlas.use_existing_uvs as u64
        + c.maps.ao.is_some() as u64
        + (c.maps.normal.is_some() || c.maps.height.is_some()) as u64
        + c.textures.len() as u64
}

struct Run<'a> {
    asset: &'a Asset,
    progress: &'a dyn Progress,
    baked: Baked,
    /// What fills each slot of the glb's material.
    slots: crate::material::Slots,
}

impl Run<'_> {
    /// Times `f` as stage `name` and advances the progress bar.
    fn stage<T>(&mut self, name: &str, f: impl FnOnce(&mut Self) -> Result<T, Error>) -> Result<T, Error> {
        self.progress.stage(&self.asset.config.name, name);
        let t = Instant::now();
        let out = f(self)?;
        self.baked
            .report
            .stages
            .push(StageTime { stage: name.to_string(), seconds: t.elapsed().as_secs_f64() });
        self.progress.advance(&self.asset.config.name);
        Ok(out)
    }

    fn file_name(&self, map: &str, ext: &str) -> String {
        let c = &self.asset.config;
        format!("{}.{ext}", c.output.naming.replace("{name}", &c.name).replace("{map}", map))
    }

    /// Mips → compress → container bytes for one map or texture; adds the file, a picture per
    /// level and returns the figures. `coverage` (the baker's covered texels) turns on the
    /// atlas-aware re-dilation of every level.
    fn encode(
        &mut self,
        name: &str,
        image: &Image,
        enc: &Encode,
        coverage: Option<&[bool]>,
        normal: bool,
    ) -> Result<TextureOutput, Error> {
        if image.has_alpha() {
            let c = image.channels as usize;
            let translucent = image.data.chunks_exact(c).filter(|t| t[c - 1] < 1.0).count();
            let texels = image.data.len() / c;
            if let Some(w) = bc1_alpha_warning(name, enc.format, translucent, texels) {
                self.warn(w);
            }
        }
        let coverage = coverage.map(|inside| Coverage { width: image.width, height: image.height, inside });
        let t = Instant::now();
        let chain = kiln_bake::mip::generate_mips(image, &enc.mips, coverage)
            .map_err(|e| self.failed(name, "mips", e))?;
        let mips_seconds = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let tex = kiln_bake::bc::compress(&chain.levels, enc.format, encode_options(enc))
            .map_err(|e| self.failed(name, "compress", e))?;
        let encode_seconds = t.elapsed().as_secs_f64();
        let decoded0 = tex.level_image(0)?;
        let source = &chain.levels[0];
        let channels = metrics::stored_channels(tex.format, source.has_alpha());
        let psnr_db = metrics::channel_psnr(&decoded0, source, channels);
        let angular = normal.then(|| angular_error(&decoded0, source)).flatten();
        let seconds = (mips_seconds, encode_seconds);
        self.finish_texture(name, enc, tex, decoded0, psnr_db, angular, seconds)
    }

    /// [`Run::encode`] of a texture read as 8-bit codes: the 8-bit mip chain and encoder (the
    /// float chain's bytes, see `kiln_bake::mip::generate_mips8`), no float copy of the levels.
    fn encode8(
        &mut self,
        name: &str,
        image: Image8,
        enc: &Encode,
        normal: bool,
    ) -> Result<TextureOutput, Error> {
        if image.has_alpha() {
            let c = image.channels as usize;
            let translucent = image.data.chunks_exact(c).filter(|t| t[c - 1] < 255).count();
            if let Some(w) = bc1_alpha_warning(name, enc.format, translucent, image.data.len() / c) {
                self.warn(w);
            }
        }
        let t = Instant::now();
        let chain = kiln_bake::mip::generate_mips8(image, &enc.mips, None)
            .map_err(|e| self.failed(name, "mips", e))?;
        let mips_seconds = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let tex = kiln_bake::bc::compress8(&chain.levels, enc.format, encode_options(enc))
            .map_err(|e| self.failed(name, "compress", e))?;
        let encode_seconds = t.elapsed().as_secs_f64();
        let decoded0 = tex.level_image(0)?;
        let source = &chain.levels[0];
        let channels = metrics::stored_channels(tex.format, source.has_alpha());
        let psnr_db = metrics::channel_psnr8(&decoded0, source, channels);
        let angular = normal.then(|| angular_error(&decoded0, &source.to_float())).flatten();
        let seconds = (mips_seconds, encode_seconds);
        self.finish_texture(name, enc, tex, decoded0, psnr_db, angular, seconds)
    }

    /// An error of stage `what` of map or texture `name`, naming the asset file.
    fn failed(&self, name: &str, what: &str, e: kiln_bake::Error) -> Error {
        Error::Input(format!("{}: {name}: {what}: {e}", self.asset.file.display()))
    }

    /// Container bytes, a picture per level and the figures of a compressed texture.
    #[allow(clippy::too_many_arguments)]
    fn finish_texture(
        &mut self,
        name: &str,
        enc: &Encode,
        tex: Texture,
        decoded0: Image,
        psnr_db: Option<f64>,
        angular_error_deg: Option<f64>,
        (mips_seconds, encode_seconds): (f64, f64),
    ) -> Result<TextureOutput, Error> {
        let (ext, bytes) = match self.asset.config.output.container {
            Container::Ktx2 => ("ktx2", kiln_bake::io::ktx2::encode_ktx2(&tex)?),
            Container::Dds => ("dds", kiln_bake::io::dds::encode_dds(&tex)?),
        };
        let file = self.file_name(name, ext);
        let normal = angular_error_deg.is_some();
        let mut decoded0 = Some(decoded0);
        for i in 0..tex.levels.len() {
            let level = match decoded0.take() {
                Some(level) => level,
                None => tex.level_image(i)?,
            };
            let shown = if normal { metrics::normal_map_rgb(&level) } else { level };
            let png = encode_png(&shown, BitDepth::Eight)?;
            let (w, h) = tex.level_dims(i);
            self.baked.pictures.push(Picture {
                group: format!("{name} · {}", enc.format.name()),
                caption: format!("level {i} · {w}×{h}"),
                png,
            });
        }
        self.baked.files.push((file.clone(), bytes));
        Ok(TextureOutput {
            file,
            format: enc.format.name().to_string(),
            srgb: tex.srgb,
            width: tex.width,
            height: tex.height,
            levels: tex.levels.len() as u32,
            psnr_db,
            angular_error_deg,
            mips_seconds,
            encode_seconds,
        })
    }

    /// The figures of a baked map, and its PNG output when `output.png` is on.
    fn map_report(
        &mut self,
        name: &str,
        image: &Image,
        baked: &[bool],
        seconds: f64,
    ) -> Result<MapReport, Error> {
        let c = &self.asset.config;
        let nan_texels = image.data.iter().filter(|v| !v.is_finite()).count() as u64;
        let covered = baked.iter().filter(|b| **b).count();
        let mut png = None;
        // The material's images are PNGs, written even when `output.png` is off.
        if c.output.png || self.slots.uses_map_named(name) {
            let depth = if c.output.bits == 16 { BitDepth::Sixteen } else { BitDepth::Eight };
            let file = self.file_name(name, "png");
            let bytes = if name == "normal" {
                encode_png(&metrics::normal_map_rgb(image), depth)?
            } else {
                encode_png(image, depth)?
            };
            self.baked.files.push((file.clone(), bytes));
            png = Some(file);
        }
        Ok(MapReport {
            name: name.to_string(),
            resolution: image.width,
            png,
            nan_texels,
            coverage: covered as f64 / baked.len().max(1) as f64,
            bake_seconds: seconds,
            ..MapReport::default()
        })
    }

    fn warn(&mut self, message: String) {
        self.baked.report.warnings.push(message);
    }
}

/// Bakes one asset in memory from its meshes as [`load`] read them.
pub fn bake(asset: &Asset, inputs: Inputs, progress: &dyn Progress) -> Result<Baked, Error> {
    let c = &asset.config;
    let report = AssetReport {
        kiln_version: env!("CARGO_PKG_VERSION").to_string(),
        asset: c.name.clone(),
        config: asset.file.display().to_string(),
        ..AssetReport::default()
    };
    let slots = crate::material::slots(c);
    let mut run =
        Run { asset, progress, baked: Baked { files: Vec::new(), report, pictures: Vec::new() }, slots };

    let Inputs { mut low, high, cage, occluders, warnings, seconds } = inputs;
    run.progress.stage(&c.name, "load");
    run.baked.report.warnings = warnings;
    for (key, mesh) in [("inputs.low", Some(&low)), ("inputs.high", high.as_ref())] {
        if let Some(volume) = mesh.and_then(inside_out_volume) {
            run.warn(format!(
                "`{key}` is inside out: it is closed and its signed volume is {volume:.4} (its triangles                  wind clockwise seen from outside, so its normals point inward and bake rays start inside);                  flip its faces"
            ));
        }
    }
    if c.atlas.use_existing_uvs {
        if let Some(uvs) = &low.uvs {
            let uv: Vec<glam::DVec2> = uvs.iter().map(|v| v.as_dvec2()).collect();
            let pairs = kiln_atlas::validate::count_overlaps(&uv, &low.indices, 100_000);
            if pairs > 0 {
                run.warn(format!(
                    "`inputs.low`'s UVs overlap ({pairs} triangle pairs, `atlas.use_existing_uvs`): texels they                      share hold one triangle's bake (mirrored or stacked UVs); give each triangle its own UV area"
                ));
            }
        }
    }
    run.baked.report.stages.push(StageTime { stage: "load".to_string(), seconds });
    run.progress.advance(&c.name);

    if c.atlas.use_existing_uvs {
        if low.uvs.is_none() {
            return Err(Error::file(
                &asset.file,
                format!(
                    "`atlas.use_existing_uvs` is set, but {} has no UVs; remove it to generate an atlas",
                    asset.path(&c.inputs.low).display()
                ),
            ));
        }
        let uvs: Vec<[f32; 2]> = low.uvs.iter().flatten().map(|v| v.to_array()).collect();
        let measured = kiln_atlas::padding::measure_uvs(&uvs, &low.indices, c.atlas.resolution);
        run.baked.report.atlas = Some(AtlasReport {
            generated: false,
            resolution: c.atlas.resolution,
            padding: c.atlas.padding,
            // The existing layout's UV islands at `atlas.resolution`.
            min_padding: Some(measured.min_texels),
            ..AtlasReport::default()
        });
    } else {
        low = run.stage("atlas", |r| atlas(r, &low))?;
    }

    run.stage("mesh", |r| {
        if c.maps.normal.is_some() || c.maps.height.is_some() {
            // The normal map is expressed in this MikkTSpace basis, so the mesh the engine loads
            // must carry the very same tangents.
            let t = kiln_bake::tangent::generate_tangents(&mut low)?;
            if t.zero_uv_area_triangles > 0 {
                r.warn(format!("{} low-poly triangles have zero UV area", t.zero_uv_area_triangles));
            }
        }
        let ext = match c.output.mesh {
            crate::config::schema::MeshFormat::Glb => "glb",
            crate::config::schema::MeshFormat::Obj => "obj",
        };
        let name = format!("{}.{ext}", c.name);
        r.baked.report.mesh = Some(MeshReport {
            file: name.clone(),
            vertices: low.positions.len() as u64,
            triangles: low.indices.len() as u64,
        });
        Ok(())
    })?;
    // The mesh is encoded last (its material names the maps' and textures' files) but keeps
    // its place among the outputs.
    let mesh_position = run.baked.files.len();
    if let Some(ao) = &c.maps.ao {
        run.stage("ao", |r| {
            let settings = kiln_bake::ao::AoSettings {
                samples: ao.samples,
                max_distance: ao.max_distance,
                dilate: ao.dilate,
                noise_threshold: ao.noise_threshold,
                terminator_offset: ao.terminator_offset,
            };
            let occ: Vec<&Mesh> = occluders.iter().collect();
            let res = ao.resolution;
            let baked = match (ao.from, high.as_ref()) {
                (kiln_bake::ao::AoSource::High, Some(high)) => {
                    // The high points are the normal map's: its window, cage and hit rule.
                    let projection = kiln_bake::normal::NormalBakeOptions {
                        width: res,
                        height: res,
                        ..normal_options(c)
                    };
                    kiln_bake::ao::bake_ao_map_from_high(
                        &low,
                        high,
                        cage.as_ref(),
                        &occ,
                        &projection,
                        &settings,
                        &|_| {},
                    )
                }
                _ => kiln_bake::ao::bake_ao_map(&low, &occ, res, res, &settings, &|_| {}),
            }
            .map_err(|e| Error::Input(format!("{}: maps.ao: {e}", asset.file.display())))?;
            if baked.missed > 0 {
                r.warn(format!(
                    "maps.ao: {} texels found no high-poly surface in the ray window and were filled by dilation",
                    baked.missed
                ));
            }
            let mut report = r.map_report("ao", &baked.image, &baked.baked, baked.timings.bake_seconds())?;
            report.rays = Some(baked.rays);
            report.texture = Some(r.encode("ao", &baked.image, &ao.encode, Some(&baked.baked), false)?);
            r.baked.report.maps.push(report);
            Ok(())
        })?;
    }
    if c.maps.normal.is_some() || c.maps.height.is_some() {
        // `resolve` refuses normal/height maps without `inputs.high`; checked again here so a
        // config built some other way still fails with the file and the field.
        let Some(high) = high.as_ref() else {
            return Err(Error::file(
                &asset.file,
                "missing `inputs.high` (the high-poly mesh the normal and height maps come from)",
            ));
        };
        run.stage("normal", |r| normal_and_height(r, &low, high, cage.as_ref()))?;
    }

    let mut packed_inputs: Vec<(String, Image)> = Vec::new();
    for t in &c.textures {
        run.stage(&format!("texture {}", t.name), |r| {
            let path = asset.path(&t.file);
            let space = t.encode.color_space.color_space();
            let (pixels, info) = kiln_bake::io::image::read_pixels(&path, space)?;
            let declared = info.declared_space.map(space_name);
            if let Some(d) = info.declared_space.filter(|d| *d != space) {
                r.warn(format!(
                    "{}: the file declares {} but role {} is {}; it is read as {}",
                    path.display(),
                    space_name(d),
                    format!("{:?}", t.role).to_lowercase(),
                    space_name(space),
                    space_name(space)
                ));
            }
            r.baked.report.textures.push(TextureReport {
                name: t.name.clone(),
                role: format!("{:?}", t.role).to_lowercase(),
                source: t.file.display().to_string(),
                color_space: space_name(space).to_string(),
                declared_color_space: declared.map(str::to_string),
                texture: None,
            });
            let normal = t.role == crate::config::schema::Role::Normal;
            if r.slots.uses_texture(&t.name) {
                let png = match &pixels {
                    Pixels::Eight(image) => encode_png8(image)?,
                    Pixels::Float(image) => encode_png(image, BitDepth::Sixteen)?,
                };
                r.baked.files.push((r.file_name(&t.name, "png"), png));
            }
            if r.slots.packs(&t.name) {
                let level0 = match &pixels {
                    Pixels::Eight(image) => image.to_float(),
                    Pixels::Float(image) => image.clone(),
                };
                packed_inputs.push((t.name.clone(), level0));
            }
            let out = match pixels {
                Pixels::Eight(image) => r.encode8(&t.name, image, &t.encode, normal)?,
                Pixels::Float(image) => r.encode(&t.name, &image, &t.encode, None, normal)?,
            };
            if let Some(rep) = r.baked.report.textures.last_mut() {
                rep.texture = Some(out);
            }
            Ok(())
        })?;
    }
    let glb = c.output.mesh == crate::config::schema::MeshFormat::Glb;
    let material = glb.then(|| material(&mut run, &packed_inputs)).transpose()?;
    let name = format!("{}.{}", c.name, if glb { "glb" } else { "obj" });
    let bytes = encode_mesh(&name, &low, material)?;
    run.baked.files.insert(mesh_position, (name, bytes));
    Ok(run.baked)
}

/// The glb's material from the files this bake wrote (PNG per slot, the DDS beside it where
/// the container is DDS); packs and writes the ORM image when roughness/metallic textures fill
/// the metallic-roughness slot.
fn material(
    r: &mut Run,
    packed_inputs: &[(String, Image)],
) -> Result<kiln_bake::io::material::Material, Error> {
    let slots = r.slots.clone();
    Ok(kiln_bake::io::material::Material {
        name: r.asset.config.material.name.clone(),
        base_color: slot_texture(r, slots.base_color.as_ref(), packed_inputs)?,
        metallic_roughness: slot_texture(r, slots.metallic_roughness.as_ref(), packed_inputs)?,
        normal: slot_texture(r, slots.normal.as_ref(), packed_inputs)?,
        occlusion: slot_texture(r, slots.occlusion.as_ref(), packed_inputs)?,
        emissive: slot_texture(r, slots.emissive.as_ref(), packed_inputs)?,
    })
}

/// The files of one material slot.
fn slot_texture(
    r: &mut Run,
    source: Option<&crate::material::Source>,
    packed_inputs: &[(String, Image)],
) -> Result<Option<kiln_bake::io::material::MaterialTexture>, Error> {
    use crate::material::Source;
    use kiln_bake::io::material::MaterialTexture;
    let dds = r.asset.config.output.container == Container::Dds;
    Ok(match source {
        None => None,
        Some(Source::Map(map)) => report_map(&r.baked.report, map, dds),
        Some(Source::Texture(name)) => {
            let t = r.baked.report.textures.iter().find(|t| &t.name == name);
            let dds_file = t.and_then(|t| t.texture.as_ref()).filter(|_| dds).map(|o| o.file.clone());
            t.map(|_| MaterialTexture { png: r.file_name(name, "png"), dds: dds_file })
        }
        Some(Source::PackedOrm { roughness, metallic }) => {
            let find = |n: &Option<String>| {
                n.as_ref().and_then(|n| packed_inputs.iter().find(|(k, _)| k == n)).map(|(_, i)| i)
            };
            let orm = crate::material::pack_orm(find(roughness), find(metallic))
                .map_err(|e| Error::file(&r.asset.file, format!("material.metallic_roughness: {e}")))?;
            let file = r.file_name("orm", "png");
            if !r.baked.files.iter().any(|(f, _)| *f == file) {
                r.baked.files.push((file.clone(), encode_png(&orm, BitDepth::Eight)?));
            }
            Some(MaterialTexture { png: file, dds: None })
        }
    })
}

/// A baked map's PNG and (with `dds`) its DDS file, from the report.
fn report_map(
    report: &AssetReport,
    map: &str,
    dds: bool,
) -> Option<kiln_bake::io::material::MaterialTexture> {
    let m = report.maps.iter().find(|m| m.name == map)?;
    Some(kiln_bake::io::material::MaterialTexture {
        png: m.png.clone()?,
        dds: m.texture.as_ref().filter(|_| dds).map(|t| t.file.clone()),
    })
}

/// The normal baker's options from `[maps.normal]` (its defaults when only `[maps.height]` is
/// set: the height map shares the normal map's rays).
pub fn normal_options(c: &crate::config::resolved::AssetConfig) -> kiln_bake::normal::NormalBakeOptions {
    let mut o =
        kiln_bake::normal::NormalBakeOptions { height_map: c.maps.height.is_some(), ..Default::default() };
    match (&c.maps.normal, &c.maps.height) {
        (Some(n), _) => {
            o.width = n.resolution;
            o.height = n.resolution;
            o.max_front = n.max_front;
            o.max_back = n.max_back;
            o.y_down = n.y_down;
            o.samples_per_texel = n.samples_per_texel;
            o.match_by_name = n.match_by_name;
            o.ignore_backfaces = n.ignore_backfaces;
            o.hit_selection = n.hit;
            o.ray_normals = n.ray_normals;
            o.dilate = n.dilate;
        }
        (None, Some(h)) => {
            o.width = h.resolution;
            o.height = h.resolution;
            o.dilate = crate::config::DEFAULT_DILATE;
        }
        (None, None) => {}
    }
    o
}

/// The normal stage: one `kiln_bake::normal` bake of `high` onto `low` (whose MikkTSpace
/// tangents, generated in the mesh stage, are the ones written with the mesh), giving the
/// normal map (BC5 by default, renormalised chart-aware mips) and/or the height map (BC4 by
/// default, stored as [`kiln_bake::normal::encode_height`]).
fn normal_and_height(r: &mut Run, low: &Mesh, high: &Mesh, cage: Option<&Mesh>) -> Result<(), Error> {
    let c = &r.asset.config;
    let opts = normal_options(c);
    let baked = kiln_bake::normal::bake_normal_map(low, high, cage, &opts).map_err(|e| {
        let key = if c.maps.normal.is_some() { "maps.normal" } else { "maps.height" };
        Error::Input(format!("{}: {key}: {e}", r.asset.file.display()))
    })?;
    let s = &baked.stats;
    let window = baked.height_window();
    let describe = |report: &mut MapReport| {
        report.miss_percent = Some(s.miss_percent);
        report.rays = Some(s.samples as u64);
        report.max_front = Some(s.max_front as f64);
        report.max_back = Some(s.max_back as f64);
    };
    if s.degenerate_frames > 0 {
        r.warn(format!("normal map: {} samples had a degenerate tangent frame", s.degenerate_frames));
    }
    if let Some(n) = &c.maps.normal {
        let mut report = r.map_report("normal", &baked.normal, &baked.coverage, s.bake_seconds)?;
        describe(&mut report);
        report.texture = Some(r.encode("normal", &baked.normal, &n.encode, Some(&baked.coverage), true)?);
        r.baked.report.maps.push(report);
    }
    if let (Some(h), Some(image)) = (&c.maps.height, baked.encoded_height()) {
        // The same rays as the normal map: the bake time is that one bake's.
        let mut report = r.map_report("height", &image, &baked.coverage, s.bake_seconds)?;
        describe(&mut report);
        report.height_window = Some(window as f64);
        report.texture = Some(r.encode("height", &image, &h.encode, Some(&baked.coverage), false)?);
        r.baked.report.maps.push(report);
    }
    Ok(())
}

fn encode_options(enc: &Encode) -> EncodeOptions {
    EncodeOptions { quality: enc.quality, alpha_cutoff: None }
}

/// Mean angle between the decoded and the source normal map (a two-channel map's z rebuilt).
fn angular_error(decoded: &Image, source: &Image) -> Option<f64> {
    metrics::mean_angular_error(&metrics::normal_map_rgb(decoded), &metrics::normal_map_rgb(source))
}

fn space_name(s: kiln_bake::ColorSpace) -> &'static str {
    match s {
        kiln_bake::ColorSpace::Srgb => "srgb",
        kiln_bake::ColorSpace::Linear => "linear",
    }
}

/// Generates the atlas (kiln-atlas) and returns the low mesh with its UVs, vertices copied per
/// atlas vertex (tangents dropped: they belonged to the old UVs and are regenerated).
fn atlas(r: &mut Run, low: &Mesh) -> Result<Mesh, Error> {
    let c = &r.asset.config;
    let options = kiln_atlas::AtlasOptions {
        resolution: c.atlas.resolution,
        padding: c.atlas.padding,
        texels_per_unit: c.atlas.texels_per_unit.map(f64::from),
        block_align: c.atlas.block_align,
        ..kiln_atlas::AtlasOptions::default()
    };
    let atlas = crate::uv_atlas::generate(low, &options)
        .map_err(|e| Error::Input(format!("{}: atlas: {e}", r.asset.path(&c.inputs.low).display())))?;
    let (mesh, _) = crate::uv_atlas::apply(low, &atlas, crate::uv_atlas::UvSet::Replace);
    let size = c.atlas.resolution;
    let png = encode_png8(&crate::uv_atlas::preview(&atlas, size))?;
    let file = r.file_name("atlas", "png");
    r.baked.pictures.insert(
        0,
        Picture {
            group: "atlas".into(),
            caption: format!("layout · {size}×{size} · {} charts", atlas.stats.charts),
            png: png.clone(),
        },
    );
    r.baked.files.push((file.clone(), png));
    let s = &atlas.stats;
    r.baked.report.atlas = Some(AtlasReport {
        generated: true,
        resolution: size,
        padding: c.atlas.padding,
        charts: Some(s.charts as u64),
        utilization: Some(s.utilization),
        stretch_l2: Some(s.stretch.l2),
        stretch_linf: Some(s.stretch.linf),
        seam_ratio: Some(s.seam_ratio),
        vertices: Some(s.output_vertices as u64),
        vertex_ratio: Some(s.output_vertices as f64 / s.input_vertices.max(1) as f64),
        overlaps: Some(s.overlapping_pairs as u64),
        // Measured on the packed UVs at the atlas resolution (conservative chart-id bitmap),
        // not taken from the setting.
        min_padding: Some(kiln_atlas::padding::measure(&atlas).min_texels),
        preview: Some(file),
    });
    Ok(mesh)
}

/// The signed volume of `mesh` when it is closed, consistently wound and inside out (negative).
fn inside_out_volume(mesh: &Mesh) -> Option<f64> {
    let t = kiln_bake::weld::survey(mesh);
    let closed = t.boundary_edges == 0 && t.non_manifold_edges == 0 && t.inconsistent_winding_edges == 0;
    let volume = mesh.signed_volume();
    (closed && t.triangles > 0 && volume < 0.0).then_some(volume)
}

/// The warning when a BC1 encode drops alpha: the share of texels that are not opaque.
fn bc1_alpha_warning(
    name: &str,
    format: kiln_bake::texture::TextureFormat,
    translucent: usize,
    texels: usize,
) -> Option<String> {
    (format == kiln_bake::texture::TextureFormat::Bc1 && translucent > 0).then(|| {
        format!(
            "{name}: BC1 stores no alpha, and {:.1}% of its texels are not opaque; use bc3 or bc7 to keep it",
            100.0 * translucent as f64 / texels.max(1) as f64
        )
    })
}

/// Encodes the output mesh (glb with its tangents and material, or OBJ).
fn encode_mesh(
    name: &str,
    mesh: &Mesh,
    material: Option<kiln_bake::io::material::Material>,
) -> Result<Vec<u8>, Error> {
    if name.ends_with(".obj") {
        mesh.validate().map_err(|m| Error::Input(format!("{name}: {m}")))?;
        let mut bytes = Vec::new();
        kiln_bake::io::obj::write_obj(&mut bytes, mesh, None)
            .map_err(|e| Error::Input(format!("{name}: {e}")))?;
        Ok(bytes)
    } else {
        Ok(kiln_bake::io::gltf::encode_glb(mesh, &MeshExtras { material, ..MeshExtras::default() })?)
    }
}
