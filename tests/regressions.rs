//! Regression tests for failures found by fuzzing and by the robustness tests, each named for
//! what broke. Inputs found by a fuzzer are also frozen in `fuzz/corpus/<target>/` (replayed by
//! `tests/fuzz_corpus.rs`); these tests state the expected behaviour in the library's terms.

/// A mesh of zero-area triangles only: the packer's area bound was 1e150 texels per unit and the
/// footprint width `size * scale as usize + 1` overflowed (panic in `kiln atlas`). Now the
/// degenerate faces are charted as segments and packed at a density bounded by the atlas side.
#[test]
fn atlas_zero_area_soup_packs_instead_of_overflowing() {
    let positions: Vec<[f32; 3]> = (0..6).map(|i| [i as f32, 2.0 * i as f32, 0.5]).collect();
    let indices = vec![[0, 1, 2], [1, 2, 3], [3, 4, 5], [0, 0, 1], [5, 5, 5]];
    let input = kiln_atlas::AtlasInput { positions: &positions, indices: &indices, normals: None, uvs: None };
    let atlas =
        kiln_atlas::generate(&input, &kiln_atlas::AtlasOptions { resolution: 256, ..Default::default() })
            .expect("a zero-area soup still gets an atlas");
    assert_eq!(atlas.indices.len(), indices.len());
    assert_eq!(atlas.stats.repairs.degenerate_faces, indices.len());
    assert!(atlas.texels_per_unit.is_finite() && atlas.texels_per_unit > 0.0, "{}", atlas.texels_per_unit);
    for v in &atlas.vertices {
        assert!(v.uv.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c)), "{:?}", v.uv);
    }
}

/// Found by the `obj` fuzz target: a relative texture-coordinate index reaching before the first
/// `vt` (`f -3/-8 …` with three `vt`) wrapped to a huge index and overflowed inside tobj (a
/// panic with overflow checks, a wrong UV without); index 0 made tobj drop a face's UVs in
/// silence. Both are now errors that name the line, the element and the index.
#[test]
fn obj_face_indices_outside_the_file_are_errors_not_overflows() {
    let path = std::path::Path::new("fuzzed.obj");
    let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";
    for (face, needle) in [
        (
            "f -3/-8 -2/-2 -1/-1",
            "line 7: face texture coordinate index -8 is out of range (3 defined above it)",
        ),
        ("f 1/0 2/2 3/3", "line 7: face texture coordinate index 0 is out of range (3 defined)"),
        ("f 1 2 9223372036854775807", "line 7: face vertex index 9223372036854775807 is out of range"),
        ("f 1 2 -4", "line 7: face vertex index -4 is out of range (3 defined above it)"),
        ("f 1//1 2//1 3//1", "line 7: face normal index 1 is out of range (0 defined)"),
        // Found on the rerun: tobj resolves `l` corners too, although kiln ignores lines.
        ("l 1 -3/-5", "line 7: face texture coordinate index -5 is out of range (3 defined above it)"),
    ] {
        let text = format!("{head}{face}\n");
        let err = kiln_bake::io::obj::parse_obj(path, text.as_bytes()).expect_err(face).to_string();
        assert!(err.contains("fuzzed.obj") && err.contains(needle), "{face}: {err}");
    }
    // Forward references by positive index stay accepted (tobj resolves them at the end).
    let forward = "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
    assert_eq!(
        kiln_bake::io::obj::parse_obj(path, forward.as_bytes()).expect("forward refs").indices.len(),
        1
    );
    let ok = format!("{head}f -3/-3 -2/-2 -1/-1\n");
    let mesh = kiln_bake::io::obj::parse_obj(path, ok.as_bytes()).expect("relative indices");
    assert_eq!(mesh.uvs.as_ref().map(|u| u.len()), Some(3));
}

/// Found by the `gltf` fuzz target: a buffer URI holding a newline made the "cannot read external
/// buffer" error span lines (the CLI's contract is one line naming the file), and a megabyte URI
/// would have been printed whole. File-borne text in errors is now escaped and cut.
#[test]
fn gltf_buffer_uri_with_a_newline_gives_a_one_line_error() {
    let long = "x".repeat(10_000);
    for uri in ["dat\\n\\na:buffer.bin", long.as_str(), "http://host/a\\u001b[31m.bin"] {
        let json = format!(
            r#"{{"asset": {{"version": "2.0"}}, "buffers": [{{"byteLength": 12, "uri": "{uri}"}}]}}"#
        );
        let path = std::path::Path::new("/nowhere/in.gltf");
        let Err(err) = kiln_bake::io::mesh::load_mesh_bytes(path, json.as_bytes()) else {
            panic!("{uri}: the buffer cannot be read")
        };
        let err = err.to_string();
        assert!(!err.chars().any(char::is_control), "{err:?}");
        assert!(err.starts_with("/nowhere/in.gltf: buffer 0:") && err.len() < 400, "{err}");
    }
}

/// Found by the `ktx2` fuzz target: a level index entry whose byteOffset + byteLength overflows
/// u64 was refused by a checked add, and the error message then computed the same sum unchecked
/// (a panic with overflow checks).
#[test]
fn ktx2_level_range_overflowing_u64_is_a_truncation_error() {
    let bytes = include_bytes!("../fuzz/corpus/ktx2/regression-level-offset-overflow");
    let err = kiln_bake::io::ktx2::parse_ktx2(std::path::Path::new("f.ktx2"), bytes).expect_err("refused");
    assert!(err.to_string().starts_with("f.ktx2: "), "{err}");
}

