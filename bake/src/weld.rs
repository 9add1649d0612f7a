//! Welding vertices by position, for topology queries (adjacency, boundaries, manifoldness) on
//! meshes whose vertices are split at UV or normal seams; and merging vertices whose attributes
//! are all equal ([`merge_identical_vertices`]).
//!
//! Two vertices weld when their positions are within `tolerance` (a fraction of the bounding-box
//! diagonal, [`DEFAULT_RELATIVE_TOLERANCE`] by default) in every axis. A uniform grid of that cell
//! size with a 27-cell neighbourhood search makes it O(n) expected. The representative of a group
//! is its lowest vertex index, so the result does not depend on hashing order.

use crate::mesh::Mesh;
use glam::{Vec2, Vec3, Vec4};
use std::collections::HashMap;

/// Default weld tolerance relative to the bounding-box diagonal.
pub const DEFAULT_RELATIVE_TOLERANCE: f32 = 1e-6;

/// For each vertex, the index of the vertex it welds to (itself for a representative).
pub fn weld_positions(positions: &[Vec3], relative_tolerance: f32) -> Vec<u32> {
    let mut lo = Vec3::INFINITY;
    let mut hi = Vec3::NEG_INFINITY;
    for &p in positions {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let diag = if positions.is_empty() { 0.0 } else { (hi - lo).length() };
    let tol = (diag * relative_tolerance).max(f32::MIN_POSITIVE);
    let cell_of = |p: Vec3| -> [i64; 3] {
        let c = ((p - lo) / tol).floor();
        [c.x as i64, c.y as i64, c.z as i64]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::with_capacity(positions.len());
    let mut rep = vec![0u32; positions.len()];
    for (i, &p) in positions.iter().enumerate() {
        let c = cell_of(p);
        let mut found: Option<u32> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        for &j in list {
                            let q = positions[j as usize];
                            if (p - q).abs().max_element() <= tol {
                                let r = rep[j as usize];
                                found = Some(found.map_or(r, |f| f.min(r)));
                            }
                        }
                    }
                }
            }
        }
        rep[i] = found.unwrap_or(i as u32);
        if found.is_none() {
            grid.entry(c).or_default().push(i as u32);
        }
    }
    rep
}

/// The bits of an attribute value with `-0.0` read as `0.0`, so values that compare equal as
/// floats get the same key (as they do in MikkTSpace's own vertex weld).
fn key_bits<const N: usize>(values: [f32; N]) -> [u32; N] {
    values.map(|x| (x + 0.0).to_bits())
}

