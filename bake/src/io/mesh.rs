//! Mesh files by extension: OBJ and glTF/glb in, OBJ and glb out; validation of what was read.

pub use super::gltf::MeshExtras;
use super::gltf::{encode_glb, is_glb, parse_gltf_with_policy};
use super::input::ReadPolicy;
use super::obj::{parse_obj, write_obj};
use crate::error::{Error, Result};
use crate::mesh::Mesh;
use std::path::Path;

/// A loaded mesh and the non-fatal problems met while loading it.
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The mesh, validated (indices in range, finite values, at least one triangle).
    pub mesh: Mesh,
    /// Non-fatal problems (skipped primitives, dropped attributes), one line each.
    pub warnings: Vec<String>,
    /// The file had no normals: [`LoadedMesh::mesh`]'s are computed (smooth, angle-weighted).
    pub normals_computed: bool,
}

/// Reads a mesh file (`.obj`, `.gltf`, `.glb`; glb is also recognised by its magic), validated,
/// with smooth normals computed when the file has none. Warnings go to stderr as
/// `kiln: warning: <file>: ...`; use [`load_mesh`] to handle them yourself.
pub fn read_mesh(path: &Path) -> Result<Mesh> {
    let loaded = load_mesh(path)?;
    for w in &loaded.warnings {
        eprintln!("kiln: warning: {}: {w}", path.display());
    }
    Ok(loaded.mesh)
}

/// Reads a mesh file like [`read_mesh`], returning the warnings instead of printing them. Files
/// the mesh refers to must be inside its folder ([`ReadPolicy::default`]).
pub fn load_mesh(path: &Path) -> Result<LoadedMesh> {
    load_mesh_with_policy(path, &ReadPolicy::default())
}

/// [`load_mesh`] with the folder the mesh's references must stay inside given by `policy`.
pub fn load_mesh_with_policy(path: &Path, policy: &ReadPolicy) -> Result<LoadedMesh> {
    let bytes = super::read_file(path)?;
    load_mesh_bytes_with_policy(path, &bytes, policy)
}

/// [`load_mesh`] from bytes in memory; `path` names the file in messages, picks the format by
/// extension and is the base for a `.gltf`'s external buffers.
pub fn load_mesh_bytes(path: &Path, bytes: &[u8]) -> Result<LoadedMesh> {
    load_mesh_bytes_with_policy(path, bytes, &ReadPolicy::default())
}

/// [`load_mesh_bytes`] with the folder the mesh's references must stay inside given by `policy`.
pub fn load_mesh_bytes_with_policy(path: &Path, bytes: &[u8], policy: &ReadPolicy) -> Result<LoadedMesh> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let mut warnings = Vec::new();
    if ext == "glb" && !is_glb(bytes) {
        // Without this a .glb with a damaged header is parsed as JSON and reported as such.
        let problem = if bytes.len() < 12 {
            format!("file is truncated ({} bytes, shorter than the 12-byte header)", bytes.len())
        } else {
            format!("wrong magic {:?} (expected \"glTF\")", String::from_utf8_lossy(&bytes[..4]))
        };
        return Err(Error::format(path, format!("invalid glb: {problem}")));
    }
    let mut mesh = if is_glb(bytes) || ext == "gltf" || ext == "glb" {
        parse_gltf_with_policy(path, bytes, policy, &mut warnings)?
    } else if ext == "obj" {
        parse_obj(path, bytes)?
    } else {
        return Err(Error::format(path, "not a mesh file kiln reads (expected .obj, .gltf or .glb)"));
    };
    mesh.validate().map_err(|m| Error::format(path, m))?;
    let normals_computed = mesh.normals.is_none();
    if normals_computed {
        mesh.normals = Some(crate::normals::smooth_normals(&mesh));
    }
    Ok(LoadedMesh { mesh, warnings, normals_computed })
}

/// Writes a mesh atomically as `.glb` (with `extras`) or `.obj` (TEXCOORD_1 and colours are not
/// representable in OBJ and are refused rather than dropped).
pub fn write_mesh(path: &Path, mesh: &Mesh, extras: &MeshExtras) -> Result<()> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "glb" => {
            let bytes = encode_glb(mesh, extras).map_err(|e| Error::format(path, e.to_string()))?;
            super::write_atomic(path, &bytes)
        }
        "obj" => {
            if extras.uv1.is_some() || extras.colors.is_some() {
                return Err(Error::format(
                    path,
                    "OBJ cannot store TEXCOORD_1 or vertex colours; write a .glb",
                ));
            }
            mesh.validate().map_err(|m| Error::format(path, m))?;
            super::write_atomic_with(path, |w| write_obj(w, mesh, None))
        }
        _ => Err(Error::format(path, "unsupported mesh output extension (use .glb or .obj)")),
    }
}
