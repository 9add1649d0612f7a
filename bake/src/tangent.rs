//! MikkTSpace tangents and the per-pixel tangent frame used to encode and decode tangent-space
//! normal maps.
//!
//! Two things live here:
//!
//! * [`generate_tangents`]: per-vertex MikkTSpace tangents (xyz + bitangent sign in w) for a mesh
//!   that has normals and UVs, with the `mikktspace` crate (a port of Morten Mikkelsen's reference
//!   implementation, the algorithm Blender, Unity, Unreal and glTF 2.0 use). MikkTSpace works on
//!   triangle corners; where two corners of one vertex get different tangents (UV mirroring,
//!   hard tangent seams) the vertex is split so the per-vertex [`Mesh::tangents`] stays exact.
//! * [`TangentFrame`]: the frame a renderer builds per pixel, exactly as the MikkTSpace reference
//!   decoder does: the tangent T and normal N are the *unnormalised* barycentric interpolations of
//!   the vertex values, the bitangent is `B = sign * cross(N, T)` with the sign of the interpolated
//!   bitangent signs. [`TangentFrame::decode`] is that decoder
//!   (`normalize(x*T + y*B + z*N)`); [`TangentFrame::encode`] is its exact inverse (a true 3×3
//!   inverse of the generally non-orthonormal `[T B N]`, as Blender's baker does), so a
//!   renderer decoding with MikkTSpace reproduces the baked world normal up to quantisation.
//!
//! Conventions: glTF UVs (v down) are handed to MikkTSpace as `(u, 1 - v)`, i.e. v up as in
//! Blender, so that `B` points toward decreasing glTF v (up in the image), which is the +Y
//! (OpenGL/glTF) normal-map convention; `w = +1` for unmirrored UVs. This reproduces the tangents
//! Blender's glTF exporter writes (checked in the tests against `shared/reference/blender/pairs`).
//!
//! Cost: tangent generation is O(corners · log corners) (MikkTSpace's welding sort) plus one hash
//! map pass for the vertex split; a frame is a few multiply-adds, `encode` one 3×3 inverse.
//!
//! Based on: M. Mikkelsen, "Simulation of Wrinkled Surfaces Revisited", MSc thesis, 2008, and the
//! reference implementation's decoder comment (mikktspace.h).

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use glam::{Mat3, Vec2, Vec3, Vec4};
use std::collections::HashMap;

/// What [`generate_tangents`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct TangentReport {
    /// Vertices removed before generation because another vertex had the same position, normal
    /// and UV (see [`crate::weld::merge_identical_vertices`]).
    pub vertices_merged: usize,
    /// Vertices added because corners of one vertex received different tangents.
    pub vertices_split: usize,
    /// Triangles whose UV area is zero: MikkTSpace gives them tangents borrowed from neighbours
    /// (or an arbitrary perpendicular when there are none); they cover no texel.
    pub zero_uv_area_triangles: usize,
    /// Corners whose tangent came back non-finite or zero and was replaced by a perpendicular of
    /// the normal (so no NaN reaches a baker).
    pub repaired_corners: usize,
}

/// Corner-level adapter between [`Mesh`] and the `mikktspace` crate.
struct MikkGeometry<'a> {
    mesh: &'a Mesh,
    normals: &'a [Vec3],
    uvs: &'a [Vec2],
    corner_tangents: Vec<[f32; 4]>,
}

impl MikkGeometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.mesh.indices[face][vert] as usize
    }
}

impl mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.normals[self.vertex(face, vert)].to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.uvs[self.vertex(face, vert)];
        // glTF v points down; MikkTSpace (like Blender) expects v up.
        [uv.x, 1.0 - uv.y]
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.corner_tangents[face * 3 + vert] = tangent;
    }
}

/// Any unit vector perpendicular to `n` (deterministic; `n` need not be normalised).
fn perpendicular(n: Vec3) -> Vec3 {
    let n = n.try_normalize().unwrap_or(Vec3::Z);
    n.any_orthonormal_vector()
}

