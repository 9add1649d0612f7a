//! Test helpers: fixture loading (tobj), OBJ writing, the Python checkers and where they are.
#![allow(dead_code)]

use kiln_atlas::Atlas;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

// Where ../shared and the Python checkers are, and what a test does without them: kiln-bake's test
// helper, included rather than copied (it uses only std).
#[path = "../../../bake/tests/support/mod.rs"]
mod inputs;
#[allow(unused_imports)] // not every test binary that includes this module uses each of them
pub use inputs::{missing, python, shared_dir, shared_path, workspace};

/// `../shared/fixtures/meshes`, else [`missing`].
pub fn fixtures() -> Option<PathBuf> {
    shared_path("fixtures/meshes")
}

/// A triangulated OBJ: positions, triangles and (if every corner has one) UVs per position.
pub struct ObjMesh {
    pub positions: Vec<[f32; 3]>,
    pub indices: Vec<[u32; 3]>,
    pub uvs: Option<Vec<[f32; 2]>>,
}

/// Loads an OBJ (single index, so UVs follow positions; v flipped to the glTF convention).
pub fn load_obj(path: &Path) -> ObjMesh {
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, _) = tobj::load_obj(path, &opts).expect("fixture loads");
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    let mut uvs = Vec::new();
    let mut all_uv = true;
    for m in &models {
        let base = positions.len() as u32;
        let mesh = &m.mesh;
        for p in mesh.positions.chunks(3) {
            positions.push([p[0], p[1], p[2]]);
        }
        if mesh.texcoords.len() * 3 == mesh.positions.len() * 2 {
            for t in mesh.texcoords.chunks(2) {
                uvs.push([t[0], 1.0 - t[1]]);
            }
        } else {
            all_uv = false;
        }
        for f in mesh.indices.chunks(3) {
            indices.push([base + f[0], base + f[1], base + f[2]]);
        }
    }
    ObjMesh { positions, indices, uvs: (all_uv && !uvs.is_empty()).then_some(uvs) }
}

/// Writes the atlas as OBJ (v up in the file).
pub fn write_obj(path: &Path, positions: &[[f32; 3]], atlas: &Atlas) {
    let mut s = String::new();
    for v in &atlas.vertices {
        let p = positions[v.xref as usize];
        writeln!(s, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for v in &atlas.vertices {
        writeln!(s, "vt {} {}", v.uv[0], 1.0 - v.uv[1]).unwrap();
    }
    for f in &atlas.indices {
        writeln!(s, "f {0}/{0} {1}/{1} {2}/{2}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
    std::fs::write(path, s).expect("write obj");
}

/// Runs atlas_metrics.py on a file at 1024² and returns its JSON report.
pub fn metrics(python: &Path, mesh: &Path, padding: u32) -> serde_json::Value {
    metrics_at(python, mesh, "1024", padding)
}

/// Runs atlas_metrics.py on a file at `resolution` (`N` or `WxH`) and returns its JSON report.
pub fn metrics_at(python: &Path, mesh: &Path, resolution: &str, padding: u32) -> serde_json::Value {
    let tool = shared_dir().join("tools/atlas_metrics.py");
    let out = std::process::Command::new(python)
        .arg(tool)
        .arg(mesh)
        .args(["--resolution", resolution, "--padding", &padding.to_string()])
        .output()
        .expect("run atlas_metrics.py");
    assert!(
        out.status.success(),
        "atlas_metrics.py {}: {}",
        mesh.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("metrics JSON")
}

/// The PyPI xatlas run the comparisons use: `python -c XATLAS_SCRIPT in.obj out.obj` unwraps with
/// xatlas at 1024 / padding 4 (no brute force), writes its atlas as OBJ and prints
/// `{"width", "height", "seconds", "cpu_seconds", "vertices"}` (`generate` alone: wall, and CPU
/// time of the process's threads; the output vertex count).
pub const XATLAS_SCRIPT: &str = r#"
import json, sys, time
import numpy as np, xatlas
src, dst = sys.argv[1], sys.argv[2]
pos, faces = [], []
for line in open(src):
    p = line.split()
    if not p: continue
    if p[0] == 'v': pos.append([float(x) for x in p[1:4]])
    elif p[0] == 'f':
        idx = [int(t.split('/')[0]) for t in p[1:]]
        idx = [i - 1 if i > 0 else len(pos) + i for i in idx]
        for k in range(1, len(idx) - 1): faces.append([idx[0], idx[k], idx[k + 1]])
pos = np.asarray(pos, dtype=np.float32); faces = np.asarray(faces, dtype=np.uint32)
atlas = xatlas.Atlas(); atlas.add_mesh(pos, faces)
pack = xatlas.PackOptions(); pack.resolution = 1024; pack.padding = 4; pack.bruteForce = False
t = time.perf_counter(); c = time.process_time(); atlas.generate(pack_options=pack)
dt = time.perf_counter() - t; dc = time.process_time() - c
vmap, ind, uv = atlas[0]
with open(dst, 'w') as out:
    for v in pos[vmap]: out.write('v %r %r %r\n' % tuple(float(c) for c in v))
    for t in uv: out.write('vt %r %r\n' % (float(t[0]), 1.0 - float(t[1])))
    for f in ind + 1: out.write('f %d/%d %d/%d %d/%d\n' % (f[0], f[0], f[1], f[1], f[2], f[2]))
print(json.dumps({'width': atlas.width, 'height': atlas.height, 'seconds': dt, 'cpu_seconds': dc, 'vertices': len(vmap)}))
"#;
