//! A binary BVH built from Morton codes (a linear BVH: Lauterbach et al. 2009, *Fast BVH
//! Construction on GPUs*; Karras 2012, *Maximizing Parallelism in the Construction of BVHs,
//! Octrees, and k-d Trees*): the primitives' centroids are quantised to a 1024³ grid, sorted by
//! the 30-bit Morton code of their cell, and every range of the sorted list is split where the
//! highest bit in which its first and last codes differ changes: a spatial-median split, read off
//! the sort instead of searched for. Boxes are then made bottom-up.
//!
//! Cost: one pass for the codes (in parallel), a three-pass radix sort, one binary search per
//! inner node and one backward sweep for the boxes: a small fraction of [`super::sah`]'s binned
//! SAH, for a tree that traverses somewhat slower (its planes ignore the primitives' sizes).
//! [`super::BuildQuality`] chooses between them.
//!
//! The grid is a cube over the centroids' largest extent (not stretched to each axis), so a flat
//! or long mesh's top splits are along its large axes, as a surface-area split would choose:
//! the bits of a short axis only start further down the code.
//!
//! Deterministic: the codes are a pure function of each box, the radix sort is stable (equal
//! codes keep primitive order) and the rest is serial, so the tree is the same on any thread
//! count. The node layout is [`super::sah`]'s: depth first, siblings side by side, children after
//! their parent.

use super::sah::{Box3, Bvh2, Bvh2Node, LEAF_SIZE};
use glam::Vec3A;

/// Grid cells per axis (10 bits per axis, 30-bit codes).
const CELLS: u32 = 1 << 10;
/// Primitives per parallel task of the code pass.
const CHUNK: usize = 4096;

/// Spreads the low 10 bits of `v` to every third bit (bit `i` to bit `3i`).
const fn spread(v: u32) -> u32 {
    let mut x = v & 0x3ff;
    x = (x | (x << 16)) & 0x0300_00ff;
    x = (x | (x << 8)) & 0x0300_f00f;
    x = (x | (x << 4)) & 0x030c_30c3;
    (x | (x << 2)) & 0x0924_9249
}

/// [`spread`] of every cell coordinate (4 KiB): three loads per code instead of 36 shifts and
/// masks.
static SPREAD: [u32; CELLS as usize] = {
    let mut t = [0u32; CELLS as usize];
    let mut i = 0;
    while i < CELLS as usize {
        t[i] = spread(i as u32);
        i += 1;
    }
    t
};

/// The Morton code of grid cell `(x, y, z)` (each below [`CELLS`]): x in the top bit of each
/// triple.
#[inline(always)]
fn interleave(x: u32, y: u32, z: u32) -> u32 {
    (SPREAD[x as usize] << 2) | (SPREAD[y as usize] << 1) | SPREAD[z as usize]
}

/// Builds the tree over primitives with boxes `refs` (at least one), whose boxes are bounded by
/// `bounds` and doubled centroids by `cbounds`.
pub(super) fn build(refs: &[Box3], bounds: Box3, cbounds: Box3) -> Bvh2 {
    use rayon::prelude::*;
    let n = refs.len();
    let extent = (cbounds.max - cbounds.min).max_element();
    // Non-finite or zero extent: every code 0, and the ranges are halved.
    let scale = if extent.is_finite() && extent > 0.0 { CELLS as f32 * (1.0 - 1e-6) / extent } else { 0.0 };
    let code = |r: &Box3| {
        // Saturating casts (a NaN lane gives cell 0), then the last cell for anything beyond it.
        let q = (r.centroid2() - cbounds.min) * scale;
        let cell = |v: f32| (v as u32).min(CELLS - 1);
        interleave(cell(q.x), cell(q.y), cell(q.z))
    };
    // Key: code in the high half, primitive in the low half.
    let mut keys: Vec<u64> = Vec::with_capacity(n);
    let key = |(i, r): (usize, &Box3)| ((code(r) as u64) << 32) | i as u64;
    if n > 2 * CHUNK {
        refs.par_iter().enumerate().with_min_len(CHUNK).map(key).collect_into_vec(&mut keys);
    } else {
        keys.extend(refs.iter().enumerate().map(key));
    }
    radix_sort_codes(&mut keys);
    let (mut prims, mut codes) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for &k in &keys {
        prims.push(k as u32);
        codes.push((k >> 32) as u32);
    }
    drop(keys);

    // Topology, depth first: (node, range of the sorted list).
    let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
    nodes.push(Bvh2Node { min: bounds.min, max: bounds.max, first: 0, count: 0 });
    let mut work = vec![(0usize, 0usize, n)];
    while let Some((node, start, end)) = work.pop() {
        if end - start <= LEAF_SIZE {
            nodes[node].first = start as u32;
            nodes[node].count = (end - start) as u32;
            continue;
        }
        let mut mid = split(&codes[start..end]);
        if end - start <= 2 * LEAF_SIZE {
            // Two leaves can hold the range: move the split as little as needed for that,
            // rather than leave a mostly empty packet.
            mid = mid.clamp(end - start - LEAF_SIZE, LEAF_SIZE);
        }
        let mid = start + mid;
        let first = nodes.len();
        let empty = Bvh2Node { min: Vec3A::ZERO, max: Vec3A::ZERO, first: 0, count: 0 };
        nodes.push(empty);
        nodes.push(empty);
        nodes[node].first = first as u32;
        work.push((first + 1, mid, end));
        work.push((first, start, mid));
    }
    node_boxes(&mut nodes, &prims, refs);
    Bvh2 { nodes, prims }
}

