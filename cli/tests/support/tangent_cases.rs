//! Meshes whose baked TANGENT is compared with Blender's `calc_tangents`
//! (`cli/tests/tangents_blender.rs`, reference made by `refgen/blender/tangents.sh`).
//!
//! Each case is a low mesh with normals and UVs that kiln bakes with its own UVs
//! (`use_existing_uvs`), so the glb it writes carries kiln's tangents for exactly these corners:
//!
//! - `hard_cube`: flat faces (a normal split at every edge) laid out as a cross, so faces that
//!   are neighbours in UV meet at hard edges; two faces' UVs turned a quarter.
//! - `seam_sphere`: a smooth UV sphere, seamed at u = 0/1 and with one pole vertex per segment.
//! - `mirrored_bump`: a smooth bump whose UVs are mirrored at x = 0 (u = |x|) and at z = 0
//!   (v = |z|), so the bitangent sign flips across a row and a column of shared vertices.
//!
//! Everything is a pure function of the constants below.

use glam::{Vec2, Vec3};
use kiln_bake::io::mesh::{write_mesh, MeshExtras};
use kiln_bake::mesh::Mesh;
use std::path::Path;

/// The generated cases, by name.
pub fn cases() -> Vec<(&'static str, Mesh)> {
    vec![("hard_cube", hard_cube()), ("seam_sphere", seam_sphere()), ("mirrored_bump", mirrored_bump())]
}

/// Writes each case's `<name>_low.glb` and `<name>.bake.toml` (a normal bake at 32² that keeps
/// the mesh's UVs; the mesh is its own high mesh) into `dir`.
pub fn write_cases(dir: &Path) -> kiln_bake::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| kiln_bake::Error::io(dir, e))?;
    let mut configs = Vec::new();
    for (name, mesh) in cases() {
        write_mesh(&dir.join(format!("{name}_low.glb")), &mesh, &MeshExtras::default())?;
        let config = dir.join(format!("{name}.bake.toml"));
        let text = format!(
            "schema = 1\nname = \"{name}\"\n\n[inputs]\nlow = \"{name}_low.glb\"\nhigh = \"{name}_low.glb\"\n\n\
             [atlas]\nuse_existing_uvs = true\nresolution = 32\n\n[maps.normal]\n"
        );
        std::fs::write(&config, text).map_err(|e| kiln_bake::Error::io(&config, e))?;
        configs.push(config);
    }
    Ok(configs)
}

/// The unit cube with flat faces; UVs a cross of 4 × 3 cells.
fn hard_cube() -> Mesh {
    // (normal, u axis, v axis, UV cell (column, row), quarter turns of the UVs)
    let faces = [
        (Vec3::Z, Vec3::X, Vec3::Y, (1, 1), 0),
        (Vec3::X, -Vec3::Z, Vec3::Y, (2, 1), 0),
        (-Vec3::Z, -Vec3::X, Vec3::Y, (3, 1), 0),
        (-Vec3::X, Vec3::Z, Vec3::Y, (0, 1), 0),
        (Vec3::Y, Vec3::X, -Vec3::Z, (1, 0), 1),
        (-Vec3::Y, Vec3::X, Vec3::Z, (1, 2), 3),
    ];
    let mut mesh = Mesh { normals: Some(Vec::new()), uvs: Some(Vec::new()), ..Mesh::default() };
    let cell = Vec2::new(0.25, 1.0 / 3.0);
    for (n, ua, va, (col, row), turns) in faces {
        let base = mesh.positions.len() as u32;
        for (s, t) in [(-0.5f32, -0.5f32), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
            mesh.positions.push(n * 0.5 + ua * s + va * t);
            mesh.normals.as_mut().unwrap().push(n);
            let mut local = Vec2::new(s, t);
            for _ in 0..turns {
                local = Vec2::new(-local.y, local.x);
            }
            // v down in glTF: image up is +t.
            let uv = (Vec2::new(col as f32, row as f32) + Vec2::new(local.x + 0.5, 0.5 - local.y)) * cell;
            mesh.uvs.as_mut().unwrap().push(uv);
        }
        mesh.indices.push([base, base + 1, base + 2]);
        mesh.indices.push([base, base + 2, base + 3]);
    }
    mesh
}

