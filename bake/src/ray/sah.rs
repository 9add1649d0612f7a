//! A binary BVH built top-down by binned SAH (Wald 2007, *On fast Construction of SAH-based
//! Bounding Volume Hierarchies*): at each node the triangles' box centroids are binned along all
//! three axes in one pass, the plane between bins with the least surface-area cost `A_l·n_l + A_r·n_r` is
//! taken, and ranges of at most [`LEAF_SIZE`] triangles (one leaf packet) stop the recursion.
//!
//! Cost: two passes over a range per level (binning, then an in-place partition that also
//! collects both sides' centroid bounds), each a handful of SSE operations per triangle: the
//! three bin indices of a centroid come from one vector subtract, multiply, clamp and convert.
//! Ranges above [`PARALLEL_ABOVE`] triangles build their two halves as `rayon::join` tasks into
//! their own node lists, which are then concatenated in a fixed order (left, then right).
//!
//! Deterministic: the tree depends only on the triangles, never on the thread count or on how the
//! tasks were scheduled (every split decision reads only its own range, and a subtree's nodes
//! are placed by its position in the tree).

use glam::Vec3A;

/// Triangles at or below which a range becomes a leaf (one 4-wide packet).
pub(super) const LEAF_SIZE: usize = 4;
const BINS: usize = 16;
/// Ranges above this many primitives are binned along all three axes.
const ALL_AXES_ABOVE: usize = 512;
/// Ranges above this many primitives build their two halves as parallel tasks (below it a
/// task costs more than it saves).
const PARALLEL_ABOVE: usize = 4096;
/// Levels down to which the build may fork: bounds the recursion depth on very unbalanced trees
/// (2¹⁰ tasks are far more than the cores there are).
const PARALLEL_DEPTH: u32 = 10;

/// A node: an inner node has `count == 0` and children `first`, `first + 1`; a leaf has the
/// `count` triangles `prims[first..first + count]`.
#[derive(Clone, Copy, Debug, PartialEq)]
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

/// An axis-aligned box (of a primitive, a node or a set of doubled centroids).
#[derive(Clone, Copy)]
pub(super) struct Box3 {
    pub min: Vec3A,
    pub max: Vec3A,
}

