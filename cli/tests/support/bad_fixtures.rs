//! The bad-input corpus: every case of `fixtures/bad/`, generated here so the files can be
//! re-made (`cargo run -p kiln-cli --example make_bad_fixtures`) and checked for staleness by the
//! test that runs them (`cli/tests/bad_inputs.rs`).
//!
//! Each case is a small file that kiln must refuse with exit code 2 and one line
//! `kiln: <file>: <problem>`, leaving no output behind and staying within a small memory bound
//! even when the file claims a huge size.

/// One broken or hostile input file.
pub struct BadCase {
    /// File name in `fixtures/bad/` (the extension picks the reader).
    pub name: &'static str,
    /// What is wrong with it, for the README table.
    pub what: &'static str,
    /// A phrase the error line must contain.
    pub problem: &'static str,
    /// The file's bytes.
    pub bytes: Vec<u8>,
}

use base64::Engine;

/// Little-endian f32s.
fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A glb with `json` as its JSON chunk and `bin` as its BIN chunk (padded as the spec says).
pub fn glb(json: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + if b.is_empty() { 0 } else { 8 + b.len() };
    let mut out = b"glTF".to_vec();
    for v in [2u32, total as u32, j.len() as u32, 0x4E4F_534A] {
        out.extend(v.to_le_bytes());
    }
    out.extend(&j);
    if !b.is_empty() {
        out.extend((b.len() as u32).to_le_bytes());
        out.extend(0x004E_4942u32.to_le_bytes());
        out.extend(&b);
    }
    out
}

/// The BIN chunk of the one-triangle glb: three positions then three u32 indices.
pub fn triangle_bin(p0: [f32; 3]) -> Vec<u8> {
    let mut bin = f32s(&[p0[0], p0[1], p0[2], 1., 0., 0., 0., 1., 0.]);
    bin.extend([0u32, 1, 2].iter().flat_map(|x| x.to_le_bytes()));
    bin
}

/// The JSON of the one-triangle glb, with its index accessor claiming `index_count` indices,
/// its first buffer view starting at `view_offset` and its index accessor holding `max_index`.
pub fn triangle_json(index_count: u64, view_offset: u64, uri: Option<&str>) -> serde_json::Value {
    let mut buffer = serde_json::json!({"byteLength": 48});
    if let Some(uri) = uri {
        buffer["uri"] = uri.into();
    }
    serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [buffer],
        "bufferViews": [
            {"buffer": 0, "byteOffset": view_offset, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
            {"bufferView": 1, "componentType": 5125, "count": index_count, "type": "SCALAR"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0, "name": "tri"}], "scenes": [{"nodes": [0]}], "scene": 0
    })
}

/// A valid one-triangle glb (the base most glb cases break one thing of).
pub fn good_glb() -> Vec<u8> {
    glb(&triangle_json(3, 0, None), &triangle_bin([0.0; 3]))
}

/// A valid one-triangle OBJ.
pub const GOOD_OBJ: &[u8] = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";

