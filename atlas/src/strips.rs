//! Splitting flattened charts that would pack badly: long strips and thin arcs.
//!
//! A chart that is too long (a box, at its best orientation [`crate::orient::min_side_rotation`],
//! with a longer side above `max_side`; for a dominant chart only if it is also twice as long as
//! wide, [`is_too_long`]), or a large chart that fills less than `min_fill` of its minimum-area box,
//! bounds the density of the whole atlas or wastes the box's empty part. Such a chart is cut
//! across its long axis where the cut is shortest: the faces are ordered by their centroid along
//! the axis of the box's longer side, and of the cuts through the middle 70 % of that extent the
//! one crossing the least edge length (the new seam) is taken. Each side, split into its
//! connected pieces, is checked again. The pieces keep their UVs (a part of a valid map is valid),
//! so nothing is flattened again. Cost: O(F log F) per cut.

use crate::orient;
use crate::param::{ChartKind, FlatChart};
use crate::topology::{Topology, NONE};
use crate::validate::signed_area2;
use glam::DVec2;
use std::collections::HashMap;

/// Cut positions tried along the long axis.
const CUTS: usize = 33;

/// A strip's minimum-area box is at least this many times as long as it is wide.
const STRIP_ASPECT: f64 = 2.0;

/// Whether a chart with these UVs (input units, area `area`) is too long: its box at the best
/// orientation has a longer side above `max_side`, and either the chart is not dominant (below
/// `dominant_area`: it would bound the density of all the others) or its minimum-area box is at
/// least [`STRIP_ASPECT`] times as long as wide (a dominant compact chart is left whole: it fills
/// the square well on its own).
pub fn is_too_long(uv: &[DVec2], area: f64, max_side: f64, dominant_area: f64) -> bool {
    if orient::longer_side(uv, orient::min_side_rotation(uv)) <= max_side {
        return false;
    }
    if area < dominant_area {
        return true;
    }
    let (w, h) = orient::extent(uv, orient::min_area_rotation(uv));
    w.max(h) >= STRIP_ASPECT * w.min(h)
}

/// When a chart must be cut.
#[derive(Clone, Copy, Debug)]
pub struct StripLimits {
    /// Largest longer side of a chart's box at its best orientation (input units).
    pub max_side: f64,
    /// Charts of at least `min_area` filling less than this of their minimum-area box are cut.
    pub min_fill: f64,
    /// See `min_fill` (input units²).
    pub min_area: f64,
    /// Charts of at least this area are cut for length only when they are elongated
    /// ([`is_too_long`]).
    pub dominant_area: f64,
}

/// Cuts every chart of `charts` that packs badly (see the module docs); returns the charts and
/// the number of cuts.
pub fn split_strips(
    topo: &Topology,
    charts: Vec<FlatChart>,
    limits: &StripLimits,
) -> (Vec<FlatChart>, usize) {
    let mut out = Vec::with_capacity(charts.len());
    let mut work = charts;
    work.reverse();
    let mut cuts = 0;
    while let Some(c) = work.pop() {
        match (c.kind != ChartKind::Degenerate && c.faces.len() >= 2).then(|| cut(topo, &c, limits)).flatten()
        {
            Some(pieces) => {
                cuts += 1;
                work.extend(pieces.into_iter().rev());
            }
            None => out.push(c),
        }
    }
    (out, cuts)
}

