//! What each fuzz target checks, one function per target taking the raw input bytes.
//!
//! The libFuzzer binaries in `fuzz_targets/` call these, and the workspace test
//! `tests/fuzz_corpus.rs` includes this file and replays every file of `fuzz/corpus/<target>/`
//! through the same functions, so CI exercises the whole corpus without a fuzzer. A check
//! panics (the fuzzer's crash signal) when kiln panics or when an invariant fails:
//! - a loader either returns a mesh that passes `Mesh::validate` (with finite unit normals and
//!   named ranges covering its triangles) or an error whose one-line message names the file;
//! - what a loader returned survives a glb write and re-read with the same triangles;
//! - the rasterizer emits every sub-sample at most once, inside the texture, with finite,
//!   normalised barycentrics, and covers every sub-sample point that lies clearly inside a
//!   non-degenerate UV triangle.

use glam::{Vec2, Vec3};
use kiln_bake::io::mesh::{load_mesh_bytes, MeshExtras};
use kiln_bake::mesh::Mesh;
use kiln_bake::raster::Rasterizer;
use kiln_bake::texture::{Texture, TextureFormat};
use std::path::Path;

/// The folder fuzz inputs pretend to live in: it does not exist, so a `.gltf` naming an
/// external buffer cannot read the machine's files.
const FAKE_DIR: &str = "/nonexistent-kiln-fuzz";

/// OBJ text through `load_mesh_bytes` (the path every command takes).
pub fn obj(data: &[u8]) {
    mesh_file(&Path::new(FAKE_DIR).join("input.obj"), data);
}

/// glTF JSON or glb bytes through `load_mesh_bytes`.
pub fn gltf(data: &[u8]) {
    let name = if data.starts_with(b"glTF") { "input.glb" } else { "input.gltf" };
    mesh_file(&Path::new(FAKE_DIR).join(name), data);
}

fn mesh_file(path: &Path, data: &[u8]) {
    match load_mesh_bytes(path, data) {
        Ok(loaded) => {
            check_mesh(&loaded.mesh);
            for w in &loaded.warnings {
                assert!(!w.contains('\n'), "warning spans lines: {w:?}");
            }
            round_trip_glb(&loaded.mesh);
        }
        Err(e) => check_error(path, &e),
    }
}

/// The CLI prints errors as `kiln: <message>` on one line; the message must name the file.
fn check_error(path: &Path, e: &kiln_bake::Error) {
    let msg = e.to_string();
    assert!(msg.starts_with(&path.display().to_string()), "error does not name the file: {msg:?}");
    assert!(!msg.contains('\n'), "error spans lines: {msg:?}");
}

fn check_mesh(mesh: &Mesh) {
    if let Err(m) = mesh.validate() {
        panic!("loader returned an invalid mesh: {m}");
    }
    let normals = mesh.normals.as_ref().expect("loaded meshes always have normals");
    for (i, n) in normals.iter().enumerate() {
        assert!(n.is_finite(), "vertex {i} normal {n:?}");
    }
    let mut next = 0u32;
    for r in &mesh.ranges {
        assert_eq!(r.start, next, "named ranges must be contiguous and in order");
        next = r.start.checked_add(r.count).expect("range end overflows");
    }
    if !mesh.ranges.is_empty() {
        assert_eq!(next as usize, mesh.indices.len(), "named ranges must cover every triangle");
    }
    // What `kiln info` computes on every mesh must not panic either.
    let _ = mesh.degenerate_triangles();
    let _ = kiln_bake::weld::survey(mesh);
}

/// A loaded mesh written as glb and read back keeps its triangles corner for corner.
fn round_trip_glb(mesh: &Mesh) {
    let bytes = kiln_bake::io::gltf::encode_glb(mesh, &MeshExtras::default()).expect("glb encode");
    let back = load_mesh_bytes(Path::new("roundtrip.glb"), &bytes).expect("re-reading kiln's own glb").mesh;
    assert_eq!(back.indices.len(), mesh.indices.len(), "triangle count changed through glb");
    for (t, (a, b)) in mesh.indices.iter().zip(&back.indices).enumerate() {
        for k in 0..3 {
            let (pa, pb) = (mesh.positions[a[k] as usize], back.positions[b[k] as usize]);
            assert!(pa.to_array() == pb.to_array(), "triangle {t} corner {k}: {pa:?} became {pb:?}");
        }
    }
}

