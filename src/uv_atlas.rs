//! The adapter between kiln-bake's [`Mesh`] and kiln-atlas (which takes plain positions and
//! indices and knows nothing of kiln's types): run the atlas on a mesh, give the mesh its new
//! UVs, and draw the layout. `kiln atlas` and the bake pipeline both go through it.
//!
//! The atlas keeps the faces and their corner order and splits vertices along chart seams; each
//! atlas vertex names the input vertex it copies (`xref`), so every per-vertex attribute is
//! carried over by index.

use glam::{Vec2, Vec3};
use kiln_atlas::{Atlas, AtlasError, AtlasInput, AtlasOptions};
use kiln_bake::{ColorSpace, Image8, Mesh};

/// Generates the atlas of `mesh` (its normals and UVs are passed on as hints).
pub fn generate(mesh: &Mesh, options: &AtlasOptions) -> Result<Atlas, AtlasError> {
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
    let normals: Option<Vec<[f32; 3]>> =
        mesh.normals.as_ref().map(|n| n.iter().map(|v| v.to_array()).collect());
    let uvs: Option<Vec<[f32; 2]>> = mesh.uvs.as_ref().map(|n| n.iter().map(|v| v.to_array()).collect());
    let input = AtlasInput {
        positions: &positions,
        indices: &mesh.indices,
        normals: normals.as_deref(),
        uvs: uvs.as_deref(),
    };
    kiln_atlas::generate(&input, options)
}

/// Where the atlas UVs go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UvSet {
    /// They replace TEXCOORD_0; the tangents, which belonged to the old UVs, are dropped.
    Replace,
    /// They become a second set (TEXCOORD_1, lightmaps); TEXCOORD_0 and tangents are kept.
    Second,
}

/// `mesh` re-indexed to the atlas's vertices, with the atlas UVs in `set`; for
/// [`UvSet::Second`] the atlas UVs are returned beside the mesh.
pub fn apply(mesh: &Mesh, atlas: &Atlas, set: UvSet) -> (Mesh, Option<Vec<Vec2>>) {
    fn pick<T: Copy>(atlas: &Atlas, v: &[T]) -> Vec<T> {
        atlas.vertices.iter().map(|a| v[a.xref as usize]).collect()
    }
    let new_uv: Vec<Vec2> = atlas.vertices.iter().map(|a| Vec2::from_array(a.uv)).collect();
    let positions: Vec<Vec3> = pick(atlas, &mesh.positions);
    let normals = mesh.normals.as_deref().map(|n| pick(atlas, n));
    let (uvs, tangents, second) = match set {
        UvSet::Replace => (Some(new_uv), None, None),
        UvSet::Second => (
            mesh.uvs.as_deref().map(|u| pick(atlas, u)),
            mesh.tangents.as_deref().map(|t| pick(atlas, t)),
            Some(new_uv),
        ),
    };
    let out = Mesh {
        positions,
        normals,
        uvs,
        tangents,
        indices: atlas.indices.clone(),
        ranges: mesh.ranges.clone(),
    };
    (out, second)
}

/// The layout picture (`size`², one colour per chart) as an 8-bit sRGB RGB image.
pub fn preview(atlas: &Atlas, size: u32) -> Image8 {
    Image8 {
        width: size,
        height: size,
        channels: 3,
        color_space: ColorSpace::Srgb,
        data: kiln_atlas::preview::render(atlas, size),
    }
}
