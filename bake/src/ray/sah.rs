//! A binary BVH built top-down by binned SAH (Wald 2007, *On fast Construction of SAH-based
//! Bounding Volume Hierarchies*): at each node the triangles' box centroids are binned along all
//! three axes in one pass, the plane between bins with the least surface-area cost `A_l·n_l + A_r·n_r` is
//! taken, and ranges of at most [`LEAF_SIZE`] triangles (one leaf packet) stop the recursion.
//! Deterministic: the same triangles give the same tree.

use glam::Vec3A;

/// Triangles at or below which a range becomes a leaf (one 4-wide packet).
pub(super) const LEAF_SIZE: usize = 4;
const BINS: usize = 16;
/// Ranges above this many primitives are binned along all three axes.
const ALL_AXES_ABOVE: usize = 512;

/// A node: an inner node has `count == 0` and children `first`, `first + 1`; a leaf has the
/// `count` triangles `prims[first..first + count]`.
#[derive(Clone, Copy)]
pub(super) struct Bvh2Node {
    pub min: Vec3A,
    pub max: Vec3A,
    pub first: u32,
    pub count: u32,
}

/// The tree: `nodes[0]` is the root.
pub(super) struct Bvh2 {
    pub nodes: Vec<Bvh2Node>,
    pub prims: Vec<u32>,
}

#[derive(Clone, Copy)]
struct Box3 {
    min: Vec3A,
    max: Vec3A,
}

impl Box3 {
    const EMPTY: Box3 = Box3 { min: Vec3A::splat(f32::INFINITY), max: Vec3A::splat(f32::NEG_INFINITY) };
    #[inline(always)]
    fn grow(&mut self, b: &Box3) {
        self.min = self.min.min(b.min);
        self.max = self.max.max(b.max);
    }
    #[inline(always)]
    fn grow_point(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    #[inline(always)]
    fn half_area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

/// Builds the tree over the triangles `tris` (corner triples; at least one).
pub(super) fn build(tris: &[[Vec3A; 3]]) -> Bvh2 {
    // Primitive boxes, reordered in place as ranges are split (with their ids alongside).
    let mut refs: Vec<Box3> =
        tris.iter().map(|t| Box3 { min: t[0].min(t[1]).min(t[2]), max: t[0].max(t[1]).max(t[2]) }).collect();
    let mut prims: Vec<u32> = (0..tris.len() as u32).collect();
    let (mut bounds, mut cbounds) = (Box3::EMPTY, Box3::EMPTY);
    for b in &refs {
        bounds.grow(b);
        cbounds.grow_point(b.min + b.max);
    }
    let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF_SIZE + 1);
    nodes.push(Bvh2Node { min: bounds.min, max: bounds.max, first: 0, count: 0 });
    // (node, prim range, bounds of the range's doubled centroids `min + max`).
    let mut work = vec![(0usize, 0usize, tris.len(), cbounds)];
    while let Some((node, start, end, cb)) = work.pop() {
        let n = end - start;
        if n <= LEAF_SIZE {
            nodes[node].first = start as u32;
            nodes[node].count = n as u32;
            continue;
        }
        let (mid, lb, lc, rb, rc) = split(&mut refs[start..end], &mut prims[start..end], cb);
        let first = nodes.len();
        nodes.push(Bvh2Node { min: lb.min, max: lb.max, first: 0, count: 0 });
        nodes.push(Bvh2Node { min: rb.min, max: rb.max, first: 0, count: 0 });
        nodes[node].first = first as u32;
        nodes[node].count = 0;
        work.push((first + 1, start + mid, end, rc));
        work.push((first, start, start + mid, lc));
    }
    Bvh2 { nodes, prims }
}

/// Splits a range (more than [`LEAF_SIZE`] primitives) in place: the left part's length, then
/// the boxes and doubled-centroid boxes of the left and right parts.
fn split(refs: &mut [Box3], prims: &mut [u32], cb: Box3) -> (usize, Box3, Box3, Box3, Box3) {
    let extent = cb.max - cb.min;
    // Small ranges (deep in the tree, most of the work) are binned along their longest
    // centroid axis only: a third of the binning for a negligible loss of tree quality.
    let longest = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let all_axes = refs.len() > ALL_AXES_ABOVE;
    let scale: [f32; 3] = std::array::from_fn(|a| {
        if extent[a] > 0.0 && (all_axes || a == longest) {
            BINS as f32 * (1.0 - 1e-6) / extent[a]
        } else {
            0.0
        }
    });
    // One pass bins every primitive along all three axes.
    let mut count = [[0u32; BINS]; 3];
    let mut bb = [[Box3::EMPTY; BINS]; 3];
    if all_axes {
        for r in refs.iter() {
            let c = r.min + r.max;
            for a in 0..3 {
                let k = bin(c[a], cb.min[a], scale[a]);
                count[a][k] += 1;
                bb[a][k].grow(r);
            }
        }
    } else {
        let a = longest;
        for r in refs.iter() {
            let k = bin((r.min + r.max)[a], cb.min[a], scale[a]);
            count[a][k] += 1;
            bb[a][k].grow(r);
        }
    }
    let total = refs.len() as u32;
    // (cost, axis, first bin of the right part, left box, right box)
    let mut best: Option<(f32, usize, usize, Box3, Box3)> = None;
    for a in 0..3 {
        if scale[a] == 0.0 {
            continue;
        }
        // Right-to-left sweep of boxes, then left-to-right costs.
        let mut right = [Box3::EMPTY; BINS];
        let mut acc = Box3::EMPTY;
        for k in (1..BINS).rev() {
            acc.grow(&bb[a][k]);
            right[k] = acc;
        }
        let (mut left, mut ln) = (Box3::EMPTY, 0u32);
        for k in 1..BINS {
            left.grow(&bb[a][k - 1]);
            ln += count[a][k - 1];
            let rn = total - ln;
            if ln == 0 || rn == 0 {
                continue;
            }
            let cost = left.half_area() * ln as f32 + right[k].half_area() * rn as f32;
            if best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((cost, a, k, left, right[k]));
            }
        }
    }
    let Some((_, a, k, lb, rb)) = best else {
        // Every centroid in one point: halve the range.
        let mid = refs.len() / 2;
        let side = |part: &[Box3]| {
            let (mut b, mut c) = (Box3::EMPTY, Box3::EMPTY);
            for r in part {
                b.grow(r);
                c.grow_point(r.min + r.max);
            }
            (b, c)
        };
        let (lb, lc) = side(&refs[..mid]);
        let (rb, rc) = side(&refs[mid..]);
        return (mid, lb, lc, rb, rc);
    };
    // Partition, collecting the centroid boxes of both sides on the way.
    let (mut lc, mut rc) = (Box3::EMPTY, Box3::EMPTY);
    let (mut i, mut j) = (0usize, refs.len());
    while i < j {
        let c = refs[i].min + refs[i].max;
        if bin(c[a], cb.min[a], scale[a]) < k {
            lc.grow_point(c);
            i += 1;
        } else {
            rc.grow_point(c);
            j -= 1;
            refs.swap(i, j);
            prims.swap(i, j);
        }
    }
    (i, lb, lc, rb, rc)
}

#[inline(always)]
fn bin(c: f32, min: f32, scale: f32) -> usize {
    (((c - min) * scale) as usize).min(BINS - 1)
}