/// Computes MikkTSpace tangents for `mesh` and stores them in [`Mesh::tangents`] (replacing any
/// present), merging vertices with equal attributes first and splitting vertices whose corners
/// disagree after.
///
/// The mesh must have normals and UVs. Merged vertices are removed (the others keep their order);
/// split vertices are appended after the existing ones with copies of every attribute; triangles
/// and [`Mesh::ranges`] keep their order. The merge is what makes the tangents the ones any
/// MikkTSpace consumer of the written mesh computes: MikkTSpace welds equal vertices itself, a
/// tool that keeps vertex indices (Blender) does not.
pub fn generate_tangents(mesh: &mut Mesh) -> Result<TangentReport> {
    mesh.validate().map_err(|e| Error::Invalid(format!("cannot generate tangents: {e}")))?;
    if mesh.normals.is_none() {
        return Err(Error::Invalid("cannot generate tangents: the mesh has no normals".into()));
    }
    if mesh.uvs.is_none() {
        return Err(Error::Invalid(
            "cannot generate tangents: the mesh has no texture coordinates (UVs)".into(),
        ));
    }
    // The old tangents are replaced; they must not keep equal vertices apart.
    mesh.tangents = None;
    let vertices_merged = crate::weld::merge_identical_vertices(mesh);
    let (Some(normals), Some(uvs)) = (mesh.normals.as_deref(), mesh.uvs.as_deref()) else {
        return Err(Error::Invalid("cannot generate tangents: the mesh needs normals and UVs".into()));
    };
    let mut report = TangentReport { vertices_merged, ..TangentReport::default() };
    for tri in &mesh.indices {
        let [a, b, c] = tri.map(|i| uvs[i as usize]);
        if (b - a).perp_dot(c - a) == 0.0 {
            report.zero_uv_area_triangles += 1;
        }
    }
    let mut geometry =
        MikkGeometry { mesh, normals, uvs, corner_tangents: vec![[f32::NAN; 4]; mesh.indices.len() * 3] };
    if !mikktspace::generate_tangents(&mut geometry) {
        return Err(Error::Invalid("MikkTSpace could not generate tangents for this mesh".into()));
    }
    let mut corners = geometry.corner_tangents;
    // Repair anything non-finite or zero (MikkTSpace leaves corners of fully degenerate
    // triangles untouched) so downstream frames never see NaN.
    for (k, t) in corners.iter_mut().enumerate() {
        let v = Vec3::new(t[0], t[1], t[2]);
        if !v.is_finite() || v.length_squared() == 0.0 || !t[3].is_finite() {
            let n = normals[mesh.indices[k / 3][k % 3] as usize];
            let p = perpendicular(n);
            *t = [p.x, p.y, p.z, 1.0];
            report.repaired_corners += 1;
        } else {
            t[3] = if t[3] < 0.0 { -1.0 } else { 1.0 };
        }
    }

    // One tangent per vertex: the first corner seen keeps the vertex, every other distinct
    // tangent gets a copy of it.
    let n = mesh.positions.len();
    let mut tangents: Vec<Option<Vec4>> = vec![None; n];
    let mut copies: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
    let mut extra: Vec<(u32, Vec4)> = Vec::new();
    for (k, t) in corners.iter().enumerate() {
        let (f, c) = (k / 3, k % 3);
        let v = mesh.indices[f][c];
        let tv = Vec4::from_array(*t);
        match tangents[v as usize] {
            None => tangents[v as usize] = Some(tv),
            Some(existing) if existing.to_array().map(f32::to_bits) == t.map(f32::to_bits) => {}
            Some(_) => {
                let key = (v, t.map(f32::to_bits));
                let next = (n + extra.len()) as u32;
                let idx = *copies.entry(key).or_insert_with(|| {
                    extra.push((v, tv));
                    next
                });
                mesh.indices[f][c] = idx;
            }
        }
    }
    report.vertices_split = extra.len();
    // Vertices used by no triangle get a valid perpendicular too.
    let mut out: Vec<Vec4> = tangents
        .iter()
        .enumerate()
        .map(|(i, t)| t.unwrap_or_else(|| perpendicular(normals[i]).extend(1.0)))
        .collect();
    if !extra.is_empty() {
        let mut normals = normals.to_vec();
        let mut uvs = uvs.to_vec();
        for &(v, t) in &extra {
            mesh.positions.push(mesh.positions[v as usize]);
            normals.push(normals[v as usize]);
            uvs.push(uvs[v as usize]);
            out.push(t);
        }
        mesh.normals = Some(normals);
        mesh.uvs = Some(uvs);
    }
    mesh.tangents = Some(out);
    Ok(report)
}

/// The per-pixel MikkTSpace frame: unnormalised interpolated tangent and normal, and the
/// bitangent `sign * cross(N, T)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentFrame {
    /// Interpolated tangent (not normalised).
    pub t: Vec3,
    /// Bitangent `sign * cross(n, t)`.
    pub b: Vec3,
    /// Interpolated normal (not normalised).
    pub n: Vec3,
}

impl TangentFrame {
    /// The frame from an interpolated tangent (xyz + interpolated sign in w) and normal.
    #[inline(always)]
    pub fn new(tangent: Vec4, normal: Vec3) -> TangentFrame {
        let t = tangent.truncate();
        let sign = if tangent.w < 0.0 { -1.0 } else { 1.0 };
        TangentFrame { t, b: sign * normal.cross(t), n: normal }
    }