/// Merges vertices whose position and every present attribute (normal, UV, tangent) are equal,
/// keeping the lowest index of each group; returns how many vertices were removed.
///
/// Two distinct vertices with equal attributes are one vertex to MikkTSpace (its weld compares
/// values) but two to a renderer or DCC tool that keeps the vertex indices (Blender's glTF
/// importer): there they are separate smooth fans, their triangles are not neighbours, and the
/// tangents it computes differ from the welded ones by degrees. With the duplicates merged,
/// every consumer sees the same connectivity. Vertices used by no triangle are kept; the order of
/// the kept vertices and of the triangles does not change, so a mesh without duplicates is left
/// exactly as it was. Cost: one hash map over the vertices, O(n).
pub fn merge_identical_vertices(mesh: &mut Mesh) -> usize {
    let n = mesh.positions.len();
    let mut first: HashMap<[u32; 12], u32> = HashMap::with_capacity(n);
    let mut rep = Vec::with_capacity(n);
    for i in 0..n {
        let mut key = [0u32; 12];
        key[0..3].copy_from_slice(&key_bits(mesh.positions[i].to_array()));
        if let Some(normals) = &mesh.normals {
            key[3..6].copy_from_slice(&key_bits(normals[i].to_array()));
        }
        if let Some(uvs) = &mesh.uvs {
            key[6..8].copy_from_slice(&key_bits(uvs[i].to_array()));
        }
        if let Some(tangents) = &mesh.tangents {
            key[8..12].copy_from_slice(&key_bits(tangents[i].to_array()));
        }
        // NaN never equals itself: such a vertex stays on its own.
        let r = if has_nan(mesh, i) { i as u32 } else { *first.entry(key).or_insert(i as u32) };
        rep.push(r);
    }
    let removed = rep.iter().enumerate().filter(|&(i, &r)| r as usize != i).count();
    if removed == 0 {
        return 0;
    }
    // New index of each kept vertex: its rank among the kept ones.
    let mut new_index = vec![0u32; n];
    let mut kept = 0u32;
    for i in 0..n {
        if rep[i] as usize == i {
            new_index[i] = kept;
            kept += 1;
        }
    }
    for tri in &mut mesh.indices {
        *tri = tri.map(|v| new_index[rep[v as usize] as usize]);
    }
    fn keep<T: Copy>(values: &[T], rep: &[u32]) -> Vec<T> {
        values.iter().enumerate().filter(|&(i, _)| rep[i] as usize == i).map(|(_, &v)| v).collect()
    }
    mesh.positions = keep(&mesh.positions, &rep);
    mesh.normals = mesh.normals.as_deref().map(|v: &[Vec3]| keep(v, &rep));
    mesh.uvs = mesh.uvs.as_deref().map(|v: &[Vec2]| keep(v, &rep));
    mesh.tangents = mesh.tangents.as_deref().map(|v: &[Vec4]| keep(v, &rep));
    removed
}

/// True when an attribute of vertex `i` holds a NaN.
fn has_nan(mesh: &Mesh, i: usize) -> bool {
    mesh.positions[i].is_nan()
        || mesh.normals.as_ref().is_some_and(|n| n[i].is_nan())
        || mesh.uvs.as_ref().is_some_and(|u| u[i].is_nan())
        || mesh.tangents.as_ref().is_some_and(|t| t[i].is_nan())
}

/// The topology of a mesh over welded positions: what the bakers skip (zero-area triangles: no
/// texels, no hits) or bake through (open, non-manifold and inconsistently wound edges).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Topology {
    /// Triangles.
    pub triangles: usize,
    /// Zero-area triangles (repeated or collinear corners).
    pub degenerate_triangles: usize,
    /// Distinct undirected edges.
    #[serde(default)]
    pub edges: usize,
    /// Edges used by one triangle (open boundary).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles (fans, duplicated faces).
    pub non_manifold_edges: usize,
    /// Edges shared by two triangles that traverse it in the same direction (one is flipped).
    pub inconsistent_winding_edges: usize,
}

impl Topology {
    /// The sum of several meshes' counts (the occluders of an AO bake).
    pub fn total(parts: impl IntoIterator<Item = Topology>) -> Topology {
        parts.into_iter().fold(Topology::default(), |a, b| Topology {
            triangles: a.triangles + b.triangles,
            degenerate_triangles: a.degenerate_triangles + b.degenerate_triangles,
            edges: a.edges + b.edges,
            boundary_edges: a.boundary_edges + b.boundary_edges,
            non_manifold_edges: a.non_manifold_edges + b.non_manifold_edges,
            inconsistent_winding_edges: a.inconsistent_winding_edges + b.inconsistent_winding_edges,
        })
    }
}

