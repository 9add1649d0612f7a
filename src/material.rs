//! Which baked map or texture fills which slot of the glb's glTF material (`[material]` and the
//! role defaults), and the ORM image packed from separate roughness and metallic textures.
//!
//! The pipeline asks [`slots`] before it bakes, so it knows which textures need a PNG beside
//! their GPU container, and fills in the file names as the maps and textures are written.

use crate::config::resolved::AssetConfig;
use crate::config::schema::Role;
use kiln_bake::{ColorSpace, Image};

/// What fills a material slot.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// A baked map: `ao` or `normal`.
    Map(&'static str),
    /// A `[[textures]]` entry, by name.
    Texture(String),
    /// Roughness (G) and metallic (B) textures packed into one ORM image (R = 1).
    PackedOrm { roughness: Option<String>, metallic: Option<String> },
}

/// The source of every slot of the material, `None` for an empty slot.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Slots {
    /// `baseColorTexture`.
    pub base_color: Option<Source>,
    /// `metallicRoughnessTexture`.
    pub metallic_roughness: Option<Source>,
    /// `normalTexture`.
    pub normal: Option<Source>,
    /// `occlusionTexture`.
    pub occlusion: Option<Source>,
    /// `emissiveTexture`.
    pub emissive: Option<Source>,
}

impl Slots {
    /// Every slot's source.
    pub fn all(&self) -> [Option<&Source>; 5] {
        [
            self.base_color.as_ref(),
            self.metallic_roughness.as_ref(),
            self.normal.as_ref(),
            self.occlusion.as_ref(),
            self.emissive.as_ref(),
        ]
    }

    /// True when texture `name` fills a slot itself (so it needs a PNG).
    pub fn uses_texture(&self, name: &str) -> bool {
        self.all().into_iter().flatten().any(|s| matches!(s, Source::Texture(t) if t == name))
    }

    /// True when map `name` fills a slot.
    pub fn uses_map_named(&self, name: &str) -> bool {
        self.all().into_iter().flatten().any(|s| matches!(s, Source::Map(m) if *m == name))
    }

    /// True when texture `name` is packed into the ORM image.
    pub fn packs(&self, name: &str) -> bool {
        self.all().into_iter().flatten().any(|s| match s {
            Source::PackedOrm { roughness, metallic } => {
                roughness.as_deref() == Some(name) || metallic.as_deref() == Some(name)
            }
            _ => false,
        })
    }
}

/// The slots of `c`'s material: `[material]`'s names where given (`"none"` empties a slot), the
/// role defaults otherwise.
pub fn slots(c: &AssetConfig) -> Slots {
    let first =
        |role: Role| c.textures.iter().find(|t| t.role == role).map(|t| Source::Texture(t.name.clone()));
    let named = |name: &str| -> Option<Source> {
        match name {
            "none" => None,
            "ao" if c.maps.ao.is_some() => Some(Source::Map("ao")),
            "normal" if c.maps.normal.is_some() => Some(Source::Map("normal")),
            other => Some(Source::Texture(other.to_string())),
        }
    };
    let pick = |configured: &Option<String>, default: Option<Source>| match configured {
        Some(name) => named(name),
        None => default,
    };
    let packed = {
        let roughness = c.textures.iter().find(|t| t.role == Role::Roughness).map(|t| t.name.clone());
        let metallic = c.textures.iter().find(|t| t.role == Role::Metallic).map(|t| t.name.clone());
        (roughness.is_some() || metallic.is_some()).then_some(Source::PackedOrm { roughness, metallic })
    };
    let orm = first(Role::Orm);
    let m = &c.material;
    Slots {
        base_color: pick(&m.base_color, first(Role::Albedo)),
        metallic_roughness: pick(&m.metallic_roughness, orm.clone().or(packed)),
        normal: pick(
            &m.normal,
            c.maps.normal.as_ref().map(|_| Source::Map("normal")).or_else(|| first(Role::Normal)),
        ),
        occlusion: pick(
            &m.occlusion,
            c.maps.ao.as_ref().map(|_| Source::Map("ao")).or_else(|| first(Role::Ao)).or(orm),
        ),
        emissive: pick(&m.emissive, first(Role::Emissive)),
    }
}

/// Packs roughness (G) and metallic (B) into a linear RGB ORM image with R = 1 (the occlusion
/// slot has its own map); a missing input takes glTF's neutral value (roughness 1, metallic 0).
/// Inputs are read from their first channel and must have the same size.
pub fn pack_orm(roughness: Option<&Image>, metallic: Option<&Image>) -> Result<Image, String> {
    let size = match (roughness, metallic) {
        (Some(r), Some(m)) if (r.width, r.height) != (m.width, m.height) => {
            return Err(format!(
                "the roughness texture is {}×{} but the metallic one is {}×{}; they are packed into one ORM image",
                r.width, r.height, m.width, m.height
            ))
        }
        (Some(i), _) | (None, Some(i)) => (i.width, i.height),
        (None, None) => return Err("no roughness or metallic texture to pack".into()),
    };
    let mut orm = Image::new(size.0, size.1, 3, ColorSpace::Linear, 1.0);
    for y in 0..size.1 {
        for x in 0..size.0 {
            let g = roughness.map_or(1.0, |r| r.texel(x, y)[0]);
            let b = metallic.map_or(0.0, |m| m.texel(x, y)[0]);
            let t = orm.texel_mut(x, y);
            t[1] = g;
            t[2] = b;
        }
    }
    Ok(orm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orm_packing_puts_roughness_in_g_and_metallic_in_b() {
        let mut r = Image::new(2, 1, 1, ColorSpace::Linear, 0.25);
        r.texel_mut(1, 0)[0] = 0.75;
        let m = Image::new(2, 1, 1, ColorSpace::Linear, 1.0);
        let orm = pack_orm(Some(&r), Some(&m)).unwrap();
        assert_eq!(orm.texel(0, 0), &[1.0, 0.25, 1.0]);
        assert_eq!(orm.texel(1, 0), &[1.0, 0.75, 1.0]);
        let only_r = pack_orm(Some(&r), None).unwrap();
        assert_eq!(only_r.texel(1, 0), &[1.0, 0.75, 0.0]);
        let small = Image::new(1, 1, 1, ColorSpace::Linear, 0.0);
        assert!(pack_orm(Some(&r), Some(&small)).unwrap_err().contains("2×1"));
    }
}