/// Every mesh case.
pub fn mesh_cases() -> Vec<BadCase> {
    let good = good_glb();
    let mut wrong_magic = good.clone();
    wrong_magic[..4].copy_from_slice(b"glTX");
    let mut chunk_past_end = good.clone();
    chunk_past_end[12..16].copy_from_slice(&100_000u32.to_le_bytes());
    let mut bad_index_bin = triangle_bin([0.0; 3]);
    bad_index_bin[44..48].copy_from_slice(&7u32.to_le_bytes());
    let mut cycle = triangle_json(3, 0, None);
    cycle["nodes"] = serde_json::json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    let mut no_triangles = triangle_json(0, 0, None);
    no_triangles["accessors"][1]["count"] = 0.into();
    let mut overflow = triangle_json(3, 0, None);
    // (count - 1) * stride overflows 64 bits: the check must use checked arithmetic.
    overflow["accessors"][0]["count"] = (1u64 << 62).into();
    overflow["bufferViews"][0]["byteStride"] = 12.into();
    let mut sparse_overflow = triangle_json(3, 0, None);
    sparse_overflow["accessors"][0]["sparse"] = serde_json::json!({
        "count": 1u64 << 40,
        "indices": {"bufferView": 1, "componentType": 5125},
        "values": {"bufferView": 0}
    });
    let bad_base64 = triangle_json(3, 0, Some("data:application/octet-stream;base64,@@@@"));
    let c = |name, what, problem, bytes| BadCase { name, what, problem, bytes };
    let mut cases = vec![
        c("empty.glb", "empty file", "truncated", Vec::new()),
        c(
            "truncated.glb",
            "glb cut short (last 10 bytes missing)",
            "truncated",
            good[..good.len() - 10].to_vec(),
        ),
        c("wrong_magic.glb", "glb whose magic is not 'glTF'", "magic", wrong_magic),
        c("chunk_past_end.glb", "glb JSON chunk longer than the file", "truncated", chunk_past_end),
        c(
            "corrupt_json.gltf",
            "glTF JSON that does not parse",
            "invalid glTF JSON",
            b"{\"asset\": {\"version\": \"2.0\"".to_vec(),
        ),
        c(
            "buffer_view_out_of_range.glb",
            "buffer view past the end of its buffer",
            "out of range",
            glb(&triangle_json(3, 1000, None), &triangle_bin([0.0; 3])),
        ),
        c(
            "accessor_count_overflow.glb",
            "accessor count x stride overflows 64 bits",
            "do not fit",
            glb(&overflow, &triangle_bin([0.0; 3])),
        ),
        c(
            "sparse_count_overflow.glb",
            "sparse accessor count larger than the accessor",
            "sparse count",
            glb(&sparse_overflow, &triangle_bin([0.0; 3])),
        ),
        c(
            "billion_triangles.glb",
            "index accessor claiming 10^9 triangles (3·10^9 indices) in a 48-byte buffer",
            "do not fit",
            glb(&triangle_json(3_000_000_000, 0, None), &triangle_bin([0.0; 3])),
        ),
        c(
            "index_out_of_range.glb",
            "glb triangle index past the vertex count",
            "out of range",
            glb(&triangle_json(3, 0, None), &bad_index_bin),
        ),
        c(
            "index_out_of_range.obj",
            "OBJ face index past the vertex count",
            "is out of range",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(),
        ),
        c(
            "nan_vertex.obj",
            "OBJ vertex with a NaN coordinate",
            "non-finite",
            b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
        ),
        c(
            "inf_vertex.obj",
            "OBJ vertex with an infinite coordinate",
            "non-finite",
            b"v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(),
        ),
        c(
            "nan_vertex.glb",
            "glb position that is NaN",
            "not finite",
            glb(&triangle_json(3, 0, None), &triangle_bin([f32::NAN, 0.0, 0.0])),
        ),
        c(
            "zero_triangles.obj",
            "OBJ with vertices and no faces",
            "no triangles",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\n".to_vec(),
        ),
        c(
            "zero_triangles.glb",
            "glb whose only primitive has no indices",
            "no triangles",
            glb(&no_triangles, &triangle_bin([0.0; 3])),
        ),
        c(
            "missing_buffer.gltf",
            ".gltf naming an external buffer that does not exist",
            "does not exist",
            serde_json::to_vec(&triangle_json(3, 0, Some("missing.bin"))).unwrap(),
        ),
        c(
            "bad_base64.gltf",
            ".gltf with a malformed base64 data URI",
            "base64",
            serde_json::to_vec(&bad_base64).unwrap(),
        ),
        c(
            "node_cycle.glb",
            "glb node that is its own ancestor",
            "cycle",
            glb(&cycle, &triangle_bin([0.0; 3])),
        ),
        c("binary_garbage.obj", "binary bytes in an .obj", "not an OBJ", vec![0, 1, 2, 255, 254, 10, 7, 7]),
        c("not_a_mesh.txt", "a text file with an unknown extension", "not a mesh", b"hello\n".to_vec()),
    ];
    cases.extend(reference_cases());
    cases
}