    /// The frame of `mesh` at barycentric coordinates `bary` (weights of the triangle's corners
    /// 0, 1, 2) of triangle `tri`. The mesh must have normals and tangents.
    #[inline(always)]
    pub fn at(mesh: &Mesh, tri: usize, bary: Vec3) -> TangentFrame {
        let [i0, i1, i2] = mesh.indices[tri].map(|i| i as usize);
        let normals = mesh.normals.as_deref().expect("TangentFrame::at needs normals");
        let tangents = mesh.tangents.as_deref().expect("TangentFrame::at needs tangents");
        let n = normals[i0] * bary.x + normals[i1] * bary.y + normals[i2] * bary.z;
        let t = tangents[i0] * bary.x + tangents[i1] * bary.y + tangents[i2] * bary.z;
        TangentFrame::new(t, n)
    }

    /// The matrix with columns T, B, N.
    pub fn matrix(&self) -> Mat3 {
        Mat3::from_cols(self.t, self.b, self.n)
    }

    /// True when the frame cannot represent directions: non-finite, or `[T B N]` (nearly)
    /// singular (zero tangent, tangent parallel to the normal, zero normal).
    pub fn is_degenerate(&self) -> bool {
        let scale = self.t.length() * self.b.length() * self.n.length();
        let det = self.matrix().determinant();
        !det.is_finite() || !scale.is_finite() || scale == 0.0 || det.abs() <= 1e-6 * scale
    }

    /// Tangent-space unit vector whose MikkTSpace decoding is the direction of `world`
    /// (`normalize([T B N]⁻¹ · world)`), or `None` when the frame is degenerate or `world` zero.
    #[inline(always)]
    pub fn encode(&self, world: Vec3) -> Option<Vec3> {
        // `is_degenerate` and `matrix().inverse()` written out once per texel: the cofactors
        // give the determinant and the inverse's rows, so it is computed once, not twice (the
        // same operations in the same order, so the same bits).
        let (t, b, n) = (self.t, self.b, self.n);
        let c0 = b.cross(n);
        let c1 = n.cross(t);
        let c2 = t.cross(b);
        let det = t.dot(c0);
        let scale = t.length() * b.length() * n.length();
        if !det.is_finite() || !scale.is_finite() || scale == 0.0 || det.abs() <= 1e-6 * scale {
            return None;
        }
        let inv_det = Vec3::splat(1.0 / det);
        let (r0, r1, r2) = (c0 * inv_det, c1 * inv_det, c2 * inv_det);
        Vec3::new(r0.dot(world), r1.dot(world), r2.dot(world)).try_normalize()
    }

    /// The MikkTSpace reference decoder: `normalize(ts.x*T + ts.y*B + ts.z*N)` (the input need
    /// not be normalised). Returns `None` for a zero result.
    pub fn decode(&self, ts: Vec3) -> Option<Vec3> {
        (self.t * ts.x + self.b * ts.y + self.n * ts.z).try_normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit quad in the xz plane (normal +y, counter-clockwise) with glTF UV (x, 1 + z), or
    /// (1 - x, 1 + z) when `mirror_u`; image up (decreasing v) is -z.
    fn quad(mirror_u: bool) -> Mesh {
        let positions = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(0.0, 0.0, -1.0),
        ];
        let uvs = positions
            .iter()
            .map(|p| {
                let u = if mirror_u { 1.0 - p.x } else { p.x };
                Vec2::new(u, 1.0 + p.z)
            })
            .collect();
        Mesh {
            normals: Some(vec![Vec3::Y; 4]),
            uvs: Some(uvs),
            positions,
            indices: vec![[0, 1, 2], [0, 2, 3]],
            ..Default::default()
        }
    }

    /// `encode` computes `normalize(inverse([T B N]) · world)` with the determinant computed
    /// once: bit for bit what glam's `Mat3::inverse` gives, and `None` exactly when
    /// `is_degenerate`.
    #[test]
    fn encode_is_the_matrix_inverse_bit_for_bit() {
        let mut rng = crate::test_rng::XorShift32(0x9e37_79b9);
        let mut next = || (rng.next() >> 8) as f32 / (1u32 << 23) as f32 - 1.0;
        let mut degenerate = 0;
        for i in 0..20_000 {
            let t = Vec4::new(next(), next(), next(), next());
            let mut n = Vec3::new(next(), next(), next());
            if i % 7 == 0 {
                // Nearly parallel to the tangent: degenerate or nearly so.
                n = t.truncate() + n * [1e-3, 1e-6, 1e-8][i % 3];
            }
            let f = TangentFrame::new(t, n);
            let w = Vec3::new(next(), next(), next());
            let expected = if f.is_degenerate() { None } else { (f.matrix().inverse() * w).try_normalize() };
            let got = f.encode(w);
            degenerate += got.is_none() as u32;
            assert_eq!(
                got.map(|v| v.to_array().map(f32::to_bits)),
                expected.map(|v| v.to_array().map(f32::to_bits))
            );
        }
        assert!(degenerate > 0);
    }