/// The pieces of `c` cut across its long axis, or None if it packs well enough.
fn cut(topo: &Topology, c: &FlatChart, limits: &StripLimits) -> Option<Vec<FlatChart>> {
    let area: f64 = c
        .tris
        .iter()
        .map(|t| 0.5 * signed_area2(c.uv[t[0] as usize], c.uv[t[1] as usize], c.uv[t[2] as usize]).abs())
        .sum();
    let too_long = is_too_long(&c.uv, area, limits.max_side, limits.dominant_area);
    let area_angle = orient::min_area_rotation(&c.uv);
    let (w, h) = orient::extent(&c.uv, area_angle);
    let too_empty = area >= limits.min_area && area < limits.min_fill * w * h;
    if !too_long && !too_empty {
        return None;
    }
    // Position of each face along the long axis of the minimum-area box.
    let angle = if w >= h { area_angle } else { area_angle + std::f64::consts::FRAC_PI_2 };
    let (s, co) = angle.sin_cos();
    let along = |p: DVec2| co * p.x - s * p.y;
    let key: Vec<f64> = c
        .tris
        .iter()
        .map(|t| (along(c.uv[t[0] as usize]) + along(c.uv[t[1] as usize]) + along(c.uv[t[2] as usize])) / 3.0)
        .collect();
    let (lo, hi) = key.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &k| (l.min(k), h.max(k)));
    if !(hi > lo) {
        return None;
    }
    // Internal edges: (key of one face, key of the other, length).
    let local: HashMap<u32, usize> = c.faces.iter().enumerate().map(|(i, &f)| (f, i)).collect();
    let mut edges = Vec::new();
    for (i, &f) in c.faces.iter().enumerate() {
        for k in 0..3 {
            let a = topo.adjacent[f as usize][k];
            if a == NONE || a <= f {
                continue;
            }
            if let Some(&j) = local.get(&a) {
                edges.push((key[i].min(key[j]), key[i].max(key[j]), topo.edge_length[f as usize][k]));
            }
        }
    }
    let mut best = (f64::INFINITY, lo);
    for n in 0..CUTS {
        let t = lo + (hi - lo) * (0.15 + 0.7 * n as f64 / (CUTS - 1) as f64);
        let cost: f64 = edges.iter().filter(|e| e.0 < t && t <= e.1).map(|e| e.2).sum();
        if cost < best.0 {
            best = (cost, t);
        }
    }
    let t = best.1;
    let side: Vec<bool> = key.iter().map(|&k| k >= t).collect();
    if side.iter().all(|&s| s) || side.iter().all(|&s| !s) {
        return None;
    }
    Some(pieces(topo, c, &side, &local))
}

/// The connected pieces of `c` once the edges between faces of different `side` are cut.
fn pieces(topo: &Topology, c: &FlatChart, side: &[bool], local: &HashMap<u32, usize>) -> Vec<FlatChart> {
    let n = c.faces.len();
    let mut piece = vec![usize::MAX; n];
    let mut count = 0;
    for start in 0..n {
        if piece[start] != usize::MAX {
            continue;
        }
        piece[start] = count;
        let mut stack = vec![start];
        while let Some(i) = stack.pop() {
            let f = c.faces[i] as usize;
            for k in 0..3 {
                let a = topo.adjacent[f][k];
                if a == NONE {
                    continue;
                }
                if let Some(&j) = local.get(&a) {
                    if piece[j] == usize::MAX && side[j] == side[i] && shares_corners(c, i, j) {
                        piece[j] = count;
                        stack.push(j);
                    }
                }
            }
        }
        count += 1;
    }
    (0..count)
        .map(|p| {
            let mut remap: HashMap<u32, u32> = HashMap::new();
            let mut faces = Vec::new();
            let mut tris = Vec::new();
            let mut uv = Vec::new();
            for i in (0..n).filter(|&i| piece[i] == p) {
                faces.push(c.faces[i]);
                tris.push(c.tris[i].map(|v| {
                    *remap.entry(v).or_insert_with(|| {
                        uv.push(c.uv[v as usize]);
                        (uv.len() - 1) as u32
                    })
                }));
            }
            FlatChart { faces, tris, uv, kind: c.kind }
        })
        .collect()
}

/// Whether local faces `i` and `j` of `c` share two chart vertices (are joined in its map).
fn shares_corners(c: &FlatChart, i: usize, j: usize) -> bool {
    c.tris[i].iter().filter(|v| c.tris[j].contains(v)).count() == 2
}