impl Box3 {
    pub const EMPTY: Box3 = Box3 { min: Vec3A::splat(f32::INFINITY), max: Vec3A::splat(f32::NEG_INFINITY) };
    #[inline(always)]
    pub fn grow(&mut self, b: &Box3) {
        self.min = self.min.min(b.min);
        self.max = self.max.max(b.max);
    }
    #[inline(always)]
    pub fn grow_point(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    #[inline(always)]
    fn half_area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
    /// Twice the box's centroid (`min + max`): what the bins are laid over.
    #[inline(always)]
    pub fn centroid2(&self) -> Vec3A {
        self.min + self.max
    }
}

/// Builds the tree over the triangles `tris` (corner triples; at least one).
#[cfg(test)]
pub(super) fn build(tris: &[[Vec3A; 3]]) -> Bvh2 {
    let (refs, bounds, cbounds) = primitive_boxes(tris);
    build_from(refs, bounds, cbounds)
}

/// The boxes of the triangles `tris`, the bounds of those boxes and the bounds of their doubled
/// centroids: what both builders start from (as [`super::bvh::Triangles`] makes them from a
/// scene's meshes), for tests. Computed in fixed chunks (in parallel) folded in chunk order.
#[cfg(test)]
pub(super) fn primitive_boxes(tris: &[[Vec3A; 3]]) -> (Vec<Box3>, Box3, Box3) {
    use rayon::prelude::*;
    let tri_box = |t: &[Vec3A; 3]| Box3 { min: t[0].min(t[1]).min(t[2]), max: t[0].max(t[1]).max(t[2]) };
    let mut refs = vec![Box3::EMPTY; tris.len()];
    let chunk_bounds = |(out, tris): (&mut [Box3], &[[Vec3A; 3]])| {
        let (mut b, mut c) = (Box3::EMPTY, Box3::EMPTY);
        for (r, t) in out.iter_mut().zip(tris) {
            *r = tri_box(t);
            b.grow(r);
            c.grow_point(r.centroid2());
        }
        (b, c)
    };
    let per_chunk: Vec<(Box3, Box3)> = if tris.len() > PARALLEL_ABOVE {
        refs.par_chunks_mut(PARALLEL_ABOVE).zip(tris.par_chunks(PARALLEL_ABOVE)).map(chunk_bounds).collect()
    } else {
        vec![chunk_bounds((&mut refs, tris))]
    };
    let (mut bounds, mut cbounds) = (Box3::EMPTY, Box3::EMPTY);
    for (b, c) in &per_chunk {
        bounds.grow(b);
        cbounds.grow(c);
    }
    (refs, bounds, cbounds)
}

/// Builds the tree over primitives with boxes `refs` (at least one; primitive `i` has box
/// `refs[i]`), whose boxes are bounded by `bounds` and doubled centroids by `cbounds`.
pub(super) fn build_from(mut refs: Vec<Box3>, bounds: Box3, cbounds: Box3) -> Bvh2 {
    // Primitive boxes with their ids alongside, moved between two buffers as ranges are split.
    let n = refs.len();
    let mut prims: Vec<u32> = (0..n as u32).collect();
    let mut refs_b = vec![Box3::EMPTY; n];
    let mut prims_b = vec![0u32; n];
    let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
    nodes.push(Bvh2Node { min: bounds.min, max: bounds.max, first: 0, count: 0 });
    let range = Range { refs: [&mut refs, &mut refs_b], prims: [&mut prims, &mut prims_b], offset: 0 };
    subtree(range, false, cbounds, 0, &mut nodes, 0);
    Bvh2 { nodes, prims }
}

/// One range of primitives in both buffers (index 0: the buffer whose ids become
/// [`Bvh2::prims`]), starting at `offset` in the whole list. Each split reads one buffer and
/// writes the other, so nothing is copied back.
struct Range<'a> {
    refs: [&'a mut [Box3]; 2],
    prims: [&'a mut [u32]; 2],
    offset: usize,
}

impl<'a> Range<'a> {
    /// The first `mid` primitives and the rest.
    fn split_at(self, mid: usize) -> (Range<'a>, Range<'a>) {
        let [r0, r1] = self.refs;
        let [p0, p1] = self.prims;
        let ((r0l, r0r), (r1l, r1r)) = (r0.split_at_mut(mid), r1.split_at_mut(mid));
        let ((p0l, p0r), (p1l, p1r)) = (p0.split_at_mut(mid), p1.split_at_mut(mid));
        (
            Range { refs: [r0l, r1l], prims: [p0l, p1l], offset: self.offset },
            Range { refs: [r0r, r1r], prims: [p0r, p1r], offset: self.offset + mid },
        )
    }
}

/// `(source, destination)` of a pair of buffers: the data is in buffer 1 when `in_b`.
fn source_and_destination<'s, T>(bufs: &'s mut [&mut [T]; 2], in_b: bool) -> (&'s [T], &'s mut [T]) {
    let [a, b] = bufs;
    if in_b {
        (&**b, &mut **a)
    } else {
        (&**a, &mut **b)
    }
}

/// Builds the subtree below `nodes[at]` (whose box is set) over one range of primitives, whose
/// data is in buffer 1 when `in_b`; `cb` bounds the range's doubled centroids.
fn subtree(mut range: Range, in_b: bool, cb: Box3, at: usize, nodes: &mut Vec<Bvh2Node>, depth: u32) {
    if range.refs[0].len() <= PARALLEL_ABOVE || depth >= PARALLEL_DEPTH {
        serial_subtree(range, in_b, cb, at, nodes);
        return;
    }
    let (src_refs, dst_refs) = source_and_destination(&mut range.refs, in_b);
    let (src_prims, dst_prims) = source_and_destination(&mut range.prims, in_b);
    let (mid, lb, lc, rb, rc) = split(src_refs, src_prims, dst_refs, dst_prims, cb);
    let (left, right) = range.split_at(mid);
    // Each half in its own list whose node 0 is the half's root.
    let half = |range: Range, b: Box3, c: Box3| {
        let mut local = Vec::with_capacity(2 * range.refs[0].len() / LEAF_SIZE + 1);
        local.push(Bvh2Node { min: b.min, max: b.max, first: 0, count: 0 });
        subtree(range, !in_b, c, 0, &mut local, depth + 1);
        local
    };
    let (left, right) = rayon::join(|| half(left, lb, lc), || half(right, rb, rc));
    // The two roots side by side, then the rest of the left half, then the rest of the right:
    // the serial build's depth-first order.
    let first = nodes.len();
    nodes[at].first = first as u32;
    nodes[at].count = 0;
    let lbase = first + 2;
    let rbase = lbase + left.len() - 1;
    nodes.push(relocate(left[0], lbase));
    nodes.push(relocate(right[0], rbase));
    nodes.extend(left[1..].iter().map(|&n| relocate(n, lbase)));
    nodes.extend(right[1..].iter().map(|&n| relocate(n, rbase)));
}

/// A node of a half's own list moved into the whole list, where that list's node `i ≥ 1` lands
/// at `base + i - 1` (node 0, the root, is nobody's child). Leaves keep their primitive range.
#[inline]
fn relocate(mut n: Bvh2Node, base: usize) -> Bvh2Node {
    if n.count == 0 {
        n.first = (base + n.first as usize - 1) as u32;
    }
    n
}

/// [`subtree`] on the calling thread, with an explicit stack (trees can be deep).
fn serial_subtree(mut range: Range, in_b: bool, cb: Box3, at: usize, nodes: &mut Vec<Bvh2Node>) {
    // (node, range within `range`, which buffer holds it, bounds of its doubled centroids).
    let mut work = vec![(at, 0usize, range.refs[0].len(), in_b, cb)];
    while let Some((node, start, end, in_b, cb)) = work.pop() {
        let n = end - start;
        if n <= LEAF_SIZE {
            if in_b {
                let [a, b] = &mut range.prims;
                a[start..end].copy_from_slice(&b[start..end]);
            }
            nodes[node].first = (range.offset + start) as u32;
            nodes[node].count = n as u32;
            continue;
        }
        let (src_refs, dst_refs) = source_and_destination(&mut range.refs, in_b);
        let (src_prims, dst_prims) = source_and_destination(&mut range.prims, in_b);
        let (mid, lb, lc, rb, rc) = split(
            &src_refs[start..end],
            &src_prims[start..end],
            &mut dst_refs[start..end],
            &mut dst_prims[start..end],
            cb,
        );
        let first = nodes.len();
        nodes.push(Bvh2Node { min: lb.min, max: lb.max, first: 0, count: 0 });
        nodes.push(Bvh2Node { min: rb.min, max: rb.max, first: 0, count: 0 });
        nodes[node].first = first as u32;
        nodes[node].count = 0;
        work.push((first + 1, start + mid, end, !in_b, rc));
        work.push((first, start, start + mid, !in_b, lc));
    }
}

/// Splits a range (more than [`LEAF_SIZE`] primitives) from `refs`/`prims` into `out_refs`/
/// `out_prims` (left part first): the left part's length, then the boxes and doubled-centroid
/// boxes of the left and right parts.
fn split(
    refs: &[Box3],
    prims: &[u32],
    out_refs: &mut [Box3],
    out_prims: &mut [u32],
    cb: Box3,
) -> (usize, Box3, Box3, Box3, Box3) {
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
    let binner = Binner::new(cb.min, Vec3A::from_array(scale));
    let total = refs.len() as u32;
    // (cost, axis, first bin of the right part, left box, right box)
    let mut best: Option<(f32, usize, usize, Box3, Box3)> = None;
    // Centroid bounds of the best split's two sides.
    let mut sides = (Box3::EMPTY, Box3::EMPTY);
    if all_axes {
        // One pass bins every primitive along all three axes, into two sets of bins (even and
        // odd primitives) merged afterwards: neighbouring primitives usually fall in the same
        // bin, and one set would make every update wait for the previous one's store.
        let mut sets = [[Bins::EMPTY; 3]; 2];
        let pairs = refs.chunks_exact(2);
        let rest = pairs.remainder();
        for pair in pairs {
            for (set, r) in sets.iter_mut().zip(pair) {
                let c = r.centroid2();
                let k = binner.bins(c);
                for a in 0..3 {
                    set[a].add(k[a], r, c);
                }
            }
        }
        for r in rest {
            let c = r.centroid2();
            let k = binner.bins(c);
            for a in 0..3 {
                sets[0][a].add(k[a], r, c);
            }
        }
        let [mut bins, odd] = sets;
        for a in 0..3 {
            bins[a].merge(&odd[a]);
            if scale[a] != 0.0 {
                bins[a].best_plane(a, total, &mut best);
            }
        }
        if let Some((_, a, k, _, _)) = best {
            sides = bins[a].centroid_sides(k);
        }
    } else if scale[longest] != 0.0 {
        // Small ranges, most of the splits: one set along one axis, so that the fixed cost
        // per split stays small.
        let a = longest;
        let mut bins = Bins::EMPTY;
        for r in refs {
            let c = r.centroid2();
            bins.add(binner.bins(c)[a], r, c);
        }
        bins.best_plane(a, total, &mut best);
        if let Some((_, _, k, _, _)) = best {
            sides = bins.centroid_sides(k);
        }
    }
    let Some((_, a, k, lb, rb)) = best else {
        // Every centroid in one point: halve the range.
        let mid = refs.len() / 2;
        let side = |part: &[Box3]| {
            let (mut b, mut c) = (Box3::EMPTY, Box3::EMPTY);
            for r in part {
                b.grow(r);
                c.grow_point(r.centroid2());
            }
            (b, c)
        };
        let (lb, lc) = side(&refs[..mid]);
        let (rb, rc) = side(&refs[mid..]);
        out_refs.copy_from_slice(refs);
        out_prims.copy_from_slice(prims);
        return (mid, lb, lc, rb, rc);
    };
    let mid = partition(refs, prims, out_refs, out_prims, &binner, a, k);
    (mid, lb, sides.0, rb, sides.1)
}

/// Primitive counts and boxes of the bins along one axis.
#[derive(Clone, Copy)]
struct Bins {
    count: [u32; BINS],
    bounds: [Box3; BINS],
    /// Bounds of the doubled centroids in each bin (the children's centroid bounds come from
    /// these, so the partition need not collect them).
    centroids: [Box3; BINS],
}

impl Bins {
    const EMPTY: Bins =
        Bins { count: [0; BINS], bounds: [Box3::EMPTY; BINS], centroids: [Box3::EMPTY; BINS] };

