//! Procedural meshes that break naive unwrappers: degenerate and duplicate faces, non-manifold
//! edges and vertices, inconsistent winding, disconnected pieces, a lone triangle, closed
//! surfaces. Each must give a valid atlas: every face kept, UVs finite and in [0, 1], no overlap,
//! no flip, no mirrored chart, padding kept between charts.

use kiln_atlas::{generate, Atlas, AtlasInput, AtlasOptions};

fn run(positions: &[[f32; 3]], indices: &[[u32; 3]], options: &AtlasOptions) -> Atlas {
    let input = AtlasInput { positions, indices, normals: None, uvs: None };
    let atlas = generate(&input, options).expect("atlas");
    assert_eq!(atlas.indices.len(), indices.len(), "every face kept");
    for (f, tri) in atlas.indices.iter().enumerate() {
        for (k, &v) in tri.iter().enumerate() {
            let out = atlas.vertices[v as usize];
            // The input vertex itself or the first bit-identical duplicate of it.
            let (a, b) = (positions[out.xref as usize], positions[indices[f][k] as usize]);
            assert!(out.xref <= indices[f][k], "face {f} corner {k}: xref {} after its vertex", out.xref);
            assert_eq!(a.map(|c| (c + 0.0).to_bits()), b.map(|c| (c + 0.0).to_bits()), "face {f} corner {k}");
            assert!(out.uv.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c)), "uv {:?}", out.uv);
        }
    }
    assert_eq!(atlas.stats.overlapping_pairs, 0);
    assert_eq!(atlas.stats.flipped_triangles, 0);
    assert_eq!(atlas.stats.mirrored_charts, 0);
    atlas
}

/// A UV sphere with `n` segments (closed: must be cut into several charts).
fn sphere(n: u32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    let mut t = Vec::new();
    for i in 0..=n {
        let th = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..2 * n {
            let ph = std::f32::consts::PI * j as f32 / n as f32;
            p.push([th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()]);
        }
    }
    let w = 2 * n;
    for i in 0..n {
        for j in 0..w {
            let (a, b, c, d) = (i * w + j, i * w + (j + 1) % w, (i + 1) * w + j, (i + 1) * w + (j + 1) % w);
            if i > 0 {
                t.push([a, b, c]);
            }
            if i + 1 < n {
                t.push([b, d, c]);
            }
        }
    }
    (p, t)
}

#[test]
fn closed_sphere_is_cut_into_valid_charts() {
    let (p, t) = sphere(16);
    let atlas = run(&p, &t, &AtlasOptions::default());
    assert!(atlas.charts.len() >= 2, "a closed surface cannot be one chart");
    assert!(atlas.stats.utilization > 0.4, "utilization {}", atlas.stats.utilization);
    assert!(atlas.stats.stretch.l2 < 1.05, "l2 {}", atlas.stats.stretch.l2);
}

#[test]
fn one_triangle() {
    let atlas =
        run(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]], &AtlasOptions::default());
    assert_eq!(atlas.charts.len(), 1);
    assert!((atlas.stats.stretch.l2 - 1.0).abs() < 1e-6);
}

#[test]
fn degenerate_duplicate_and_nonmanifold_faces_are_kept() {
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.5, 0.0, 0.0], // on the edge 0-1: face [0, 4, 1] has zero area
        [0.5, 0.5, 1.0], // a third face on edge 1-2: non-manifold
        [0.0, 0.0, 0.0], // a bit-identical copy of vertex 0 (welds with it)
    ];
    let t = [
        [0, 1, 2],
        [1, 3, 2],
        [0, 4, 1], // degenerate (collinear)
        [0, 0, 1], // degenerate (repeated vertex)
        [1, 2, 5], // non-manifold edge 1-2, and wound against face 0 there
        [1, 3, 2], // duplicate of face 1
        [2, 1, 3], // face 1 reversed (inconsistent winding)
        [6, 1, 2], // face 0 again through the welded copy
    ];
    let atlas = run(&p, &t, &AtlasOptions::default());
    assert_eq!(atlas.stats.repairs.degenerate_faces, 2);
    assert!(atlas.stats.repairs.non_manifold_edges > 0);
}

#[test]
fn disconnected_pieces_and_bowtie_vertex() {
    // Two triangles touching at one vertex (a bowtie), plus a far-away quad.
    #[rustfmt::skip]
    let p = [
        [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0],
        [10.0, 0.0, 0.0], [11.0, 0.0, 0.0], [11.0, 1.0, 0.0], [10.0, 1.0, 0.0],
    ];
    let t = [[0, 1, 2], [0, 3, 4], [5, 6, 7], [5, 7, 8]];
    let atlas = run(&p, &t, &AtlasOptions::default());
    assert!(atlas.charts.len() >= 2);
}

