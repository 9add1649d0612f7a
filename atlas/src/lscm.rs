//! Least Squares Conformal Maps: the flattening of one chart.
//!
//! Minimises `Σ_t A_t·(|∂u/∂x − ∂v/∂y|² + |∂u/∂y + ∂v/∂x|²)` (the Cauchy–Riemann residual of the
//! piecewise-linear map over each triangle in its own isometric 2D frame) with two vertices pinned,
//! which fixes translation, rotation and scale; the map is orientation preserving, so front faces
//! stay counter-clockwise in (u, v) with v up. The normal equations are solved by Jacobi-PCG
//! ([`crate::sparse`]) started from the planar projection `x₀`, with a Tikhonov term `ε·|x − x₀|²`
//! (ε = 1e-9 × mean diagonal) so that vertices touched only by near-degenerate triangles stay put.
//! Units: the result is in input length units up to a global scale (the caller rescales).
//! Based on: Lévy, Petitjean, Ray, Maillot 2002, "Least Squares Conformal Maps for Automatic
//! Texture Atlas Generation". Cost: O(V) memory, O(V^1.5) time for mesh-like charts.

use crate::sparse::{conjugate_gradient, Csr};
use glam::{DVec2, DVec3};

/// Flattens the triangle mesh (`positions`, `tris`) starting from `initial`, pinning the two
/// vertices `pins` at their initial positions. Returns the new (u, v) per vertex.
pub fn lscm(positions: &[DVec3], tris: &[[u32; 3]], initial: &[DVec2], pins: [usize; 2]) -> Vec<DVec2> {
    let mut fixed = vec![false; positions.len()];
    fixed[pins[0]] = true;
    fixed[pins[1]] = true;
    lscm_fixed(positions, tris, initial, &fixed, None)
}

/// LSCM with every vertex marked in `fixed` held at its `initial` position (at least two, or the
/// map is defined only up to a similarity). Triangles with all three corners fixed drop out, so
/// relaxing a small region of a large chart costs in proportion to the region. `max_iterations`
/// caps the solver (a start close to the solution needs few; the result is validated anyway).
pub fn lscm_fixed(
    positions: &[DVec3],
    tris: &[[u32; 3]],
    initial: &[DVec2],
    fixed: &[bool],
    max_iterations: Option<usize>,
) -> Vec<DVec2> {
    let n = positions.len();
    // dof index: u_i = i, v_i = n + i; free dofs are renumbered, pinned ones carry values.
    let mut free = vec![u32::MAX; 2 * n];
    let mut nfree = 0u32;
    for i in 0..n {
        if !fixed[i] {
            free[i] = nfree;
            free[n + i] = nfree + 1;
            nfree += 2;
        }
    }
    let value = |d: usize| if d < n { initial[d].x } else { initial[d - n].y };
    let mut triplets: Vec<(u32, u32, f64)> = Vec::with_capacity(tris.len() * 36);
    let mut rhs = vec![0.0; nfree as usize];
    let add = |r: usize, c: usize, v: f64, triplets: &mut Vec<(u32, u32, f64)>, rhs: &mut [f64]| {
        let fr = free[r];
        if fr == u32::MAX {
            return;
        }
        let fc = free[c];
        if fc == u32::MAX {
            rhs[fr as usize] -= v * value(c);
        } else {
            triplets.push((fr, fc, v));
        }
    };
    for t in tris {
        if t.iter().all(|&v| fixed[v as usize]) {
            continue;
        }
        let p = [positions[t[0] as usize], positions[t[1] as usize], positions[t[2] as usize]];
        let e1 = p[1] - p[0];
        let e2 = p[2] - p[0];
        let l1 = e1.length();
        if !(l1 > 0.0) {
            continue;
        }
        let ex = e1 / l1;
        let x = [0.0, l1, e2.dot(ex)];
        let y = [0.0, 0.0, e2.cross(ex).length()];
        let twice_area = x[1] * y[2] - x[2] * y[1];
        if !(twice_area > 0.0) {
            continue;
        }
        let area = 0.5 * twice_area;
        let a: [f64; 3] = std::array::from_fn(|j| (y[(j + 1) % 3] - y[(j + 2) % 3]) / twice_area);
        let b: [f64; 3] = std::array::from_fn(|j| (x[(j + 2) % 3] - x[(j + 1) % 3]) / twice_area);
        for j in 0..3 {
            let vj = t[j] as usize;
            for k in 0..3 {
                let vk = t[k] as usize;
                let same = area * (a[j] * a[k] + b[j] * b[k]);
                let cross = area * (b[j] * a[k] - a[j] * b[k]);
                add(vj, vk, same, &mut triplets, &mut rhs);
                add(n + vj, n + vk, same, &mut triplets, &mut rhs);
                add(vj, n + vk, cross, &mut triplets, &mut rhs);
                add(n + vk, vj, cross, &mut triplets, &mut rhs);
            }
        }
    }
    let mut out = initial.to_vec();
    if nfree == 0 {
        return out;
    }
    let mut matrix_diag_sum = 0.0;
    let mut diag_count = 0usize;
    for &(r, c, v) in &triplets {
        if r == c {
            matrix_diag_sum += v;
            diag_count += 1;
        }
    }
    let eps = 1e-9 * (matrix_diag_sum / diag_count.max(1) as f64).max(1e-300);
    let mut x = vec![0.0; nfree as usize];
    for d in 0..2 * n {
        if free[d] != u32::MAX {
            let f = free[d];
            x[f as usize] = value(d);
            triplets.push((f, f, eps));
            rhs[f as usize] += eps * value(d);
        }
    }
    let a = Csr::from_triplets(nfree as usize, triplets);
    let max_iter = 200 + 20 * ((nfree / 2 + 2) as f64).sqrt() as usize;
    conjugate_gradient(&a, &rhs, &mut x, 1e-10, max_iterations.unwrap_or(max_iter).min(max_iter).min(20_000));
    for i in 0..n {
        if free[i] != u32::MAX {
            out[i] = DVec2::new(x[free[i] as usize], x[free[n + i] as usize]);
        }
    }
    out
}
