//! Closest point on a triangle mesh, and the first surface point along a ray found with
//! closest-point queries only (sphere tracing on the unsigned distance).
//!
//! This is the verifier's own geometry engine, deliberately independent of the baker's ray
//! casting (`crate::ray`, kiln's Möller–Trumbore kernel): a binary AABB tree with median splits, a
//! best-first descent pruned by the squared distance to each box, and Ericson's closest point on a
//! triangle with its barycentrics. Distances are in the mesh's world units.
//!
//! [`ClosestPointTree::first_surface_along`] marches from the origin along the direction by the
//! distance to the nearest surface point; because that distance is a lower bound on the distance
//! to *any* surface point, the march can never step over a surface, so it converges on the first
//! crossing from the origin, the same point a nearest-hit ray cast finds, two-sided.
//!
//! Cost: build O(n log n); a query O(log n) for points near the surface; a march converges in a
//! few queries when the ray meets the surface steeply and needs ~1/sin(angle) of them at grazing
//! incidence (capped).
//!
//! Based on: C. Ericson, Real-Time Collision Detection, 2005, §5.1.5 (closest point on
//! triangle); J. C. Hart, "Sphere tracing", The Visual Computer 12, 1996.

use crate::mesh::Mesh;
use glam::Vec3;

/// Triangles per leaf.
const LEAF_SIZE: usize = 4;
/// Closest-point queries allowed per march before it gives up (grazing rays).
const MAX_MARCH_STEPS: usize = 2000;

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle slot; interior: index of the first child (the second follows it).
    first: u32,
    /// Leaf: number of triangles; interior: 0.
    count: u32,
}

/// The nearest surface point to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    /// Squared distance from the query point.
    pub distance_squared: f32,
    /// Triangle index in the source mesh.
    pub triangle: u32,
    /// Barycentric weights of the triangle's corners 0, 1, 2.
    pub bary: Vec3,
    /// The point itself.
    pub point: Vec3,
}

/// A bounding-volume tree over a mesh's triangles for closest-point queries.
#[derive(Debug, Clone)]
pub struct ClosestPointTree {
    nodes: Vec<Node>,
    /// Triangle corners in leaf order.
    tris: Vec<[Vec3; 3]>,
    /// Source triangle index of each slot.
    ids: Vec<u32>,
}

fn bounds_of(tris: &[[Vec3; 3]], ids: &[u32]) -> (Vec3, Vec3) {
    let mut min = Vec3::INFINITY;
    let mut max = Vec3::NEG_INFINITY;
    for &i in ids {
        for p in tris[i as usize] {
            min = min.min(p);
            max = max.max(p);
        }
    }
    (min, max)
}

impl ClosestPointTree {
    /// Builds the tree over every triangle of `mesh` (degenerate ones included: they still have
    /// a closest point).
    pub fn new(mesh: &Mesh) -> ClosestPointTree {
        let src: Vec<[Vec3; 3]> = (0..mesh.indices.len()).map(|t| mesh.triangle(t)).collect();
        let centroids: Vec<Vec3> = src.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let mut ids: Vec<u32> = (0..src.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * src.len() / LEAF_SIZE + 1);
        // Explicit stack of (node index, range of ids) to avoid deep recursion.
        nodes.push(Node { min: Vec3::ZERO, max: Vec3::ZERO, first: 0, count: 0 });
        let mut stack = vec![(0usize, 0usize, ids.len())];
        while let Some((node, lo, hi)) = stack.pop() {
            let (min, max) = bounds_of(&src, &ids[lo..hi]);
            if hi - lo <= LEAF_SIZE {
                nodes[node] = Node { min, max, first: lo as u32, count: (hi - lo) as u32 };
                continue;
            }
            let mut cmin = Vec3::INFINITY;
            let mut cmax = Vec3::NEG_INFINITY;
            for &i in &ids[lo..hi] {
                cmin = cmin.min(centroids[i as usize]);
                cmax = cmax.max(centroids[i as usize]);
            }
            let ext = cmax - cmin;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let mid = (lo + hi) / 2;
            ids[lo..hi].select_nth_unstable_by(mid - lo, |&a, &b| {
                let (ca, cb) = (centroids[a as usize][axis], centroids[b as usize][axis]);
                ca.total_cmp(&cb).then(a.cmp(&b))
            });
            let left = nodes.len();
            nodes.push(Node { min: Vec3::ZERO, max: Vec3::ZERO, first: 0, count: 0 });
            nodes.push(Node { min: Vec3::ZERO, max: Vec3::ZERO, first: 0, count: 0 });
            nodes[node] = Node { min, max, first: left as u32, count: 0 };
            stack.push((left, lo, mid));
            stack.push((left + 1, mid, hi));
        }
        let tris = ids.iter().map(|&i| src[i as usize]).collect();
        ClosestPointTree { nodes, tris, ids }
    }