/// Surveys `mesh`'s topology. Edges are counted over welded positions
/// ([`DEFAULT_RELATIVE_TOLERANCE`]); triangles whose corners weld together are left out of the
/// edge counts. Cost: one weld and one hash map over the edges, O(n).
pub fn survey(mesh: &Mesh) -> Topology {
    let rep = weld_positions(&mesh.positions, DEFAULT_RELATIVE_TOLERANCE);
    // Per undirected edge: uses in (low → high) and (high → low) direction.
    let mut uses: HashMap<(u32, u32), [u32; 2]> = HashMap::with_capacity(mesh.indices.len() * 3 / 2);
    for t in &mesh.indices {
        let w = t.map(|i| rep[i as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            uses.entry((a.min(b), a.max(b))).or_default()[(a > b) as usize] += 1;
        }
    }
    let mut r = Topology {
        triangles: mesh.indices.len(),
        degenerate_triangles: mesh.degenerate_triangles().len(),
        edges: uses.len(),
        ..Topology::default()
    };
    for [forward, backward] in uses.into_values() {
        match forward + backward {
            1 => r.boundary_edges += 1,
            2 if forward != 1 => r.inconsistent_winding_edges += 1,
            2 => {}
            _ => r.non_manifold_edges += 1,
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra(flip_one: bool) -> Mesh {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let mut indices = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        if flip_one {
            indices[0] = [0, 1, 2];
        }
        Mesh { positions, indices, ..Mesh::default() }
    }

    #[test]
    fn a_closed_tetrahedron_is_clean_and_a_flipped_face_shows() {
        let clean = survey(&tetra(false));
        assert_eq!(clean, Topology { triangles: 4, edges: 6, ..Topology::default() });
        let flipped = survey(&tetra(true));
        assert_eq!(flipped.inconsistent_winding_edges, 3, "{flipped:?}");
    }

    /// Two quads sharing an edge, the second with its own copies of the shared vertices (as an
    /// atlas writes them when the input mesh was split there).
    fn split_strip() -> Mesh {
        let positions = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::Y,
            Vec3::X,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        let uvs = positions.iter().map(|p| Vec2::new(p.x / 2.0, 1.0 - p.y)).collect();
        Mesh {
            normals: Some(vec![Vec3::Z; 8]),
            uvs: Some(uvs),
            positions,
            indices: vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]],
            ..Mesh::default()
        }
    }

    #[test]
    fn identical_vertices_merge_and_the_rest_keep_their_order() {
        let mut m = split_strip();
        assert_eq!(merge_identical_vertices(&mut m), 2);
        assert_eq!(m.positions.len(), 6);
        assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]]);
        assert_eq!(m.positions[4], Vec3::new(2.0, 0.0, 0.0));
        assert_eq!(m.uvs.as_ref().unwrap().len(), 6);
        // A second pass finds nothing, and a mesh without duplicates is untouched.
        let before = m.clone();
        assert_eq!(merge_identical_vertices(&mut m), 0);
        assert_eq!(m, before);
    }

    #[test]
    fn vertices_differing_in_one_attribute_or_holding_nan_stay_apart() {
        let mut m = split_strip();
        m.uvs.as_mut().unwrap()[4].x += 1e-7; // a UV seam: vertex 4 is not vertex 1
        m.normals.as_mut().unwrap()[7] = Vec3::new(0.0, 0.6, 0.8); // a hard edge at vertex 7
        assert_eq!(merge_identical_vertices(&mut m), 0);
        let mut m = split_strip();
        m.positions[1].z = -0.0;
        m.positions[4].z = 0.0; // -0.0 == 0.0: still one vertex
        m.normals.as_mut().unwrap()[2] = Vec3::NAN;
        m.normals.as_mut().unwrap()[7] = Vec3::NAN; // NaN != NaN: 2 and 7 stay two vertices
        assert_eq!(merge_identical_vertices(&mut m), 1);
        assert_eq!(m.positions.len(), 7);
    }

    #[test]
    fn fans_duplicates_and_zero_area_faces_are_counted() {
        let mut m = tetra(false);
        m.indices.push([0, 2, 1]); // a duplicate: its three edges get a third use
        m.indices.push([1, 1, 2]); // zero area
        let r = survey(&m);
        assert_eq!((r.non_manifold_edges, r.degenerate_triangles, r.triangles), (3, 1, 6), "{r:?}");
        assert_eq!(Topology::total([r, r]).triangles, 12);
    }
}