/// The one-triangle .gltf with its buffer at `uri` (48 bytes declared).
fn gltf_with_buffer_uri(uri: &str) -> Vec<u8> {
    serde_json::to_vec(&triangle_json(3, 0, Some(uri))).unwrap()
}

/// .gltf files whose references leave their folder (`fixtures/bad/`) or are not files: each is
/// refused before anything is read from the target.
pub fn reference_cases() -> Vec<BadCase> {
    let escape = "../../../../../../../../../../etc/passwd";
    let data = base64::engine::general_purpose::STANDARD.encode(triangle_bin([0.0; 3]));
    let mut image_escape = triangle_json(3, 0, Some(&format!("data:application/octet-stream;base64,{data}")));
    image_escape["images"] = serde_json::json!([{"uri": escape}]);
    let c = |name, what, problem, bytes| BadCase { name, what, problem, bytes };
    vec![
        c(
            "buffer_escape.gltf",
            "buffer uri `../../…/etc/passwd` climbing out of the folder",
            "resolves outside the folder",
            gltf_with_buffer_uri(escape),
        ),
        c(
            "buffer_percent_escape.gltf",
            "buffer uri `%2e%2e/…/etc/passwd`: the same escape percent-encoded",
            "resolves outside the folder",
            gltf_with_buffer_uri(&escape.replace("..", "%2e%2e")),
        ),
        c(
            "buffer_absolute.gltf",
            "buffer uri `/etc/passwd`",
            "is an absolute path",
            gltf_with_buffer_uri("/etc/passwd"),
        ),
        c(
            "buffer_dev_zero.gltf",
            "buffer uri `/dev/zero` (an endless device)",
            "is an absolute path",
            gltf_with_buffer_uri("/dev/zero"),
        ),
        c(
            "buffer_file_uri.gltf",
            "buffer uri `file:///etc/passwd`",
            "scheme 'file:'",
            gltf_with_buffer_uri("file:///etc/passwd"),
        ),
        c(
            "buffer_http_uri.gltf",
            "buffer uri `http://example.com/tri.bin`",
            "scheme 'http:'",
            gltf_with_buffer_uri("http://example.com/tri.bin"),
        ),
        c(
            "image_escape.gltf",
            "image uri `../../…/etc/passwd` (images are checked though not read)",
            "image 0: uri",
            serde_json::to_vec(&image_escape).unwrap(),
        ),
    ]
}

/// A DDS header (legacy, FourCC `DXT1`) for `width x height` with `mips` levels.
pub fn dds_header(width: u32, height: u32, mips: u32) -> Vec<u8> {
    let mut h = b"DDS ".to_vec();
    let linear = (width.div_ceil(4) as u64 * height.div_ceil(4) as u64 * 8).min(u32::MAX as u64) as u32;
    // size, flags (CAPS|HEIGHT|WIDTH|PIXELFORMAT|MIPMAPCOUNT|LINEARSIZE), height, width,
    // linear size, depth, mip count, 11 reserved.
    for v in [124u32, 0x0002_1007 | 0x8_0000, height, width, linear, 0, mips] {
        h.extend(v.to_le_bytes());
    }
    h.extend([0u8; 44]);
    // Pixel format: size, flags (FOURCC), fourcc, then 5 unused masks.
    h.extend(32u32.to_le_bytes());
    h.extend(4u32.to_le_bytes());
    h.extend(b"DXT1");
    h.extend([0u8; 20]);
    // caps (TEXTURE | MIPMAP | COMPLEX), caps2-4, reserved.
    h.extend(0x0040_1008u32.to_le_bytes());
    h.extend([0u8; 16]);
    h
}

