//! The wide BVH the ray kernels traverse, and how it is built.
//!
//! Layout (after Wald et al. 2008, *Getting Rid of Packets*, and Embree's BVH8 with `Triangle4`
//! leaves): every inner [`Node`] has [`WIDTH`] = 8 child slots whose boxes are stored
//! structure-of-arrays (all min x, then all max x, …), so one 8-lane slab test checks every child
//! at once; leaves are runs of [`Packet`]s, four triangles each, stored structure-of-arrays with
//! precomputed edges and normal so four triangles are tested at once.
//!
//! Build: a binary BVH by binned SAH ([`super::sah`]) or from Morton codes ([`super::morton`];
//! [`super::BuildQuality`] picks), leaves of at most four triangles, is
//! collapsed top-down into 8-wide nodes by repeatedly opening the child with the largest surface
//! area (Wald et al. 2008); any subtree of at most four triangles becomes one leaf packet. The
//! packets (one per BVH2 leaf) are made up front in parallel, in BVH2 node order. (The
//! binned SAH tree traverses 10–20% faster here than obvhs 0.4's PLOC tree collapsed the same
//! way, and builds about as fast.) Child boxes are padded outward by a few ULPs-worth of their size so
//! that the slab test's rounding never culls a box whose triangle the triangle test would hit.
//! Degenerate triangles (zero normal) and triangles with non-finite corners are left out: they
//! can never be hit.

use super::sah::{Box3, Bvh2};
use super::BuildQuality;
use crate::mesh::{Aabb, Mesh};
use glam::Vec3;
use glam::Vec3A;

/// Children per inner node.
pub(super) const WIDTH: usize = 8;
/// Triangles per leaf packet.
pub(super) const PACKET: usize = 4;
/// Set on a child reference that names a leaf (a run of packets) rather than an inner node.
pub(super) const LEAF: u32 = 1 << 31;
const COUNT_SHIFT: u32 = 27;
const FIRST_MASK: u32 = (1 << COUNT_SHIFT) - 1;

/// A leaf reference: `count` (1..=16) packets from `first`.
fn leaf_ref(first: u32, count: u32) -> u32 {
    LEAF | ((count - 1) << COUNT_SHIFT) | first
}

/// The packets `(first, count)` a leaf reference names.
#[inline(always)]
pub(super) fn leaf_range(r: u32) -> (usize, usize) {
    ((r & FIRST_MASK) as usize, (((r & !LEAF) >> COUNT_SHIFT) + 1) as usize)
}

/// An 8-wide inner node: child boxes as structure-of-arrays planes, then child references.
///
/// `planes[2a]` holds the children's minimum along axis `a`, `planes[2a + 1]` their maximum. An
/// unused slot has an empty box (min +∞, max −∞), which no finite ray enters.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
pub(super) struct Node {
    pub planes: [[f32; WIDTH]; 6],
    pub child: [u32; WIDTH],
}

/// Four triangles, structure-of-arrays: corner `v0`, `f1 = v0 - v1`, `e2 = v2 - v0` and the
/// unnormalised normal `ng = (v1 - v0) × (v2 - v0)`, component by component, and global ids.
/// Unused lanes hold a zero triangle (`ng = 0`, never hit).
#[derive(Clone, Copy)]
#[repr(C, align(16))]
pub(super) struct Packet {
    pub v0: [[f32; PACKET]; 3],
    pub f1: [[f32; PACKET]; 3],
    pub e2: [[f32; PACKET]; 3],
    pub ng: [[f32; PACKET]; 3],
    pub id: [u32; PACKET],
}

/// The precomputed data of one triangle, as the kernels use it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Prepared {
    pub v0: Vec3,
    pub f1: Vec3,
    pub e2: Vec3,
    pub ng: Vec3,
}

impl Prepared {
    /// The kernels' form of triangle `(a, b, c)`; `None` if it can never be hit (non-finite
    /// corners or a zero normal).
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Option<Prepared> {
        let e1 = b - a;
        let e2 = c - a;
        let ng = cross(e1, e2);
        let ok = a.is_finite() && b.is_finite() && c.is_finite() && ng.is_finite() && ng != Vec3::ZERO;
        ok.then_some(Prepared { v0: a, f1: -e1, e2, ng })
    }
}

/// `a × b`, written out so every kernel computes it with the same operations.
#[inline(always)]
pub(super) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x)
}

/// The wide BVH over a scene's triangles.
pub(super) struct WideBvh {
    /// Inner nodes; `nodes[0]` is the root when `root` is not a leaf.
    pub nodes: Vec<Node>,
    pub packets: Vec<Packet>,
    /// The root reference (an inner node index or a leaf reference).
    pub root: u32,
    /// Stack entries a traversal can need at most.
    pub stack_capacity: usize,
}