/// A radius-0.5 UV sphere: 16 segments, 8 rings, smooth normals.
fn seam_sphere() -> Mesh {
    let (segments, rings) = (16u32, 8u32);
    let mut mesh = Mesh { normals: Some(Vec::new()), uvs: Some(Vec::new()), ..Mesh::default() };
    let point = |i: u32, j: u32| {
        let phi = std::f32::consts::TAU * i as f32 / segments as f32;
        let theta = std::f32::consts::PI * j as f32 / rings as f32;
        Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin())
    };
    // Ring vertices (j = 1..rings-1) for i = 0..=segments (i = segments repeats i = 0 at u = 1).
    let ring_index = |i: u32, j: u32| (j - 1) * (segments + 1) + i;
    for j in 1..rings {
        for i in 0..=segments {
            let n = point(i, j);
            mesh.positions.push(n * 0.5);
            mesh.normals.as_mut().unwrap().push(n);
            mesh.uvs.as_mut().unwrap().push(Vec2::new(i as f32 / segments as f32, j as f32 / rings as f32));
        }
    }
    for j in 1..rings - 1 {
        for i in 0..segments {
            let (a, b) = (ring_index(i, j), ring_index(i + 1, j));
            let (c, d) = (ring_index(i + 1, j + 1), ring_index(i, j + 1));
            mesh.indices.push([a, d, c]);
            mesh.indices.push([a, c, b]);
        }
    }
    // One pole vertex per segment, at the segment's middle u.
    for (pole_j, ring_j) in [(0, 1), (rings, rings - 1)] {
        for i in 0..segments {
            let n = point(0, pole_j);
            let p = mesh.positions.len() as u32;
            mesh.positions.push(n * 0.5);
            mesh.normals.as_mut().unwrap().push(n);
            let u = (i as f32 + 0.5) / segments as f32;
            mesh.uvs.as_mut().unwrap().push(Vec2::new(u, pole_j as f32 / rings as f32));
            let (a, b) = (ring_index(i, ring_j), ring_index(i + 1, ring_j));
            mesh.indices.push(if pole_j == 0 { [p, a, b] } else { [p, b, a] });
        }
    }
    mesh
}

/// A 2 × 2 heightfield y = 0.3 (1 − x²)(1 − z²) over a 10 × 10 grid, with analytic normals and
/// UVs mirrored at both axes.
fn mirrored_bump() -> Mesh {
    let n = 10u32;
    let mut mesh = Mesh { normals: Some(Vec::new()), uvs: Some(Vec::new()), ..Mesh::default() };
    for j in 0..=n {
        for i in 0..=n {
            let x = -1.0 + 2.0 * i as f32 / n as f32;
            let z = -1.0 + 2.0 * j as f32 / n as f32;
            let y = 0.3 * (1.0 - x * x) * (1.0 - z * z);
            let (dx, dz) = (-0.6 * x * (1.0 - z * z), -0.6 * z * (1.0 - x * x));
            mesh.positions.push(Vec3::new(x, y, z));
            mesh.normals.as_mut().unwrap().push(Vec3::new(-dx, 1.0, -dz).normalize());
            mesh.uvs.as_mut().unwrap().push(Vec2::new(0.05 + 0.9 * x.abs(), 0.05 + 0.9 * z.abs()));
        }
    }
    let row = n + 1;
    for j in 0..n {
        for i in 0..n {
            let q = j * row + i;
            // Counter-clockwise seen from +y.
            mesh.indices.push([q, q + row, q + row + 1]);
            mesh.indices.push([q, q + row + 1, q + 1]);
        }
    }
    mesh
}