#[test]
fn block_align_keeps_charts_on_4x4_blocks() {
    let (p, t) = sphere(12);
    let options = AtlasOptions { block_align: true, resolution: 256, ..AtlasOptions::default() };
    let atlas = run(&p, &t, &options);
    // No 4x4 block may hold texels of two charts: map each chart's UV triangles' bounding blocks.
    let r = options.resolution as f32;
    let mut owner = vec![u32::MAX; (256 / 4) * (256 / 4)];
    for c in 0..atlas.charts.len() as u32 {
        let mut blocks = std::collections::HashSet::new();
        for tri in &atlas.indices {
            if atlas.vertices[tri[0] as usize].chart != c {
                continue;
            }
            // Blocks under the triangle's corners (a subset of what it touches suffices to catch sharing).
            for &v in tri {
                let uv = atlas.vertices[v as usize].uv;
                let (bx, by) = (((uv[0] * r) as usize / 4).min(63), ((uv[1] * r) as usize / 4).min(63));
                blocks.insert(by * 64 + bx);
            }
        }
        for b in blocks {
            assert!(owner[b] == u32::MAX || owner[b] == c, "block {b} holds charts {} and {c}", owner[b]);
            owner[b] = c;
        }
    }
}

#[test]
fn explicit_texel_density_is_honoured() {
    let (p, t) = sphere(8);
    let options = AtlasOptions { texels_per_unit: Some(40.0), resolution: 512, ..AtlasOptions::default() };
    let atlas = run(&p, &t, &options);
    assert_eq!(atlas.texels_per_unit, 40.0);
    // Sphere area ~4π (a bit less, faceted): UV area in texels² ≈ 40² × area.
    let texels = atlas.stats.utilization * 512.0 * 512.0;
    let area = texels / (40.0 * 40.0);
    assert!(area > 11.0 && area < 12.6, "area {area}");
    let too_dense = AtlasOptions { texels_per_unit: Some(4000.0), ..options };
    let input = AtlasInput { positions: &p, indices: &t, normals: None, uvs: None };
    assert!(generate(&input, &too_dense).is_err());
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let input = AtlasInput { positions: &p, indices: &[[0, 1, 3]], normals: None, uvs: None };
    assert!(generate(&input, &AtlasOptions::default()).is_err());
    let input = AtlasInput { positions: &p, indices: &[], normals: None, uvs: None };
    assert!(generate(&input, &AtlasOptions::default()).is_err());
    let nan = [[f32::NAN, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let input = AtlasInput { positions: &nan, indices: &[[0, 1, 2]], normals: None, uvs: None };
    assert!(generate(&input, &AtlasOptions::default()).is_err());
    let input = AtlasInput { positions: &p, indices: &[[0, 1, 2]], normals: None, uvs: None };
    assert!(generate(&input, &AtlasOptions { resolution: 8, padding: 4, ..AtlasOptions::default() }).is_err());
}

#[test]
fn output_is_deterministic_across_thread_counts() {
    let (p, t) = sphere(20);
    let input = AtlasInput { positions: &p, indices: &t, normals: None, uvs: None };
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let a = one.install(|| generate(&input, &AtlasOptions::default()).unwrap());
    let b = two.install(|| generate(&input, &AtlasOptions::default()).unwrap());
    assert_eq!(a.vertices, b.vertices);
    assert_eq!(a.indices, b.indices);
}

/// Whether the output faces of `chart` form a topological disk: connected through shared edges,
/// V − E + F = 1, with vertices welded by input position (as kiln-atlas welds them) and kept
/// apart by UV (a seam inside the chart would be two vertices at one position).
fn chart_is_disk(atlas: &Atlas, positions: &[[f32; 3]], chart: u32) -> bool {
    use std::collections::{HashMap, HashSet};
    let mut ids: HashMap<[u32; 5], u32> = HashMap::new();
    let mut weld = |v: u32| {
        let out = atlas.vertices[v as usize];
        let p = positions[out.xref as usize].map(|c| (c + 0.0).to_bits()); // -0.0 welds with 0.0
        let key = [p[0], p[1], p[2], out.uv[0].to_bits(), out.uv[1].to_bits()];
        let next = ids.len() as u32;
        *ids.entry(key).or_insert(next)
    };
    let faces: Vec<[u32; 3]> = atlas
        .indices
        .iter()
        .filter(|t| atlas.vertices[t[0] as usize].chart == chart)
        .map(|t| t.map(&mut weld))
        .collect();
    let vertices: HashSet<u32> = faces.iter().flatten().copied().collect();
    let mut edge_faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (f, t) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edge_faces.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    if vertices.len() + faces.len() != edge_faces.len() + 1 {
        return false;
    }
    let mut seen = vec![false; faces.len()];
    let mut stack = vec![0];
    seen[0] = true;
    while let Some(f) = stack.pop() {
        let t = faces[f];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            for &g in &edge_faces[&(a.min(b), a.max(b))] {
                if !seen[g] {
                    seen[g] = true;
                    stack.push(g);
                }
            }
        }
    }
    seen.iter().all(|&s| s)
}

#[test]
fn a_flat_ring_is_cut_into_disks() {
    // A planar annulus: one flat region whose projection is valid, but with a hole. It must not
    // stay one chart (LSCM's free boundary and packing both assume disks).
    let n = 24;
    let mut p = Vec::new();
    for i in 0..n {
        let a = std::f32::consts::TAU * i as f32 / n as f32;
        p.push([a.cos(), 0.0, a.sin()]);
        p.push([2.0 * a.cos(), 0.0, 2.0 * a.sin()]);
    }
    let mut t = Vec::new();
    for i in 0..n {
        let (a, b, c, d) = (2 * i, 2 * i + 1, 2 * ((i + 1) % n), 2 * ((i + 1) % n) + 1);
        t.push([a, c, b]);
        t.push([b, c, d]);
    }
    let atlas = run(&p, &t, &AtlasOptions::default());
    assert!(atlas.charts.len() >= 2, "the ring stayed one chart");
    assert!(atlas.stats.repairs.non_disk_splits >= 1, "no non-disk split reported");
    for c in 0..atlas.charts.len() as u32 {
        assert!(chart_is_disk(&atlas, &p, c), "chart {c} is not a disk");
    }
}

#[test]
fn sphere_charts_are_disks() {
    let (p, t) = sphere(16);
    let atlas = run(&p, &t, &AtlasOptions::default());
    for c in 0..atlas.charts.len() as u32 {
        assert!(chart_is_disk(&atlas, &p, c), "chart {c} is not a disk");
    }
}

/// An `nx` × `ny` grid over [0, w] × [0, h], bent round the y axis by `bend` radians in all.
fn sheet(nx: u32, ny: u32, w: f32, h: f32, bend: f32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let x = w * i as f32 / nx as f32;
            let y = h * j as f32 / ny as f32;
            if bend > 0.0 {
                let r = w / bend;
                let a = x / r;
                p.push([r * a.sin(), y, r * (1.0 - a.cos())]);
            } else {
                p.push([x, y, 0.0]);
            }
        }
    }
    let mut t = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let a = j * (nx + 1) + i;
            t.push([a, a + 1, a + nx + 2]);
            t.push([a, a + nx + 2, a + nx + 1]);
        }
    }
    (p, t)
}