    #[inline(always)]
    fn add(&mut self, k: usize, r: &Box3, c: Vec3A) {
        self.count[k] += 1;
        self.bounds[k].grow(r);
        self.centroids[k].grow_point(c);
    }

    fn merge(&mut self, o: &Bins) {
        for k in 0..BINS {
            self.count[k] += o.count[k];
            self.bounds[k].grow(&o.bounds[k]);
            self.centroids[k].grow(&o.centroids[k]);
        }
    }

    /// Centroid bounds of the bins below `k` and of the others.
    fn centroid_sides(&self, k: usize) -> (Box3, Box3) {
        let (mut l, mut r) = (Box3::EMPTY, Box3::EMPTY);
        for b in &self.centroids[..k] {
            l.grow(b);
        }
        for b in &self.centroids[k..] {
            r.grow(b);
        }
        (l, r)
    }

    /// Updates `best` with the cheapest plane between these bins (along axis `a`, `total`
    /// primitives) that leaves both sides non-empty; an equal cost keeps the earlier plane.
    fn best_plane(&self, a: usize, total: u32, best: &mut Option<(f32, usize, usize, Box3, Box3)>) {
        // Right-to-left sweep of boxes, then left-to-right costs.
        let mut right = [Box3::EMPTY; BINS];
        let mut acc = Box3::EMPTY;
        for k in (1..BINS).rev() {
            acc.grow(&self.bounds[k]);
            right[k] = acc;
        }
        let (mut left, mut ln) = (Box3::EMPTY, 0u32);
        // `k` names the plane (bins below it on the left): clearer than zipped iterators.
        #[allow(clippy::needless_range_loop)]
        for k in 1..BINS {
            left.grow(&self.bounds[k - 1]);
            ln += self.count[k - 1];
            let rn = total - ln;
            if ln == 0 || rn == 0 {
                continue;
            }
            let cost = left.half_area() * ln as f32 + right[k].half_area() * rn as f32;
            if best.as_ref().is_none_or(|b| cost < b.0) {
                *best = Some((cost, a, k, left, right[k]));
            }
        }
    }
}

/// Writes the primitives whose bin along axis `a` is below `k` to the front of `out_refs`/
/// `out_prims` (in order) and the others to the back (in reverse order): the left part's
/// length.
///
/// Branch-free (the side is a coin flip the predictor would miss half the time): each
/// primitive goes to the next free slot of its side. The order within a side does not change
/// the tree, only the primitive order inside leaves.
fn partition(
    refs: &[Box3],
    prims: &[u32],
    out_refs: &mut [Box3],
    out_prims: &mut [u32],
    binner: &Binner,
    a: usize,
    k: usize,
) -> usize {
    let n = refs.len();
    // `l` slots used at the front, `r` at the back.
    let (mut l, mut r) = (0usize, 0usize);
    for (b, &p) in refs.iter().zip(prims) {
        let left = binner.below(b.centroid2(), a, k);
        // `l + r < n` before this primitive, so the slot is in range.
        let slot = if left { l } else { n - 1 - r };
        out_refs[slot] = *b;
        out_prims[slot] = p;
        l += left as usize;
        r += !left as usize;
    }
    l
}

/// Maps doubled centroids to bins along the three axes at once.
struct Binner {
    min: Vec3A,
    scale: Vec3A,
}

impl Binner {
    fn new(min: Vec3A, scale: Vec3A) -> Binner {
        Binner { min, scale }
    }

