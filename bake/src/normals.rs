//! Angle-weighted smooth vertex normals (Thürmer & Wüthrich 1998, "Computing vertex normals from
//! polygonal facets"), for meshes loaded without normals.
//!
//! Each triangle adds its unit face normal weighted by its corner angle to every vertex at the
//! same welded position, so the result is smooth across UV seams (where vertices are split) and
//! does not depend on how the surface is tessellated. Vertices touching only degenerate
//! triangles get +Z rather than NaN.

use crate::mesh::Mesh;
use crate::weld::{weld_positions, DEFAULT_RELATIVE_TOLERANCE};
use glam::Vec3;

/// Angle-weighted smooth normals, one per vertex of `mesh`.
pub fn smooth_normals(mesh: &Mesh) -> Vec<Vec3> {
    let rep = weld_positions(&mesh.positions, DEFAULT_RELATIVE_TOLERANCE);
    let mut acc = vec![Vec3::ZERO; mesh.positions.len()];
    for t in &mesh.indices {
        let p = t.map(|i| mesh.positions[i as usize]);
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        let Some(face) = face.try_normalize() else { continue };
        for k in 0..3 {
            let e1 = p[(k + 1) % 3] - p[k];
            let e2 = p[(k + 2) % 3] - p[k];
            let angle = e1.angle_between(e2);
            if angle.is_finite() {
                acc[rep[t[k] as usize] as usize] += face * angle;
            }
        }
    }
    (0..mesh.positions.len()).map(|i| acc[rep[i] as usize].normalize_or(Vec3::Z)).collect()
}

/// The unit barycentric interpolation of per-vertex `normals` over triangle `tri` of `mesh`
/// (`None` where the interpolated vector vanishes, e.g. across a fold).
#[inline(always)]
pub fn interpolate(normals: &[Vec3], mesh: &Mesh, tri: u32, bary: Vec3) -> Option<Vec3> {
    let idx = mesh.indices[tri as usize];
    (normals[idx[0] as usize] * bary.x
        + normals[idx[1] as usize] * bary.y
        + normals[idx[2] as usize] * bary.z)
        .try_normalize()
}