#[test]
fn a_developable_sheet_merges_into_few_charts_within_the_stretch_bound() {
    // Half a cylinder: its normals span 180°, so the normal-cone segmentation cuts it into
    // several charts, but it unrolls without stretch, so merging joins them again.
    let (p, t) = sheet(60, 20, 3.0, 1.0, std::f32::consts::PI);
    let merged = run(&p, &t, &AtlasOptions::default());
    let mut unmerged_options = AtlasOptions::default();
    unmerged_options.charts.merge_max_l2 = 0.0;
    let unmerged = run(&p, &t, &unmerged_options);
    assert!(unmerged.stats.charts >= 4, "segmentation alone: {} charts", unmerged.stats.charts);
    assert!(merged.stats.charts < unmerged.stats.charts, "{} charts", merged.stats.charts);
    assert!(merged.stats.merged_charts > 0);
    assert!(merged.stats.seam_ratio < unmerged.stats.seam_ratio);
    assert!(merged.vertices.len() < unmerged.vertices.len());
    assert!(merged.stats.stretch.l2 <= 1.01 + 1e-9, "L2 {}", merged.stats.stretch.l2);
    assert!(merged.stats.stretch.linf <= 1.5 + 1e-6, "L∞ {}", merged.stats.stretch.linf);
}

#[test]
fn a_long_flat_strip_is_cut_to_fit_the_square() {
    // 40 : 1: as one chart it covers at most 1/40 of the square.
    let (p, t) = sheet(200, 5, 40.0, 1.0, 0.0);
    let atlas = run(&p, &t, &AtlasOptions::default());
    assert!(atlas.stats.strip_cuts > 0 && atlas.stats.charts >= 4, "{} charts", atlas.stats.charts);
    assert!(atlas.stats.utilization > 0.3, "utilization {}", atlas.stats.utilization);
    for c in 0..atlas.stats.charts as u32 {
        assert!(chart_is_disk(&atlas, &p, c), "chart {c} is not a disk");
    }
}

#[test]
fn duplicate_vertices_inside_a_chart_become_one() {
    // A square whose two triangles do not share vertex indices, only positions.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let t = [[0, 1, 2], [3, 4, 5]];
    let atlas = run(&p, &t, &AtlasOptions::default());
    assert_eq!(atlas.stats.charts, 1);
    assert_eq!(atlas.vertices.len(), 4, "{:?}", atlas.vertices);
    assert_eq!(atlas.stats.seam_ratio, 0.0);
    assert_eq!((atlas.stats.input_vertices, atlas.stats.output_vertices), (6, 4));
}
