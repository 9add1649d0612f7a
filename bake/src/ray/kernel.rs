//! The traversal kernels: an 8-lane slab test per node, a 4-lane Möller–Trumbore test per leaf
//! packet, any-hit (first hit ends the query) and closest hit (the current best `t` shrinks the
//! ray, nearer children are visited first and farther stack entries are dropped).
//!
//! Two implementations of the lane operations ([`Lanes`]) share one traversal: [`Portable`]
//! (plain lane loops, any CPU) and, on x86-64, `Avx2` (`std::arch` intrinsics in
//! `kernel/avx2.rs`, used when the CPU has x86-64-v3). They perform the same IEEE operations in the same order — sub, mul, add, div,
//! compares, `max(a, b) = if a > b { a } else { b }` and `min(a, b) = if a < b { a } else { b }`
//! (the SSE/AVX `max`/`min` semantics, NaN in `a` yields `b`), no FMA — so they return the same
//! bits, and the traversal visits the same nodes in the same order with either.
//!
//! Triangle test (Möller & Trumbore 1997 in the form Embree uses, division-free until a hit):
//! with `c = v0 - o`, `r = c × d`, `den = ng · d`, and `s` the sign of `den`,
//! `U = s·(e2 · r)`, `V = s·(f1 · r)`, `T = s·(ng · c)`; the ray hits when `den ≠ 0`, `U ≥ 0`,
//! `V ≥ 0`, `U + V ≤ |den|`, `T > 0` (as in Embree: a ray does not hit a surface it starts on,
//! at `t = 0`) and `t = T / |den|` is below the ray's limit. Both faces
//! hit; a degenerate triangle (`ng = 0`) never does. Barycentrics are `u = U/|den|` (weight of
//! v1) and `v = V/|den|` (weight of v2).

use super::bvh::{leaf_range, Node, Packet, Prepared, WideBvh, LEAF, PACKET, WIDTH};
use crate::simd::X86_64V3;
#[cfg(target_arch = "x86_64")]
use avx2::Avx2;
use glam::Vec3;
use std::mem::MaybeUninit;

/// A ray prepared for traversal.
#[derive(Clone, Copy)]
pub(super) struct RayPre {
    pub o: [f32; 3],
    pub d: [f32; 3],
    /// `1 / d` per axis (±∞ for a ±0 component, so a -0.0 component is handled like any other).
    pub inv: [f32; 3],
    /// Index into `Node::planes` of the near plane per axis (the far one is `near ^ 1`).
    pub near: [usize; 3],
}

impl RayPre {
    /// `None` for a non-finite origin or direction (such a ray hits nothing).
    #[inline(always)]
    pub fn new(o: Vec3, d: Vec3) -> Option<RayPre> {
        if !(o.is_finite() && d.is_finite()) {
            return None;
        }
        Some(RayPre::with_inverse(o.to_array(), d.to_array(), [1.0 / d.x, 1.0 / d.y, 1.0 / d.z]))
    }

    /// The ray from finite `o` and `d` and `inv = 1 / d` per axis, which the caller has already
    /// computed (a bundle divides all its directions at once): the near planes follow the sign
    /// bit of `inv`.
    #[inline(always)]
    pub fn with_inverse(o: [f32; 3], d: [f32; 3], inv: [f32; 3]) -> RayPre {
        let near = std::array::from_fn(|a| 2 * a + inv[a].is_sign_negative() as usize);
        RayPre { o, d, inv, near }
    }
}