/// Found by the `dds` fuzz target: an unsupported FourCC is quoted in the error, and its bytes
/// may be a newline. Control characters in messages are escaped now (see `Error::format`).
#[test]
fn dds_fourcc_with_control_bytes_gives_a_one_line_error() {
    let bytes = include_bytes!("../fuzz/corpus/dds/regression-newline-in-fourcc");
    let err = kiln_bake::io::dds::parse_dds(std::path::Path::new("f.dds"), bytes).expect_err("refused");
    let msg = err.to_string();
    assert!(msg.starts_with("f.dds: ") && !msg.chars().any(char::is_control), "{msg:?}");
}

/// Found by the `raster` fuzz target: a sub-sample inside the fixed-point (rounded) copy of a UV
/// sliver lay a rounding error outside the unrounded one, and its clamped barycentrics put the
/// interpolated point 0.28 texels away from the sample (a wrong world position for the bake
/// rays). Inside samples now take the weights of the nearest point of the unrounded triangle.
#[test]
fn raster_sliver_barycentrics_reproduce_the_sample_point() {
    use glam::{Vec2, Vec3};
    let uv = [Vec2::new(-0.9954681, -0.9977111), Vec2::new(0.16470587, 0.9922179), Vec2::new(-1.0, -1.0)];
    let mesh = kiln_bake::mesh::Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        uvs: Some(uv.to_vec()),
        indices: vec![[0, 1, 2]],
        ..Default::default()
    };
    let (w, h, n) = (32u32, 8u32, 4u32);
    let samples = kiln_bake::raster::rasterize(&mesh, w, h, n).expect("rasterizes");
    let inside: Vec<_> = samples.iter().filter(|s| s.inside).collect();
    assert!(!inside.is_empty(), "the sliver covers sub-samples");
    for s in inside {
        let b = s.barycentrics;
        let p = uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2];
        let (i, j) = ((s.sub % n) as f32, (s.sub / n) as f32);
        let point = Vec2::new(
            (s.x as f32 + (i + 0.5) / n as f32) / w as f32,
            (s.y as f32 + (j + 0.5) / n as f32) / h as f32,
        );
        let off = (p - point) * Vec2::new(w as f32, h as f32);
        assert!(
            off.abs().max_element() < 0.01,
            "({}, {}) sub {}: weights {b:?} are {off:?} texels off",
            s.x,
            s.y,
            s.sub
        );
    }
}

/// Found by the `raster` fuzz target: UV corners on one line ((−0.247, −0.247), (2, 2),
/// (0.165, 0.165) at 3×1) round to a fixed-point sliver of positive area; the texel centre on that
/// line passed every edge test of the unrounded triangle with zero and got the centroid's weights,
/// a point 0.42 texels away. A triangle thinner than 1e-9 of its longest edge is now measured by
/// its edges.
#[test]
fn raster_collinear_uvs_weigh_the_nearest_point() {
    use glam::{Vec2, Vec3};
    let uv = [Vec2::splat(-0.24705875), Vec2::splat(2.0), Vec2::splat(0.16470587)];
    let mesh = kiln_bake::mesh::Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        uvs: Some(uv.to_vec()),
        indices: vec![[0, 1, 2]],
        ..Default::default()
    };
    let samples = kiln_bake::raster::rasterize(&mesh, 3, 1, 1).expect("rasterizes");
    assert!(!samples.is_empty(), "the sliver touches texels");
    for s in &samples {
        let b = s.barycentrics;
        let p = uv[0] * b[0] + uv[1] * b[1] + uv[2] * b[2];
        let off = (p - s.uv) * Vec2::new(3.0, 1.0);
        assert!(
            off.abs().max_element() < 1e-3,
            "({}, {}): weights {b:?} put the point {off:?} texels off",
            s.x,
            s.y
        );
    }
}

/// Found by the `atlas` fuzz target: a fan of four right angles round a boundary vertex closes to
/// 360° (two of its boundary edges leave the vertex 4.5° apart in 3D, coincident once flattened).
/// The flattening passed the f64 overlap test — the two triangles only touched — but crossed once
/// rotated, scaled and rounded to f32 UVs: one overlapping pair in the output. The atlas now
/// measures the written UVs and splits and repacks a chart that overlaps there.
#[test]
fn atlas_fan_closing_to_a_full_turn_does_not_overlap_after_rounding() {
    #[rustfmt::skip]
    let positions = [
        [0.0, 0.0, 0.0], [-7.0, 0.625, 0.0], [0.0625, 1.0, 0.0], [0.0, 1.0, -7.0],
        [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [1.0, 0.0, -0.9375], [2.0, 0.0, 0.0],
    ];
    #[rustfmt::skip]
    let normals = [
        [0.0, -0.007874016, -1.0], [0.0, 0.0, -0.992126], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0],
        [0.2519685, 0.0, 0.7559055], [0.0, 0.0, -0.53543305], [0.12598425, 0.0, 0.0],
        [0.5826772, 0.5826772, 0.5826772],
    ];
    #[rustfmt::skip]
    let indices = [
        [2, 0, 0], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 0, 7], [7, 7, 7],
        [7, 7, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 4, 5],
    ];
    let input = kiln_atlas::AtlasInput {
        positions: &positions,
        indices: &indices,
        normals: Some(&normals),
        uvs: None,
    };
    // The charts of the current segmentation (strip cuts, dominant-chart orientation) no longer
    // lay this fan out so that rounding closes it, so no rounding split is asserted; what must
    // hold is that nothing written overlaps.
    let options =
        kiln_atlas::AtlasOptions { resolution: 256, padding: 2, block_align: true, ..Default::default() };
    let atlas = kiln_atlas::generate(&input, &options).expect("atlas");
    assert_eq!(atlas.indices.len(), indices.len(), "every face kept");
    assert_eq!(atlas.stats.overlapping_pairs, 0, "the written UVs overlap");
}
