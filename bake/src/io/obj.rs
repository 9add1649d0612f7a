//! Wavefront OBJ reading (via tobj) and writing.
//!
//! Reading merges every object/group into one [`Mesh`], one [`NamedRange`] per object. Faces with
//! more than three corners are triangulated by ear clipping in the plane of the polygon's Newell
//! normal, so concave polygons get a valid triangulation (a fan would fold over); a polygon that
//! ear clipping cannot finish (self-intersecting or degenerate) falls back to a fan. `v`, `vt`,
//! `vn` and negative (relative) indices are supported; `vt`'s v is flipped to the glTF
//! convention (v down) on read and back on write. Materials are ignored: `mtllib` is never
//! followed (the loader given to tobj refuses every file), so an OBJ cannot make kiln open a file.

use crate::error::{Error, Result};
use crate::mesh::{Mesh, NamedRange};
use glam::{Vec2, Vec3};
use std::io::Write;
use std::path::Path;

/// Parses OBJ text into a mesh. `path` is only used in error messages.
pub fn parse_obj(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    if let Err(e) = std::str::from_utf8(bytes) {
        return Err(Error::format(
            path,
            format!("not an OBJ mesh: the file is not text (invalid UTF-8 at byte {})", e.valid_up_to()),
        ));
    }
    check_face_indices(path, bytes)?;
    let options =
        tobj::LoadOptions { single_index: true, triangulate: false, ignore_points: true, ignore_lines: true };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| Error::format(path, format!("invalid OBJ: {e}")))?;
    let mut mesh = Mesh::default();
    let any_uv = models.iter().any(|m| !m.mesh.texcoords.is_empty());
    let all_normals = !models.is_empty() && models.iter().all(|m| !m.mesh.normals.is_empty());
    let mut uvs: Vec<Vec2> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let base = mesh.positions.len() as u32;
        let n = m.positions.len() / 3;
        if m.positions.len() % 3 != 0
            || (!m.texcoords.is_empty() && m.texcoords.len() != 2 * n)
            || (!m.normals.is_empty() && m.normals.len() != 3 * n)
        {
            return Err(Error::format(
                path,
                format!("object '{}' mixes faces with and without vt/vn indices", model.name),
            ));
        }
        mesh.positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if any_uv {
            if m.texcoords.is_empty() {
                uvs.extend(std::iter::repeat_n(Vec2::ZERO, n));
            } else {
                uvs.extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], 1.0 - t[1])));
            }
        }
        if all_normals {
            normals.extend(m.normals.chunks_exact(3).map(|v| Vec3::new(v[0], v[1], v[2])));
        }
        let start = mesh.indices.len() as u32;
        let check = |i: u32| -> Result<u32> {
            if (i as usize) < n {
                Ok(base + i)
            } else {
                Err(Error::format(path, format!("face index {} is out of range ({} vertices)", i + 1, n)))
            }
        };
        let mut corner = 0usize;
        let arities: Vec<u32> =
            if m.face_arities.is_empty() { vec![3; m.indices.len() / 3] } else { m.face_arities.clone() };
        let mut polygon = Vec::new();
        for &arity in &arities {
            let arity = arity as usize;
            if corner + arity > m.indices.len() {
                return Err(Error::format(path, "face list is truncated"));
            }
            polygon.clear();
            for &i in &m.indices[corner..corner + arity] {
                polygon.push(check(i)?);
            }
            corner += arity;
            if arity < 3 {
                continue;
            }
            triangulate_polygon(&mesh.positions, &polygon, &mut mesh.indices);
        }
        mesh.ranges.push(NamedRange {
            name: model.name.clone(),
            start,
            count: mesh.indices.len() as u32 - start,
        });
    }
    mesh.ranges.retain(|r| r.count > 0);
    if any_uv {
        mesh.uvs = Some(uvs);
    }
    if all_normals {
        mesh.normals = Some(normals);
    }
    if mesh.indices.is_empty() {
        return Err(Error::format(path, "contains no triangles (not an OBJ mesh, or only points/lines)"));
    }
    Ok(mesh)
}

