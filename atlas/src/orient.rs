//! Minimum-area bounding rectangle of a chart, to turn each chart to its tightest axis-aligned box.
//!
//! The optimal rectangle has a side collinear with an edge of the convex hull (Freeman & Shapira
//! 1975, "Determining the minimum-area encasing rectangle for an arbitrary closed curve"); the hull
//! is Andrew's monotone chain (1979). Cost: O(n log n + h²) for h hull vertices (h is small for
//! charts). The angle returned is a proper rotation, never a reflection.

use glam::DVec2;

fn cross(o: DVec2, a: DVec2, b: DVec2) -> f64 {
    (a - o).perp_dot(b - o)
}

/// Convex hull, counter-clockwise, without collinear points.
pub fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut p: Vec<DVec2> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> =
            if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
        for &q in iter {
            while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0 {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// The rotation angle (radians) that, applied to the points, makes their minimum-area bounding
/// rectangle axis aligned.
pub fn min_area_rotation(points: &[DVec2]) -> f64 {
    let hull = convex_hull(points);
    if hull.len() < 3 {
        return match hull.as_slice() {
            [a, b] => -(b.y - a.y).atan2(b.x - a.x),
            _ => 0.0,
        };
    }
    let mut best = (f64::INFINITY, 0.0);
    for i in 0..hull.len() {
        let e = hull[(i + 1) % hull.len()] - hull[i];
        let len = e.length();
        if len <= 0.0 {
            continue;
        }
        let d = e / len;
        let n = d.perp();
        let (mut a0, mut a1, mut b0, mut b1) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for p in &hull {
            let (a, b) = (p.dot(d), p.dot(n));
            a0 = a0.min(a);
            a1 = a1.max(a);
            b0 = b0.min(b);
            b1 = b1.max(b);
        }
        let area = (a1 - a0) * (b1 - b0);
        if area < best.0 * (1.0 - 1e-9) {
            best = (area, -d.y.atan2(d.x));
        }
    }
    best.1
}

/// Extent `(w, h)` of the axis-aligned box of `hull` (or any points) turned by `angle`.
pub fn extent(hull: &[DVec2], angle: f64) -> (f64, f64) {
    let (s, c) = angle.sin_cos();
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in hull {
        let q = DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y);
        lo = lo.min(q);
        hi = hi.max(q);
    }
    (hi.x - lo.x, hi.y - lo.y)
}

/// The longer side of the axis-aligned box of `points` turned by `angle`.
pub fn longer_side(points: &[DVec2], angle: f64) -> f64 {
    let (w, h) = extent(points, angle);
    w.max(h)
}

/// Steps of the sweep over a quarter turn in [`min_side_rotation`].
const SIDE_SWEEP: usize = 90;

/// The rotation angle (radians) that makes the longer side of the points' axis-aligned box as short
/// as it can be (the box that fits a square best), the smaller area breaking ties within 1e-9.
///
/// The longer side `max(w(θ), h(θ))` has its minima either where a hull edge is on a side (as for
/// the minimum-area box) or where `w = h`; the candidates are the hull edges' angles and a sweep
/// of a quarter turn in [`SIDE_SWEEP`] steps, the best refined by golden-section search within one
/// step. Cost: O(h·(h + SIDE_SWEEP)) for h hull vertices.
pub fn min_side_rotation(points: &[DVec2]) -> f64 {
    let hull = convex_hull(points);
    if hull.len() < 3 {
        return min_area_rotation(points);
    }
    let score = |a: f64| {
        let (w, h) = extent(&hull, a);
        (w.max(h), w * h)
    };
    let better = |x: (f64, f64), y: (f64, f64)| {
        x.0 < y.0 * (1.0 - 1e-9) || (x.0 <= y.0 * (1.0 + 1e-9) && x.1 < y.1 * (1.0 - 1e-9))
    };
    let mut best_angle = min_area_rotation(points);
    let mut best = score(best_angle);
    let step = std::f64::consts::FRAC_PI_2 / SIDE_SWEEP as f64;
    let edges = (0..hull.len()).map(|i| {
        let e = hull[(i + 1) % hull.len()] - hull[i];
        -e.y.atan2(e.x)
    });
    for a in edges.chain((0..SIDE_SWEEP).map(|k| k as f64 * step)) {
        let s = score(a);
        if better(s, best) {
            best = s;
            best_angle = a;
        }
    }
    // Golden-section search on the longer side around the best candidate.
    let (mut lo, mut hi) = (best_angle - step, best_angle + step);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..40 {
        let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if score(m1).0 <= score(m2).0 {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let refined = 0.5 * (lo + hi);
    if better(score(refined), best) {
        best_angle = refined;
    }
    best_angle
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotated_rectangle_is_straightened() {
        let a = 0.3f64;
        let (c, s) = (a.cos(), a.sin());
        let rect = [DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0), DVec2::new(4.0, 1.0), DVec2::new(0.0, 1.0)];
        let pts: Vec<DVec2> = rect.iter().map(|p| DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y)).collect();
        let r = min_area_rotation(&pts);
        let (c2, s2) = (r.cos(), r.sin());
        let back: Vec<DVec2> =
            pts.iter().map(|p| DVec2::new(c2 * p.x - s2 * p.y, s2 * p.x + c2 * p.y)).collect();
        let lo = back.iter().fold(DVec2::splat(f64::INFINITY), |m, p| m.min(*p));
        let hi = back.iter().fold(DVec2::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
        assert!(((hi - lo).x * (hi - lo).y - 4.0).abs() < 1e-9, "{:?}", hi - lo);
    }

    #[test]
    fn longer_side_is_minimised_not_the_area() {
        // A thin 10 × 1 diagonal bar: its minimum-area box is 10 × 1 (longer side 10); turned 45°
        // from that, its box is about 7.8 × 7.8, which fits a square better.
        let bar = [DVec2::new(0.0, 0.0), DVec2::new(10.0, 0.0), DVec2::new(10.0, 1.0), DVec2::new(0.0, 1.0)];
        let (w, h) = extent(&convex_hull(&bar), min_side_rotation(&bar));
        let want = 11.0 / 2f64.sqrt();
        assert!(w.max(h) < want + 1e-6 && w.max(h) < 10.0, "{w} x {h}");
        // A square is left with its sides on the axes.
        let sq = [DVec2::new(0.0, 0.0), DVec2::new(2.0, 0.0), DVec2::new(2.0, 2.0), DVec2::new(0.0, 2.0)];
        let (w, h) = extent(&convex_hull(&sq), min_side_rotation(&sq));
        assert!((w - 2.0).abs() < 1e-9 && (h - 2.0).abs() < 1e-9, "{w} x {h}");
    }
}