    /// The bin of `c` along each axis: `⌊(c - min)·scale⌋` clamped to `0..BINS` (a NaN lane
    /// gives 0, as a saturating float-to-integer cast does).
    #[inline(always)]
    fn bins(&self, c: Vec3A) -> [usize; 3] {
        let v = (c - self.min) * self.scale;
        #[cfg(target_arch = "x86_64")]
        {
            sse2::bins(v)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            bins_portable(v)
        }
    }

    /// Whether the bin of `c` along axis `a` is below `k` (`bins(c)[a] < k`, without the
    /// round trip of the indices through memory).
    #[inline(always)]
    fn below(&self, c: Vec3A, a: usize, k: usize) -> bool {
        let v = (c - self.min) * self.scale;
        #[cfg(target_arch = "x86_64")]
        {
            sse2::below(v, a, k)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            bins_portable(v)[a] < k
        }
    }
}

/// The bins of the scaled offsets `v` (see [`Binner::bins`]) in plain Rust: the twin of
/// `sah/sse2.rs`, which the tests compare with it.
#[cfg(any(test, not(target_arch = "x86_64")))]
#[inline(always)]
fn bins_portable(v: Vec3A) -> [usize; 3] {
    [v.x, v.y, v.z].map(|x| (x as usize).min(BINS - 1))
}

/// The bin lookups in SSE2 intrinsics.
#[cfg(target_arch = "x86_64")]
mod sse2;

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A deterministic soup of `n` small triangles clustered unevenly in a box.
    pub(in crate::ray) fn soup(n: usize) -> Vec<[Vec3A; 3]> {
        let mut rng = crate::test_rng::XorShift64(0x2545_f491_4f6c_dd1d);
        let mut next = || (rng.next() >> 40) as f32 / (1u64 << 24) as f32;
        (0..n)
            .map(|_| {
                let c = Vec3A::new(next().powi(3) * 10.0, next() * 2.0, next() * next());
                [c, c + Vec3A::new(next(), next(), 0.0) * 0.05, c + Vec3A::new(0.0, next(), next()) * 0.05]
            })
            .collect()
    }

