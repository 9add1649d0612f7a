//! Parameterization of charts: planar projection or LSCM, validated, split until valid.
//!
//! A chart that is not a topological disk ([`crate::chart::ChartMesh::is_disk`]: several pieces, a
//! hole or a handle) is split before anything else, so every chart flattened is a disk.
//! Per chart: project onto the plane of its area-weighted mean normal (exact for planar charts);
//! otherwise run LSCM ([`crate::lscm`]) from that projection. The result must pass
//! [`crate::validate`] (all triangles counter-clockwise, none squashed, no two overlapping); if it
//! does not, the orthogonal projection is tried for nearly flat charts (normals within ~18° of the
//! mean), and failing that the chart is split in two ([`crate::chart::ChartMesh::split`]) and each
//! half is flattened again. A single non-degenerate triangle always flattens validly, so the
//! recursion ends and no face is ever dropped. Every accepted chart is scaled so its UV area equals
//! its 3D area (one texel density for all charts). Degenerate faces (see [`crate::topology`]) get a
//! chart of their own whose three UVs lie exactly on one horizontal line, spaced as in 3D.
//! Units: input length units. Cost: dominated by LSCM.

use crate::chart::ChartMesh;
use crate::lscm::{lscm, lscm_fixed};
use crate::topology::Topology;
use crate::validate::{count_overlaps, orientation_ok, signed_area2};
use glam::{DVec2, DVec3};

/// Solver iterations for an LSCM started from a near solution (a merge's aligned parts).
const WARM_ITERATIONS: usize = 300;

/// How a chart was flattened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChartKind {
    /// Exact projection of a planar chart.
    Planar,
    /// Orthogonal projection of a nearly flat chart whose LSCM map failed validation.
    Ortho,
    /// Least squares conformal map.
    Conformal,
    /// UV islands taken from the input (repack).
    Input,
    /// A degenerate (zero-area) face, mapped to a segment.
    Degenerate,
}

/// A flattened chart.
pub struct FlatChart {
    /// Global face ids.
    pub faces: Vec<u32>,
    /// Local vertex per face corner.
    pub tris: Vec<[u32; 3]>,
    /// UV per local vertex (input length units, v up).
    pub uv: Vec<DVec2>,
    /// How it was made.
    pub kind: ChartKind,
}

/// Counters of repairs done while flattening.
#[derive(Default, Clone, Copy, Debug)]
pub struct FlattenCounters {
    /// Charts split because their map flipped or overlapped.
    pub splits: usize,
    /// Charts split because they were not topological disks (holes, handles, several pieces).
    pub non_disk_splits: usize,
    /// Charts that fell back to an orthogonal projection.
    pub ortho_fallbacks: usize,
    /// LSCM maps rejected for a flipped or squashed triangle.
    pub flipped: usize,
    /// LSCM maps rejected for overlapping triangles.
    pub overlapping: usize,
}

/// Orthonormal tangent frame (t, b) with (t, b, n) right-handed.
fn frame(n: DVec3) -> (DVec3, DVec3) {
    let t = if n.x.abs() < 0.6 { DVec3::X } else { DVec3::Y };
    let t = (t - n * n.dot(t)).normalize();
    (t, n.cross(t))
}

/// Scales `uv` so its total UV area equals `area_3d`.
fn normalize_area(uv: &mut [DVec2], tris: &[[u32; 3]], area_3d: f64) {
    let a: f64 = tris
        .iter()
        .map(|t| 0.5 * signed_area2(uv[t[0] as usize], uv[t[1] as usize], uv[t[2] as usize]))
        .sum();
    if a > 0.0 && area_3d > 0.0 {
        let s = (area_3d / a).sqrt();
        for p in uv.iter_mut() {
            *p *= s;
        }
    }
}

/// Flattens one chart (non-degenerate faces), splitting as needed.
pub fn flatten(topo: &Topology, faces: Vec<u32>, counters: &mut FlattenCounters) -> Vec<FlatChart> {
    let mut out = Vec::new();
    let mut work = vec![faces];
    while let Some(faces) = work.pop() {
        let mesh = ChartMesh::build(topo, faces);
        if mesh.faces.len() > 1 && !mesh.is_disk() {
            // A chart with a hole, a handle or two pieces: split before flattening, so every
            // chart that is flattened (and packed) is a disk.
            counters.non_disk_splits += 1;
            let (a, b) = mesh.split();
            work.push(b);
            work.push(a);
            continue;
        }
        let accepted = flatten_disk(topo, &mesh, None, counters);
        match accepted {
            Some((uv, kind)) => {
                out.push(FlatChart { faces: mesh.faces, tris: mesh.tris, uv, kind });
            }
            None if mesh.faces.len() > 1 => {
                counters.splits += 1;
                let (a, b) = mesh.split();
                work.push(b);
                work.push(a);
            }
            None => {
                // A lone triangle whose projection failed the squash test (a needle): keep it
                // isometric in its own plane, laid out by edge lengths.
                let uv = isometric_triangle(&mesh.positions);
                out.push(FlatChart { faces: mesh.faces, tris: mesh.tris, uv, kind: ChartKind::Planar });
            }
        }
    }
    out
}

