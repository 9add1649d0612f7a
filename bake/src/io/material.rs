//! The glTF 2.0 material written with a baked mesh: which image fills which slot of the core
//! metallic-roughness material, and its JSON (`materials`, `textures`, `images`).
//!
//! Images are referenced by URI relative to the glb (the files `kiln bake` writes beside it).
//! Every slot has a PNG, which is what core glTF allows and every viewer loads; where the same
//! texture is also written as DDS, the texture carries `MSFT_texture_dds` with the DDS as its
//! source, so an engine that reads the extension loads the block-compressed mips and the rest
//! fall back to the PNG. KTX2 files are not referenced: core glTF has no slot for them and
//! `KHR_texture_basisu` admits only ETC1S/UASTC payloads, not BCn.

use serde_json::{json, Value};

/// One texture of a material slot: the PNG every viewer loads and, optionally, the same texture
/// as a DDS file (BCn with mips) for `MSFT_texture_dds`. Both are URIs relative to the glb.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct MaterialTexture {
    /// The PNG image (core glTF `source`).
    pub png: String,
    /// The DDS image (`MSFT_texture_dds` source), when one is written.
    pub dds: Option<String>,
}

/// A metallic-roughness material whose slots are textures (factors stay glTF's defaults, except
/// metallic = 0 when no metallic-roughness texture says otherwise: a baked asset without one is
/// a dielectric, not glTF's default full metal).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Material {
    /// Material name.
    pub name: String,
    /// `pbrMetallicRoughness.baseColorTexture` (sRGB).
    pub base_color: Option<MaterialTexture>,
    /// `pbrMetallicRoughness.metallicRoughnessTexture` (G = roughness, B = metallic; an ORM
    /// texture also holds occlusion in R).
    pub metallic_roughness: Option<MaterialTexture>,
    /// `normalTexture` (tangent space, +Y; needs the mesh's TANGENT).
    pub normal: Option<MaterialTexture>,
    /// `occlusionTexture` (R channel).
    pub occlusion: Option<MaterialTexture>,
    /// `emissiveTexture` (sRGB), with `emissiveFactor` 1.
    pub emissive: Option<MaterialTexture>,
}

/// The JSON arrays a material adds to a glTF document.
#[derive(Debug, Default)]
pub struct MaterialJson {
    /// `materials` (one).
    pub materials: Vec<Value>,
    /// `textures`.
    pub textures: Vec<Value>,
    /// `images`.
    pub images: Vec<Value>,
    /// Extensions the material uses (`extensionsUsed`); none is required, as every texture has
    /// a PNG.
    pub extensions_used: Vec<&'static str>,
}

impl Material {
    /// The slots in the order their textures are numbered.
    fn slots(&self) -> [Option<&MaterialTexture>; 5] {
        [
            self.base_color.as_ref(),
            self.metallic_roughness.as_ref(),
            self.normal.as_ref(),
            self.occlusion.as_ref(),
            self.emissive.as_ref(),
        ]
    }

    /// The material's JSON; a texture used by several slots (an ORM in occlusion and
    /// metallic-roughness) and an image used by several textures appear once.
    pub fn to_json(&self) -> MaterialJson {
        let mut out = MaterialJson::default();
        // Core glTF knows only PNG and JPEG mime types; a DDS image is named by its URI alone,
        // as the MSFT_texture_dds examples do.
        let image_index = |out: &mut MaterialJson, uri: &str, mime: Option<&str>| -> usize {
            if let Some(i) = out.images.iter().position(|im| im["uri"] == uri) {
                return i;
            }
            let mut image = json!({ "uri": uri });
            if let Some(mime) = mime {
                image["mimeType"] = json!(mime);
            }
            out.images.push(image);
            out.images.len() - 1
        };
        let mut textures: Vec<&MaterialTexture> = Vec::new();
        let mut index = [None; 5];
        for (slot, texture) in self.slots().into_iter().enumerate() {
            let Some(texture) = texture else { continue };
            let i = match textures.iter().position(|t| *t == texture) {
                Some(i) => i,
                None => {
                    let png = image_index(&mut out, &texture.png, Some("image/png"));
                    let mut t = json!({"source": png});
                    if let Some(dds) = &texture.dds {
                        let dds = image_index(&mut out, dds, None);
                        t["extensions"] = json!({"MSFT_texture_dds": {"source": dds}});
                        if !out.extensions_used.contains(&"MSFT_texture_dds") {
                            out.extensions_used.push("MSFT_texture_dds");
                        }
                    }
                    out.textures.push(t);
                    textures.push(texture);
                    out.textures.len() - 1
                }
            };
            index[slot] = Some(i);
        }
        let mut pbr = json!({});
        if let Some(i) = index[0] {
            pbr["baseColorTexture"] = json!({"index": i});
        }
        match index[1] {
            Some(i) => pbr["metallicRoughnessTexture"] = json!({"index": i}),
            None => pbr["metallicFactor"] = json!(0.0),
        }
        let mut m = json!({"name": self.name, "pbrMetallicRoughness": pbr});
        if let Some(i) = index[2] {
            m["normalTexture"] = json!({"index": i});
        }
        if let Some(i) = index[3] {
            m["occlusionTexture"] = json!({"index": i});
        }
        if let Some(i) = index[4] {
            m["emissiveTexture"] = json!({"index": i});
            m["emissiveFactor"] = json!([1.0, 1.0, 1.0]);
        }
        out.materials.push(m);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tex(png: &str, dds: Option<&str>) -> MaterialTexture {
        MaterialTexture { png: png.into(), dds: dds.map(str::to_string) }
    }

    #[test]
    fn shared_textures_and_images_appear_once_and_dds_uses_the_extension() {
        let orm = tex("a_orm.png", None);
        let m = Material {
            name: "a".into(),
            base_color: Some(tex("a_albedo.png", Some("a_albedo.dds"))),
            metallic_roughness: Some(orm.clone()),
            occlusion: Some(orm),
            normal: Some(tex("a_normal.png", Some("a_normal.dds"))),
            emissive: None,
        };
        let j = m.to_json();
        assert_eq!(j.textures.len(), 3);
        assert_eq!(j.images.len(), 5);
        assert_eq!(j.extensions_used, vec!["MSFT_texture_dds"]);
        let mat = &j.materials[0];
        assert_eq!(
            mat["occlusionTexture"]["index"],
            mat["pbrMetallicRoughness"]["metallicRoughnessTexture"]["index"]
        );
        assert_eq!(j.textures[0]["extensions"]["MSFT_texture_dds"]["source"], 1);
        assert!(j.images[1].get("mimeType").is_none());
        assert_eq!(j.images[1]["uri"], "a_albedo.dds");
        assert!(mat.get("emissiveTexture").is_none());
        assert!(mat["pbrMetallicRoughness"].get("metallicFactor").is_none());
    }

    #[test]
    fn without_a_metallic_roughness_texture_the_material_is_a_dielectric() {
        let m = Material { name: "b".into(), emissive: Some(tex("e.png", None)), ..Material::default() };
        let j = m.to_json();
        assert_eq!(j.materials[0]["pbrMetallicRoughness"]["metallicFactor"], 0.0);
        assert_eq!(j.materials[0]["emissiveFactor"], json!([1.0, 1.0, 1.0]));
        assert!(j.extensions_used.is_empty());
    }
}