/// A little-endian cursor over the fuzz input that yields zeros once exhausted.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Builds a small mesh with UVs from the input: a header (width, height, supersampling, flags),
/// then vertices (quantised positions and UVs in [-1, 2], or raw f32 bit patterns when flag bit 0
/// is set), then triangles as vertex indices modulo the vertex count.
fn uv_mesh(data: &[u8]) -> (Mesh, u32, u32, u32) {
    let mut b = Bytes(data);
    let width = 1 + (b.u8() % 64) as u32;
    let height = 1 + (b.u8() % 64) as u32;
    let supersample = 1 + (b.u8() % 4) as u32;
    let flags = b.u8();
    let raw = flags & 1 != 0;
    let with_normals = flags & 2 != 0;
    let vertex_count = 3 + (b.u8() % 30) as usize;
    let mut mesh = Mesh::default();
    let mut uvs = Vec::new();
    let mut normals = Vec::new();
    for _ in 0..vertex_count {
        if raw {
            mesh.positions.push(Vec3::new(b.f32(), b.f32(), b.f32()));
            uvs.push(Vec2::new(b.f32(), b.f32()));
        } else {
            let q = |v: u8| (v as i8) as f32 / 16.0;
            mesh.positions.push(Vec3::new(q(b.u8()), q(b.u8()), q(b.u8())));
            let uv = |v: u16| v as f32 / 65535.0 * 3.0 - 1.0;
            uvs.push(Vec2::new(uv(b.u16()), uv(b.u16())));
        }
        if with_normals {
            let q = |v: u8| (v as i8) as f32 / 127.0;
            normals.push(Vec3::new(q(b.u8()), q(b.u8()), q(b.u8())));
        }
    }
    mesh.uvs = Some(uvs);
    if with_normals {
        mesh.normals = Some(normals);
    }
    while !b.is_empty() && mesh.indices.len() < 24 {
        let n = vertex_count as u8;
        mesh.indices.push([b.u8() % n, b.u8() % n, b.u8() % n].map(u32::from));
    }
    if mesh.indices.is_empty() {
        mesh.indices = (0..vertex_count as u32 / 3).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    }
    (mesh, width, height, supersample)
}