/// Sets every node's box: the leaves' from their primitives (in parallel: the scattered reads of
/// the primitive boxes are most of the work), then the inner nodes' from their children in one
/// backward sweep (children come after their parent).
fn node_boxes(nodes: &mut [Bvh2Node], prims: &[u32], refs: &[Box3]) {
    use rayon::prelude::*;
    let leaf_box = |node: &mut Bvh2Node| {
        if node.count > 0 {
            let mut b = Box3::EMPTY;
            for &p in &prims[node.first as usize..][..node.count as usize] {
                b.grow(&refs[p as usize]);
            }
            (node.min, node.max) = (b.min, b.max);
        }
    };
    if nodes.len() > 2 * CHUNK {
        nodes.par_chunks_mut(CHUNK).for_each(|chunk| chunk.iter_mut().for_each(leaf_box));
    } else {
        nodes.iter_mut().for_each(leaf_box);
    }
    for i in (0..nodes.len()).rev() {
        let node = nodes[i];
        if node.count == 0 {
            let (l, r) = (&nodes[node.first as usize], &nodes[node.first as usize + 1]);
            (nodes[i].min, nodes[i].max) = (l.min.min(r.min), l.max.max(r.max));
        }
    }
}

/// Where to split a sorted run of codes (more than [`LEAF_SIZE`]): before the first code that
/// has the highest differing bit of the run's first and last codes set (both parts non-empty),
/// or in the middle when all codes are equal.
fn split(codes: &[u32]) -> usize {
    let (a, b) = (codes[0], codes[codes.len() - 1]);
    if a == b {
        return codes.len() / 2;
    }
    // Every code of the run shares the bits above `bit`, so those with it clear come first.
    let bit = 31 - (a ^ b).leading_zeros();
    codes.partition_point(|&c| c & (1 << bit) == 0)
}

/// Sorts `keys` by their high 32 bits (30-bit codes), stably: three passes of 10 bits, least
/// significant first.
fn radix_sort_codes(keys: &mut Vec<u64>) {
    const BITS: u32 = 10;
    const BUCKETS: usize = 1 << BITS;
    let mut counts = vec![[0u32; BUCKETS]; 3];
    for &k in keys.iter() {
        let c = (k >> 32) as u32;
        for (pass, count) in counts.iter_mut().enumerate() {
            count[((c >> (BITS * pass as u32)) as usize) & (BUCKETS - 1)] += 1;
        }
    }
    let mut other = vec![0u64; keys.len()];
    for (pass, count) in counts.iter().enumerate() {
        let shift = 32 + BITS * pass as u32;
        // A pass where every key is in one bucket would only copy.
        if count.iter().any(|&c| c as usize == keys.len()) {
            continue;
        }
        let mut next = [0u32; BUCKETS];
        let mut sum = 0u32;
        for (slot, &c) in next.iter_mut().zip(count) {
            *slot = sum;
            sum += c;
        }
        for &k in keys.iter() {
            let b = ((k >> shift) as usize) & (BUCKETS - 1);
            other[next[b] as usize] = k;
            next[b] += 1;
        }
        std::mem::swap(keys, &mut other);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleave_puts_x_highest() {
        assert_eq!(interleave(1, 0, 0), 0b100);
        assert_eq!(interleave(0, 1, 0), 0b010);
        assert_eq!(interleave(0, 0, 1), 0b001);
        assert_eq!(interleave(0b11, 0, 0b10), 0b101_000 | 0b000_100);
        assert_eq!(interleave(CELLS - 1, CELLS - 1, CELLS - 1), (1 << 30) - 1);
    }

    #[test]
    fn radix_sort_is_a_stable_sort_by_code() {
        let mut rng = crate::test_rng::XorShift64(0x9e37_79b9_7f4a_7c15);
        let mut keys: Vec<u64> = (0..5000u64)
            .map(|i| {
                let s = rng.next();
                // Few distinct codes (so that stability is tested), spread over all 30 bits.
                ((((s >> 20) % 3000) * 357_913) << 32) | i
            })
            .collect();
        let mut expected = keys.clone();
        expected.sort_by_key(|&k| k >> 32);
        radix_sort_codes(&mut keys);
        assert_eq!(keys, expected);
    }

    #[test]
    fn same_valid_tree_on_any_thread_count() {
        use crate::ray::sah::primitive_boxes;
        use crate::ray::sah::tests::{check_valid, same_tree_on_any_thread_count, soup};
        // Large enough for the parallel code pass (2 · CHUNK).
        let tris = soup(40_000);
        same_tree_on_any_thread_count(&tris, || {
            let (refs, b, c) = primitive_boxes(&tris);
            build(&refs, b, c)
        });
        // Equal centroids (one grid cell): halved until leaves, still valid.
        let same = vec![[Vec3A::ZERO, Vec3A::X, Vec3A::Y]; 37];
        let (refs, b, c) = primitive_boxes(&same);
        check_valid(&build(&refs, b, c), &same);
    }

    #[test]
    fn split_is_at_the_highest_differing_bit() {
        assert_eq!(split(&[0b000, 0b001, 0b100, 0b101, 0b111]), 2);
        assert_eq!(split(&[0b1000, 0b1001, 0b1001, 0b1010, 0b1011]), 3);
        assert_eq!(split(&[7; 9]), 4);
    }
}
