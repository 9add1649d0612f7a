//! What is wrong with a mesh's geometry, for the reports of `kiln ao`, `kiln normal` and
//! `kiln bake`: zero-area triangles (skipped by the rasterizer, never hit by rays), open and
//! non-manifold edges, and edges whose two triangles wind the same way (inconsistent winding).
//! None of these stops a bake; the counts say what the bakers skipped or worked around.
//!
//! Edges are counted over welded positions (`kiln_bake::weld`, tolerance 1e-6 of the bounding
//! box diagonal), as `kiln info` counts them; triangles whose corners weld together are left out
//! of the edge counts. Cost: one weld and one hash map over the edges, O(n).

use kiln_bake::weld::{weld_positions, DEFAULT_RELATIVE_TOLERANCE};
use kiln_bake::Mesh;
use std::collections::HashMap;

/// Geometry counts of one mesh.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GeometryReport {
    /// Triangles.
    pub triangles: usize,
    /// Zero-area triangles (repeated or collinear corners): no texels, no hits.
    pub degenerate_triangles: usize,
    /// Edges used by one triangle.
    pub boundary_edges: usize,
    /// Edges used by more than two triangles (fans, duplicated faces).
    pub non_manifold_edges: usize,
    /// Edges shared by two triangles that traverse it in the same direction (one is flipped).
    pub inconsistent_winding_edges: usize,
}

/// Counts `mesh`'s geometry problems.
pub fn survey(mesh: &Mesh) -> GeometryReport {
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
    let mut r = GeometryReport {
        triangles: mesh.indices.len(),
        degenerate_triangles: mesh.degenerate_triangles().len(),
        ..GeometryReport::default()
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

/// The sum of several meshes' counts (occluders).
pub fn total(reports: impl IntoIterator<Item = GeometryReport>) -> GeometryReport {
    reports.into_iter().fold(GeometryReport::default(), |a, b| GeometryReport {
        triangles: a.triangles + b.triangles,
        degenerate_triangles: a.degenerate_triangles + b.degenerate_triangles,
        boundary_edges: a.boundary_edges + b.boundary_edges,
        non_manifold_edges: a.non_manifold_edges + b.non_manifold_edges,
        inconsistent_winding_edges: a.inconsistent_winding_edges + b.inconsistent_winding_edges,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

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
        assert_eq!(clean, GeometryReport { triangles: 4, ..GeometryReport::default() });
        let flipped = survey(&tetra(true));
        assert_eq!(flipped.inconsistent_winding_edges, 3, "{flipped:?}");
    }

    #[test]
    fn fans_duplicates_and_zero_area_faces_are_counted() {
        let mut m = tetra(false);
        m.indices.push([0, 2, 1]); // a duplicate: its three edges get a third use
        m.indices.push([1, 1, 2]); // zero area
        let r = survey(&m);
        assert_eq!((r.non_manifold_edges, r.degenerate_triangles, r.triangles), (3, 1, 6), "{r:?}");
    }
}