/// A KTX2 header and level index for a BC1 `width x height` texture with `levels` levels, no DFD.
pub fn ktx2_header(width: u32, height: u32, levels: u32) -> Vec<u8> {
    let mut h = b"\xABKTX 20\xBB\r\n\x1A\n".to_vec();
    // vkFormat BC1_RGBA_UNORM_BLOCK, typeSize, width, height, depth, layers, faces, levels,
    // supercompression.
    for v in [133u32, 1, width, height, 0, 0, 1, levels, 0] {
        h.extend(v.to_le_bytes());
    }
    // dfd offset/length, kvd offset/length (u32), sgd offset/length (u64).
    h.extend([0u8; 16 + 16]);
    for l in 0..levels.min(4) {
        // byteOffset far past the end of the file; byteLength and uncompressedByteLength right.
        let bytes = (width >> l).max(1).div_ceil(4) as u64 * (height >> l).max(1).div_ceil(4) as u64 * 8;
        for v in [1u64 << 40, bytes, bytes] {
            h.extend(v.to_le_bytes());
        }
    }
    h
}

/// Every texture case (DDS and KTX2, read by `kiln decode`).
pub fn texture_cases() -> Vec<BadCase> {
    let mut small = dds_header(8, 8, 1);
    small.extend([0x55u8; 32]);
    let mut wrong_magic = small.clone();
    wrong_magic[..4].copy_from_slice(b"DDX ");
    let c = |name, what, problem, bytes| BadCase { name, what, problem, bytes };
    vec![
        c(
            "huge.dds",
            "DDS header claiming 10^6 x 10^6 texels and no data",
            "exceeds",
            dds_header(1_000_000, 1_000_000, 1),
        ),
        c(
            "truncated.dds",
            "8x8 BC1 DDS missing its last 5 bytes",
            "truncated",
            small[..small.len() - 5].to_vec(),
        ),
        c("wrong_magic.dds", "DDS whose magic is not 'DDS '", "not a DDS", wrong_magic),
        c("too_many_mips.dds", "8x8 DDS claiming 200 mip levels", "mip", {
            let mut d = dds_header(8, 8, 200);
            d.extend([0u8; 64]);
            d
        }),
        c(
            "huge.ktx2",
            "KTX2 header claiming 10^6 x 10^6 texels",
            "exceeds",
            ktx2_header(1_000_000, 1_000_000, 1),
        ),
        c(
            "level_past_end.ktx2",
            "KTX2 level index pointing past the end of the file",
            "truncated",
            ktx2_header(8, 8, 1),
        ),
        c(
            "truncated_header.ktx2",
            "KTX2 cut inside its header",
            "80-byte header",
            ktx2_header(8, 8, 1)[..40].to_vec(),
        ),
    ]
}

/// CRC-32 (ISO-HDLC, the one PNG chunks carry), bitwise: the fixtures are a few bytes.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A PNG chunk: length, type, data, CRC over type and data.
fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut out = (data.len() as u32).to_be_bytes().to_vec();
    let mut body = kind.to_vec();
    body.extend(data);
    out.extend(&body);
    out.extend(crc32(&body).to_be_bytes());
    out
}

/// A PNG whose IHDR (valid CRC) claims `width x height` RGBA8 texels, with one tiny IDAT (a
/// zlib stream of one filter byte) and IEND.
pub fn png_claiming(width: u32, height: u32) -> Vec<u8> {
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]); // 8 bits, RGBA, deflate, adaptive filter, no interlace
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    out.extend(png_chunk(b"IHDR", &ihdr));
    // zlib header, one stored block holding the byte 0, Adler-32 of [0].
    out.extend(png_chunk(b"IDAT", &[0x78, 0x01, 0x01, 0x01, 0x00, 0xFE, 0xFF, 0x00, 0x00, 0x01, 0x00, 0x01]));
    out.extend(png_chunk(b"IEND", &[]));
    out
}

