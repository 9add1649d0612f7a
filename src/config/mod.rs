//! Per-asset bake configs: finding them, reading them with line/column errors, layering folder
//! defaults under them, and resolving every default.
//!
//! An asset is a `<name>.bake.toml`. Its folder and every parent folder up to the repository root
//! (a folder holding `.git`) or a `kiln.toml` with `root = true` may hold a `kiln.toml` with
//! defaults; nearer files override farther ones, the asset file overrides them all, tables merge
//! key by key and arrays are replaced whole. A relative path is relative to the folder of the file
//! that names it. See `schema` for the keys and README.md for a full example.

pub mod confine;
pub mod diagnostics;
pub mod resolved;
pub mod schema;

use crate::error::Error;
use kiln_bake::mip::MipOptions;
use resolved::*;
use schema::{AoSource, Layer, MeshFormat, Quality, Role, TextureFormat, SCHEMA_VERSION};
use std::path::{Component, Path, PathBuf};

/// The suffix that marks an asset config.
pub const ASSET_SUFFIX: &str = ".bake.toml";
/// The name of folder-default files.
pub const DEFAULTS_FILE: &str = "kiln.toml";
/// Default dilation of baked maps into the padding, texels.
pub const DEFAULT_DILATE: u32 = 8;

/// One asset, loaded and resolved.
#[derive(Debug, Clone)]
pub struct Asset {
    /// The `*.bake.toml` file.
    pub file: PathBuf,
    /// Its folder (as given, possibly relative to the working directory).
    pub dir: PathBuf,
    /// The `kiln.toml` files applied, farthest first.
    pub defaults: Vec<PathBuf>,
    /// The resolved settings.
    pub config: AssetConfig,
    /// The folder every path of the config must resolve inside (canonical): `--confine`, or the
    /// folder of a `kiln.toml` with `root = true` and `confine = true` ([`confine`]).
    pub confine: Option<PathBuf>,
}

impl Asset {
    /// A path of the config (relative to the asset folder, or absolute) as a usable path.
    pub fn path(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            normalize(&self.dir.join(p))
        }
    }

    /// The asset's output folder: `<output.dir>/<name>`, or `<out>/<name>` when `--out` is given.
    pub fn out_dir(&self, out: Option<&Path>) -> PathBuf {
        match out {
            Some(o) => o.join(&self.config.name),
            None => self.path(&self.config.output.dir).join(&self.config.name),
        }
    }

    /// How the files its meshes refer to are read: inside the confining folder when there is
    /// one, else inside each mesh's own folder.
    pub fn read_policy(&self) -> kiln_bake::io::input::ReadPolicy {
        match &self.confine {
            Some(root) => kiln_bake::io::input::ReadPolicy::within(root),
            None => kiln_bake::io::input::ReadPolicy::default(),
        }
    }

    /// Every input file the bake reads, in a fixed order (low, high, occluders, textures).
    pub fn input_files(&self) -> Vec<PathBuf> {
        let c = &self.config;
        let mut files = vec![self.path(&c.inputs.low)];
        files.extend(c.inputs.high.iter().map(|p| self.path(p)));
        files.extend(c.inputs.cage.iter().map(|p| self.path(p)));
        files.extend(c.inputs.occluders.iter().map(|p| self.path(p)));
        files.extend(c.textures.iter().map(|t| self.path(&t.file)));
        files
    }
}

/// Expands the command-line arguments into asset files: a file is taken as is, a folder is
/// searched recursively for `*.bake.toml` (hidden folders skipped), sorted, without duplicates.
pub fn find_assets(args: &[PathBuf]) -> Result<Vec<PathBuf>, Error> {
    let mut found = Vec::new();
    for arg in args {
        let meta = std::fs::metadata(arg).map_err(|e| Error::file(arg, e))?;
        if meta.is_dir() {
            let before = found.len();
            walk(arg, &mut found)?;
            if found.len() == before {
                return Err(Error::file(arg, format!("no *{ASSET_SUFFIX} file in this folder")));
            }
        } else if !meta.is_file()
            || arg.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(ASSET_SUFFIX))
        {
            found.push(arg.clone());
        } else {
            return Err(Error::file(
                arg,
                format!("not an asset config: asset configs are named *{ASSET_SUFFIX} (kiln.toml holds a folder's defaults)"),
            ));
        }
    }
    let mut seen = std::collections::HashSet::new();
    found.retain(|p| seen.insert(std::fs::canonicalize(p).unwrap_or_else(|_| p.clone())));
    Ok(found)
}

