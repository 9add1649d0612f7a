//! Chart segmentation by region growing (the xatlas / D-Charts family).
//!
//! Charts grow one at a time from a seed face over manifold edges (see [`crate::topology`]). A
//! candidate face `f` next to chart `C` costs
//!
//! ```text
//! cost = w_n·(1 − n_f·N̂_C)                        normal deviation from the chart's mean normal
//!      + w_r·max(0, P'²/A' − P²/A)/(4π)          roundness: growth of the isoperimetric ratio
//!      + w_s·min(0, (l_out − l_in)/(l_out + l_in)) straightness: reward for filling concavities
//!      + w_ns·(normal-seam length)/l_in + w_ts·(UV-seam length)/l_in
//! ```
//!
//! where `l_in` is the length of `f`'s edges shared with `C` and `l_out` the rest; `f` joins while
//! `cost ≤ max_cost`, its normal stays within `max_normal_deviation` (in `1 − cos`) of `N̂_C`, and the
//! optional area and boundary-length caps hold. Costs are evaluated lazily from a binary heap: a
//! popped face is re-priced against the current chart and pushed back if its price rose.
//! Faces rejected by one chart seed the next ones (so charts tile outward from the first), and
//! after growing, small charts merge into the neighbour they share most boundary with when the
//! union still satisfies the normal limit. Each chart is connected; whether it flattens without
//! overlap is decided later by the parameterizer, which splits it if not.
//! Based on: Sander, Wood, Gortler, Snyder, Hoppe 2003, "Multi-chart geometry images"; Julius,
//! Kraevoy, Sheffer 2005, "D-Charts"; the xatlas cost terms (Castaño 2008, "thekla_atlas").
//! Cost: O(F log F) per growth round.

