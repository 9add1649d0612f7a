//! glTF 2.0 reading (`.gltf` with external buffers or data URIs, and `.glb`) into a world-space
//! [`Mesh`], and `.glb` writing.
//!
//! Reading walks every node of the default scene (every root node when there is no scene), flattens
//! node transforms (positions by the matrix, normals by its inverse transpose, tangent.xyz by the
//! matrix with the bitangent sign multiplied by the sign of the determinant, winding reversed when
//! the determinant is negative) and merges every TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN
//! primitive; POINTS and LINES are skipped with a warning. Accessors of any component type are
//! read (u8/u16/u32 indices, non-indexed primitives, normalized integer attributes as
//! KHR_mesh_quantization allows, sparse accessors).
//!
//! The JSON is parsed with gltf-json and every index and byte range is checked here before use:
//! the `gltf` crate's document wrapper panics on out-of-range indices when validation is off,
//! and its validation rejects files that require KHR_mesh_quantization. No allocation is sized by a
//! count from the file before that count has been checked against the bytes that back it.
//!
//! External buffer and image URIs are confined to the glTF file's folder (or a wider
//! [`ReadPolicy`] root) and buffers are read for their declared `byteLength` only: see
//! [`super::input`].

use super::input::{read_referenced_buffer, resolve_reference, ReadPolicy};
use crate::error::{Error, Result};
use crate::mesh::{Mesh, NamedRange};
use base64::Engine;
use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use gltf_json as json;
use json::validation::Checked;
use std::path::Path;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;
/// Deepest node hierarchy followed (guards against cycles and stack exhaustion).
const MAX_NODE_DEPTH: usize = 256;

/// Whether `bytes` start like a binary glTF.
pub fn is_glb(bytes: &[u8]) -> bool {
    bytes.starts_with(GLB_MAGIC)
}

/// Splits a `.glb` into its JSON chunk and optional BIN chunk, validating the container.
fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    let bad = |m: &str| Error::format(path, format!("invalid glb: {m}"));
    if bytes.len() < 20 {
        return Err(bad("file is truncated (shorter than the 20-byte header)"));
    }
    let u32_at = |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let version = u32_at(4);
    if version != 2 {
        return Err(bad(&format!("container version {version}, expected 2")));
    }
    let length = u32_at(8) as usize;
    if length > bytes.len() {
        return Err(bad(&format!("header says {length} bytes but the file has {} (truncated)", bytes.len())));
    }
    let mut offset = 12;
    let mut json_chunk = None;
    let mut bin_chunk = None;
    while offset + 8 <= length {
        let chunk_len = u32_at(offset) as usize;
        let kind = u32_at(offset + 4);
        let start = offset + 8;
        let end = start.checked_add(chunk_len).filter(|&e| e <= length).ok_or_else(|| {
            bad(&format!(
                "chunk at byte {offset} claims {chunk_len} bytes past the end of the file (truncated)"
            ))
        })?;
        match kind {
            CHUNK_JSON if json_chunk.is_none() => json_chunk = Some(&bytes[start..end]),
            CHUNK_BIN if bin_chunk.is_none() && json_chunk.is_some() => bin_chunk = Some(&bytes[start..end]),
            _ => {}
        }
        offset = (end + 3) & !3;
    }
    let json_chunk = json_chunk.ok_or_else(|| bad("no JSON chunk"))?;
    Ok((json_chunk, bin_chunk))
}

/// Parses glTF (JSON or glb) bytes into a mesh. External buffers are resolved relative to
/// `path`'s folder and must stay inside it ([`ReadPolicy::default`]). Non-fatal problems
/// (skipped primitives) are pushed to `warnings`.
pub fn parse_gltf(path: &Path, bytes: &[u8], warnings: &mut Vec<String>) -> Result<Mesh> {
    parse_gltf_with_policy(path, bytes, &ReadPolicy::default(), warnings)
}

