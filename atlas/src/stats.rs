//! Quality figures of a finished atlas, measured on the f32 UVs as written.
//!
//! * utilization: Σ |UV triangle area| over the unit square (the texel coverage when nothing
//!   overlaps);
//! * stretch (Sander, Snyder, Gortler, Hoppe 2001, "Texture mapping progressive meshes"): for the
//!   affine map from texel space to each 3D triangle with singular values Γ ≥ γ,
//!   `L2 = √((Γ² + γ²)/2)`, `L∞ = Γ`; over the mesh `l2 = s·√(Σ A₃·L2² / Σ A₃)` and
//!   `linf = s·max Γ`, with `s = √(Σ A_uv / Σ A₃)` so an isometry of any scale gives 1 — the same
//!   definition as `shared/tools/atlas_metrics.py`, which it is checked against in the tests;
//! * per chart: triangles wound against the chart majority, overlapping triangle pairs, and
//!   clockwise (mirrored) charts;
//! * seam ratio: the 3D length of seam edges over that of all mesh edges, a seam edge being a mesh
//!   edge (two welded 3D vertices) of two or more triangles that do not all carry the same UVs at
//!   its ends (open borders are edges, not seams) — `seams.length_ratio` of `atlas_metrics.py`.
//!
//! Triangles with zero UV area (`2|A| ≤ 1e-12 × longest UV edge²`) are left out, as the metric does.
//! Cost: O(T) plus the per-chart overlap grids.

use crate::validate::{count_overlaps, signed_area2};
use crate::{Atlas, AtlasStats};
use glam::{DVec2, DVec3};
use std::collections::HashMap;

/// Area-weighted L2 and maximum L∞ stretch.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stretch {
    /// Area-weighted L2 stretch (1 = isometric up to scale).
    pub l2: f64,
    /// Worst triangle's L∞ stretch.
    pub linf: f64,
}

fn zero_area(a: DVec2, b: DVec2, c: DVec2) -> bool {
    let longest = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
    signed_area2(a, b, c).abs() <= 1e-12 * longest
}

/// Stretch of a mesh given per-corner UVs and positions.
pub fn stretch(uv: &[[DVec2; 3]], pos: &[[DVec3; 3]]) -> Stretch {
    let (mut sum_a3, mut sum_auv, mut sum_l2, mut max_g) = (0.0, 0.0, 0.0, 0.0f64);
    for (q, p) in uv.iter().zip(pos) {
        if zero_area(q[0], q[1], q[2]) {
            continue;
        }
        let a2 = signed_area2(q[0], q[1], q[2]);
        let (s, t) = ([q[0].x, q[1].x, q[2].x], [q[0].y, q[1].y, q[2].y]);
        let ss = (p[0] * (t[1] - t[2]) + p[1] * (t[2] - t[0]) + p[2] * (t[0] - t[1])) / a2;
        let st = (p[0] * (s[2] - s[1]) + p[1] * (s[0] - s[2]) + p[2] * (s[1] - s[0])) / a2;
        let (a, b, c) = (ss.dot(ss), ss.dot(st), st.dot(st));
        let big = (0.5 * ((a + c) + ((a - c) * (a - c) + 4.0 * b * b).sqrt())).sqrt();
        let a3 = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        sum_a3 += a3;
        sum_auv += 0.5 * a2.abs();
        sum_l2 += a3 * 0.5 * (a + c);
        max_g = max_g.max(big);
    }
    if sum_a3 <= 0.0 {
        return Stretch { l2: 1.0, linf: 1.0 };
    }
    let s = (sum_auv / sum_a3).sqrt();
    Stretch { l2: s * (sum_l2 / sum_a3).sqrt(), linf: s * max_g }
}