fn walk(dir: &Path, found: &mut Vec<PathBuf>) -> Result<(), Error> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| Error::file(dir, e))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with('.') {
            continue;
        }
        if path.is_dir() {
            walk(&path, found)?;
        } else if name.ends_with(ASSET_SUFFIX) {
            found.push(path);
        }
    }
    Ok(())
}

/// Reads, layers and resolves one asset config. `gate_overrides` are `--gate NAME=VALUE`
/// arguments applied over the file's `[gates]`.
pub fn load_asset(file: &Path, gate_overrides: &[String]) -> Result<Asset, Error> {
    let dir = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let own = read_layer(file)?;
    for (key, present) in [("root", own.root.is_some()), ("confine", own.confine.is_some())] {
        if present {
            return Err(Error::file(file, format!("`{key}` belongs in a kiln.toml, not in an asset config")));
        }
    }
    let mut confine = None;
    // Folder defaults, nearest first while searching, applied farthest first.
    let mut defaults = Vec::new();
    let abs = std::fs::canonicalize(&dir).map_err(|e| Error::file(&dir, e))?;
    let mut up = PathBuf::new();
    let mut here = Some(abs.as_path());
    while let Some(d) = here {
        let candidate = d.join(DEFAULTS_FILE);
        if candidate.is_file() {
            let shown = normalize(&dir.join(&up).join(DEFAULTS_FILE));
            let layer = read_layer(&candidate).map_err(|e| rename_error(e, &candidate, &shown))?;
            for (key, present) in [("name", layer.name.is_some()), ("textures", layer.textures.is_some())] {
                if present {
                    return Err(Error::file(&shown, format!("`{key}` belongs in an asset's *.bake.toml")));
                }
            }
            let stop = layer.root == Some(true);
            if layer.confine.is_some() && !stop {
                return Err(Error::file(&shown, "`confine` needs `root = true` in the same kiln.toml"));
            }
            if layer.confine == Some(true) {
                confine = Some(d.to_path_buf());
            }
            defaults.push((shown, rebase(layer, &up)));
            if stop {
                break;
            }
        }
        if d.join(".git").exists() {
            break;
        }
        up.push("..");
        here = d.parent();
    }
    let mut merged = toml::Table::new();
    let mut applied = Vec::new();
    for (shown, layer) in defaults.into_iter().rev() {
        merge_into(&mut merged, to_table(&layer, &shown)?);
        applied.push(shown);
    }
    merge_into(&mut merged, to_table(&own, file)?);
    let mut layer: Layer = toml::Value::Table(merged)
        .try_into()
        .map_err(|e: toml::de::Error| Error::file(file, format!("merging defaults: {}", e.message())))?;
    for spec in gate_overrides {
        apply_gate(&mut layer, spec)?;
    }
    let config = resolve(layer, file)?;
    Ok(Asset { file: file.to_path_buf(), dir, defaults: applied, config, confine })
}

fn rename_error(e: Error, from: &Path, to: &Path) -> Error {
    match e {
        Error::Input(m) => {
            Error::Input(m.replacen(&from.display().to_string(), &to.display().to_string(), 1))
        }
        other => other,
    }
}

/// Parses one file into a layer; errors carry line, column and key path. A device, FIFO or
/// folder is refused without reading ([`kiln_bake::io::read_file`]).
pub fn read_layer(file: &Path) -> Result<Layer, Error> {
    let bytes = kiln_bake::io::read_file(file)?;
    let text =
        String::from_utf8(bytes).map_err(|_| Error::file(file, "not UTF-8 text (TOML must be UTF-8)"))?;
    parse_layer(file, &text)
}

/// Parses TOML `text` of `file` into a layer.
pub fn parse_layer(file: &Path, text: &str) -> Result<Layer, Error> {
    let layer: Layer =
        toml::from_str(text).map_err(|e| Error::Input(diagnostics::describe(file, text, &e)))?;
    if layer.schema.is_none() {
        return Err(Error::Input(format!(
            "{}:1:1: missing `schema = {SCHEMA_VERSION}` (the version of this file's format)",
            file.display()
        )));
    }
    Ok(layer)
}

fn to_table(layer: &Layer, file: &Path) -> Result<toml::Table, Error> {
    toml::Table::try_from(layer).map_err(|e| Error::file(file, format!("cannot re-serialise: {e}")))
}