/// One attempt at flattening a chart that is a topological disk: the exact projection if it is
/// planar, else LSCM, else the orthogonal projection if it is nearly flat. Returns the UVs scaled
/// to the chart's 3D area, or None if no map passed validation (the chart must then be split).
///
/// `start`, if given, is a layout of the chart's vertices close to its LSCM map (the aligned maps
/// of two charts being merged) and the vertices to hold where they are: LSCM then relaxes only
/// the others, starting from that layout (see [`crate::merge`]).
pub fn flatten_disk(
    topo: &Topology,
    mesh: &ChartMesh,
    start: Option<(&[DVec2], &[bool])>,
    counters: &mut FlattenCounters,
) -> Option<(Vec<DVec2>, ChartKind)> {
    let areas: Vec<f64> = mesh.faces.iter().map(|&f| topo.areas[f as usize]).collect();
    let area_3d: f64 = areas.iter().sum();
    let normal = mesh.faces.iter().map(|&f| topo.normals[f as usize] * topo.areas[f as usize]).sum::<DVec3>();
    let normal = normal.try_normalize().unwrap_or(topo.normals[mesh.faces[0] as usize]);
    let max_dev = mesh.faces.iter().map(|&f| 1.0 - topo.normals[f as usize].dot(normal)).fold(0.0, f64::max);
    let (t, b) = frame(normal);
    let projected: Vec<DVec2> = mesh.positions.iter().map(|p| DVec2::new(p.dot(t), p.dot(b))).collect();
    let valid =
        |uv: &[DVec2]| orientation_ok(uv, &mesh.tris, &areas) && count_overlaps(uv, &mesh.tris, 1) == 0;
    let mut accepted = None;
    if max_dev < 1e-9 && valid(&projected) {
        accepted = Some((projected.clone(), ChartKind::Planar));
    }
    if accepted.is_none() && mesh.faces.len() > 1 {
        let initial = start.map_or(&projected[..], |s| s.0);
        let (lo, hi) = initial
            .iter()
            .fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(l, h), p| {
                (l.min(*p), h.max(*p))
            });
        let axis = if hi.x - lo.x >= hi.y - lo.y { 0 } else { 1 };
        let key = |p: &DVec2| if axis == 0 { p.x } else { p.y };
        let mut pin_lo = 0;
        let mut pin_hi = 0;
        for (i, p) in initial.iter().enumerate() {
            if key(p) < key(&initial[pin_lo]) {
                pin_lo = i;
            }
            if key(p) > key(&initial[pin_hi]) {
                pin_hi = i;
            }
        }
        let held = start.map(|s| s.1).filter(|f| f.iter().filter(|&&x| x).count() >= 2);
        if pin_lo != pin_hi || held.is_some() {
            let mut uv = match held {
                Some(fixed) => lscm_fixed(&mesh.positions, &mesh.tris, initial, fixed, Some(WARM_ITERATIONS)),
                None if start.is_some() => {
                    let mut fixed = vec![false; mesh.positions.len()];
                    fixed[pin_lo] = true;
                    fixed[pin_hi] = true;
                    lscm_fixed(&mesh.positions, &mesh.tris, initial, &fixed, Some(WARM_ITERATIONS))
                }
                None => lscm(&mesh.positions, &mesh.tris, initial, [pin_lo, pin_hi]),
            };
            if uv.iter().all(|p| p.is_finite()) {
                let total: f64 = mesh
                    .tris
                    .iter()
                    .map(|t| signed_area2(uv[t[0] as usize], uv[t[1] as usize], uv[t[2] as usize]))
                    .sum();
                if total < 0.0 {
                    uv.iter_mut().for_each(|p| p.x = -p.x);
                }
                if !orientation_ok(&uv, &mesh.tris, &areas) {
                    counters.flipped += 1;
                } else if count_overlaps(&uv, &mesh.tris, 1) != 0 {
                    counters.overlapping += 1;
                } else {
                    accepted = Some((uv, ChartKind::Conformal));
                }
            }
        }
        if accepted.is_none() && max_dev < 0.05 && valid(&projected) {
            counters.ortho_fallbacks += 1;
            accepted = Some((projected.clone(), ChartKind::Ortho));
        }
    } else if accepted.is_none() && valid(&projected) {
        // A single triangle: its projection onto its own plane is exact.
        accepted = Some((projected.clone(), ChartKind::Planar));
    }
    accepted.map(|(mut uv, kind)| {
        normalize_area(&mut uv, &mesh.tris, area_3d);
        (uv, kind)
    })
}

/// A triangle laid out in its own plane with its 3D edge lengths, counter-clockwise.
fn isometric_triangle(p: &[DVec3]) -> Vec<DVec2> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let l1 = e1.length().max(1e-300);
    let ex = e1 / l1;
    vec![DVec2::ZERO, DVec2::new(l1, 0.0), DVec2::new(e2.dot(ex), e2.cross(ex).length())]
}

/// The chart of one degenerate face: its corners on a horizontal line, spaced along the face's
/// longest 3D extent (all three at one point when the face has no extent at all).
pub fn degenerate_chart(topo: &Topology, face: u32) -> FlatChart {
    let f = topo.faces[face as usize];
    let p = [topo.positions[f[0] as usize], topo.positions[f[1] as usize], topo.positions[f[2] as usize]];
    let mut axis = p[1] - p[0];
    for d in [p[2] - p[1], p[0] - p[2]] {
        if d.length_squared() > axis.length_squared() {
            axis = d;
        }
    }
    let axis = axis.normalize_or_zero();
    let uv = p.iter().map(|q| DVec2::new((*q - p[0]).dot(axis), 0.0)).collect();
    FlatChart { faces: vec![face], tris: vec![[0, 1, 2]], uv, kind: ChartKind::Degenerate }
}