/// Axis-aligned box (internal to the build).
#[derive(Clone, Copy)]
struct Bounds {
    min: Vec3,
    max: Vec3,
}

/// Triangles per parallel task when the triangles are read.
const READ_CHUNK: usize = 4096;

/// The triangles of a scene that can be hit, in both forms the build needs, read from the meshes
/// once: the kernels' [`Prepared`] form (for the packets) and a box (for the binary builders).
pub(super) struct Triangles {
    /// By compact index (the hittable triangles, in global id order).
    prep: Vec<Prepared>,
    boxes: Vec<Box3>,
    /// Global id of each compact index.
    ids: Vec<u32>,
    /// Bounds of `boxes`, and of their doubled centroids.
    bounds: Box3,
    cbounds: Box3,
    /// Bounds of every corner of every triangle, hittable or not (NaN coordinates ignored).
    pub corners: Aabb,
}

impl Triangles {
    /// Reads the triangles of `meshes`, whose first global ids are `offsets` (in parallel over
    /// fixed chunks for big meshes; every result is the sequential one).
    pub fn new(meshes: &[&Mesh], offsets: &[u32]) -> Triangles {
        use rayon::prelude::*;
        let total = *offsets.last().unwrap_or(&0) as usize;
        let (mut prep, mut boxes) = (Vec::with_capacity(total), Vec::with_capacity(total));
        // Unhittable triangles get an empty box (and a zero triangle), and are dropped below.
        let read = |m: &Mesh, t: &[u32; 3]| {
            let p = |j: usize| m.positions[t[j] as usize];
            let (a, b, c) = (p(0), p(1), p(2));
            match Prepared::new(a, b, c) {
                Some(tri) => {
                    let (a, b, c) = (Vec3A::from(a), Vec3A::from(b), Vec3A::from(c));
                    (tri, Box3 { min: a.min(b).min(c), max: a.max(b).max(c) })
                }
                None => (ZERO_TRIANGLE, Box3::EMPTY),
            }
        };
        for m in meshes {
            if m.indices.len() > 4 * READ_CHUNK {
                let (mut p, mut b) = (Vec::new(), Vec::new());
                let out = if prep.is_empty() { (&mut prep, &mut boxes) } else { (&mut p, &mut b) };
                m.indices
                    .par_iter()
                    .with_min_len(READ_CHUNK)
                    .map(|t| read(m, t))
                    .unzip_into_vecs(out.0, out.1);
                prep.extend(p);
                boxes.extend(b);
            } else {
                for t in &m.indices {
                    let (tri, b) = read(m, t);
                    prep.push(tri);
                    boxes.push(b);
                }
            }
        }
        // Bounds and hittable counts of fixed chunks, folded in order.
        let fold = |chunk: &[Box3]| {
            let (mut b, mut c, mut n) = (Box3::EMPTY, Box3::EMPTY, 0usize);
            for r in chunk {
                if r.min.x <= r.max.x {
                    b.grow(r);
                    c.grow_point(r.centroid2());
                    n += 1;
                }
            }
            (b, c, n)
        };
        let per_chunk: Vec<(Box3, Box3, usize)> = if total > 4 * READ_CHUNK {
            boxes.par_chunks(READ_CHUNK).map(fold).collect()
        } else {
            boxes.chunks(READ_CHUNK).map(fold).collect()
        };
        let (mut bounds, mut cbounds, mut hittable) = (Box3::EMPTY, Box3::EMPTY, 0usize);
        for (b, c, n) in &per_chunk {
            bounds.grow(b);
            cbounds.grow(c);
            hittable += n;
        }
        // Every corner of a hittable triangle is finite, so its box holds its corners exactly.
        let mut corners = Aabb::EMPTY;
        if hittable > 0 {
            corners.grow(bounds.min.into());
            corners.grow(bounds.max.into());
        }
        let mut ids: Vec<u32> = (0..total as u32).collect();
        if hittable < total {
            // Rare: drop the unhittable triangles, whose corners still count for the bounds.
            for (k, m) in meshes.iter().enumerate() {
                for (i, t) in m.indices.iter().enumerate() {
                    if boxes[offsets[k] as usize + i].min.x > boxes[offsets[k] as usize + i].max.x {
                        for &v in t {
                            corners.grow(m.positions[v as usize]);
                        }
                    }
                }
            }
            let keep: Vec<bool> = boxes.iter().map(|r| r.min.x <= r.max.x).collect();
            let mut k = keep.iter();
            ids.retain(|_| *k.next().unwrap_or(&false));
            let mut k = keep.iter();
            prep.retain(|_| *k.next().unwrap_or(&false));
            let mut k = keep.iter();
            boxes.retain(|_| *k.next().unwrap_or(&false));
        }
        Triangles { prep, boxes, ids, bounds, cbounds, corners }
    }
}