/// Deep merge: tables merge key by key, anything else (arrays included) is replaced.
fn merge_into(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_into(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// Applies `--gate section.key=value` (TOML syntax for the value; a bare word is taken as a
/// string) over the layer's gates.
fn apply_gate(layer: &mut Layer, spec: &str) -> Result<(), Error> {
    let bad = |m: String| Error::Input(format!("--gate {spec}: {m}"));
    let (name, value) = spec.split_once('=').ok_or_else(|| bad("expected NAME=VALUE".into()))?;
    let (name, value) = (name.trim(), value.trim());
    if name.is_empty() || !name.contains('.') {
        return Err(bad("NAME is section.key, e.g. atlas.min_utilization".into()));
    }
    let parse = |v: &str| toml::from_str::<schema::GatesLayer>(&format!("{name} = {v}"));
    let gates = match parse(value) {
        Ok(g) => g,
        Err(first) => match parse(&format!("{:?}", value)) {
            Ok(g) => g,
            Err(_) => return Err(bad(first.message().trim().to_string())),
        },
    };
    let mut base =
        toml::Table::try_from(layer.gates.clone().unwrap_or_default()).map_err(|e| bad(e.to_string()))?;
    merge_into(&mut base, toml::Table::try_from(gates).map_err(|e| bad(e.to_string()))?);
    layer.gates = Some(toml::Value::Table(base).try_into().map_err(|e: toml::de::Error| bad(e.to_string()))?);
    Ok(())
}

/// Makes the relative paths of a `kiln.toml` layer relative to the asset folder by prefixing the
/// way up (`../..`) from the asset to it.
fn rebase(mut layer: Layer, up: &Path) -> Layer {
    let fix = |p: &mut PathBuf| {
        if p.is_relative() {
            *p = normalize(&up.join(&*p));
        }
    };
    if let Some(inputs) = layer.inputs.as_mut() {
        inputs.low.as_mut().map(fix);
        inputs.high.as_mut().map(fix);
        inputs.cage.as_mut().map(fix);
        inputs.occluders.iter_mut().flatten().for_each(fix);
    }
    if let Some(output) = layer.output.as_mut() {
        output.dir.as_mut().map(fix);
    }
    if let Some(golden) = layer.gates.as_mut().and_then(|g| g.golden.as_mut()) {
        golden.dir.as_mut().map(fix);
    }
    layer
}

/// Lexical normalisation: drops `.` and folds `name/..` (never touches the file system).
pub fn normalize(p: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir) | Some(Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            _ => out.push(c),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}

/// The colour space a role fixes.
pub fn role_space(role: Role) -> Space {
    match role {
        Role::Albedo | Role::Emissive => Space::Srgb,
        _ => Space::Linear,
    }
}

/// The default compressed format of a role.
pub fn role_format(role: Role) -> TextureFormat {
    match role {
        Role::Albedo | Role::Emissive | Role::Orm => TextureFormat::Bc7,
        Role::Normal => TextureFormat::Bc5,
        Role::Mask | Role::Height | Role::Ao | Role::Roughness | Role::Metallic => TextureFormat::Bc4,
        Role::Hdr => TextureFormat::Bc6h,
    }
}

/// Mip options: the texture's or map's own `mips` table over the global `[mips]` over the
/// library defaults, with `normal_map` from the role.
fn mips_of(global: Option<&schema::MipsLayer>, own: Option<&schema::MipsLayer>, normal: bool) -> MipOptions {
    let base = MipOptions { normal_map: normal, ..MipOptions::default() };
    let mut o = [global, own].into_iter().flatten().fold(base, |o, layer| layer.apply(&o));
    if !normal {
        o.normal_length = false;
    }
    o
}

fn missing(file: &Path, key: &str, hint: &str) -> Error {
    Error::file(file, format!("missing `{key}`{hint}"))
}

/// Applies every default to the merged layer.
fn resolve(layer: Layer, file: &Path) -> Result<AssetConfig, Error> {
    let stem = file.file_name().and_then(|n| n.to_str()).unwrap_or("asset");
    let name =
        layer.name.clone().unwrap_or_else(|| stem.strip_suffix(ASSET_SUFFIX).unwrap_or(stem).to_string());
    if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
        return Err(Error::file(file, format!("`name` = {name:?} cannot name an output folder")));
    }
    let inputs = layer.inputs.clone().unwrap_or_default();
    let low = inputs.low.ok_or_else(|| missing(file, "inputs.low", " (the low-poly mesh)"))?;
    let a = layer.atlas.clone().unwrap_or_default();
    let atlas = Atlas {
        use_existing_uvs: a.use_existing_uvs.unwrap_or(false),
        resolution: a.resolution.unwrap_or(1024),
        padding: a.padding.unwrap_or(4),
        texels_per_unit: a.texels_per_unit,
        block_align: a.block_align.unwrap_or(true),
    };
    let global_mips = layer.mips.as_ref();
    let m = layer.maps.clone().unwrap_or_default();
    let map_res = m.resolution.unwrap_or(atlas.resolution);
    let encode = |format: Option<TextureFormat>,
                  quality: Option<Quality>,
                  mips: Option<&schema::MipsLayer>,
                  default: TextureFormat,
                  normal: bool| Encode {
        color_space: Space::Linear,
        format: format.unwrap_or(default),
        quality: quality.unwrap_or(Quality::Normal),
        mips: mips_of(global_mips, mips, normal),
    };
    let ao_from = |l: &schema::AoLayer| {
        let default = if inputs.high.is_some() { AoSource::High } else { AoSource::Low };
        match l.from.unwrap_or(default) {
            AoSource::High if inputs.high.is_none() => Err(missing(
                file,
                "inputs.high",
                " (`maps.ao.from = \"high\"` traces AO from the high-poly mesh)",
            )),
            from => Ok(from),
        }
    };
    let ao_source = m.ao.as_ref().filter(|l| l.enabled != Some(false)).map(ao_from).transpose()?;
    let ao = m.ao.filter(|l| l.enabled != Some(false)).map(|l| AoMap {
        resolution: l.resolution.unwrap_or(map_res),
        samples: l.samples.unwrap_or(256),
        noise_threshold: l.noise_threshold.unwrap_or(kiln_bake::ao::DEFAULT_NOISE_THRESHOLD),
        terminator_offset: l.terminator_offset.unwrap_or(kiln_bake::ao::DEFAULT_TERMINATOR_OFFSET),
        from: ao_source.unwrap_or_default(),
        max_distance: l.max_distance,
        dilate: l.dilate.unwrap_or(DEFAULT_DILATE),
        encode: encode(l.format, l.quality, l.mips.as_ref(), TextureFormat::Bc4, false),
    });
    let normal = m.normal.filter(|l| l.enabled != Some(false)).map(|l| NormalMap {
        resolution: l.resolution.unwrap_or(map_res),
        max_front: l.max_front,
        max_back: l.max_back,
        y_down: l.y_down.unwrap_or(false),
        samples_per_texel: l.samples_per_texel.unwrap_or(1),
        match_by_name: l.match_by_name.unwrap_or(false),
        ignore_backfaces: l.ignore_backfaces.unwrap_or(false),
        hit: l.hit.unwrap_or_default(),
        ray_normals: l.ray_normals.unwrap_or_default(),
        dilate: l.dilate.unwrap_or(DEFAULT_DILATE),
        encode: encode(l.format, l.quality, l.mips.as_ref(), TextureFormat::Bc5, true),
    });
    let height = m.height.filter(|l| l.enabled != Some(false)).map(|l| HeightMap {
        resolution: normal.as_ref().map_or(map_res, |n| n.resolution),
        encode: encode(l.format, l.quality, l.mips.as_ref(), TextureFormat::Bc4, false),
    });
    if (normal.is_some() || height.is_some()) && inputs.high.is_none() {
        return Err(missing(
            file,
            "inputs.high",
            " (the high-poly mesh the normal and height maps come from)",
        ));
    }
    for (key, map) in [("ao", ao.as_ref().map(|m| &m.encode)), ("normal", normal.as_ref().map(|m| &m.encode))]
    {
        if let Some(e) = map {
            check_format_fits(file, &format!("maps.{key}.format"), e.format, key == "normal")?;
        }
    }
    let mut textures = Vec::new();
    let mut names = std::collections::HashSet::new();
    for (i, t) in layer.textures.clone().unwrap_or_default().into_iter().enumerate() {
        let key = |k: &str| format!("textures[{i}].{k}");
        let tfile = t.file.ok_or_else(|| missing(file, &key("file"), " (the source image)"))?;
        let role = t.role.ok_or_else(|| {
            missing(
                file,
                &key("role"),
                " (albedo, emissive, normal, orm, mask, height, ao, roughness or metallic)",
            )
        })?;
        let tname = t
            .name
            .unwrap_or_else(|| tfile.file_stem().and_then(|s| s.to_str()).unwrap_or("texture").to_string());
        if !names.insert(tname.clone()) || ["ao", "normal", "height"].contains(&tname.as_str()) {
            return Err(Error::file(
                file,
                format!(
                    "`{}` = {tname:?} is already the name of another output; set a unique `name`",
                    key("name")
                ),
            ));
        }
        let format = t.format.unwrap_or(role_format(role));
        check_format_fits(file, &key("format"), format, role == Role::Normal)?;
        textures.push(Texture {
            name: tname,
            file: tfile,
            role,
            encode: Encode {
                color_space: role_space(role),
                format,
                quality: t.quality.unwrap_or(Quality::Normal),
                mips: mips_of(global_mips, t.mips.as_ref(), role == Role::Normal),
            },
        });
    }
    let o = layer.output.clone().unwrap_or_default();
    let naming = o.naming.unwrap_or_else(|| "{name}_{map}".to_string());
    if !naming.contains("{map}") || naming.contains(['/', '\\']) {
        return Err(Error::file(
            file,
            format!("`output.naming` = {naming:?} must contain {{map}} and no '/'"),
        ));
    }
    let output = Output {
        dir: o.dir.unwrap_or_else(|| PathBuf::from("out")),
        naming,
        container: o.container.unwrap_or(schema::Container::Ktx2),
        mesh: o.mesh.unwrap_or(MeshFormat::Glb),
        png: o.png.unwrap_or(true),
        bits: o.bits.unwrap_or(8),
    };
    let mat = layer.material.clone().unwrap_or_default();
    let material = resolved::Material {
        name: mat.name.unwrap_or_else(|| name.clone()),
        base_color: mat.base_color,
        metallic_roughness: mat.metallic_roughness,
        normal: mat.normal,
        occlusion: mat.occlusion,
        emissive: mat.emissive,
    };
    for (key, value) in [
        ("base_color", &material.base_color),
        ("metallic_roughness", &material.metallic_roughness),
        ("normal", &material.normal),
        ("occlusion", &material.occlusion),
        ("emissive", &material.emissive),
    ] {
        let Some(v) = value else { continue };
        let known = v == "none"
            || (v == "ao" && ao.is_some())
            || (v == "normal" && normal.is_some())
            || textures.iter().any(|t| &t.name == v);
        if !known {
            return Err(Error::file(
                file,
                format!("`material.{key}` = {v:?} names no baked map (ao, normal) and no [[textures]] entry; use \"none\" for an empty slot"),
            ));
        }
    }
    let gates = resolve_gates(layer.gates.clone().unwrap_or_default(), file)?;
    Ok(AssetConfig {
        schema: SCHEMA_VERSION,
        name,
        inputs: resolved::Inputs {
            low,
            high: inputs.high,
            occluders: inputs.occluders.unwrap_or_default(),
            cage: inputs.cage,
        },
        atlas,
        maps: Maps { ao, normal, height },
        textures,
        output,
        material,
        gates,
    })
}

/// Applies defaults to `[gates]`.
fn resolve_gates(g: schema::GatesLayer, file: &Path) -> Result<Gates, Error> {
    let (ga, gm, gt) =
        (g.atlas.unwrap_or_default(), g.maps.unwrap_or_default(), g.textures.unwrap_or_default());
    let golden = match g.golden {
        Some(gg) => Some(GoldenGates {
            dir: gg.dir.ok_or_else(|| missing(file, "gates.golden.dir", " (the folder of golden PNGs)"))?,
            min_psnr: gg.min_psnr.unwrap_or(40.0),
            max_angular_error: gg.max_angular_error.unwrap_or(2.0),
        }),
        None => None,
    };
    let gates = Gates {
        atlas: AtlasGates {
            max_overlaps: ga.max_overlaps.unwrap_or(0),
            min_utilization: ga.min_utilization,
            max_stretch: ga.max_stretch,
            min_padding: ga.min_padding,
            max_seam_ratio: ga.max_seam_ratio,
            max_vertex_ratio: ga.max_vertex_ratio,
        },
        maps: MapGates { max_nan: gm.max_nan.unwrap_or(0), max_miss_percent: gm.max_miss_percent },
        textures: TextureGates {
            format: gt.format.unwrap_or(true),
            complete_mips: gt.complete_mips.unwrap_or(true),
            block_compatible: gt.block_compatible.unwrap_or(true),
            min_psnr: gt.min_psnr,
        },
        golden,
    };
    Ok(gates)
}

/// Applies `--gate` overrides to gates already resolved (those recorded in a report).
pub fn override_gates(base: Gates, specs: &[String], file: &Path) -> Result<Gates, Error> {
    let table = toml::Table::try_from(&base).map_err(|e| Error::file(file, e))?;
    let gates: schema::GatesLayer = toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| Error::file(file, format!("recorded gates: {}", e.message())))?;
    let mut layer = Layer { gates: Some(gates), ..Layer::default() };
    for spec in specs {
        apply_gate(&mut layer, spec)?;
    }
    resolve_gates(layer.gates.unwrap_or_default(), file)
}

