//! Merging flattened charts while a distortion bound holds: fewer charts, shorter seams and fewer
//! duplicated vertices, stretch traded for seam length on purpose.
//!
//! Segmentation ([`crate::segment`]) cuts by a normal-cone limit, which is a proxy: a cylinder or a
//! gently curved patch spans a wide cone but flattens with almost no stretch. This pass decides by
//! the flattening itself. Rounds repeat until none merges anything: the pairs of neighbouring
//! charts are ranked by the seam a merge removes (the mean of shared boundary length over the
//! shorter perimeter and shared edge count over the shorter edge count, so seams through finely
//! meshed regions, which cost many vertices, go first; hard edges are not counted), a greedy
//! matching takes each chart into at most one pair, every matched union is flattened in parallel
//! ([`crate::param::flatten_disk`]: it must be a disk and its map valid) and the results are applied
//! in the matching's order. A union is kept when
//! * its area-weighted L2 stretch is at most `max_l2` and its worst triangle's L∞ at most `max_linf`;
//! * the rise in the atlas's L2² it causes is at most `stretch_per_seam` times the fall in the seam
//!   ratio, and the atlas's L2 stays within `max_atlas_l2`;
//! * it is not too long for the square ([`crate::strips::is_too_long`]) and fills at least
//!   `min_fill` of its minimum-area box, or as much as its parts did together.
//!
//! A pair that failed is not tried again unless one side has changed.
//! The union's LSCM starts from the two maps aligned by the least-squares similarity of their shared
//! vertices and relaxes only a band of [`RELAX_RINGS`] rings round the seam (and the smaller part
//! whole when it is small), the rest held; both parts are conformal already, so only the band where
//! they meet has to settle, and a merge costs in proportion to its seam. A union of at most
//! [`FULL_RELAX_FACES`] faces that misses the bounds that way gets a full LSCM from the same start.
//! Cost: per round O(F) for the adjacency plus one banded LSCM and O(union) checks per pair.

use crate::chart::ChartMesh;
use crate::orient;
use crate::param::{flatten_disk, ChartKind, FlatChart, FlattenCounters};
use crate::stats::{stretch, Stretch};
use crate::strips::is_too_long;
use crate::topology::{Topology, NONE};
use crate::validate::signed_area2;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

/// Bounds a merged chart must satisfy.
#[derive(Clone, Copy, Debug)]
pub struct MergeLimits {
    /// Largest area-weighted L2 stretch of a merged chart (1 = isometric).
    pub max_l2: f64,
    /// Largest L∞ stretch of any triangle of a merged chart.
    pub max_linf: f64,
    /// A merged chart must fill at least this fraction of its minimum-area box, or no less than
    /// its parts did.
    pub min_fill: f64,
    /// Exchange rate of stretch for seams: a merge is kept only if the rise it causes in the
    /// atlas's L2² is at most this times the fall in its seam ratio.
    pub stretch_per_seam: f64,
    /// Merges stop short of raising the atlas's area-weighted L2 above this.
    pub max_atlas_l2: f64,
    /// A merged chart may not be too long for this longer side (input units,
    /// [`crate::strips::is_too_long`]).
    pub max_side: f64,
    /// See [`crate::strips::is_too_long`] (input units²).
    pub dominant_area: f64,
    /// Upper bound on merge rounds.
    pub max_rounds: usize,
}

/// Mesh-wide totals the exchange rate is measured against.
#[derive(Clone, Copy)]
struct Totals {
    area: f64,
    edge_length: f64,
}

/// Stretch of a flattened chart (its UVs at its own 3D area scale).
pub fn chart_stretch(topo: &Topology, c: &FlatChart) -> Stretch {
    let (uv, pos): (Vec<[DVec2; 3]>, Vec<[DVec3; 3]>) = c
        .faces
        .iter()
        .zip(&c.tris)
        .map(|(&f, t)| {
            let g = topo.faces[f as usize];
            (
                [c.uv[t[0] as usize], c.uv[t[1] as usize], c.uv[t[2] as usize]],
                [topo.positions[g[0] as usize], topo.positions[g[1] as usize], topo.positions[g[2] as usize]],
            )
        })
        .unzip();
    stretch(&uv, &pos)
}