use crate::topology::{Topology, NONE};
use glam::DVec3;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Segmentation knobs (names follow xatlas's `ChartOptions` where the meaning is the same).
#[derive(Clone, Debug)]
pub struct ChartOptions {
    /// Maximum 3D area of a chart (input units²); 0 = no limit.
    pub max_chart_area: f64,
    /// Maximum boundary length of a chart (input units); 0 = no limit.
    pub max_boundary_length: f64,
    /// Weight of the normal deviation `1 − n·N̂`.
    pub normal_deviation_weight: f64,
    /// Weight of the roundness (isoperimetric) term.
    pub roundness_weight: f64,
    /// Weight of the straightness reward.
    pub straightness_weight: f64,
    /// Weight of crossing a hard edge (input normals differ); ≥ 1000 makes hard edges chart borders.
    pub normal_seam_weight: f64,
    /// Weight of crossing an input UV seam.
    pub texture_seam_weight: f64,
    /// A face joins a chart while its cost stays at or below this.
    pub max_cost: f64,
    /// Hard limit on a face's deviation from the chart normal, as `1 − cos(angle)`.
    pub max_normal_deviation: f64,
    /// Charts below this fraction of the mean chart area try to merge into a neighbour.
    pub merge_fraction: f64,
    /// After flattening, neighbouring charts merge while the union's area-weighted L2 stretch
    /// stays at or below this ([`crate::merge`]); 0 = no merging.
    pub merge_max_l2: f64,
    /// A merge is kept only if the rise in the atlas's L2² it causes is at most this times the
    /// fall in the seam ratio (seam length over all edge length).
    pub stretch_per_seam: f64,
    /// Merging stops short of raising the whole atlas's L2 stretch above this.
    pub merge_atlas_l2: f64,
    /// Largest L∞ stretch (worst triangle) a merged chart may have.
    pub max_stretch: f64,
    /// A merged chart fills at least this fraction of its minimum-area box, or as much as its
    /// parts did.
    pub merge_min_fill: f64,
}

impl Default for ChartOptions {
    fn default() -> Self {
        ChartOptions {
            max_chart_area: 0.0,
            max_boundary_length: 0.0,
            normal_deviation_weight: 2.0,
            roundness_weight: 0.01,
            straightness_weight: 6.0,
            normal_seam_weight: 4.0,
            texture_seam_weight: 0.5,
            max_cost: 2.0,
            max_normal_deviation: 0.1,
            merge_fraction: 0.25,
            merge_max_l2: 1.01,
            stretch_per_seam: 0.4,
            merge_atlas_l2: 1.01,
            max_stretch: 1.5,
            merge_min_fill: 0.5,
        }
    }
}

/// The running state of the chart being grown.
struct Growing {
    normal_sum: DVec3,
    area: f64,
    perimeter: f64,
}

/// Result of segmentation: one chart id per face (`NONE` for degenerate faces) and the chart count.
pub struct Segmentation {
    /// Chart of each face, or [`NONE`] for degenerate faces (charted apart).
    pub chart_of: Vec<u32>,
    /// Number of charts.
    pub count: usize,
}

fn key(cost: f64) -> u64 {
    // Monotone map from f64 to u64 (costs may be negative).
    let b = cost.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// Price of adding face `f` to chart `c` (None if it may not join at all).
fn price(
    topo: &Topology,
    chart_of: &[u32],
    opts: &ChartOptions,
    g: &Growing,
    c: u32,
    f: usize,
) -> Option<f64> {
    let n = topo.normals[f];
    let chart_n = g.normal_sum.normalize_or_zero();
    let dev = 1.0 - n.dot(chart_n);
    if dev > opts.max_normal_deviation {
        return None;
    }
    let (mut l_in, mut l_out, mut seam_n, mut seam_t) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..3 {
        let l = topo.edge_length[f][k];
        let a = topo.adjacent[f][k];
        if a != NONE && chart_of[a as usize] == c {
            l_in += l;
            if topo.seams[f][k].normal {
                seam_n += l;
            }
            if topo.seams[f][k].uv {
                seam_t += l;
            }
        } else {
            l_out += l;
        }
    }
    if l_in <= 0.0 {
        return None;
    }
    let area = g.area + topo.areas[f];
    let perimeter = g.perimeter + l_out - l_in;
    if opts.max_chart_area > 0.0 && area > opts.max_chart_area {
        return None;
    }
    if opts.max_boundary_length > 0.0 && perimeter > opts.max_boundary_length {
        return None;
    }
    let four_pi = 4.0 * std::f64::consts::PI;
    let roundness = ((perimeter * perimeter / area - g.perimeter * g.perimeter / g.area) / four_pi).max(0.0);
    let straight = ((l_out - l_in) / (l_out + l_in)).min(0.0);
    let cost = opts.normal_deviation_weight * dev
        + opts.roundness_weight * roundness
        + opts.straightness_weight * straight
        + opts.normal_seam_weight * seam_n / l_in
        + opts.texture_seam_weight * seam_t / l_in;
    (cost <= opts.max_cost).then_some(cost)
}

/// Grows charts over the whole mesh.
pub fn segment(topo: &Topology, opts: &ChartOptions) -> Segmentation {
    let nf = topo.face_count();
    let mut chart_of = vec![NONE; nf];
    let mut count = 0u32;
    let mut seeds: VecDeque<usize> = VecDeque::new();
    let mut next_unvisited = 0usize;
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    loop {
        // Next seed: a face rejected by an earlier chart, else the first unassigned face.
        let seed = loop {
            if let Some(s) = seeds.pop_front() {
                if chart_of[s] == NONE {
                    break Some(s);
                }
                continue;
            }
            while next_unvisited < nf && (chart_of[next_unvisited] != NONE || topo.degenerate[next_unvisited])
            {
                next_unvisited += 1;
            }
            break (next_unvisited < nf).then_some(next_unvisited);
        };
        let Some(seed) = seed else { break };
        let c = count;
        count += 1;
        chart_of[seed] = c;
        let mut g = Growing {
            normal_sum: topo.normals[seed] * topo.areas[seed],
            area: topo.areas[seed],
            perimeter: topo.edge_length[seed].iter().sum(),
        };
        heap.clear();
        let push_neighbours =
            |f: usize, g: &Growing, chart_of: &[u32], heap: &mut BinaryHeap<Reverse<(u64, u32)>>| {
                for k in 0..3 {
                    let a = topo.adjacent[f][k];
                    if a != NONE && chart_of[a as usize] == NONE {
                        if let Some(cost) = price(topo, chart_of, opts, g, c, a as usize) {
                            heap.push(Reverse((key(cost), a)));
                        }
                    }
                }
            };
        push_neighbours(seed, &g, &chart_of, &mut heap);
        while let Some(Reverse((k, f))) = heap.pop() {
            let f = f as usize;
            if chart_of[f] != NONE {
                continue;
            }
            match price(topo, &chart_of, opts, &g, c, f) {
                None => {
                    seeds.push_back(f);
                    continue;
                }
                Some(cost) if key(cost) > k => {
                    heap.push(Reverse((key(cost), f as u32)));
                    continue;
                }
                Some(_) => {}
            }
            let mut l_in = 0.0;
            for e in 0..3 {
                let a = topo.adjacent[f][e];
                if a != NONE && chart_of[a as usize] == c {
                    l_in += topo.edge_length[f][e];
                }
            }
            let total: f64 = topo.edge_length[f].iter().sum();
            chart_of[f] = c;
            g.normal_sum += topo.normals[f] * topo.areas[f];
            g.area += topo.areas[f];
            g.perimeter += total - 2.0 * l_in;
            push_neighbours(f, &g, &chart_of, &mut heap);
        }
    }
    let mut seg = Segmentation { chart_of, count: count as usize };
    merge_small(topo, opts, &mut seg);
    seg
}

/// Merges charts below `merge_fraction` of the mean chart area into the neighbour they share the
/// longest boundary with, when every face of the union stays within the normal limit.
fn merge_small(topo: &Topology, opts: &ChartOptions, seg: &mut Segmentation) {
    let n = seg.count;
    if n < 2 || opts.merge_fraction <= 0.0 {
        return;
    }
    let mut area = vec![0.0; n];
    let mut nsum = vec![DVec3::ZERO; n];
    let mut faces: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f, &c) in seg.chart_of.iter().enumerate() {
        if c != NONE {
            area[c as usize] += topo.areas[f];
            nsum[c as usize] += topo.normals[f] * topo.areas[f];
            faces[c as usize].push(f as u32);
        }
    }
    let mean = area.iter().sum::<f64>() / n as f64;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| area[a].total_cmp(&area[b]).then(a.cmp(&b)));
    let mut alive = vec![true; n];
    for &c in &order {
        if !alive[c] || area[c] >= opts.merge_fraction * mean {
            continue;
        }
        // Shared boundary length per neighbour chart.
        let mut shared: Vec<(u32, f64)> = Vec::new();
        for &f in &faces[c] {
            let f = f as usize;
            for k in 0..3 {
                let a = topo.adjacent[f][k];
                if a == NONE {
                    continue;
                }
                let d = seg.chart_of[a as usize];
                if d != c as u32 && d != NONE {
                    match shared.iter_mut().find(|(x, _)| *x == d) {
                        Some(s) => s.1 += topo.edge_length[f][k],
                        None => shared.push((d, topo.edge_length[f][k])),
                    }
                }
            }
        }
        shared.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        for &(d, _) in &shared {
            let d = d as usize;
            let merged_n = (nsum[c] + nsum[d]).normalize_or_zero();
            let ok = faces[c]
                .iter()
                .chain(faces[d].iter())
                .all(|&f| 1.0 - topo.normals[f as usize].dot(merged_n) <= opts.max_normal_deviation);
            let area_ok = opts.max_chart_area <= 0.0 || area[c] + area[d] <= opts.max_chart_area;
            if ok && area_ok {
                let moved = std::mem::take(&mut faces[c]);
                for &f in &moved {
                    seg.chart_of[f as usize] = d as u32;
                }
                faces[d].extend(moved);
                area[d] += area[c];
                let add = nsum[c];
                nsum[d] += add;
                alive[c] = false;
                break;
            }
        }
    }
    // Renumber the surviving charts densely, in order of first face.
    let mut remap = vec![NONE; n];
    let mut next = 0u32;
    for c in seg.chart_of.iter_mut() {
        if *c == NONE {
            continue;
        }
        if remap[*c as usize] == NONE {
            remap[*c as usize] = next;
            next += 1;
        }
        *c = remap[*c as usize];
    }
    seg.count = next as usize;
}