/// `if a > b { a } else { b }` (x86 `maxps` semantics).
#[inline(always)]
fn mx(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// `if a < b { a } else { b }` (x86 `minps` semantics).
#[inline(always)]
fn mn(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

#[inline(always)]
fn flip(x: f32, sign: u32) -> f32 {
    f32::from_bits(x.to_bits() ^ sign)
}

/// One triangle against a ray: `(T, |den|, U, V)` when the ray crosses it at `t = T/|den| > 0`
/// (any distance), else `None`. The scalar statement of what every lane of every kernel
/// computes.
#[inline(always)]
pub(super) fn triangle_test(t: &Prepared, o: Vec3, d: Vec3) -> Option<(f32, f32, f32, f32)> {
    let c = t.v0 - o;
    let r = super::bvh::cross(c, d);
    let den = t.ng.x * d.x + t.ng.y * d.y + t.ng.z * d.z;
    let s = den.to_bits() & 0x8000_0000;
    let abs = f32::from_bits(den.to_bits() & 0x7fff_ffff);
    let u = flip(t.e2.x * r.x + t.e2.y * r.y + t.e2.z * r.z, s);
    let v = flip(t.f1.x * r.x + t.f1.y * r.y + t.f1.z * r.z, s);
    let tt = flip(t.ng.x * c.x + t.ng.y * c.y + t.ng.z * c.z, s);
    (den != 0.0 && u >= 0.0 && v >= 0.0 && u + v <= abs && tt > 0.0).then_some((tt, abs, u, v))
}

/// The lane operations a traversal needs.
pub(super) trait Lanes {
    /// Slab test of the ray against the node's children over `[0, tmax]`: the bit mask of the
    /// children it enters, and their entry distances in `tn`.
    fn node(&self, node: &Node, tmax: f32, tn: &mut [f32; WIDTH]) -> u32;
    /// The lanes of `p` the ray crosses at `t < tmax`, excluding triangle `skip`.
    fn packet_any(&self, p: &Packet, tmax: f32, skip: u32) -> u32;
    /// The lanes of `p` the ray crosses at `t ≤ tmax`, and their distances.
    fn packet_closest(&self, p: &Packet, tmax: f32, t: &mut [f32; PACKET]) -> u32;
    /// [`Lanes::packet_closest`], also storing each crossed lane's `U`, `V` and `|den|` (the
    /// barycentric numerators and their denominator) in `uva[0]`, `uva[1]`, `uva[2]`.
    fn packet_closest_uv(
        &self,
        p: &Packet,
        tmax: f32,
        t: &mut [f32; PACKET],
        uva: &mut [[f32; PACKET]; 3],
    ) -> u32;
}

/// Plain lane loops: the reference kernel, for every CPU.
pub(super) struct Portable(pub RayPre);

// Lane loops index several arrays by lane, as the SIMD kernel's lanes do.
#[allow(clippy::needless_range_loop)]
impl Lanes for Portable {
    #[inline(always)]
    fn node(&self, node: &Node, tmax: f32, tn: &mut [f32; WIDTH]) -> u32 {
        let r = &self.0;
        let mut mask = 0;
        for i in 0..WIDTH {
            let mut t0 = 0.0f32;
            let mut t1 = tmax;
            for a in (0..3).rev() {
                let n = (node.planes[r.near[a]][i] - r.o[a]) * r.inv[a];
                let f = (node.planes[r.near[a] ^ 1][i] - r.o[a]) * r.inv[a];
                t0 = mx(n, t0);
                t1 = mn(f, t1);
            }
            tn[i] = t0;
            mask |= ((t0 <= t1) as u32) << i;
        }
        mask
    }

    #[inline(always)]
    fn packet_any(&self, p: &Packet, tmax: f32, skip: u32) -> u32 {
        let mut t = [0.0; PACKET];
        let m = self.packet_closest(p, f32::INFINITY, &mut t);
        let mut mask = 0;
        for i in 0..PACKET {
            mask |= ((m >> i & 1 != 0 && t[i] < tmax && p.id[i] != skip) as u32) << i;
        }
        mask
    }

    #[inline(always)]
    fn packet_closest_uv(
        &self,
        p: &Packet,
        tmax: f32,
        t: &mut [f32; PACKET],
        uva: &mut [[f32; PACKET]; 3],
    ) -> u32 {
        let (o, d) = (Vec3::from_array(self.0.o), Vec3::from_array(self.0.d));
        let mut mask = 0;
        for i in 0..PACKET {
            let tri = lane(p, i);
            if let Some((tt, abs, u, v)) = triangle_test(&tri, o, d) {
                let tv = tt / abs;
                t[i] = tv;
                (uva[0][i], uva[1][i], uva[2][i]) = (u, v, abs);
                mask |= ((tv <= tmax) as u32) << i;
            }
        }
        mask
    }

    #[inline(always)]
    fn packet_closest(&self, p: &Packet, tmax: f32, t: &mut [f32; PACKET]) -> u32 {
        let (o, d) = (Vec3::from_array(self.0.o), Vec3::from_array(self.0.d));
        let mut mask = 0;
        for i in 0..PACKET {
            let tri = lane(p, i);
            if let Some((tt, abs, _, _)) = triangle_test(&tri, o, d) {
                let tv = tt / abs;
                t[i] = tv;
                mask |= ((tv <= tmax) as u32) << i;
            }
        }
        mask
    }
}

/// Lane `i` of packet `p`.
#[inline(always)]
pub(super) fn lane(p: &Packet, i: usize) -> Prepared {
    let g = |a: &[[f32; PACKET]; 3]| Vec3::new(a[0][i], a[1][i], a[2][i]);
    Prepared { v0: g(&p.v0), f1: g(&p.f1), e2: g(&p.e2), ng: g(&p.ng) }
}

/// One entry of the traversal stack: a child reference and its entry distance.
#[derive(Clone, Copy)]
pub(super) struct Entry {
    node: u32,
    t: f32,
}

/// Traversal stack storage: on the call stack when the tree is shallow enough (always, short of
/// pathological inputs), else on the heap.
const INLINE_STACK: usize = 256;

/// Runs `f` with a stack of at least `capacity` entries.
#[inline(always)]
pub(super) fn with_stack<R>(capacity: usize, f: impl FnOnce(&mut [MaybeUninit<Entry>]) -> R) -> R {
    if capacity <= INLINE_STACK {
        let mut s = [MaybeUninit::<Entry>::uninit(); INLINE_STACK];
        f(&mut s)
    } else {
        let mut s = vec![MaybeUninit::<Entry>::uninit(); capacity];
        f(&mut s)
    }
}

/// Any-hit: whether the ray hits a triangle other than `skip` at `t < tmax`.
///
/// `stack` must hold `bvh.stack_capacity` entries.
#[inline(always)]
pub(super) fn occluded<L: Lanes>(
    bvh: &WideBvh,
    k: &L,
    tmax: f32,
    skip: u32,
    stack: &mut [MaybeUninit<Entry>],
) -> bool {
    debug_assert!(stack.len() >= bvh.stack_capacity);
    let mut sp = 0usize;
    let mut cur = bvh.root;
    let mut tn = [0.0f32; WIDTH];
    loop {
        if cur & LEAF == 0 {
            // SAFETY: inner references are indices into `nodes` (built so).
            let node = unsafe { bvh.nodes.get_unchecked(cur as usize) };
            let mut mask = k.node(node, tmax, &mut tn);
            if mask != 0 {
                let first = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                while mask != 0 {
                    let i = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    // SAFETY: at most WIDTH - 1 entries per level of the path, and the
                    // capacity covers the tree's depth (`WideBvh::stack_capacity`).
                    unsafe { stack.get_unchecked_mut(sp).write(Entry { node: node.child[i], t: 0.0 }) };
                    sp += 1;
                }
                cur = node.child[first];
                continue;
            }
        } else {
            let (first, count) = leaf_range(cur);
            for p in &bvh.packets[first..first + count] {
                if k.packet_any(p, tmax, skip) != 0 {
                    return true;
                }
            }
        }
        if sp == 0 {
            return false;
        }
        sp -= 1;
        // SAFETY: entries below `sp` were written.
        cur = unsafe { stack.get_unchecked(sp).assume_init() }.node;
    }
}

/// Rays per bundle of [`occluded_bundle`]: rays traced one after another with their setup shared.
pub(super) const BUNDLE: usize = 8;

/// Any-hit for up to [`BUNDLE`] rays: the bit mask of the first `count` rays (ray `j` from
/// `origins[..][j]` along unit `dirs[..][j]`, both structure-of-arrays) that hit a triangle other
/// than `skips[j]` at `t < tmax`. Each ray gets exactly the answer of [`occluded`] on it alone
/// (`lanes` makes the kernel for a prepared ray); a ray with a non-finite origin or direction hits
/// nothing. What only depends on the bundle (the inverse directions, computed lane-wise, and the
/// stack) is set up once.
///
/// `stack` must hold `bvh.stack_capacity` entries. (The caller makes it, with [`with_stack`]
/// called from its own body: a closure is compiled with the target features of the function it
/// is written in, so a closure written here would run the AVX2 lanes out of line.)
#[inline(always)]
#[allow(clippy::too_many_arguments)] // the ray bundle, its query and the kernel: all used per ray
pub(super) fn occluded_bundle<L: Lanes>(
    bvh: &WideBvh,
    origins: &[[f32; BUNDLE]; 3],
    dirs: &[[f32; BUNDLE]; 3],
    skips: &[u32; BUNDLE],
    count: usize,
    tmax: f32,
    lanes: impl Fn(RayPre) -> L,
    stack: &mut [MaybeUninit<Entry>],
) -> u32 {
    let inv: [[f32; BUNDLE]; 3] = std::array::from_fn(|a| std::array::from_fn(|j| 1.0 / dirs[a][j]));
    let mut hits = 0;
    for j in 0..count.min(BUNDLE) {
        let d = [dirs[0][j], dirs[1][j], dirs[2][j]];
        let o = [origins[0][j], origins[1][j], origins[2][j]];
        if !d.iter().chain(&o).all(|c| c.is_finite()) {
            continue;
        }
        let ray = RayPre::with_inverse(o, d, [inv[0][j], inv[1][j], inv[2][j]]);
        hits |= (occluded(bvh, &lanes(ray), tmax, skips[j], stack) as u32) << j;
    }
    hits
}

/// [`closest`] on a stack of its own, with no closure in between: everything here is inlined
/// into the caller, so it is compiled with the caller's target features (a closure would be a
/// function of its own, compiled without them, and the AVX2 lanes would then run out of line).
/// With `wide`, the AVX2 lanes.
#[inline(always)]
pub(super) fn closest_inline(
    bvh: &WideBvh,
    ray: RayPre,
    tmax: f32,
    accept: &mut impl FnMut(u32) -> bool,
    wide: Option<X86_64V3>,
) -> Best {
    let mut on_stack = [MaybeUninit::<Entry>::uninit(); INLINE_STACK];
    let mut on_heap = Vec::new();
    let stack: &mut [MaybeUninit<Entry>] = if bvh.stack_capacity <= INLINE_STACK {
        &mut on_stack
    } else {
        on_heap.resize(bvh.stack_capacity, MaybeUninit::<Entry>::uninit());
        &mut on_heap
    };
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = wide {
        return closest(bvh, &Avx2::new(v3, ray), tmax, accept, stack);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = wide;
    closest(bvh, &Portable(ray), tmax, accept, stack)
}

/// The best hit so far of a closest-hit query.
#[derive(Clone, Copy)]
pub(super) struct Best {
    pub t: f32,
    pub id: u32,
    pub found: bool,
    /// The hit lane's `U`, `V` and `|den|` (barycentrics `U / |den|`, `V / |den|`).
    pub uva: [f32; 3],
}

/// Closest hit among triangles for which `accept(id)` holds, at `t < tmax`; ties in `t` go to
/// the lower triangle id, so the answer does not depend on the traversal order.
///
/// `stack` must hold `bvh.stack_capacity` entries.
#[inline(always)]
pub(super) fn closest<L: Lanes>(
    bvh: &WideBvh,
    k: &L,
    tmax: f32,
    accept: &mut impl FnMut(u32) -> bool,
    stack: &mut [MaybeUninit<Entry>],
) -> Best {
    debug_assert!(stack.len() >= bvh.stack_capacity);
    let mut w = Walk::new(bvh, tmax, true);
    while w.live {
        walk_step(bvh, k, &mut w, stack, accept);
    }
    w.best
}

/// One ray's closest-hit traversal in progress ([`closest`] runs one, [`closest2`] two
/// interleaved): the best hit so far, the stack depth, the reference to visit next, and whether
/// there is one.
struct Walk {
    best: Best,
    sp: usize,
    cur: u32,
    live: bool,
}

impl Walk {
    /// A traversal from the root, finding nothing beyond `tmax`; `live = false`: a ray that
    /// visits nothing.
    #[inline(always)]
    fn new(bvh: &WideBvh, tmax: f32, live: bool) -> Walk {
        Walk { best: Best { t: tmax, id: u32::MAX, found: false, uva: [0.0; 3] }, sp: 0, cur: bvh.root, live }
    }
}

/// One step of walk `w`: the node or leaf `w.cur`, then the next reference (a child, or the
/// nearest stack entry not behind the best hit); `w.live` turns false when the stack runs out.
/// Children are visited nearest first (equal distances in slot order), and a hit replaces the
/// best one when it is nearer, or as near with a lower id.
#[inline(always)]
fn walk_step<L: Lanes>(
    bvh: &WideBvh,
    k: &L,
    w: &mut Walk,
    stack: &mut [MaybeUninit<Entry>],
    accept: &mut impl FnMut(u32) -> bool,
) {
    let cur = w.cur;
    if cur & LEAF == 0 {
        // SAFETY: inner references are indices into `nodes` (built so).
        let node = unsafe { bvh.nodes.get_unchecked(cur as usize) };
        let mut tn = [0.0f32; WIDTH];
        let mut mask = k.node(node, w.best.t, &mut tn);
        if mask != 0 {
            let a = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if mask == 0 {
                w.cur = node.child[a];
                return;
            }
            let b = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if mask == 0 {
                let (near, far) = if tn[b] < tn[a] { (b, a) } else { (a, b) };
                // SAFETY: see `occluded`.
                unsafe { stack.get_unchecked_mut(w.sp).write(Entry { node: node.child[far], t: tn[far] }) };
                w.sp += 1;
                w.cur = node.child[near];
                return;
            }
            let base = w.sp;
            for i in [a, b] {
                // SAFETY: as above: within the capacity of the stack.
                unsafe { stack.get_unchecked_mut(w.sp).write(Entry { node: node.child[i], t: tn[i] }) };
                w.sp += 1;
            }
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                // SAFETY: as above: within the capacity of the stack.
                unsafe { stack.get_unchecked_mut(w.sp).write(Entry { node: node.child[i], t: tn[i] }) };
                w.sp += 1;
            }
            // SAFETY: entries base..sp were just written.
            let run = unsafe { &mut *(&mut stack[base..w.sp] as *mut [MaybeUninit<Entry>] as *mut [Entry]) };
            for i in 1..run.len() {
                let e = run[i];
                let mut j = i;
                while j > 0 && run[j - 1].t < e.t {
                    run[j] = run[j - 1];
                    j -= 1;
                }
                run[j] = e;
            }
            w.sp -= 1;
            w.cur = run[run.len() - 1].node;
            return;
        }
    } else {
        let (first, count) = leaf_range(cur);
        let mut tl = [0.0f32; PACKET];
        let mut uva = [[0.0f32; PACKET]; 3];
        for pi in first..first + count {
            let p = &bvh.packets[pi];
            let mut m = k.packet_closest_uv(p, w.best.t, &mut tl, &mut uva);
            while m != 0 {
                let i = m.trailing_zeros() as usize;
                m &= m - 1;
                let (t, id) = (tl[i], p.id[i]);
                let best = &w.best;
                let better =
                    if best.found { t < best.t || (t == best.t && id < best.id) } else { t < best.t };
                if better && accept(id) {
                    let uva = [uva[0][i], uva[1][i], uva[2][i]];
                    w.best = Best { t, id, found: true, uva };
                }
            }
        }
    }
    loop {
        if w.sp == 0 {
            w.live = false;
            return;
        }
        w.sp -= 1;
        // SAFETY: entries below `sp` were written.
        let e = unsafe { stack.get_unchecked(w.sp).assume_init() };
        if e.t <= w.best.t {
            w.cur = e.node;
            return;
        }
    }
}

/// [`closest`] for two rays at once, their traversals interleaved step by step: each step is a
/// chain of dependent loads and tests, and the other ray's step can run while one waits. Each
/// ray gets exactly [`closest`]'s answer on its own (`None` rays find nothing); `accept` gets
/// the ray's index (0 or 1) and a triangle id. Everything is inlined into the caller, with no
/// closure holding lane code, so it takes the caller's target features; with `wide`, the
/// AVX2 lanes.
#[inline(always)]
pub(super) fn closest2_inline(
    bvh: &WideBvh,
    rays: [Option<RayPre>; 2],
    tmax: [f32; 2],
    accept: &mut impl FnMut(usize, u32) -> bool,
    wide: Option<X86_64V3>,
) -> [Best; 2] {
    let mut on_stack = [[MaybeUninit::<Entry>::uninit(); INLINE_STACK]; 2];
    let mut on_heap = [Vec::new(), Vec::new()];
    let [s0, s1] = &mut on_stack;
    let [h0, h1] = &mut on_heap;
    let (s0, s1): (&mut [MaybeUninit<Entry>], &mut [MaybeUninit<Entry>]) =
        if bvh.stack_capacity <= INLINE_STACK {
            (s0, s1)
        } else {
            h0.resize(bvh.stack_capacity, MaybeUninit::<Entry>::uninit());
            h1.resize(bvh.stack_capacity, MaybeUninit::<Entry>::uninit());
            (h0, h1)
        };
    let dummy = RayPre::with_inverse([0.0; 3], [0.0, 0.0, 1.0], [f32::INFINITY, f32::INFINITY, 1.0]);
    let (r0, r1) = (rays[0].unwrap_or(dummy), rays[1].unwrap_or(dummy));
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = wide {
        let (k0, k1) = (Avx2::new(v3, r0), Avx2::new(v3, r1));
        return closest2(bvh, [&k0, &k1], [rays[0].is_some(), rays[1].is_some()], tmax, accept, s0, s1);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = wide;
    let (k0, k1) = (Portable(r0), Portable(r1));
    closest2(bvh, [&k0, &k1], [rays[0].is_some(), rays[1].is_some()], tmax, accept, s0, s1)
}

/// The interleaved loop of [`closest2_inline`].
#[inline(always)]
fn closest2<L: Lanes>(
    bvh: &WideBvh,
    k: [&L; 2],
    live: [bool; 2],
    tmax: [f32; 2],
    accept: &mut impl FnMut(usize, u32) -> bool,
    s0: &mut [MaybeUninit<Entry>],
    s1: &mut [MaybeUninit<Entry>],
) -> [Best; 2] {
    debug_assert!(s0.len() >= bvh.stack_capacity && s1.len() >= bvh.stack_capacity);
    let (mut w0, mut w1) = (Walk::new(bvh, tmax[0], live[0]), Walk::new(bvh, tmax[1], live[1]));
    while w0.live && w1.live {
        walk_step(bvh, k[0], &mut w0, s0, &mut |id| accept(0, id));
        walk_step(bvh, k[1], &mut w1, s1, &mut |id| accept(1, id));
    }
    while w0.live {
        walk_step(bvh, k[0], &mut w0, s0, &mut |id| accept(0, id));
    }
    while w1.live {
        walk_step(bvh, k[1], &mut w1, s1, &mut |id| accept(1, id));
    }
    [w0.best, w1.best]
}

#[cfg(target_arch = "x86_64")]
pub(super) mod avx2;