/// Area of a chart's UV triangles over the area of its minimum-area bounding box.
fn box_fill(c: &FlatChart) -> (f64, f64) {
    let area: f64 = c
        .tris
        .iter()
        .map(|t| 0.5 * signed_area2(c.uv[t[0] as usize], c.uv[t[1] as usize], c.uv[t[2] as usize]).abs())
        .sum();
    let angle = orient::min_area_rotation(&c.uv);
    let (s, co) = angle.sin_cos();
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in &c.uv {
        let q = DVec2::new(co * p.x - s * p.y, s * p.x + co * p.y);
        lo = lo.min(q);
        hi = hi.max(q);
    }
    let d = hi - lo;
    (area, (d.x * d.y).max(1e-300))
}

/// Merges neighbouring charts of `charts` while `limits` hold; returns the charts and the number
/// of merges. Degenerate charts are left as they are.
pub fn merge_charts(
    topo: &Topology,
    charts: Vec<FlatChart>,
    limits: &MergeLimits,
    counters: &mut FlattenCounters,
) -> (Vec<FlatChart>, usize) {
    let nf = topo.face_count();
    let mut slots: Vec<Option<FlatChart>> = charts.into_iter().map(Some).collect();
    // Generation per slot: a failed pair is remembered with both generations.
    let mut generation = vec![0u32; slots.len()];
    let mut failed: HashSet<(u32, u32, u32, u32)> = HashSet::new();
    let mut chart_of = vec![NONE; nf];
    for (i, c) in slots.iter().enumerate() {
        let c = c.as_ref().expect("all slots full");
        if c.kind != ChartKind::Degenerate {
            for &f in &c.faces {
                chart_of[f as usize] = i as u32;
            }
        }
    }
    let mut totals = Totals { area: 0.0, edge_length: 0.0 };
    for f in 0..nf {
        totals.area += topo.areas[f];
        for k in 0..3 {
            let l = topo.edge_length[f][k];
            totals.edge_length += if topo.adjacent[f][k] == NONE { l } else { 0.5 * l };
        }
    }
    // Σ A·(L2² − 1) over the charts, kept within the atlas's L2 bound.
    let mut excess_total: f64 = slots
        .iter()
        .flatten()
        .filter(|c| c.kind != ChartKind::Degenerate)
        .map(|c| {
            let s = chart_stretch(topo, c);
            c.faces.iter().map(|&f| topo.areas[f as usize]).sum::<f64>() * (s.l2 * s.l2 - 1.0)
        })
        .sum();
    let excess_budget = limits.max_atlas_l2 * limits.max_atlas_l2 - 1.0;
    let mut merges = 0;
    for _round in 0..limits.max_rounds {
        // Shared (soft) boundary per chart pair and perimeter per chart.
        let mut perimeter = vec![0.0f64; slots.len()];
        let mut perimeter_edges = vec![0.0f64; slots.len()];
        let mut shared: HashMap<(u32, u32), (f64, f64)> = HashMap::new();
        for f in 0..nf {
            let c = chart_of[f];
            if c == NONE {
                continue;
            }
            for k in 0..3 {
                let a = topo.adjacent[f][k];
                let d = if a == NONE { NONE } else { chart_of[a as usize] };
                if d == c {
                    continue;
                }
                let l = topo.edge_length[f][k];
                perimeter[c as usize] += l;
                perimeter_edges[c as usize] += 1.0;
                if d != NONE && c < d && !topo.seams[f][k].normal {
                    let e = shared.entry((c, d)).or_insert((0.0, 0.0));
                    e.0 += l;
                    e.1 += 1.0;
                }
            }
        }
        let mut candidates: Vec<(f64, u32, u32, f64)> = shared
            .into_iter()
            .filter(|&((c, d), _)| !failed.contains(&(c, generation[c as usize], d, generation[d as usize])))
            .map(|((c, d), (l, e))| {
                let (c_, d_) = (c as usize, d as usize);
                let by_length = l / perimeter[c_].min(perimeter[d_]).max(1e-300);
                let by_edges = e / perimeter_edges[c_].min(perimeter_edges[d_]).max(1.0);
                (0.5 * (by_length + by_edges), c, d, l)
            })
            .collect();
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut used = vec![false; slots.len()];
        let mut pairs = Vec::new();
        for &(_, c, d, l) in &candidates {
            if !used[c as usize] && !used[d as usize] {
                used[c as usize] = true;
                used[d as usize] = true;
                pairs.push((c, d, l));
            }
        }
        if pairs.is_empty() {
            break;
        }
        let slots_ref = &slots;
        let results: Vec<(Option<(FlatChart, f64)>, FlattenCounters)> = pairs
            .par_iter()
            .map(|&(c, d, shared)| {
                let (a, b) = (
                    slots_ref[c as usize].as_ref().expect("live"),
                    slots_ref[d as usize].as_ref().expect("live"),
                );
                let mut counters = FlattenCounters::default();
                let merged = try_merge(topo, a, b, shared, totals, limits, &mut counters);
                (merged, counters)
            })
            .collect();
        let mut merged_any = false;
        for (&(c, d, _), (merged, cnt)) in pairs.iter().zip(results) {
            counters.flipped += cnt.flipped;
            counters.overlapping += cnt.overlapping;
            // The atlas-wide bound, in the matching's order (deterministic).
            let merged = merged.filter(|(_, rise)| (excess_total + rise) / totals.area <= excess_budget);
            match merged {
                Some((m, rise)) => {
                    excess_total += rise;
                    for &f in &m.faces {
                        chart_of[f as usize] = c;
                    }
                    slots[c as usize] = Some(m);
                    slots[d as usize] = None;
                    generation[c as usize] += 1;
                    merges += 1;
                    merged_any = true;
                }
                None => {
                    failed.insert((c, generation[c as usize], d, generation[d as usize]));
                }
            }
        }
        if !merged_any {
            break;
        }
    }
    (slots.into_iter().flatten().collect(), merges)
}