/// [`parse_gltf`] with the folder external buffers and images must stay inside given by `policy`.
pub fn parse_gltf_with_policy(
    path: &Path,
    bytes: &[u8],
    policy: &ReadPolicy,
    warnings: &mut Vec<String>,
) -> Result<Mesh> {
    let (json_bytes, bin) = if is_glb(bytes) { split_glb(path, bytes)? } else { (bytes, None) };
    let root: json::Root = serde_json::from_slice(json_bytes)
        .map_err(|e| Error::format(path, format!("invalid glTF JSON: {e}")))?;
    check_image_uris(path, &root, policy)?;
    let buffers = load_buffers(path, &root, bin, policy)?;
    let mut ctx =
        Reader { path, root: &root, buffers, warnings, mesh: Mesh::default(), flags: Flags::default() };
    let roots: Vec<usize> =
        match root.scene.map(|s| s.value()).or(if root.scenes.is_empty() { None } else { Some(0) }) {
            Some(s) => {
                let scene =
                    root.scenes.get(s).ok_or_else(|| ctx.bad(format!("default scene {s} does not exist")))?;
                scene.nodes.iter().map(|n| n.value()).collect()
            }
            None => {
                // No scene: every node that is nobody's child.
                let mut is_child = vec![false; root.nodes.len()];
                for n in &root.nodes {
                    for c in n.children.iter().flatten() {
                        if let Some(f) = is_child.get_mut(c.value()) {
                            *f = true;
                        }
                    }
                }
                (0..root.nodes.len()).filter(|&i| !is_child[i]).collect()
            }
        };
    for n in roots {
        ctx.visit_node(n, Mat4::IDENTITY, 0)?;
    }
    ctx.finish()
}

/// Image URIs are checked by the same rule as buffers, though kiln does not read images yet: an
/// asset that names a file outside its folder is refused whatever kiln later reads of it. An image
/// file that does not exist is left alone (meshes are often baked without their textures).
fn check_image_uris(path: &Path, root: &json::Root, policy: &ReadPolicy) -> Result<()> {
    for (i, image) in root.images.iter().enumerate() {
        match &image.uri {
            Some(uri) if !uri.starts_with("data:") => match resolve_reference(path, uri, policy) {
                Err(refused) if !refused.missing => {
                    return Err(Error::format(path, format!("image {i}: {}", refused.message)))
                }
                _ => {}
            },
            _ => {}
        }
    }
    Ok(())
}