/// The texel rasterizer on random UV triangles.
pub fn raster(data: &[u8]) {
    let (mesh, width, height, n) = uv_mesh(data);
    let rasterizer = match Rasterizer::new(&mesh, width, height, n) {
        Ok(r) => r,
        Err(e) => {
            assert!(mesh.validate().is_err(), "rasterizer refused a valid mesh: {e}");
            return;
        }
    };
    let samples = rasterizer.rasterize_all();
    let nn = (n * n) as usize;
    let mut seen = vec![false; width as usize * height as usize * nn];
    let mut inside = vec![false; seen.len()];
    let uvs = mesh.uvs.as_ref().unwrap();
    for s in &samples {
        assert!(s.x < width && s.y < height && (s.sub as usize) < nn, "sample out of the texture: {s:?}");
        let slot = (s.y as usize * width as usize + s.x as usize) * nn + s.sub as usize;
        assert!(!seen[slot], "texel ({}, {}) sub {} emitted twice", s.x, s.y, s.sub);
        seen[slot] = true;
        inside[slot] = s.inside;
        assert!((s.triangle as usize) < mesh.indices.len());
        let w = s.barycentrics;
        assert!(w.iter().all(|v| v.is_finite() && *v >= -1e-3), "barycentrics {w:?}");
        assert!((w[0] + w[1] + w[2] - 1.0).abs() < 1e-3, "barycentrics {w:?} do not sum to 1");
        assert!(s.uv.is_finite() && s.normal.is_finite() && s.geometric_normal.is_finite(), "{s:?}");
        if !raw_input(data) {
            assert!(s.position.is_finite(), "{s:?}");
            let len = s.normal.length();
            assert!(len == 0.0 || (len - 1.0).abs() < 1e-3, "normal not unit: {s:?}");
        }
        // The UV recorded is the one the barycentrics interpolate.
        let idx = mesh.indices[s.triangle as usize];
        let uv = uvs[idx[0] as usize] * w[0] + uvs[idx[1] as usize] * w[1] + uvs[idx[2] as usize] * w[2];
        let tol = 2e-3 * (1.0 + uv.abs().max_element());
        assert!(
            (uv - s.uv).abs().max_element() < tol,
            "uv {:?} but barycentrics {w:?} give {uv:?} on UV triangle {:?} ({width}x{height}, inside {})",
            s.uv,
            idx.map(|i| uvs[i as usize]),
            s.inside
        );
        if s.inside {
            let i = s.sub % n;
            let j = s.sub / n;
            let p = Vec2::new(
                (s.x as f32 + (i as f32 + 0.5) / n as f32) / width as f32,
                (s.y as f32 + (j as f32 + 0.5) / n as f32) / height as f32,
            );
            assert!((p - s.uv).abs().max_element() < 1e-4, "inside sample at {:?}, point is {p:?}", s.uv);
        }
    }
    // Every sub-sample point clearly inside a rasterizable triangle is covered.
    let degenerate = mesh.degenerate_triangles();
    for (t, tri) in mesh.indices.iter().enumerate() {
        if degenerate.contains(&(t as u32)) {
            continue;
        }
        let c = tri.map(|i| uvs[i as usize]);
        if c.iter().any(|p| p.abs().max_element() > 16.0) {
            continue;
        }
        let px = c.map(|p| [p.x as f64 * width as f64, p.y as f64 * height as f64]);
        for y in 0..height {
            for x in 0..width {
                for s in 0..nn {
                    let (i, j) = (s as u32 % n, s as u32 / n);
                    let q = [x as f64 + (i as f64 + 0.5) / n as f64, y as f64 + (j as f64 + 0.5) / n as f64];
                    if clearly_inside(px, q, 0.01) {
                        let slot = (y as usize * width as usize + x as usize) * nn + s;
                        assert!(
                            inside[slot],
                            "triangle {t} contains texel ({x}, {y}) sub {s} but it is not covered"
                        );
                    }
                }
            }
        }
    }
}

fn raw_input(data: &[u8]) -> bool {
    data.get(3).is_some_and(|f| f & 1 != 0)
}