    /// The surface point of the mesh nearest to `p` (`None` only for an empty mesh).
    pub fn closest(&self, p: Vec3) -> Option<ClosestPoint> {
        if self.tris.is_empty() {
            return None;
        }
        let mut best =
            ClosestPoint { distance_squared: f32::INFINITY, triangle: u32::MAX, bary: Vec3::ZERO, point: p };
        let mut stack: Vec<(u32, f32)> = Vec::with_capacity(64);
        stack.push((0, box_distance_squared(&self.nodes[0], p)));
        while let Some((ni, d2)) = stack.pop() {
            if d2 >= best.distance_squared {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                for slot in node.first..node.first + node.count {
                    let [a, b, c] = self.tris[slot as usize];
                    let (q, bary) = closest_on_triangle(p, a, b, c);
                    let e2 = (q - p).length_squared();
                    if e2 < best.distance_squared {
                        best = ClosestPoint {
                            distance_squared: e2,
                            triangle: self.ids[slot as usize],
                            bary,
                            point: q,
                        };
                    }
                }
            } else {
                let (l, r) = (node.first, node.first + 1);
                let dl = box_distance_squared(&self.nodes[l as usize], p);
                let dr = box_distance_squared(&self.nodes[r as usize], p);
                // Push the farther child first so the nearer one is explored first.
                if dl <= dr {
                    stack.push((r, dr));
                    stack.push((l, dl));
                } else {
                    stack.push((l, dl));
                    stack.push((r, dr));
                }
            }
        }
        Some(best)
    }

    /// The first surface point met going from `origin` along the unit vector `dir`, no farther
    /// than `max_t`, and its distance `t` from `origin`. A point counts as on the surface when it
    /// is within `tolerance` of it. `None` when the march leaves the window or does not converge.
    pub fn first_surface_along(
        &self,
        origin: Vec3,
        dir: Vec3,
        max_t: f32,
        tolerance: f32,
    ) -> Option<(f32, ClosestPoint)> {
        let mut t = 0.0f32;
        for _ in 0..MAX_MARCH_STEPS {
            let cp = self.closest(origin + dir * t)?;
            let d = cp.distance_squared.sqrt();
            if d <= tolerance {
                return (t <= max_t).then_some((t, cp));
            }
            t += d;
            if t > max_t + tolerance {
                return None;
            }
        }
        None
    }
}

fn box_distance_squared(n: &Node, p: Vec3) -> f32 {
    let d = (n.min - p).max(p - n.max).max(Vec3::ZERO);
    d.length_squared()
}

/// Closest point to `p` on triangle (a, b, c) and its barycentric weights (Ericson §5.1.5).
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (Vec3, Vec3) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Vec3::X);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Vec3::Y);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Vec3::new(1.0 - v, v, 0.0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Vec3::Z);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Vec3::new(1.0 - w, 0.0, w));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Vec3::new(0.0, 1.0 - w, w));
    }
    let denom = va + vb + vc;
    if denom.abs() <= f32::MIN_POSITIVE || !denom.is_finite() {
        // Degenerate (collinear) triangle that slipped past the edge tests: use the nearest corner.
        let corners = [(a, Vec3::X), (b, Vec3::Y), (c, Vec3::Z)];
        return corners
            .into_iter()
            .min_by(|x, y| (x.0 - p).length_squared().total_cmp(&(y.0 - p).length_squared()))
            .unwrap();
    }
    let v = vb / denom;
    let w = vc / denom;
    (a + ab * v + ac * w, Vec3::new(1.0 - v - w, v, w))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A height field z = f(x, y) on an n×n grid over [-1, 1]², as a mesh.
    fn grid(n: u32, f: impl Fn(f32, f32) -> f32) -> Mesh {
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                let x = -1.0 + 2.0 * i as f32 / n as f32;
                let y = -1.0 + 2.0 * j as f32 / n as f32;
                positions.push(Vec3::new(x, y, f(x, y)));
            }
        }
        let mut indices = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let v = j * (n + 1) + i;
                indices.push([v, v + 1, v + n + 2]);
                indices.push([v, v + n + 2, v + n + 1]);
            }
        }
        Mesh { positions, indices, ..Default::default() }
    }

    #[test]
    fn closest_matches_brute_force() {
        let mesh = grid(24, |x, y| 0.2 * (3.0 * x).sin() * (2.0 * y).cos());
        let tree = ClosestPointTree::new(&mesh);
        let mut rng = crate::test_rng::Lcg32(12345);
        let mut rnd = || (rng.next() >> 8) as f32 / (1u32 << 24) as f32 * 3.0 - 1.5;
        for _ in 0..300 {
            let p = Vec3::new(rnd(), rnd(), rnd() * 0.5);
            let got = tree.closest(p).unwrap();
            let brute = (0..mesh.indices.len())
                .map(|t| {
                    let [a, b, c] = mesh.triangle(t);
                    (closest_on_triangle(p, a, b, c).0 - p).length_squared()
                })
                .fold(f32::INFINITY, f32::min);
            assert!((got.distance_squared - brute).abs() <= 1e-6 * (1.0 + brute), "{p}");
            let [a, b, c] = mesh.triangle(got.triangle as usize);
            let q = a * got.bary.x + b * got.bary.y + c * got.bary.z;
            assert!((q - got.point).length() < 1e-5);
        }
    }

    #[test]
    fn march_finds_the_first_crossing_of_a_height_field() {
        let mesh = grid(64, |x, y| 0.05 * (4.0 * x).sin() * (4.0 * y).cos());
        let tree = ClosestPointTree::new(&mesh);
        for &(x, y) in &[(0.1f32, 0.2f32), (-0.5, 0.7), (0.33, -0.8)] {
            let origin = Vec3::new(x, y, 0.3);
            let (t, cp) = tree.first_surface_along(origin, Vec3::NEG_Z, 1.0, 1e-6).unwrap();
            assert!((cp.point.x - x).abs() < 1e-4 && (cp.point.y - y).abs() < 1e-4, "{cp:?}");
            assert!((origin.z - t - cp.point.z).abs() < 1e-4);
        }
        // A window that ends above the surface finds nothing.
        assert!(tree.first_surface_along(Vec3::new(0.0, 0.0, 0.3), Vec3::NEG_Z, 0.1, 1e-6).is_none());
    }
}