fn load_buffers(
    path: &Path,
    root: &json::Root,
    bin: Option<&[u8]>,
    policy: &ReadPolicy,
) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::with_capacity(root.buffers.len().min(1024));
    for (i, b) in root.buffers.iter().enumerate() {
        let declared = b.byte_length.0 as usize;
        let data: Vec<u8> = match &b.uri {
            None => match (i, bin) {
                (0, Some(bin)) => bin.to_vec(),
                _ => {
                    return Err(Error::format(
                        path,
                        format!("buffer {i} has no uri and there is no glb BIN chunk"),
                    ))
                }
            },
            Some(uri) if uri.starts_with("data:") => {
                let comma = uri
                    .find(',')
                    .ok_or_else(|| Error::format(path, format!("buffer {i}: malformed data URI")))?;
                if !uri[..comma].ends_with(";base64") {
                    return Err(Error::format(
                        path,
                        format!("buffer {i}: only base64 data URIs are supported"),
                    ));
                }
                base64::engine::general_purpose::STANDARD
                    .decode(&uri[comma + 1..])
                    .map_err(|e| Error::format(path, format!("buffer {i}: invalid base64 data URI: {e}")))?
            }
            Some(uri) => read_referenced_buffer(path, uri, b.byte_length.0, policy).map_err(|refused| {
                Error::format(path, format!("buffer {i}: external buffer {}", refused.message))
            })?,
        };
        if data.len() < declared {
            return Err(Error::format(
                path,
                format!(
                    "buffer {i} declares {declared} bytes but only {} are present (truncated)",
                    data.len()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// Which optional attributes every primitive seen so far carried.
#[derive(Default)]
struct Flags {
    primitives: usize,
    with_normals: usize,
    with_uvs: usize,
    with_tangents: usize,
}

struct Reader<'a> {
    path: &'a Path,
    root: &'a json::Root,
    buffers: Vec<Vec<u8>>,
    warnings: &'a mut Vec<String>,
    mesh: Mesh,
    flags: Flags,
}

/// Per-primitive attribute data before merging.
struct Primitive {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    tangents: Option<Vec<Vec4>>,
    triangles: Vec<[u32; 3]>,
}

impl<'a> Reader<'a> {
    fn bad(&self, message: impl Into<String>) -> Error {
        Error::format(self.path, message)
    }

    fn visit_node(&mut self, index: usize, parent: Mat4, depth: usize) -> Result<()> {
        if depth > MAX_NODE_DEPTH {
            return Err(self.bad(format!("node hierarchy deeper than {MAX_NODE_DEPTH} (a cycle?)")));
        }
        let node =
            self.root.nodes.get(index).ok_or_else(|| self.bad(format!("node {index} does not exist")))?;
        let local = match node.matrix {
            Some(m) => Mat4::from_cols_array(&m),
            None => Mat4::from_scale_rotation_translation(
                node.scale.map(Vec3::from).unwrap_or(Vec3::ONE),
                node.rotation.map(|q| Quat::from_array(q.0)).unwrap_or(Quat::IDENTITY),
                node.translation.map(Vec3::from).unwrap_or(Vec3::ZERO),
            ),
        };
        let world = parent * local;
        if !world.is_finite() {
            return Err(self.bad(format!("node {index} has a non-finite transform")));
        }
        if let Some(mesh_index) = node.mesh {
            let mi = mesh_index.value();
            let gmesh = self
                .root
                .meshes
                .get(mi)
                .ok_or_else(|| self.bad(format!("node {index} uses mesh {mi}, which does not exist")))?;
            let name = node.name.clone().or_else(|| gmesh.name.clone()).unwrap_or_default();
            let start = self.mesh.indices.len() as u32;
            for (pi, prim) in gmesh.primitives.iter().enumerate() {
                if let Some(p) = self.read_primitive(mi, pi, prim)? {
                    self.append(p, world);
                }
            }
            let count = self.mesh.indices.len() as u32 - start;
            if count > 0 {
                self.mesh.ranges.push(NamedRange { name, start, count });
            }
        }
        for child in node.children.iter().flatten() {
            self.visit_node(child.value(), world, depth + 1)?;
        }
        Ok(())
    }

    fn read_primitive(
        &mut self,
        mi: usize,
        pi: usize,
        prim: &json::mesh::Primitive,
    ) -> Result<Option<Primitive>> {
        use json::mesh::{Mode, Semantic};
        let mode = match prim.mode {
            Checked::Valid(m) => m,
            Checked::Invalid => return Err(self.bad(format!("mesh {mi} primitive {pi}: invalid mode"))),
        };
        if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
            self.warnings.push(format!(
                "mesh {mi} primitive {pi}: {mode:?} primitive skipped (only triangles are baked)"
            ));
            return Ok(None);
        }
        let attr = |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|i| i.value());
        let pos = attr(Semantic::Positions)
            .ok_or_else(|| self.bad(format!("mesh {mi} primitive {pi}: no POSITION attribute")))?;
        let positions: Vec<Vec3> =
            self.read_floats::<3>(pos, "POSITION")?.into_iter().map(Vec3::from).collect();
        let n = positions.len();
        let optional = |s: Semantic, what: &str, comps: usize| -> Result<Option<Vec<f32>>> {
            match attr(s) {
                None => Ok(None),
                Some(a) => {
                    let v = self.read_accessor(a, what)?;
                    if v.components != comps || v.count != n {
                        return Err(self.bad(format!(
                            "mesh {mi} primitive {pi}: {what} has {} elements of {} components, expected {n} of {comps}",
                            v.count, v.components
                        )));
                    }
                    Ok(Some(v.values))
                }
            }
        };
        let normals = optional(Semantic::Normals, "NORMAL", 3)?
            .map(|v| v.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect());
        let uvs = optional(Semantic::TexCoords(0), "TEXCOORD_0", 2)?
            .map(|v| v.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect());
        let tangents = optional(Semantic::Tangents, "TANGENT", 4)?
            .map(|v| v.chunks_exact(4).map(|c| Vec4::new(c[0], c[1], c[2], c[3])).collect());
        let corner_list: Vec<u32> = match prim.indices {
            Some(ia) => {
                let v = self.read_indices(ia.value())?;
                if let Some(&bad) = v.iter().find(|&&i| i as usize >= n) {
                    return Err(self.bad(format!(
                        "mesh {mi} primitive {pi}: index {bad} is out of range ({n} vertices)"
                    )));
                }
                v
            }
            None => (0..n as u32).collect(),
        };
        let triangles = assemble(mode, &corner_list);
        Ok(Some(Primitive { positions, normals, uvs, tangents, triangles }))
    }

    fn append(&mut self, p: Primitive, world: Mat4) {
        let m3 = Mat3::from_mat4(world);
        let det = m3.determinant();
        let normal_matrix = if det.abs() > f32::MIN_POSITIVE { m3.inverse().transpose() } else { m3 };
        let base = self.mesh.positions.len() as u32;
        let n = p.positions.len();
        self.mesh.positions.extend(p.positions.iter().map(|&v| world.transform_point3(v)));
        let prev = self.flags.primitives;
        self.flags.primitives += 1;
        // Attribute arrays are grown only while every primitive so far had them; the first
        // primitive lacking one drops it (normals are then recomputed, tangents regenerated).
        merge_attr(
            &mut self.mesh.normals,
            p.normals.map(|v| v.iter().map(|&x| (normal_matrix * x).normalize_or_zero()).collect()),
            n,
            prev,
            &mut self.flags.with_normals,
        );
        merge_attr(&mut self.mesh.uvs, p.uvs, n, prev, &mut self.flags.with_uvs);
        merge_attr(
            &mut self.mesh.tangents,
            p.tangents.map(|v| {
                v.iter()
                    .map(|t| {
                        let xyz = (m3 * t.truncate()).normalize_or_zero();
                        let w = if t.w < 0.0 { -1.0 } else { 1.0 } * det.signum();
                        xyz.extend(w)
                    })
                    .collect()
            }),
            n,
            prev,
            &mut self.flags.with_tangents,
        );
        let flip = det < 0.0;
        self.mesh.indices.extend(p.triangles.iter().map(|t| {
            if flip {
                [base + t[0], base + t[2], base + t[1]]
            } else {
                [base + t[0], base + t[1], base + t[2]]
            }
        }));
    }

    fn finish(mut self) -> Result<Mesh> {
        let total = self.flags.primitives;
        if self.flags.with_normals != total {
            self.mesh.normals = None;
        }
        if self.flags.with_uvs != total {
            if self.flags.with_uvs > 0 {
                self.warnings.push("some primitives have no TEXCOORD_0; UVs dropped".into());
            }
            self.mesh.uvs = None;
        }
        if self.flags.with_tangents != total {
            self.mesh.tangents = None;
        }
        if self.mesh.indices.is_empty() {
            return Err(self.bad("contains no triangles"));
        }
        Ok(self.mesh)
    }

    fn read_floats<const N: usize>(&self, accessor: usize, what: &str) -> Result<Vec<[f32; N]>> {
        let v = self.read_accessor(accessor, what)?;
        if v.components != N {
            return Err(
                self.bad(format!("{what} accessor {accessor} has {} components, expected {N}", v.components))
            );
        }
        Ok(v.values.chunks_exact(N).map(|c| std::array::from_fn(|k| c[k])).collect())
    }

    fn read_indices(&self, accessor: usize) -> Result<Vec<u32>> {
        let a = self.accessor(accessor)?;
        if !matches!(a.component_type, Checked::Valid(json::accessor::GenericComponentType(ct)) if matches!(ct, json::accessor::ComponentType::U8 | json::accessor::ComponentType::U16 | json::accessor::ComponentType::U32))
        {
            return Err(self.bad(format!("index accessor {accessor} must be unsigned byte, short or int")));
        }
        let v = self.read_raw(accessor, "indices")?;
        if v.components != 1 {
            return Err(self.bad(format!("index accessor {accessor} must be SCALAR")));
        }
        Ok(v.values.iter().map(|&x| x as u32).collect())
    }

    fn accessor(&self, index: usize) -> Result<&json::Accessor> {
        self.root.accessors.get(index).ok_or_else(|| self.bad(format!("accessor {index} does not exist")))
    }

    /// Reads an accessor as floats, applying `normalized` integer scaling.
    fn read_accessor(&self, index: usize, what: &str) -> Result<AccessorData> {
        let mut v = self.read_raw(index, what)?;
        let a = self.accessor(index)?;
        if a.normalized {
            use json::accessor::ComponentType as C;
            let ct = component_type(a).unwrap_or(C::F32);
            for x in v.values.iter_mut() {
                *x = match ct {
                    C::I8 => (*x / 127.0).max(-1.0),
                    C::U8 => *x / 255.0,
                    C::I16 => (*x / 32767.0).max(-1.0),
                    C::U16 => *x / 65535.0,
                    _ => *x,
                };
            }
        }
        if let Some(i) = v.values.iter().position(|x| !x.is_finite()) {
            return Err(self
                .bad(format!("{what} accessor {index}: element {} is not finite", i / v.components.max(1))));
        }
        Ok(v)
    }

    /// Reads an accessor's raw component values (as f32; u32 indices are exact below 2^24 and
    /// checked against the vertex count, which is far below that).
    fn read_raw(&self, index: usize, what: &str) -> Result<AccessorData> {
        let a = self.accessor(index)?;
        let ct = component_type(a)
            .ok_or_else(|| self.bad(format!("{what} accessor {index}: invalid component type")))?;
        let comps = match a.type_ {
            Checked::Valid(t) => t.multiplicity(),
            Checked::Invalid => return Err(self.bad(format!("{what} accessor {index}: invalid type"))),
        };
        let count = a.count.0 as usize;
        let elem = ct.size() * comps;
        let mut values: Vec<f32>;
        match a.buffer_view {
            Some(view_index) => {
                let (bytes, stride) = self.view_bytes(view_index.value(), elem, index, what)?;
                let offset = a.byte_offset.map(|o| o.0 as usize).unwrap_or(0);
                let needed = if count == 0 {
                    Some(0)
                } else {
                    (count - 1).checked_mul(stride).and_then(|x| x.checked_add(offset + elem))
                };
                match needed {
                    Some(needed) if needed <= bytes.len() => {}
                    _ => {
                        return Err(self.bad(format!(
                        "{what} accessor {index}: {count} elements do not fit in buffer view {} ({} bytes)",
                        view_index.value(),
                        bytes.len()
                    )))
                    }
                }
                values = Vec::with_capacity(count * comps);
                for e in 0..count {
                    let base = offset + e * stride;
                    for c in 0..comps {
                        values.push(read_component(ct, &bytes[base + c * ct.size()..]));
                    }
                }
            }
            None => {
                // All zeros unless sparse; bound by the input size so a huge count cannot allocate.
                let budget: usize = self.buffers.iter().map(Vec::len).sum::<usize>().max(1 << 16) * 4;
                if count.saturating_mul(comps) > budget {
                    return Err(self.bad(format!(
                        "{what} accessor {index}: count {count} without a buffer view is implausibly large"
                    )));
                }
                values = vec![0.0; count * comps];
            }
        }
        if let Some(sparse) = &a.sparse {
            let sc = sparse.count.0 as usize;
            if sc > count {
                return Err(
                    self.bad(format!("{what} accessor {index}: sparse count {sc} exceeds count {count}"))
                );
            }
            let ict = match sparse.indices.component_type {
                Checked::Valid(json::accessor::IndexComponentType(c)) => c,
                Checked::Invalid => {
                    return Err(self.bad(format!("{what} accessor {index}: invalid sparse index type")))
                }
            };
            let (ib, _) = self.view_bytes(sparse.indices.buffer_view.value(), ict.size(), index, what)?;
            let (vb, _) = self.view_bytes(sparse.values.buffer_view.value(), elem, index, what)?;
            let io = sparse.indices.byte_offset.0 as usize;
            let vo = sparse.values.byte_offset.0 as usize;
            if io.checked_add(sc * ict.size()).is_none_or(|e| e > ib.len())
                || vo.checked_add(sc * elem).is_none_or(|e| e > vb.len())
            {
                return Err(
                    self.bad(format!("{what} accessor {index}: sparse data exceeds its buffer views"))
                );
            }
            for s in 0..sc {
                let target = read_component(ict, &ib[io + s * ict.size()..]) as usize;
                if target >= count {
                    return Err(
                        self.bad(format!("{what} accessor {index}: sparse index {target} out of range"))
                    );
                }
                for c in 0..comps {
                    values[target * comps + c] = read_component(ct, &vb[vo + s * elem + c * ct.size()..]);
                }
            }
        }
        Ok(AccessorData { values, count, components: comps })
    }

    /// The bytes of a buffer view and its element stride.
    fn view_bytes(&self, view: usize, elem: usize, accessor: usize, what: &str) -> Result<(&[u8], usize)> {
        let v = self.root.buffer_views.get(view).ok_or_else(|| {
            self.bad(format!("{what} accessor {accessor}: buffer view {view} does not exist"))
        })?;
        let buffer = self.buffers.get(v.buffer.value()).ok_or_else(|| {
            self.bad(format!("buffer view {view}: buffer {} does not exist", v.buffer.value()))
        })?;
        let start = v.byte_offset.map(|o| o.0 as usize).unwrap_or(0);
        let len = v.byte_length.0 as usize;
        let end = start.checked_add(len).filter(|&e| e <= buffer.len()).ok_or_else(|| {
            self.bad(format!(
                "buffer view {view} (bytes {start}..{}) is out of range of buffer {} ({} bytes)",
                start as u64 + len as u64,
                v.buffer.value(),
                buffer.len()
            ))
        })?;
        let stride = v.byte_stride.map(|s| s.0).unwrap_or(elem);
        if stride < elem {
            return Err(self.bad(format!(
                "buffer view {view}: stride {stride} is smaller than the element size {elem}"
            )));
        }
        Ok((&buffer[start..end], stride))
    }
}

struct AccessorData {
    values: Vec<f32>,
    count: usize,
    components: usize,
}

fn component_type(a: &json::Accessor) -> Option<json::accessor::ComponentType> {
    match a.component_type {
        Checked::Valid(json::accessor::GenericComponentType(c)) => Some(c),
        Checked::Invalid => None,
    }
}

fn read_component(ct: json::accessor::ComponentType, b: &[u8]) -> f32 {
    use json::accessor::ComponentType as C;
    match ct {
        C::I8 => b[0] as i8 as f32,
        C::U8 => b[0] as f32,
        C::I16 => i16::from_le_bytes([b[0], b[1]]) as f32,
        C::U16 => u16::from_le_bytes([b[0], b[1]]) as f32,
        C::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
        C::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

/// Turns a corner list into triangles for the given mode (strips alternate winding, fans pivot on
/// the first corner).
fn assemble(mode: json::mesh::Mode, c: &[u32]) -> Vec<[u32; 3]> {
    use json::mesh::Mode;
    match mode {
        Mode::Triangles => c.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        Mode::TriangleStrip => (0..c.len().saturating_sub(2))
            .map(|i| if i % 2 == 0 { [c[i], c[i + 1], c[i + 2]] } else { [c[i + 1], c[i], c[i + 2]] })
            .collect(),
        Mode::TriangleFan => (1..c.len().saturating_sub(1)).map(|i| [c[0], c[i], c[i + 1]]).collect(),
        _ => Vec::new(),
    }
}

fn merge_attr<T: Clone>(
    dst: &mut Option<Vec<T>>,
    src: Option<Vec<T>>,
    n: usize,
    prev: usize,
    have: &mut usize,
) {
    match src {
        Some(v) if *have == prev => {
            debug_assert_eq!(v.len(), n);
            dst.get_or_insert_with(Vec::new).extend(v);
            *have += 1;
        }
        _ => *dst = None,
    }
}

/// Vertex attributes a written mesh may carry beyond [`Mesh`]'s own.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshExtras {
    /// TEXCOORD_1 (e.g. a lightmap atlas), one per vertex.
    pub uv1: Option<Vec<Vec2>>,
    /// COLOR_0 as linear RGBA (e.g. per-vertex AO), one per vertex.
    pub colors: Option<Vec<Vec4>>,
    /// The material every primitive uses (the baked maps), if any.
    pub material: Option<super::material::Material>,
}

/// Encodes a mesh as a binary glTF 2.0 file.
///
/// Layout: one node and one mesh per named range (one in all when the mesh has no ranges), each
/// with its own compacted vertex set (vertices keep their relative order), attributes POSITION
/// (with min/max), NORMAL, TANGENT, TEXCOORD_0, TEXCOORD_1 and COLOR_0 when present, u32 indices;
/// chunks padded to 4 bytes (JSON with spaces, BIN with zeros); with a material, every primitive
/// uses it (`materials`, `textures`, `images` by URI). The JSON is checked by parsing it back into
/// gltf-json's `Root` before it is written.
pub fn encode_glb(mesh: &Mesh, extras: &MeshExtras) -> Result<Vec<u8>> {
    use serde_json::json;
    let n = mesh.positions.len();
    for (what, len) in
        [("uv1", extras.uv1.as_ref().map(Vec::len)), ("colors", extras.colors.as_ref().map(Vec::len))]
    {
        if let Some(len) = len {
            if len != n {
                return Err(Error::Invalid(format!("{what} has {len} entries for {n} vertices")));
            }
        }
    }
    mesh.validate().map_err(Error::Invalid)?;
    let whole = [NamedRange { name: "mesh".into(), start: 0, count: mesh.indices.len() as u32 }];
    let ranges = if mesh.ranges.is_empty() { &whole[..] } else { &mesh.ranges[..] };

    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    let mut nodes = Vec::new();
    let mut push_view = |bin: &mut Vec<u8>, data: &[u8], target: u32| -> usize {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": data.len(), "target": target}));
        bin.extend_from_slice(data);
        views.len() - 1
    };
    fn floats<const N: usize>(v: impl Iterator<Item = [f32; N]>) -> Vec<u8> {
        v.flat_map(|a| a.into_iter().flat_map(f32::to_le_bytes)).collect()
    }
    for r in ranges {
        let tris = &mesh.indices[r.start as usize..(r.start + r.count) as usize];
        // Compact the vertices this range uses, in ascending original order.
        let mut used: Vec<u32> = tris.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        let mut remap = std::collections::HashMap::with_capacity(used.len());
        for (new, &old) in used.iter().enumerate() {
            remap.insert(old, new as u32);
        }
        let pick = |i: &u32| *i as usize;
        let mut attributes = serde_json::Map::new();
        let mut add =
            |name: &str, bytes: Vec<u8>, ty: &str, minmax: Option<(Vec3, Vec3)>, bin: &mut Vec<u8>| {
                let view = push_view(bin, &bytes, 34962);
                let mut acc =
                    json!({"bufferView": view, "componentType": 5126, "count": used.len(), "type": ty});
                if let Some((mn, mx)) = minmax {
                    acc["min"] = json!([mn.x, mn.y, mn.z]);
                    acc["max"] = json!([mx.x, mx.y, mx.z]);
                }
                accessors.push(acc);
                attributes.insert(name.to_string(), json!(accessors.len() - 1));
            };
        let pos: Vec<Vec3> = used.iter().map(|i| mesh.positions[pick(i)]).collect();
        let (mn, mx) =
            pos.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), &p| (a.min(p), b.max(p)));
        add("POSITION", floats(pos.iter().map(|p| p.to_array())), "VEC3", Some((mn, mx)), &mut bin);
        if let Some(v) = &mesh.normals {
            add(
                "NORMAL",
                floats(used.iter().map(|i| v[pick(i)].normalize_or(Vec3::Z).to_array())),
                "VEC3",
                None,
                &mut bin,
            );
        }
        if let Some(v) = &mesh.tangents {
            add(
                "TANGENT",
                floats(used.iter().map(|i| {
                    let t = v[pick(i)];
                    t.truncate().normalize_or(Vec3::X).extend(if t.w < 0.0 { -1.0 } else { 1.0 }).to_array()
                })),
                "VEC4",
                None,
                &mut bin,
            );
        }
        if let Some(v) = &mesh.uvs {
            add("TEXCOORD_0", floats(used.iter().map(|i| v[pick(i)].to_array())), "VEC2", None, &mut bin);
        }
        if let Some(v) = &extras.uv1 {
            add("TEXCOORD_1", floats(used.iter().map(|i| v[pick(i)].to_array())), "VEC2", None, &mut bin);
        }
        if let Some(v) = &extras.colors {
            add("COLOR_0", floats(used.iter().map(|i| v[pick(i)].to_array())), "VEC4", None, &mut bin);
        }
        let idx: Vec<u8> = tris.iter().flatten().flat_map(|i| remap[i].to_le_bytes()).collect();
        let view = push_view(&mut bin, &idx, 34963);
        accessors.push(
            json!({"bufferView": view, "componentType": 5125, "count": tris.len() * 3, "type": "SCALAR"}),
        );
        let name = if r.name.is_empty() { "mesh" } else { r.name.as_str() };
        let mut primitive = json!({"attributes": attributes, "indices": accessors.len() - 1, "mode": 4});
        if extras.material.is_some() {
            primitive["material"] = json!(0);
        }
        meshes.push(json!({"name": name, "primitives": [primitive]}));
        nodes.push(json!({"name": name, "mesh": meshes.len() - 1}));
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let node_ids: Vec<usize> = (0..nodes.len()).collect();
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": format!("kiln {}", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"nodes": node_ids}],
        "nodes": nodes,
        "meshes": meshes,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}],
    });
    if let Some(material) = &extras.material {
        let m = material.to_json();
        doc["materials"] = json!(m.materials);
        doc["textures"] = json!(m.textures);
        doc["images"] = json!(m.images);
        if !m.extensions_used.is_empty() {
            doc["extensionsUsed"] = json!(m.extensions_used);
        }
    }
    let root: json::Root = serde_json::from_value(doc)
        .map_err(|e| Error::Invalid(format!("internal error: generated glTF does not parse: {e}")))?;
    let mut text =
        root.to_vec().map_err(|e| Error::Invalid(format!("internal error: cannot serialise glTF: {e}")))?;
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
    out.extend_from_slice(&text);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
    out.extend_from_slice(&bin);
    Ok(out)
}