/// Whether `q` lies inside triangle `p` (either winding) by more than `margin` from every edge.
fn clearly_inside(p: [[f64; 2]; 3], q: [f64; 2], margin: f64) -> bool {
    let area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
    if area.abs() < 1e-6 {
        return false;
    }
    (0..3).all(|k| {
        let (a, b) = (p[k], p[(k + 1) % 3]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        let cross = e[0] * (q[1] - a[1]) - e[1] * (q[0] - a[0]);
        len > 0.0 && cross * area.signum() / len > margin
    })
}

/// A DDS file through the texture reader, then every level through its decoder.
pub fn dds(data: &[u8]) {
    texture_file(&Path::new(FAKE_DIR).join("input.dds"), data, kiln_bake::io::dds::encode_dds);
}

/// A KTX2 file through the texture reader, then every level through its decoder.
pub fn ktx2(data: &[u8]) {
    texture_file(&Path::new(FAKE_DIR).join("input.ktx2"), data, kiln_bake::io::ktx2::encode_ktx2);
}

/// A texture the reader accepts is valid, decodes level by level to finite values, and comes
/// back unchanged through kiln's own writer for the same container.
fn texture_file(path: &Path, data: &[u8], encode: fn(&Texture) -> kiln_bake::Result<Vec<u8>>) {
    let tex = match Texture::from_file_bytes(path, data) {
        Ok(t) => t,
        Err(e) => return check_error(path, &e),
    };
    if let Err(m) = tex.validate() {
        panic!("reader returned an invalid texture: {m}");
    }
    for i in 0..tex.levels.len() {
        let img = tex.level_image(i).unwrap_or_else(|e| panic!("level {i} of a valid texture: {e}"));
        assert_eq!((img.width, img.height), tex.level_dims(i));
        assert_eq!(img.data.len(), (img.width * img.height * img.channels) as usize);
        if !tex.format.is_float() {
            assert!(img.data.iter().all(|v| (0.0..=1.0).contains(v)), "level {i} out of [0, 1]");
        } else if tex.format.is_bc6h() {
            assert!(img.data.iter().all(|v| v.is_finite()), "BC6H level {i} decodes to non-finite values");
        }
    }
    let bytes = encode(&tex).expect("re-encoding a texture kiln read");
    let back = Texture::from_file_bytes(path, &bytes).expect("re-reading kiln's own texture");
    assert!(back == tex, "texture changed through kiln's writer");
}

/// Every BC decoder on arbitrary blocks: byte 0 picks the format, bytes 1-2 the size (1 to 32
/// texels), the rest is the level data (zero-padded to the size the level needs). Besides not
/// panicking, each format's decode must agree with its parts: BC3 = BC1 colour (always
/// four-colour) + BC4 alpha, BC4 fills R only, BC5 = two BC4 channels, BC7 mode byte 0 (reserved)
/// decodes to transparent black.
pub fn bc(data: &[u8]) {
    use kiln_bake::bc;
    let formats =
        [TextureFormat::Bc1, TextureFormat::Bc3, TextureFormat::Bc4, TextureFormat::Bc5, TextureFormat::Bc7];
    let mut b = Bytes(data);
    let format = formats[b.u8() as usize % formats.len()];
    let (w, h) = (1 + (b.u8() % 32) as u32, 1 + (b.u8() % 32) as u32);
    let need = format.level_bytes(w, h);
    let mut level = b.0.to_vec();
    // A wrong length must be refused, never read out of bounds.
    if level.len() != need {
        assert!(bc::decode(format, &level, w, h).is_err(), "{format}: wrong-length level accepted");
    }
    level.resize(need, 0);
    let rgba = bc::decode(format, &level, w, h).expect("a level of the right length decodes");
    assert_eq!(rgba.len(), (w * h * 4) as usize);
    let unit = format.unit_bytes();
    let bw = w.div_ceil(4) as usize;
    for (k, block) in level.chunks_exact(unit).enumerate() {
        let (bx, by) = (k % bw, k / bw);
        let texels = match format {
            TextureFormat::Bc1 => bc::bc1::decode_block(block),
            TextureFormat::Bc3 => bc::bc3::decode_block(block),
            TextureFormat::Bc4 => bc::bc4::decode_block(block),
            TextureFormat::Bc5 => bc::bc5::decode_block(block),
            _ => bc::bc7::decode_block(block),
        };
        match format {
            TextureFormat::Bc1 => {
                for t in &texels {
                    assert!(t[3] == 255 || *t == [0, 0, 0, 0], "BC1 alpha is 0 (black) or 255: {t:?}");
                }
            }
            TextureFormat::Bc3 => {
                let c0 = u16::from_le_bytes([block[8], block[9]]);
                let c1 = u16::from_le_bytes([block[10], block[11]]);
                let pal = kiln_bake::bc::palette::bc1_palette_u8(c0, c1, true);
                let bits = u32::from_le_bytes([block[12], block[13], block[14], block[15]]);
                let alpha = bc::bc4::decode_channel(&block[..8]);
                for (i, t) in texels.iter().enumerate() {
                    let c = pal[(bits >> (2 * i)) as usize & 3];
                    assert_eq!(t[..3], c[..3], "BC3 colour is BC1 four-colour mode");
                    assert_eq!(t[3], alpha[i], "BC3 alpha is BC4");
                }
            }
            TextureFormat::Bc4 => {
                let r = bc::bc4::decode_channel(block);
                for (i, t) in texels.iter().enumerate() {
                    assert_eq!(*t, [r[i], 0, 0, 255]);
                }
            }
            TextureFormat::Bc5 => {
                let (r, g) = (bc::bc4::decode_channel(&block[..8]), bc::bc4::decode_channel(&block[8..]));
                for (i, t) in texels.iter().enumerate() {
                    assert_eq!(*t, [r[i], g[i], 0, 255]);
                }
            }
            _ => {
                if block[0] == 0 {
                    assert!(texels.iter().all(|t| *t == [0, 0, 0, 0]), "BC7 reserved mode 0 decodes to zero");
                }
            }
        }
        // The level decode places each block where it belongs, cropped to the level.
        for y in 0..4 {
            for x in 0..4 {
                let (px, py) = (bx * 4 + x, by * 4 + y);
                if px < w as usize && py < h as usize {
                    let o = (py * w as usize + px) * 4;
                    assert_eq!(rgba[o..o + 4], texels[y * 4 + x], "block {k} texel ({x}, {y})");
                }
            }
        }
    }
}

/// The atlas on a random triangle soup: quantised positions (so zero-area, duplicate,
/// non-manifold and inconsistently wound faces are common), optional normals, random options.
/// Checks: no panic; on success every input triangle maps corner for corner onto output vertices
/// copying its input vertices, UVs are finite and inside [0, 1]², and no charts overlap.
pub fn atlas(data: &[u8]) {
    let mut b = Bytes(data);
    let resolution = 16 + (b.u8() as u32) * 2;
    let padding = (b.u8() % 4) as u32;
    let flags = b.u8();
    let vertex_count = 3 + (b.u8() % 40) as usize;
    let mut positions = Vec::with_capacity(vertex_count);
    let mut normals = Vec::with_capacity(vertex_count);
    for _ in 0..vertex_count {
        let q = |v: u8| (v as i8) as f32 / 16.0;
        positions.push([q(b.u8()), q(b.u8()), q(b.u8())]);
        if flags & 2 != 0 {
            let q = |v: u8| (v as i8) as f32 / 127.0;
            normals.push([q(b.u8()), q(b.u8()), q(b.u8())]);
        }
    }
    let mut indices = Vec::new();
    while !b.is_empty() && indices.len() < 48 {
        let n = vertex_count as u8;
        indices.push([b.u8() % n, b.u8() % n, b.u8() % n].map(u32::from));
    }
    if indices.is_empty() {
        return;
    }
    let input = kiln_atlas::AtlasInput {
        positions: &positions,
        indices: &indices,
        normals: if flags & 2 != 0 { Some(&normals) } else { None },
        uvs: None,
    };
    let options = kiln_atlas::AtlasOptions {
        resolution,
        padding,
        block_align: flags & 1 != 0 && resolution.is_multiple_of(4),
        ..Default::default()
    };
    let atlas = match kiln_atlas::generate(&input, &options) {
        Ok(a) => a,
        Err(kiln_atlas::AtlasError::DoesNotFit { .. }) => return,
        Err(e) => panic!("atlas refused a valid soup: {e}"),
    };
    assert_eq!(atlas.indices.len(), indices.len(), "triangle count changed");
    for (t, (out, inp)) in atlas.indices.iter().zip(&indices).enumerate() {
        for k in 0..3 {
            let v = atlas.vertices.get(out[k] as usize).expect("output index in range");
            assert_eq!(v.xref, inp[k], "triangle {t} corner {k} copies the wrong input vertex");
        }
    }
    for v in &atlas.vertices {
        assert!(
            v.uv.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c)),
            "uv {:?} outside [0, 1]",
            v.uv
        );
    }
    assert_eq!(atlas.stats.overlapping_pairs, 0, "charts overlap");
}