/// The union of two charts, flattened, if it is a disk whose map meets `limits`.
fn try_merge(
    topo: &Topology,
    a: &FlatChart,
    b: &FlatChart,
    shared: f64,
    totals: Totals,
    limits: &MergeLimits,
    counters: &mut FlattenCounters,
) -> Option<(FlatChart, f64)> {
    let mut faces = a.faces.clone();
    faces.extend_from_slice(&b.faces);
    faces.sort_unstable();
    let mesh = ChartMesh::build(topo, faces);
    if !mesh.is_disk() {
        return None;
    }
    let start = aligned_start(&mesh, a, b);
    let held = start.as_ref().map(|_| held_vertices(&mesh, a, b));
    // Σ A·(L2² − 1) of a chart at its own area scale: its share of the atlas's L2² − 1.
    let excess = |c: &FlatChart, s: Stretch| {
        let area: f64 = c.faces.iter().map(|&f| topo.areas[f as usize]).sum();
        area * (s.l2 * s.l2 - 1.0)
    };
    let parts = excess(a, chart_stretch(topo, a)) + excess(b, chart_stretch(topo, b));
    let rise = |c: &FlatChart| excess(c, chart_stretch(topo, c)) - parts;
    let within = |c: &FlatChart| {
        let s = chart_stretch(topo, c);
        let rise = (excess(c, s) - parts) / totals.area;
        s.l2 <= limits.max_l2
            && s.linf <= limits.max_linf
            && rise <= limits.stretch_per_seam * shared / totals.edge_length
    };
    let mut flatten = |held: Option<&[bool]>| {
        flatten_disk(topo, &mesh, start.as_deref().map(|s| (s, held.unwrap_or(&[]))), counters)
            .map(|(uv, kind)| FlatChart { faces: mesh.faces.clone(), tris: mesh.tris.clone(), uv, kind })
    };
    // The seam band first; a union of moderate size that misses the bounds gets a full LSCM
    // (from the same start), which spreads the distortion over the whole chart.
    let mut merged = flatten(held.as_deref()).filter(|m| within(m));
    if merged.is_none() && held.is_some() && mesh.faces.len() <= FULL_RELAX_FACES {
        merged = flatten(None).filter(|m| within(m));
    }
    let merged = merged?;
    let merged_area: f64 = merged.faces.iter().map(|&f| topo.areas[f as usize]).sum();
    if is_too_long(&merged.uv, merged_area, limits.max_side, limits.dominant_area) {
        return None;
    }
    let (area, bbox) = box_fill(&merged);
    let fill = area / bbox;
    if fill < limits.min_fill {
        let ((aa, ab), (ba, bb)) = (box_fill(a), box_fill(b));
        if fill < (aa + ba) / (ab + bb) {
            return None;
        }
    }
    let rise = rise(&merged);
    Some((merged, rise))
}