impl WideBvh {
    /// Builds the BVH over the triangles `tris` with the binary builder `quality` names; `None`
    /// when none can be hit.
    pub fn build(tris: Triangles, quality: BuildQuality) -> Option<WideBvh> {
        let Triangles { prep, boxes, ids, bounds, cbounds, .. } = tris;
        if boxes.is_empty() {
            return None;
        }
        let bvh2 = match quality {
            BuildQuality::Sah => super::sah::build_from(boxes, bounds, cbounds),
            BuildQuality::Fast => super::morton::build(&boxes, bounds, cbounds),
        };
        let (tris, ids) = (&prep[..], &ids[..]);
        let counts = subtree_counts(&bvh2);
        let bounds = |n: usize| {
            let a = &bvh2.nodes[n];
            Bounds { min: a.min.into(), max: a.max.into() }
        };
        let is_leaf = |n: usize| bvh2.nodes[n].count > 0;
        let half_area = |n: usize| {
            let d = bvh2.nodes[n].max - bvh2.nodes[n].min;
            d.x * d.y + d.y * d.z + d.z * d.x
        };
        // One packet per BVH2 leaf (at most LEAF_SIZE = PACKET triangles), all made up front in
        // parallel, in node order (the memory reads of the triangles, scattered over the mesh,
        // are most of the collapse's time); the collapse then only refers to them.
        const _: () = assert!(super::sah::LEAF_SIZE <= PACKET);
        let leaf_nodes: Vec<usize> = (0..bvh2.nodes.len()).filter(|&n| is_leaf(n)).collect();
        let mut leaf_packet = vec![u32::MAX; bvh2.nodes.len()];
        for (k, &n) in leaf_nodes.iter().enumerate() {
            leaf_packet[n] = k as u32;
        }
        let leaf_prims =
            |n: usize| &bvh2.prims[bvh2.nodes[n].first as usize..][..bvh2.nodes[n].count as usize];
        let packets: Vec<Packet> = if leaf_nodes.len() > 1024 {
            use rayon::prelude::*;
            leaf_nodes.par_iter().with_min_len(256).map(|&n| packet(leaf_prims(n), tris, ids)).collect()
        } else {
            leaf_nodes.iter().map(|&n| packet(leaf_prims(n), tris, ids)).collect()
        };
        // An 8-wide node per three or so BVH2 inner nodes.
        let mut out = WideBvh {
            nodes: Vec::with_capacity(leaf_nodes.len() / 3 + 1),
            packets,
            root: 0,
            stack_capacity: 0,
        };
        let mut max_depth = 1usize;
        if is_leaf(0) {
            out.root = leaf_ref(leaf_packet[0], 1);
        } else if counts[0] as usize <= PACKET {
            out.root = out.leaf(&bvh2, 0, tris, ids);
        } else {
            // (BVH2 node, wide node to fill, depth of that wide node).
            let mut work = vec![(0usize, 0usize, 1usize)];
            out.nodes.push(EMPTY_NODE);
            while let Some((n2, wide, depth)) = work.pop() {
                max_depth = max_depth.max(depth);
                let first = bvh2.nodes[n2].first as usize;
                let mut members = [0usize; WIDTH];
                // The half area of each member that is too big for one leaf packet (it can be
                // opened), computed once per member.
                let mut area = [None; WIDTH];
                let openable = |m: usize| (counts[m] as usize > PACKET && !is_leaf(m)).then(|| half_area(m));
                (members[0], members[1]) = (first, first + 1);
                (area[0], area[1]) = (openable(first), openable(first + 1));
                let mut len = 2;
                while len < WIDTH {
                    // Open the largest openable member (the last of equal ones).
                    let mut pick: Option<(usize, f32)> = None;
                    for (i, a) in area[..len].iter().enumerate() {
                        if let Some(a) = *a {
                            if pick.is_none_or(|(_, b)| a.total_cmp(&b).is_ge()) {
                                pick = Some((i, a));
                            }
                        }
                    }
                    let Some((i, _)) = pick else { break };
                    let f = bvh2.nodes[members[i]].first as usize;
                    (members[i], members[len]) = (f, f + 1);
                    (area[i], area[len]) = (openable(f), openable(f + 1));
                    len += 1;
                }
                for (slot, &m) in members[..len].iter().enumerate() {
                    let b = pad(bounds(m));
                    let node = &mut out.nodes[wide];
                    for a in 0..3 {
                        node.planes[2 * a][slot] = b.min[a];
                        node.planes[2 * a + 1][slot] = b.max[a];
                    }
                    let r = if is_leaf(m) {
                        leaf_ref(leaf_packet[m], 1)
                    } else if counts[m] as usize <= PACKET {
                        out.leaf(&bvh2, m, tris, ids)
                    } else {
                        let index = out.nodes.len() as u32;
                        out.nodes.push(EMPTY_NODE);
                        work.push((m, index as usize, depth + 1));
                        index
                    };
                    out.nodes[wide].child[slot] = r;
                }
            }
        }
        // Each level of the path holds at most WIDTH - 1 pending siblings.
        out.stack_capacity = max_depth * (WIDTH - 1) + WIDTH;
        Some(out)
    }