/// A baseline grey JPEG whose SOF0 claims `width x height` (JPEG's 16-bit maximum is 65535),
/// with the tables and scan header a decoder needs to get that far, and an empty scan.
pub fn jpeg_claiming(width: u16, height: u16) -> Vec<u8> {
    let mut out = vec![0xFF, 0xD8];
    // DQT: table 0, all ones.
    out.extend([0xFF, 0xDB, 0x00, 0x43, 0x00]);
    out.extend([1u8; 64]);
    // SOF0: precision 8, height, width, one component (id 1, 1x1 sampling, table 0).
    out.extend([0xFF, 0xC0, 0x00, 0x0B, 0x08]);
    out.extend(height.to_be_bytes());
    out.extend(width.to_be_bytes());
    out.extend([0x01, 0x01, 0x11, 0x00]);
    // DHT: DC table 0 and AC table 0, each one code of length 1 for the symbol 0.
    for class in [0x00u8, 0x10] {
        out.extend([0xFF, 0xC4, 0x00, 0x14, class]);
        let mut counts = [0u8; 16];
        counts[0] = 1;
        out.extend(counts);
        out.push(0x00);
    }
    // SOS: one component, tables 0/0, full spectral range; then a little scan data and EOI.
    out.extend([0xFF, 0xDA, 0x00, 0x08, 0x01, 0x01, 0x00, 0x00, 0x3F, 0x00]);
    out.extend([0x00; 4]);
    out.extend([0xFF, 0xD9]);
    out
}

/// An OpenEXR (single-part scan lines, no compression, one HALF channel `Y`) whose data window
/// claims `width x height`, with the required attributes and no offset table or pixels.
pub fn exr_claiming(width: i32, height: i32) -> Vec<u8> {
    fn attribute(out: &mut Vec<u8>, name: &str, kind: &str, value: &[u8]) {
        out.extend(name.as_bytes());
        out.push(0);
        out.extend(kind.as_bytes());
        out.push(0);
        out.extend((value.len() as i32).to_le_bytes());
        out.extend(value);
    }
    let box2i =
        |x1: i32, y1: i32| -> Vec<u8> { [0, 0, x1, y1].iter().flat_map(|v: &i32| v.to_le_bytes()).collect() };
    let mut out = vec![0x76, 0x2f, 0x31, 0x01, 0x02, 0x00, 0x00, 0x00];
    // chlist: "Y", HALF (1), pLinear 0, 3 reserved, x/y sampling 1; then the terminating 0.
    let mut channels = b"Y\0".to_vec();
    channels.extend(1i32.to_le_bytes());
    channels.extend([0u8; 4]);
    channels.extend(1i32.to_le_bytes());
    channels.extend(1i32.to_le_bytes());
    channels.push(0);
    attribute(&mut out, "channels", "chlist", &channels);
    attribute(&mut out, "compression", "compression", &[0]);
    attribute(&mut out, "dataWindow", "box2i", &box2i(width - 1, height - 1));
    attribute(&mut out, "displayWindow", "box2i", &box2i(width - 1, height - 1));
    attribute(&mut out, "lineOrder", "lineOrder", &[0]);
    attribute(&mut out, "pixelAspectRatio", "float", &1f32.to_le_bytes());
    attribute(&mut out, "screenWindowCenter", "v2f", &[0u8; 8]);
    attribute(&mut out, "screenWindowWidth", "float", &1f32.to_le_bytes());
    out.push(0);
    out
}

/// Decompression bombs: PNG, JPEG and EXR headers claiming far more texels than kiln reads
/// (`kiln_bake::io::image::MAX_TEXELS`), read by `kiln info`, `mips` and `compress`.
pub fn image_cases() -> Vec<BadCase> {
    let c = |name, what, problem, bytes| BadCase { name, what, problem, bytes };
    vec![
        c(
            "huge.png",
            "PNG whose IHDR (valid CRC) claims 10^5 x 10^5 RGBA texels, 12-byte IDAT",
            "more than the 268435456 texels",
            png_claiming(100_000, 100_000),
        ),
        c(
            "huge.jpg",
            "baseline JPEG whose SOF0 claims 65535 x 65535 texels (JPEG's largest)",
            "more than the 268435456 texels",
            jpeg_claiming(65_535, 65_535),
        ),
        c(
            "huge.exr",
            "EXR whose data window claims 10^5 x 10^5 texels, no pixels",
            "more than the 268435456 texels",
            exr_claiming(100_000, 100_000),
        ),
    ]
}

/// Every case, in the order the README lists them.
pub fn cases() -> Vec<BadCase> {
    let mut all = mesh_cases();
    all.extend(texture_cases());
    all.extend(image_cases());
    all
}
