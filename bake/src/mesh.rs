//! The world-space triangle mesh every part of kiln works on, and the geometric queries on it
//! (bounding box, triangle areas, validation).
//!
//! Conventions (see DESIGN.md): positions and normals in world space, UVs in the glTF convention
//! (u right, v down, (0,0) is the top-left corner of the first texel), tangents as xyz plus the
//! MikkTSpace bitangent sign in w (`B = w * cross(N, T)`).

use glam::{Vec2, Vec3, Vec4};

/// A named, contiguous range of triangles: the object or node they were loaded from.
///
/// Bakers match low- and high-poly parts by these names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamedRange {
    /// Object/node/mesh name as it appears in the source file (may be empty).
    pub name: String,
    /// First triangle index of the range.
    pub start: u32,
    /// Number of triangles in the range.
    pub count: u32,
}

/// A world-space triangle mesh: positions, optional per-vertex attributes, triangle indices.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions, world space.
    pub positions: Vec<Vec3>,
    /// Per-vertex shading normals (unit length), world space.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates, glTF convention (v down).
    pub uvs: Option<Vec<Vec2>>,
    /// Per-vertex MikkTSpace tangents: xyz and bitangent sign in w.
    pub tangents: Option<Vec<Vec4>>,
    /// Triangles, counter-clockwise front faces (glTF convention).
    pub indices: Vec<[u32; 3]>,
    /// Which object/node each triangle came from; covers every triangle, in order, when non-empty.
    pub ranges: Vec<NamedRange>,
}

/// Axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf); growing it by any point gives that point.
    pub const EMPTY: Aabb = Aabb { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    /// Grows the box to contain `p`.
    pub fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    /// Length of the diagonal (0 for an empty or point box).
    pub fn diagonal(&self) -> f32 {
        if self.min.x > self.max.x {
            0.0
        } else {
            (self.max - self.min).length()
        }
    }

    /// Box centre.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
}

impl Mesh {
    /// The signed volume the triangles enclose (Σ p0 · (p1 × p2) / 6, in f64): positive when
    /// they wind counter-clockwise seen from outside, negative for an inside-out mesh. It means
    /// a volume only for a closed, consistently wound mesh ([`crate::weld::survey`]).
    pub fn signed_volume(&self) -> f64 {
        self.indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Bytes the mesh's vectors hold at their lengths (a named range counted as 64 B).
    pub fn heap_bytes(&self) -> u64 {
        let per_vertex = 12
            + self.normals.as_ref().map_or(0, |_| 12)
            + self.uvs.as_ref().map_or(0, |_| 8)
            + self.tangents.as_ref().map_or(0, |_| 16);
        self.positions.len() as u64 * per_vertex
            + self.indices.len() as u64 * 12
            + self.ranges.len() as u64 * 64
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Bounding box of all vertex positions.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for &p in &self.positions {
            b.grow(p);
        }
        b
    }

    /// The three corner positions of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.indices[t];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Unnormalised geometric normal of triangle `t` (length = twice the area).
    pub fn face_normal_scaled(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.triangle(t);
        (b - a).cross(c - a)
    }

    /// Triangles whose area is zero relative to the mesh scale, or that repeat a vertex index.
    ///
    /// A triangle is degenerate when twice its area is below `1e-12 * diagonal²`: at that size no
    /// texel or ray can resolve it.
    pub fn degenerate_triangles(&self) -> Vec<u32> {
        let d = self.bounds().diagonal();
        let eps = 1e-12 * d * d;
        (0..self.indices.len())
            .filter(|&t| {
                let [a, b, c] = self.indices[t];
                a == b || b == c || a == c || self.face_normal_scaled(t).length() <= eps
            })
            .map(|t| t as u32)
            .collect()
    }

    /// The name of the object triangle `t` came from (empty when the file had none).
    pub fn range_name_of(&self, t: u32) -> &str {
        self.ranges
            .iter()
            .find(|r| t >= r.start && t < r.start + r.count)
            .map(|r| r.name.as_str())
            .unwrap_or("")
    }

    /// Checks the invariants every consumer relies on: indices in range, attribute arrays the
    /// length of `positions`, every float finite, at least one triangle.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if self.indices.is_empty() {
            return Err("mesh has zero triangles".into());
        }
        for (name, len) in [
            ("normals", self.normals.as_ref().map(Vec::len)),
            ("uvs", self.uvs.as_ref().map(Vec::len)),
            ("tangents", self.tangents.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len {
                if len != n {
                    return Err(format!("{name} has {len} entries for {n} vertices"));
                }
            }
        }
        if let Some((t, i)) = self
            .indices
            .iter()
            .enumerate()
            .find_map(|(t, tri)| tri.iter().find(|&&i| i as usize >= n).map(|&i| (t, i)))
        {
            return Err(format!("triangle {t} uses vertex index {i}, but there are only {n} vertices"));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(format!("vertex {i} has a non-finite position {:?}", self.positions[i]));
        }
        if let Some(i) = self.normals.iter().flatten().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} has a non-finite normal"));
        }
        if let Some(i) = self.uvs.iter().flatten().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} has a non-finite UV"));
        }
        if let Some(i) = self.tangents.iter().flatten().position(|v| !v.is_finite()) {
            return Err(format!("vertex {i} has a non-finite tangent"));
        }
        Ok(())
    }
}