    #[test]
    fn plane_tangent_points_along_u_and_bitangent_up_the_image() {
        let mut m = quad(false);
        let r = generate_tangents(&mut m).unwrap();
        assert_eq!(r, TangentReport::default());
        for t in m.tangents.as_ref().unwrap() {
            assert!((t.truncate() - Vec3::X).length() < 1e-6, "{t}");
            assert_eq!(t.w, 1.0);
        }
        let f = TangentFrame::at(&m, 0, Vec3::splat(1.0 / 3.0));
        // Up in the image = decreasing glTF v = -z here.
        assert!((f.b - Vec3::NEG_Z).length() < 1e-6, "{:?}", f.b);
    }

    #[test]
    fn mirrored_uvs_give_negative_sign_and_same_image_up() {
        let mut m = quad(true);
        generate_tangents(&mut m).unwrap();
        for t in m.tangents.as_ref().unwrap() {
            assert!((t.truncate() - Vec3::NEG_X).length() < 1e-6, "{t}");
            assert_eq!(t.w, -1.0);
        }
        let f = TangentFrame::at(&m, 0, Vec3::splat(1.0 / 3.0));
        assert!((f.b - Vec3::NEG_Z).length() < 1e-6, "{:?}", f.b);
    }

    #[test]
    fn mirrored_seam_splits_shared_vertices() {
        // Two quads sharing the edge x = 1; the second mirrors u, so the shared vertices need
        // two tangents each.
        let positions = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, -1.0),
        ];
        let uvs = vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(0.0, 0.0),
        ];
        let mut m = Mesh {
            positions,
            normals: Some(vec![Vec3::Y; 6]),
            uvs: Some(uvs),
            indices: vec![[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]],
            ..Default::default()
        };
        let r = generate_tangents(&mut m).unwrap();
        assert_eq!(r.vertices_split, 2);
        assert_eq!(m.positions.len(), 8);
        m.validate().unwrap();
        let t = m.tangents.as_ref().unwrap();
        for tri in &m.indices[2..] {
            for &i in tri {
                assert_eq!(t[i as usize].w, -1.0);
            }
        }
        for tri in &m.indices[..2] {
            for &i in tri {
                assert_eq!(t[i as usize].w, 1.0);
            }
        }
    }

    #[test]
    fn zero_uv_area_triangle_gives_finite_tangents() {
        let mut m = quad(false);
        m.uvs.as_mut().unwrap()[2] = m.uvs.as_ref().unwrap()[0];
        m.uvs.as_mut().unwrap()[3] = m.uvs.as_ref().unwrap()[0];
        m.uvs.as_mut().unwrap()[1] = m.uvs.as_ref().unwrap()[0];
        let r = generate_tangents(&mut m).unwrap();
        assert_eq!(r.zero_uv_area_triangles, 2);
        for t in m.tangents.as_ref().unwrap() {
            assert!(t.is_finite() && t.truncate().length() > 0.0, "{t}");
        }
    }

    #[test]
    fn missing_uvs_or_normals_is_an_error() {
        let mut m = quad(false);
        m.uvs = None;
        assert!(generate_tangents(&mut m).unwrap_err().to_string().contains("UVs"));
        let mut m = quad(false);
        m.normals = None;
        assert!(generate_tangents(&mut m).unwrap_err().to_string().contains("normals"));
    }

    #[test]
    fn encode_inverts_the_reference_decoder_on_a_skewed_frame() {
        // A deliberately non-orthonormal, unnormalised frame, as interpolation produces.
        let f = TangentFrame::new(Vec4::new(0.9, 0.3, 0.2, -1.0), Vec3::new(0.1, 0.2, 1.3));
        for w in [Vec3::new(0.3, -0.2, 1.0), Vec3::new(-0.7, 0.1, 0.2), Vec3::Z] {
            let ts = f.encode(w).unwrap();
            assert!((ts.length() - 1.0).abs() < 1e-6);
            let back = f.decode(ts).unwrap();
            assert!(back.angle_between(w.normalize()) < 1e-4, "{back} vs {w}");
        }
        // The interpolated normal itself encodes to +Z.
        let ts = f.encode(f.n).unwrap();
        assert!((ts - Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn degenerate_frames_refuse_to_encode() {
        let parallel = TangentFrame::new(Vec4::new(0.0, 0.0, 2.0, 1.0), Vec3::Z);
        assert!(parallel.is_degenerate());
        assert_eq!(parallel.encode(Vec3::Z), None);
        let zero = TangentFrame::new(Vec4::ZERO, Vec3::Z);
        assert_eq!(zero.encode(Vec3::Z), None);
        let nan = TangentFrame::new(Vec4::new(f32::NAN, 0.0, 0.0, 1.0), Vec3::Z);
        assert_eq!(nan.encode(Vec3::Z), None);
    }
}