/// The seam ratio of an atlas (see the module docs): welded by bit-identical input position
/// (`-0.0 == 0.0`), UVs compared bit for bit.
pub fn seam_ratio(atlas: &Atlas, positions: &[[f32; 3]]) -> f64 {
    let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
    let mut id_of = vec![u32::MAX; positions.len()];
    let mut pos_id = |xref: u32| {
        let i = xref as usize;
        if id_of[i] == u32::MAX {
            let key = positions[i].map(|c| (c + 0.0).to_bits());
            let next = weld.len() as u32;
            id_of[i] = *weld.entry(key).or_insert(next);
        }
        id_of[i]
    };
    // Per mesh edge: the UVs (bits) at its lower and upper end first seen, whether another
    // triangle differed, how many triangles, and its length.
    struct Edge {
        uv: [u32; 4],
        differs: bool,
        count: u32,
        length: f64,
    }
    // Edges in order of first appearance, so the sums are the same on every run.
    let mut edge_of: HashMap<(u32, u32), usize> = HashMap::with_capacity(atlas.indices.len() * 2);
    let mut edges: Vec<Edge> = Vec::with_capacity(atlas.indices.len() * 2);
    for tri in &atlas.indices {
        for k in 0..3 {
            let (va, vb) = (atlas.vertices[tri[k] as usize], atlas.vertices[tri[(k + 1) % 3] as usize]);
            let (pa, pb) = (pos_id(va.xref), pos_id(vb.xref));
            if pa == pb {
                continue;
            }
            let (lo, hi) = if pa < pb { (va, vb) } else { (vb, va) };
            let uv = [lo.uv[0], lo.uv[1], hi.uv[0], hi.uv[1]].map(|c| (c + 0.0).to_bits());
            let i = *edge_of.entry((pa.min(pb), pa.max(pb))).or_insert_with(|| {
                let (a, b) = (positions[va.xref as usize], positions[vb.xref as usize]);
                let d = DVec3::new((a[0] - b[0]) as f64, (a[1] - b[1]) as f64, (a[2] - b[2]) as f64);
                edges.push(Edge { uv, differs: false, count: 0, length: d.length() });
                edges.len() - 1
            });
            let e = &mut edges[i];
            e.count += 1;
            e.differs |= e.uv != uv;
        }
    }
    let (mut seam, mut total) = (0.0, 0.0);
    for e in &edges {
        total += e.length;
        if e.count >= 2 && e.differs {
            seam += e.length;
        }
    }
    if total > 0.0 {
        seam / total
    } else {
        0.0
    }
}

/// Measures an atlas against the input positions.
pub fn measure(atlas: &Atlas, positions: &[[f32; 3]]) -> AtlasStats {
    measure_charts(atlas, positions).0
}

/// [`measure`], plus the indices of the charts that overlap themselves.
pub fn measure_charts(atlas: &Atlas, positions: &[[f32; 3]]) -> (AtlasStats, Vec<usize>) {
    let uv_of = |v: u32| {
        let t = atlas.vertices[v as usize].uv;
        DVec2::new(t[0] as f64, 1.0 - t[1] as f64)
    };
    let pos_of = |v: u32| {
        let p = positions[atlas.vertices[v as usize].xref as usize];
        DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
    };
    let uv: Vec<[DVec2; 3]> = atlas.indices.iter().map(|f| [uv_of(f[0]), uv_of(f[1]), uv_of(f[2])]).collect();
    let pos: Vec<[DVec3; 3]> =
        atlas.indices.iter().map(|f| [pos_of(f[0]), pos_of(f[1]), pos_of(f[2])]).collect();
    let utilization = uv.iter().map(|q| 0.5 * signed_area2(q[0], q[1], q[2]).abs()).sum();
    // Per-chart orientation and overlap, on local copies of the chart's triangles.
    let n = atlas.charts.len();
    let mut overlapping_charts = Vec::new();
    let mut chart_tris: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (f, tri) in atlas.indices.iter().enumerate() {
        chart_tris[atlas.vertices[tri[0] as usize].chart as usize].push(f);
    }
    let (mut flipped, mut mirrored, mut overlapping) = (0, 0, 0);
    for (ci, faces) in chart_tris.iter().enumerate() {
        let (mut ccw, mut cw) = (0usize, 0usize);
        let mut pts = Vec::with_capacity(faces.len() * 3);
        let mut tris = Vec::with_capacity(faces.len());
        for &f in faces {
            let q = uv[f];
            if zero_area(q[0], q[1], q[2]) {
                continue;
            }
            if signed_area2(q[0], q[1], q[2]) > 0.0 {
                ccw += 1;
            } else {
                cw += 1;
            }
            let b = pts.len() as u32;
            pts.extend_from_slice(&q);
            tris.push(if signed_area2(q[0], q[1], q[2]) > 0.0 {
                [b, b + 1, b + 2]
            } else {
                [b, b + 2, b + 1]
            });
        }
        flipped += ccw.min(cw);
        if cw > ccw {
            mirrored += 1;
        }
        let pairs = count_overlaps(&pts, &tris, usize::MAX);
        if pairs > 0 {
            overlapping_charts.push(ci);
        }
        overlapping += pairs;
    }
    let stats = AtlasStats {
        charts: n,
        utilization,
        stretch: stretch(&uv, &pos),
        overlapping_pairs: overlapping,
        flipped_triangles: flipped,
        mirrored_charts: mirrored,
        seam_ratio: seam_ratio(atlas, positions),
        input_vertices: positions.len(),
        output_vertices: atlas.vertices.len(),
        ..AtlasStats::default()
    };
    (stats, overlapping_charts)
}