/// Checks every `f` and `l` corner's `v/vt/vn` indices before tobj sees them: a positive index against
/// the elements the whole file defines, a negative (relative) one against those defined above its
/// line. tobj turns index 0 into "missing" (a face silently loses its UVs) and an index outside
/// the file into an arithmetic overflow (a panic, or a wrapped index that reads the wrong
/// element). Indices that are not integers are left to tobj's own parse error.
fn check_face_indices(path: &Path, bytes: &[u8]) -> Result<()> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    // parse_obj has checked that the file is UTF-8, and so is each of its lines.
    let lines = || bytes.split(|&b| b == b'\n').map(|l| std::str::from_utf8(l).unwrap_or_default());
    let kind_of = |word: Option<&str>| match word {
        Some("v") => Some(0),
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    };
    let mut totals = [0i64; 3];
    for line in lines() {
        if let Some(k) = kind_of(line.split_whitespace().next()) {
            totals[k] += 1;
        }
    }
    let mut above = [0i64; 3];
    for (number, line) in lines().enumerate() {
        let mut words = line.split_whitespace();
        let first = words.next();
        if let Some(k) = kind_of(first) {
            above[k] += 1;
        }
        // tobj resolves `l` (line) corners like face corners, even when it ignores lines.
        if first != Some("f") && first != Some("l") {
            continue;
        }
        for word in words {
            for (kind, field) in word.split('/').enumerate().take(3) {
                let Ok(index) = field.parse::<i64>() else { continue };
                let (resolved, defined) =
                    if index < 0 { (above[kind] + index, above[kind]) } else { (index - 1, totals[kind]) };
                if index == 0 || !(0..defined).contains(&resolved) {
                    return Err(Error::format(
                        path,
                        format!(
                            "line {}: face {} index {index} is out of range ({defined} defined{})",
                            number + 1,
                            KINDS[kind],
                            if index < 0 { " above it" } else { "" }
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Triangulates a simple polygon (vertex indices into `positions`) into `out`.
///
/// Ear clipping in the plane of the Newell normal: O(n²) per polygon, which is fine for the
/// quads and n-gons of real assets. Falls back to a fan when no ear can be found.
pub fn triangulate_polygon(positions: &[Vec3], polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    let n = polygon.len();
    if n == 3 {
        out.push([polygon[0], polygon[1], polygon[2]]);
        return;
    }
    let p = |i: u32| positions[i as usize];
    // Newell normal: robust for non-planar and concave polygons.
    let mut normal = Vec3::ZERO;
    for k in 0..n {
        let a = p(polygon[k]);
        let b = p(polygon[(k + 1) % n]);
        normal += Vec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
    }
    if normal.length_squared() == 0.0 || !normal.is_finite() {
        fan(polygon, out);
        return;
    }
    let normal = normal.normalize();
    let u_axis = normal.any_orthonormal_vector();
    let v_axis = normal.cross(u_axis);
    let flat: Vec<Vec2> = polygon.iter().map(|&i| Vec2::new(p(i).dot(u_axis), p(i).dot(v_axis))).collect();
    let mut remaining: Vec<usize> = (0..n).collect();
    let cross = |a: Vec2, b: Vec2, c: Vec2| (b - a).perp_dot(c - a);
    let mut emitted = Vec::with_capacity(n - 2);
    while remaining.len() > 3 {
        let m = remaining.len();
        let ear = (0..m).find(|&k| {
            let (ia, ib, ic) = (remaining[(k + m - 1) % m], remaining[k], remaining[(k + 1) % m]);
            let (a, b, c) = (flat[ia], flat[ib], flat[ic]);
            if cross(a, b, c) <= 0.0 {
                return false; // reflex or degenerate corner
            }
            remaining.iter().all(|&j| {
                if j == ia || j == ib || j == ic {
                    return true;
                }
                let q = flat[j];
                !(cross(a, b, q) >= 0.0 && cross(b, c, q) >= 0.0 && cross(c, a, q) >= 0.0)
            })
        });
        let Some(k) = ear else {
            fan(polygon, out);
            return;
        };
        let (ia, ib, ic) = (remaining[(k + m - 1) % m], remaining[k], remaining[(k + 1) % m]);
        emitted.push([polygon[ia], polygon[ib], polygon[ic]]);
        remaining.remove(k);
    }
    emitted.push([polygon[remaining[0]], polygon[remaining[1]], polygon[remaining[2]]]);
    out.extend(emitted);
}

fn fan(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..polygon.len() - 1 {
        out.push([polygon[0], polygon[k], polygon[k + 1]]);
    }
}

/// Writes a mesh as OBJ text: one `o` per named range, `v`, `vt` (v flipped back to OBJ's v-up),
/// `vn`, and `f` with shared indices. `uvs` overrides the mesh's UVs when given (e.g. a new atlas).
pub fn write_obj(w: &mut dyn Write, mesh: &Mesh, uvs: Option<&[Vec2]>) -> std::io::Result<()> {
    writeln!(w, "# written by kiln {}", env!("CARGO_PKG_VERSION"))?;
    for p in &mesh.positions {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
    }
    let uvs = uvs.or(mesh.uvs.as_deref());
    if let Some(uvs) = uvs {
        for t in uvs {
            writeln!(w, "vt {} {}", t.x, 1.0 - t.y)?;
        }
    }
    if let Some(normals) = &mesh.normals {
        for n in normals {
            writeln!(w, "vn {} {} {}", n.x, n.y, n.z)?;
        }
    }
    let corner = |i: u32| -> String {
        let i = i + 1;
        match (uvs.is_some(), mesh.normals.is_some()) {
            (true, true) => format!("{i}/{i}/{i}"),
            (true, false) => format!("{i}/{i}"),
            (false, true) => format!("{i}//{i}"),
            (false, false) => format!("{i}"),
        }
    };
    let whole = [NamedRange { name: "mesh".into(), start: 0, count: mesh.indices.len() as u32 }];
    let ranges = if mesh.ranges.is_empty() { &whole[..] } else { &mesh.ranges[..] };
    for r in ranges {
        let name = if r.name.is_empty() { "mesh" } else { r.name.as_str() };
        writeln!(w, "o {name}")?;
        for t in &mesh.indices[r.start as usize..(r.start + r.count) as usize] {
            writeln!(w, "f {} {} {}", corner(t[0]), corner(t[1]), corner(t[2]))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `mtllib` naming a file outside the folder, or an endless device, is not opened: the OBJ
    /// loads without its materials.
    #[test]
    fn mtllib_is_never_followed() {
        let text = b"mtllib ../../../../etc/passwd\nmtllib /dev/zero\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let mesh = parse_obj(Path::new("/nowhere/m.obj"), text).unwrap();
        assert_eq!(mesh.indices.len(), 1);
    }
}