/// A normal map needs two channels (BC5, or BC1/BC3/BC7 for three); a one-channel format
/// would drop the vector.
fn check_format_fits(file: &Path, key: &str, format: TextureFormat, normal: bool) -> Result<(), Error> {
    if normal && format == TextureFormat::Bc4 {
        return Err(Error::file(
            file,
            format!("`{key}` = bc4 keeps one channel; a normal map needs bc5 (or bc7)"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        match parse_layer(Path::new("a.bake.toml"), text) {
            Err(Error::Input(m)) => m,
            other => panic!("expected an error, got {other:?}"),
        }
    }

    #[test]
    fn typo_is_an_error_with_line_column_and_key() {
        let m = err("schema = 1\n[maps.ao]\nsample = 64\n");
        assert!(m.starts_with("a.bake.toml:3:1: `maps.ao.sample`: unknown field `sample`"), "{m}");
    }

    #[test]
    fn bad_value_is_reported_at_the_value() {
        let m = err("schema = 1\n[maps.ao]\nsamples = 0\n");
        assert!(m.starts_with("a.bake.toml:3:11: `maps.ao.samples`: invalid value 0"), "{m}");
        let m = err("schema = 1\n[[textures]]\nfile = 'a.png'\nrole = 'albedoo'\n");
        assert!(m.starts_with("a.bake.toml:4:8: `textures[0].role`: unknown variant `albedoo`"), "{m}");
    }

    #[test]
    fn schema_version_is_required_and_checked() {
        assert!(err("name = 'x'\n").contains("missing `schema = 1`"));
        assert!(err("schema = 2\n").starts_with("a.bake.toml:1:10: `schema`: invalid value 2"));
    }

    #[test]
    fn ao_is_traced_from_the_high_mesh_when_there_is_one() {
        let resolve_text = |text: &str| {
            resolve(parse_layer(Path::new("a.bake.toml"), text).unwrap(), Path::new("a.bake.toml"))
        };
        let base = "schema = 1\n[inputs]\nlow = 'l.obj'\n";
        let from = |text: &str| resolve_text(text).unwrap().maps.ao.unwrap().from;
        assert_eq!(from(&format!("{base}high = 'h.glb'\n[maps.ao]\n")), AoSource::High);
        assert_eq!(from(&format!("{base}high = 'h.glb'\n[maps.ao]\nfrom = 'low'\n")), AoSource::Low);
        assert_eq!(from(&format!("{base}[maps.ao]\n")), AoSource::Low);
        let Err(Error::Input(m)) = resolve_text(&format!("{base}[maps.ao]\nfrom = 'high'\n")) else {
            panic!("`from = 'high'` without inputs.high must be refused")
        };
        assert!(m.contains("missing `inputs.high`") && m.contains("maps.ao.from"), "{m}");
        let m = err("schema = 1\n[maps.ao]\nterminator_offset = 2.0\n");
        assert!(m.contains("`maps.ao.terminator_offset`: invalid value"), "{m}");
    }

    #[test]
    fn normalize_folds_parent_components() {
        assert_eq!(normalize(Path::new("a/./b/../c")), PathBuf::from("a/c"));
        assert_eq!(normalize(Path::new("../x/../../y")), PathBuf::from("../../y"));
        assert_eq!(normalize(Path::new("a/..")), PathBuf::from("."));
    }

    #[test]
    fn merge_replaces_arrays_and_merges_tables() {
        let mut a: toml::Table = toml::from_str("[x]\na = 1\nb = [1, 2]\n").unwrap();
        merge_into(&mut a, toml::from_str("[x]\nb = [3]\nc = 2\n").unwrap());
        assert_eq!(
            a.to_string(),
            toml::from_str::<toml::Table>("[x]\na = 1\nb = [3]\nc = 2\n").unwrap().to_string()
        );
    }
}
