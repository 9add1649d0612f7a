//! One asset's bake, in memory: load → atlas → bakes → dilate → mips → compress, producing the
//! output files' bytes, the report and the pictures of `report.html`. Writing is the caller's
//! (`cmd::bake`), so nothing touches the output folder until everything has been computed.
//!
//! Every stage is a call into the library crates (`kiln_atlas`, `kiln_bake`); this module only
//! maps config keys onto their option structs and collects figures.

use crate::asset_report::*;
use crate::config::resolved::Encode;
use crate::config::schema::Container;
use crate::config::Asset;
use crate::error::CliError;
use crate::html::Picture;
use indicatif::ProgressBar;
use kiln_bake::bc::EncodeOptions;
use kiln_bake::io::image::{encode_png, BitDepth, Pixels};
use kiln_bake::io::mesh::{load_mesh, MeshExtras};
use kiln_bake::mesh::Mesh;
use kiln_bake::texture::TextureFormat;
use kiln_bake::{Image, Image8};
use std::path::Path;
use std::time::Instant;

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
    bar: &'a ProgressBar,
    baked: Baked,
}

impl Run<'_> {
    /// Times `f` as stage `name` and advances the progress bar.
    fn stage<T>(
        &mut self,
        name: &str,
        f: impl FnOnce(&mut Self) -> Result<T, CliError>,
    ) -> Result<T, CliError> {
        self.bar.set_message(name.to_string());
        let t = Instant::now();
        let out = f(self)?;
        self.baked
            .report
            .stages
            .push(StageTime { stage: name.to_string(), seconds: t.elapsed().as_secs_f64() });
        self.bar.inc(1);
        Ok(out)
    }

    fn file_name(&self, map: &str, ext: &str) -> String {
        let c = &self.asset.config;
        format!("{}.{ext}", c.output.naming.replace("{name}", &c.name).replace("{map}", map))
    }

    /// Mips → compress → container bytes for one map or texture; adds the file, a picture per
    /// level and returns the figures. `coverage` (channel 0 ≥ 0.5 inside a chart) turns on the
    /// atlas-aware re-dilation of every level.
    fn encode(
        &mut self,
        name: &str,
        image: &Image,
        enc: &Encode,
        coverage: Option<&Image>,
        normal: bool,
    ) -> Result<TextureOutput, CliError> {
        let t = Instant::now();
        let chain = kiln_bake::mip::generate_mips(image, &enc.mips, coverage)
            .map_err(|e| CliError::Usage(format!("{}: {name}: mips: {e}", self.asset.file.display())))?;
        let mips_seconds = t.elapsed().as_secs_f64();
        self.encode_levels(name, &chain.levels, mips_seconds, enc, normal)
    }

    /// [`Run::encode`] of a texture read as 8-bit codes: the 8-bit mip chain (the float chain's
    /// bytes, see `kiln_bake::mip::generate_mips8`), its levels then handed on as float images.
    fn encode8(
        &mut self,
        name: &str,
        image: Image8,
        enc: &Encode,
        normal: bool,
    ) -> Result<TextureOutput, CliError> {
        let t = Instant::now();
        let chain = kiln_bake::mip::generate_mips8(image, &enc.mips, None)
            .map_err(|e| CliError::Usage(format!("{}: {name}: mips: {e}", self.asset.file.display())))?;
        let levels: Vec<Image> = chain.levels.iter().map(Image8::to_float).collect();
        let mips_seconds = t.elapsed().as_secs_f64();
        self.encode_levels(name, &levels, mips_seconds, enc, normal)
    }

    /// Compress → container bytes for a finished chain (`levels[0]` the full size).
    fn encode_levels(
        &mut self,
        name: &str,
        levels: &[Image],
        mips_seconds: f64,
        enc: &Encode,
        normal: bool,
    ) -> Result<TextureOutput, CliError> {
        let format = enc.format;
        let opts = EncodeOptions { quality: enc.quality, alpha_cutoff: None };
        let t = Instant::now();
        let tex = kiln_bake::bc::compress(levels, format, opts)
            .map_err(|e| CliError::Usage(format!("{}: {name}: compress: {e}", self.asset.file.display())))?;
        let encode_seconds = t.elapsed().as_secs_f64();
        let (ext, bytes) = match self.asset.config.output.container {
            Container::Ktx2 => ("ktx2", kiln_bake::io::ktx2::encode_ktx2(&tex)?),
            Container::Dds => ("dds", kiln_bake::io::dds::encode_dds(&tex)?),
        };
        let file = self.file_name(name, ext);
        let decoded0 = tex.level_image(0)?;
        // PSNR over the channels the format stores (for a normal map too: what `textures.min_psnr`
        // gates), and for a normal map also the mean angle between decoded and source vectors.
        let psnr_db = channel_psnr(&decoded0, &levels[0], enc.format);
        let angular_error_deg = if normal {
            crate::gates::mean_angular_error(&normal_rgb(&decoded0), &normal_rgb(&levels[0]))
        } else {
            None
        };
        for i in 0..tex.levels.len() {
            let level = if i == 0 { decoded0.clone() } else { tex.level_image(i)? };
            let shown = if normal { normal_rgb(&level) } else { level };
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
    ) -> Result<MapReport, CliError> {
        let c = &self.asset.config;
        let nan_texels = image.data.iter().filter(|v| !v.is_finite()).count() as u64;
        let covered = baked.iter().filter(|b| **b).count();
        let mut png = None;
        if c.output.png {
            let depth = if c.output.bits == 16 { BitDepth::Sixteen } else { BitDepth::Eight };
            let file = self.file_name(name, "png");
            let shown = if name == "normal" { normal_rgb(image) } else { image.clone() };
            self.baked.files.push((file.clone(), encode_png(&shown, depth)?));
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

    fn load(&mut self, path: &Path, what: &str) -> Result<Mesh, CliError> {
        let full = self.asset.path(path);
        let loaded = load_mesh(&full)?;
        for w in loaded.warnings {
            self.warn(format!("{what} {}: {w}", full.display()));
        }
        Ok(loaded.mesh)
    }
}

/// Bakes one asset in memory.
pub fn bake(asset: &Asset, bar: &ProgressBar) -> Result<Baked, CliError> {
    let c = &asset.config;
    let report = AssetReport {
        kiln_version: env!("CARGO_PKG_VERSION").to_string(),
        asset: c.name.clone(),
        config: asset.file.display().to_string(),
        ..AssetReport::default()
    };
    let mut run = Run { asset, bar, baked: Baked { files: Vec::new(), report, pictures: Vec::new() } };

    let (mut low, high, cage, occluders) = run.stage("load", |r| {
        let low = r.load(&c.inputs.low, "low mesh")?;
        let high = c.inputs.high.as_ref().map(|p| r.load(p, "high mesh")).transpose()?;
        let cage = c.inputs.cage.as_ref().map(|p| r.load(p, "cage")).transpose()?;
        let occluders =
            c.inputs.occluders.iter().map(|p| r.load(p, "occluder")).collect::<Result<Vec<_>, _>>()?;
        Ok((low, high, cage, occluders))
    })?;
    if let Some(cage) = &cage {
        // The atlas keeps the faces and their corner order, so the cage matches the low mesh
        // triangle for triangle before and after it.
        if cage.indices.len() != low.indices.len() {
            return Err(CliError::file(
                &asset.file,
                format!(
                    "`inputs.cage` has {} triangles but `inputs.low` has {}: a cage is the low mesh pushed outward",
                    cage.indices.len(),
                    low.indices.len()
                ),
            ));
        }
    }

    if c.atlas.use_existing_uvs {
        if low.uvs.is_none() {
            return Err(CliError::file(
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
        let bytes = encode_mesh(&name, &low)?;
        r.baked.report.mesh = Some(MeshReport {
            file: name.clone(),
            vertices: low.positions.len() as u64,
            triangles: low.indices.len() as u64,
        });
        r.baked.files.push((name, bytes));
        Ok(())
    })?;
    if let Some(ao) = &c.maps.ao {
        run.stage("ao", |r| {
            let settings = kiln_bake::ao::AoSettings {
                samples: ao.samples,
                max_distance: ao.max_distance,
                dilate: ao.dilate,
                noise_threshold: ao.noise_threshold,
            };
            let occ: Vec<&Mesh> = occluders.iter().collect();
            let res = ao.resolution;
            let baked = kiln_bake::ao::bake_ao_map(&low, &occ, res, res, &settings, &|_| {})
                .map_err(|e| CliError::Usage(format!("{}: maps.ao: {e}", asset.file.display())))?;
            let coverage = mask_image(&baked.baked, res, res);
            let mut report = r.map_report("ao", &baked.image, &baked.baked, baked.timings.bake_seconds())?;
            report.rays = Some(baked.rays);
            report.texture = Some(r.encode("ao", &baked.image, &ao.encode, Some(&coverage), false)?);
            r.baked.report.maps.push(report);
            Ok(())
        })?;
    }
    if c.maps.normal.is_some() || c.maps.height.is_some() {
        // `resolve` refuses normal/height maps without `inputs.high`; checked again here so a
        // config built some other way still fails with the file and the field.
        let Some(high) = high.as_ref() else {
            return Err(CliError::file(
                &asset.file,
                "missing `inputs.high` (the high-poly mesh the normal and height maps come from)",
            ));
        };
        run.stage("normal", |r| normal_and_height(r, &low, high, cage.as_ref()))?;
    }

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
    Ok(run.baked)
}

/// The normal baker's options from `[maps.normal]` (its defaults when only `[maps.height]` is
/// set: the height map shares the normal map's rays).
fn normal_options(c: &crate::config::resolved::AssetConfig) -> kiln_bake::normal::NormalBakeOptions {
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
/// default, stored as `0.5 + 0.5 * h / window`).
fn normal_and_height(r: &mut Run, low: &Mesh, high: &Mesh, cage: Option<&Mesh>) -> Result<(), CliError> {
    let c = &r.asset.config;
    let opts = normal_options(c);
    let baked = kiln_bake::normal::bake_normal_map(low, high, cage, &opts).map_err(|e| {
        let key = if c.maps.normal.is_some() { "maps.normal" } else { "maps.height" };
        CliError::Usage(format!("{}: {key}: {e}", r.asset.file.display()))
    })?;
    let s = &baked.stats;
    let coverage = mask_image(&baked.coverage, opts.width, opts.height);
    let window = s.max_front.max(s.max_back);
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
        report.texture = Some(r.encode("normal", &baked.normal, &n.encode, Some(&coverage), true)?);
        r.baked.report.maps.push(report);
    }
    if let (Some(h), Some(distances)) = (&c.maps.height, &baked.height) {
        let mut image = distances.clone();
        for v in &mut image.data {
            *v = (0.5 + 0.5 * *v / window).clamp(0.0, 1.0);
        }
        // The same rays as the normal map: the bake time is that one bake's.
        let mut report = r.map_report("height", &image, &baked.coverage, s.bake_seconds)?;
        describe(&mut report);
        report.height_window = Some(window as f64);
        report.texture = Some(r.encode("height", &image, &h.encode, Some(&coverage), false)?);
        r.baked.report.maps.push(report);
    }
    Ok(())
}

/// A chart mask as a one-channel image (1 inside a chart), what the mip chain re-dilates by.
fn mask_image(baked: &[bool], width: u32, height: u32) -> Image {
    let data = baked.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
    Image { width, height, channels: 1, color_space: kiln_bake::ColorSpace::Linear, data }
}

/// One texel as RGBA the way the encoder sees it (gray → RGB, missing alpha → 1).
fn rgba_of(p: &[f32]) -> [f32; 4] {
    match p.len() {
        1 => [p[0], p[0], p[0], 1.0],
        2 => [p[0], p[0], p[0], p[1]],
        3 => [p[0], p[1], p[2], 1.0],
        _ => [p[0], p[1], p[2], p[3]],
    }
}

/// An image's texels as RGBA (see [`rgba_of`]).
fn rgba(img: &Image) -> Vec<[f32; 4]> {
    img.data.chunks_exact(img.channels as usize).map(rgba_of).collect()
}

/// PSNR in dB of a decoded level against its source over the channels the format stores
/// (BC4: R; BC5: R, G; BC1: RGB; BC3/BC7: RGB, plus A when the source has alpha), in the
/// images' own encoding (sRGB values for sRGB textures).
fn channel_psnr(decoded: &Image, source: &Image, format: TextureFormat) -> Option<f64> {
    let channels: &[usize] = match format {
        TextureFormat::Bc4 => &[0],
        TextureFormat::Bc5 => &[0, 1],
        TextureFormat::Bc1 => &[0, 1, 2],
        _ if source.has_alpha() => &[0, 1, 2, 3],
        _ => &[0, 1, 2],
    };
    // Sources are compared as the encoder sees them (gray → RGB, no alpha → 1); decoders give
    // BC4 as one channel (R) and BC5 as two (R, G), the others as RGBA.
    let b = rgba(source);
    let dc = decoded.channels as usize;
    if decoded.data.len() != b.len() * dc {
        return None;
    }
    let mut sum = 0.0f64;
    for (i, src) in b.iter().enumerate() {
        let d = &decoded.data[i * dc..(i + 1) * dc];
        for &c in channels {
            let x = if dc >= 3 { rgba_of(d)[c] } else { d[c] };
            sum += ((x - src[c]) as f64).powi(2);
        }
    }
    let mse = sum / (b.len() * channels.len()).max(1) as f64;
    Some(if mse == 0.0 { f64::INFINITY } else { 10.0 * (1.0 / mse).log10() })
}

/// A normal map as 3-channel RGB: a 2-channel (BC5) map gets z = √(1 − x² − y²) rebuilt.
fn normal_rgb(img: &Image) -> Image {
    let c = img.channels as usize;
    let mut data = Vec::with_capacity(img.data.len() / c * 3);
    for p in img.data.chunks_exact(c) {
        if c >= 3 {
            data.extend_from_slice(&p[..3]);
        } else {
            let (x, y) = (p[0] * 2.0 - 1.0, p.get(1).copied().unwrap_or(0.5) * 2.0 - 1.0);
            let z = (1.0 - x * x - y * y).max(0.0).sqrt();
            data.extend_from_slice(&[p[0], p.get(1).copied().unwrap_or(0.5), z * 0.5 + 0.5]);
        }
    }
    Image { width: img.width, height: img.height, channels: 3, color_space: img.color_space, data }
}

fn space_name(s: kiln_bake::ColorSpace) -> &'static str {
    match s {
        kiln_bake::ColorSpace::Srgb => "srgb",
        kiln_bake::ColorSpace::Linear => "linear",
    }
}

/// Generates the atlas (kiln-atlas) and returns the low mesh with its UVs, vertices copied per
/// atlas vertex (tangents dropped: they belonged to the old UVs and are regenerated).
fn atlas(r: &mut Run, low: &Mesh) -> Result<Mesh, CliError> {
    let c = &r.asset.config;
    let positions: Vec<[f32; 3]> = low.positions.iter().map(|p| p.to_array()).collect();
    let normals: Option<Vec<[f32; 3]>> =
        low.normals.as_ref().map(|n| n.iter().map(|v| v.to_array()).collect());
    let uvs: Option<Vec<[f32; 2]>> = low.uvs.as_ref().map(|n| n.iter().map(|v| v.to_array()).collect());
    let input = kiln_atlas::AtlasInput {
        positions: &positions,
        indices: &low.indices,
        normals: normals.as_deref(),
        uvs: uvs.as_deref(),
    };
    let options = kiln_atlas::AtlasOptions {
        resolution: c.atlas.resolution,
        padding: c.atlas.padding,
        texels_per_unit: c.atlas.texels_per_unit.map(f64::from),
        block_align: c.atlas.block_align,
        ..kiln_atlas::AtlasOptions::default()
    };
    let atlas = kiln_atlas::generate(&input, &options)
        .map_err(|e| CliError::Usage(format!("{}: atlas: {e}", r.asset.path(&c.inputs.low).display())))?;
    let pick = |v: &Vec<glam::Vec3>| atlas.vertices.iter().map(|a| v[a.xref as usize]).collect::<Vec<_>>();
    let mesh = Mesh {
        positions: pick(&low.positions),
        normals: low.normals.as_ref().map(pick),
        uvs: Some(atlas.vertices.iter().map(|a| glam::Vec2::from_array(a.uv)).collect()),
        tangents: None,
        indices: atlas.indices.clone(),
        ranges: low.ranges.clone(),
    };
    let size = c.atlas.resolution;
    let pixels = kiln_atlas::preview::render(&atlas, size);
    let mut image = Image::new(size, size, 3, kiln_bake::ColorSpace::Srgb, 0.0);
    for (d, &p) in image.data.iter_mut().zip(&pixels) {
        *d = p as f32 / 255.0;
    }
    let png = encode_png(&image, BitDepth::Eight)?;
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
        overlaps: Some(s.overlapping_pairs as u64),
        // Measured on the packed UVs at the atlas resolution (conservative chart-id bitmap),
        // not taken from the setting.
        min_padding: Some(kiln_atlas::padding::measure(&atlas).min_texels),
        preview: Some(file),
    });
    Ok(mesh)
}

/// Encodes the output mesh (glb with its tangents, or OBJ).
fn encode_mesh(name: &str, mesh: &Mesh) -> Result<Vec<u8>, CliError> {
    if name.ends_with(".obj") {
        mesh.validate().map_err(|m| CliError::Usage(format!("{name}: {m}")))?;
        let mut bytes = Vec::new();
        kiln_bake::io::obj::write_obj(&mut bytes, mesh, None)
            .map_err(|e| CliError::Usage(format!("{name}: {e}")))?;
        Ok(bytes)
    } else {
        Ok(kiln_bake::io::gltf::encode_glb(mesh, &MeshExtras::default())?)
    }
}
