//! A subdivided square with UVs over [0, 1]², shared by the AO tests.

use glam::{Vec2, Vec3};
use kiln_bake::mesh::Mesh;

/// A square in the plane through `centre` spanned by `u` and `v` (half-sizes included), normal
/// `u × v`, UVs covering [0, 1]², subdivided into `n × n` quads.
pub fn quad(centre: Vec3, u: Vec3, v: Vec3, n: u32) -> Mesh {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (s, t) = (i as f32 / n as f32, j as f32 / n as f32);
            positions.push(centre + u * (2.0 * s - 1.0) + v * (2.0 * t - 1.0));
            uvs.push(Vec2::new(s, t));
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            indices.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            indices.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let nrm = u.cross(v).normalize();
    Mesh {
        normals: Some(vec![nrm; positions.len()]),
        positions,
        uvs: Some(uvs),
        indices,
        ..Default::default()
    }
}