    /// Appends the triangles below BVH2 inner node `n` (a subtree of at most [`PACKET`]
    /// triangles; the SAH builder makes none) as one leaf and returns its reference.
    fn leaf(&mut self, bvh2: &Bvh2, n: usize, tris: &[Prepared], ids: &[u32]) -> u32 {
        let mut prims = Vec::new();
        let mut stack = vec![n];
        while let Some(m) = stack.pop() {
            let node = &bvh2.nodes[m];
            let first = node.first as usize;
            if node.count > 0 {
                prims.extend(bvh2.prims[first..first + node.count as usize].iter().copied());
            } else {
                stack.push(first + 1);
                stack.push(first);
            }
        }
        let first = self.packets.len() as u32;
        for chunk in prims.chunks(PACKET) {
            self.packets.push(packet(chunk, tris, ids));
        }
        // A BVH2 leaf holds at most `sah::LEAF_SIZE` = PACKET triangles, so a leaf is one packet;
        // longer runs (never built) would still be encoded up to 16 packets.
        let count = (self.packets.len() as u32 - first).clamp(1, 16);
        leaf_ref(first, count)
    }
}

/// The packet of up to [`PACKET`] triangles `prims` (unused lanes never hit).
fn packet(prims: &[u32], tris: &[Prepared], ids: &[u32]) -> Packet {
    let mut p = EMPTY_PACKET;
    for (lane, &prim) in prims.iter().take(PACKET).enumerate() {
        let t = &tris[prim as usize];
        for a in 0..3 {
            p.v0[a][lane] = t.v0[a];
            p.f1[a][lane] = t.f1[a];
            p.e2[a][lane] = t.e2[a];
            p.ng[a][lane] = t.ng[a];
        }
        p.id[lane] = ids[prim as usize];
    }
    p
}

const EMPTY_NODE: Node = Node {
    planes: [
        [f32::INFINITY; WIDTH],
        [f32::NEG_INFINITY; WIDTH],
        [f32::INFINITY; WIDTH],
        [f32::NEG_INFINITY; WIDTH],
        [f32::INFINITY; WIDTH],
        [f32::NEG_INFINITY; WIDTH],
    ],
    child: [LEAF; WIDTH],
};

/// The lanes of an unused packet slot: never hit.
const ZERO_TRIANGLE: Prepared = Prepared { v0: Vec3::ZERO, f1: Vec3::ZERO, e2: Vec3::ZERO, ng: Vec3::ZERO };

const EMPTY_PACKET: Packet = Packet {
    v0: [[0.0; PACKET]; 3],
    f1: [[0.0; PACKET]; 3],
    e2: [[0.0; PACKET]; 3],
    ng: [[0.0; PACKET]; 3],
    id: [u32::MAX; PACKET],
};

/// `b` grown outward by 2⁻²⁰ of its largest coordinate magnitude plus 2⁻¹⁶ of its largest
/// extent: far above the slab test's rounding (a few ULPs of the coordinates and of `t`), far
/// below anything that costs traversal time.
fn pad(b: Bounds) -> Bounds {
    let mag = b.min.abs().max(b.max.abs()).max_element();
    let ext = (b.max - b.min).max_element();
    let e = mag * (1.0 / 1048576.0) + ext * (1.0 / 65536.0) + f32::MIN_POSITIVE;
    Bounds { min: b.min - Vec3::splat(e), max: b.max + Vec3::splat(e) }
}

/// Triangles in each BVH2 node's subtree.
fn subtree_counts(bvh2: &Bvh2) -> Vec<u32> {
    let mut counts = vec![0u32; bvh2.nodes.len()];
    // Children always come after their parent (the builder lays nodes out depth first), so
    // one backward sweep sees every child before its parent.
    for (n, node) in bvh2.nodes.iter().enumerate().rev() {
        counts[n] = if node.count > 0 {
            node.count
        } else {
            let f = node.first as usize;
            debug_assert!(f > n);
            counts[f] + counts[f + 1]
        };
    }
    counts
}