    /// Every primitive in exactly one leaf of at most LEAF_SIZE, every box holding its children's.
    pub(in crate::ray) fn check_valid(t: &Bvh2, tris: &[[Vec3A; 3]]) {
        let mut seen = vec![false; tris.len()];
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = t.nodes[n];
            if node.count > 0 {
                assert!(node.count as usize <= LEAF_SIZE);
                for &p in &t.prims[node.first as usize..][..node.count as usize] {
                    assert!(!seen[p as usize], "primitive {p} twice");
                    seen[p as usize] = true;
                    for c in tris[p as usize] {
                        assert!(c.cmpge(node.min).all() && c.cmple(node.max).all());
                    }
                }
            } else {
                for ch in [node.first as usize, node.first as usize + 1] {
                    let c = t.nodes[ch];
                    assert!(c.min.cmpge(node.min).all() && c.max.cmple(node.max).all());
                    stack.push(ch);
                }
            }
        }
        assert!(seen.iter().all(|&s| s), "a primitive is in no leaf");
    }

    /// The tree `build` makes of `tris` in a pool of one thread, after checking that it is valid
    /// and that pools of 2, 3 and 8 threads make the same one.
    pub(in crate::ray) fn same_tree_on_any_thread_count(
        tris: &[[Vec3A; 3]],
        build: impl Fn() -> Bvh2 + Sync,
    ) -> Bvh2 {
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(&build)
        };
        let one = on(1);
        check_valid(&one, tris);
        for threads in [2, 3, 8] {
            let other = on(threads);
            assert_eq!(one.nodes, other.nodes, "{threads} threads");
            assert_eq!(one.prims, other.prims, "{threads} threads");
        }
        one
    }

    #[test]
    fn parallel_build_gives_the_same_tree_on_any_thread_count() {
        // Large enough to fork several levels (PARALLEL_ABOVE = 4096).
        let tris = soup(40_000);
        let one = same_tree_on_any_thread_count(&tris, || build(&tris));
        // Forking changes nothing: the halves' lists, concatenated, are the serial build's
        // depth-first node order.
        let mut serial = Bvh2 { nodes: Vec::new(), prims: Vec::new() };
        {
            let mut refs: Vec<Box3> = tris
                .iter()
                .map(|t| Box3 { min: t[0].min(t[1]).min(t[2]), max: t[0].max(t[1]).max(t[2]) })
                .collect();
            let mut prims: Vec<u32> = (0..tris.len() as u32).collect();
            let (mut b, mut c) = (Box3::EMPTY, Box3::EMPTY);
            for r in &refs {
                b.grow(r);
                c.grow_point(r.centroid2());
            }
            serial.nodes.push(Bvh2Node { min: b.min, max: b.max, first: 0, count: 0 });
            let (mut refs_b, mut prims_b) = (refs.clone(), prims.clone());
            let range =
                Range { refs: [&mut refs, &mut refs_b], prims: [&mut prims, &mut prims_b], offset: 0 };
            serial_subtree(range, false, c, 0, &mut serial.nodes);
            serial.prims = prims;
        }
        assert_eq!(serial.nodes, one.nodes);
        assert_eq!(serial.prims, one.prims);
    }

    #[test]
    fn bins_clamp_like_a_saturating_cast() {
        let b = Binner::new(Vec3A::ZERO, Vec3A::new(1.0, f32::INFINITY, 1.0));
        // Lane x: in range and past the last bin; lane y: 0·∞ = NaN → 0; lane z: negative → 0.
        assert_eq!(b.bins(Vec3A::new(3.7, 0.0, -2.0)), [3, 0, 0]);
        assert_eq!(b.bins(Vec3A::new(99.0, 1.0, 15.99)), [BINS - 1, BINS - 1, 15]);
        for c in [Vec3A::new(3.7, 0.0, -2.0), Vec3A::new(99.0, 1.0, 15.99)] {
            for a in 0..3 {
                for k in 0..=BINS {
                    assert_eq!(b.below(c, a, k), b.bins(c)[a] < k, "{c} {a} {k}");
                }
            }
        }
    }

    #[test]
    fn identical_centroids_still_split_into_leaves() {
        let t = [Vec3A::ZERO, Vec3A::X, Vec3A::Y];
        let tris = vec![t; 37];
        let tree = build(&tris);
        check_valid(&tree, &tris);
    }
}