/// The maps of `a` and `b` laid side by side as a start for the union's LSCM: `b` moved by the
/// similarity that best fits its copies of the shared vertices onto `a`'s (least squares in
/// complex form), shared vertices at the mean of both. None if they share fewer than two vertices.
fn aligned_start(mesh: &ChartMesh, a: &FlatChart, b: &FlatChart) -> Option<Vec<DVec2>> {
    // UV of every union vertex from each part (the union's faces are sorted; each part's are
    // looked up by global face id).
    let n = mesh.positions.len();
    let mut from_a = vec![None; n];
    let mut from_b = vec![None; n];
    let part_uv = |part: &FlatChart| -> HashMap<u32, [DVec2; 3]> {
        part.faces
            .iter()
            .zip(&part.tris)
            .map(|(&f, t)| (f, [part.uv[t[0] as usize], part.uv[t[1] as usize], part.uv[t[2] as usize]]))
            .collect()
    };
    let (ua, ub) = (part_uv(a), part_uv(b));
    for (&f, t) in mesh.faces.iter().zip(&mesh.tris) {
        let (slot, uv) = match ua.get(&f) {
            Some(uv) => (&mut from_a, uv),
            None => (&mut from_b, &ub[&f]),
        };
        for k in 0..3 {
            slot[t[k] as usize] = Some(uv[k]);
        }
    }
    // Similarity z·q + t mapping b's shared points q onto a's p.
    let shared: Vec<(DVec2, DVec2)> =
        from_a.iter().zip(&from_b).filter_map(|(p, q)| Some(((*p)?, (*q)?))).collect();
    if shared.len() < 2 {
        return None;
    }
    let m = shared.len() as f64;
    let (pc, qc) = shared.iter().fold((DVec2::ZERO, DVec2::ZERO), |(s, t), (p, q)| (s + *p, t + *q));
    let (pc, qc) = (pc / m, qc / m);
    let (mut re, mut im, mut qq) = (0.0, 0.0, 0.0);
    for (p, q) in &shared {
        let (p, q) = (*p - pc, *q - qc);
        // Σ p·conj(q) and Σ |q|².
        re += p.x * q.x + p.y * q.y;
        im += p.y * q.x - p.x * q.y;
        qq += q.length_squared();
    }
    if !(qq > 0.0) {
        return None;
    }
    let z = DVec2::new(re / qq, im / qq);
    let map = |q: DVec2| {
        let d = q - qc;
        pc + DVec2::new(z.x * d.x - z.y * d.y, z.x * d.y + z.y * d.x)
    };
    let start: Vec<DVec2> = from_a
        .iter()
        .zip(&from_b)
        .map(|(p, q)| match (p, q) {
            (Some(p), Some(q)) => 0.5 * (*p + map(*q)),
            (Some(p), None) => *p,
            (None, Some(q)) => map(*q),
            (None, None) => DVec2::ZERO,
        })
        .collect();
    start.iter().all(|p| p.is_finite()).then_some(start)
}

/// Unions of at most this many faces whose seam-band map misses the bounds get a full LSCM.
const FULL_RELAX_FACES: usize = 1500;

/// Rings around the seam relaxed when two charts merge.
const RELAX_RINGS: usize = 4;

/// A smaller part of at most this many faces is relaxed whole.
const RELAX_WHOLE_FACES: usize = 600;

/// The vertices of the union held in place by the merge's LSCM: all but those within
/// [`RELAX_RINGS`] edges of the seam between the parts, and of the smaller part when it has at most
/// [`RELAX_WHOLE_FACES`] faces. Both parts are already conformal maps, so only the band where
/// they meet has to settle.
fn held_vertices(mesh: &ChartMesh, a: &FlatChart, b: &FlatChart) -> Vec<bool> {
    let n = mesh.positions.len();
    let (larger, smaller) = if a.faces.len() >= b.faces.len() { (a, b) } else { (b, a) };
    let in_larger: HashSet<u32> = larger.faces.iter().copied().collect();
    // Ring 0: the seam's vertices (touched by faces of both parts), and the whole smaller part
    // when it is small.
    let mut side = vec![0u8; n];
    for (f, t) in mesh.faces.iter().zip(&mesh.tris) {
        let bit = if in_larger.contains(f) { 1 } else { 2 };
        for &v in t {
            side[v as usize] |= bit;
        }
    }
    let whole = smaller.faces.len() <= RELAX_WHOLE_FACES;
    let mut ring: Vec<usize> =
        side.iter().map(|&s| if s == 3 || (whole && s & 2 != 0) { 0 } else { usize::MAX }).collect();
    for r in 0..RELAX_RINGS {
        for t in &mesh.tris {
            if t.iter().any(|&v| ring[v as usize] == r) {
                for &v in t {
                    if ring[v as usize] == usize::MAX {
                        ring[v as usize] = r + 1;
                    }
                }
            }
        }
    }
    ring.iter().map(|&r| r == usize::MAX).collect()
}
