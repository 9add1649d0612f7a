//! A chart as a small stand-alone mesh, and splitting a chart in two.
//!
//! A chart's vertices are the classes of its face corners joined across the chart's *internal*
//! edges (manifold edges between two of its faces), so a non-manifold vertex touched by two fans of
//! one chart becomes two chart vertices and the chart's topology is exactly what flattening sees.
//! Splitting grows two regions by breadth-first search from two mutually distant faces (the ends
//! of a double sweep), which keeps both halves connected. Cost: O(F) per build or split.

use crate::topology::{Topology, NONE};
use glam::DVec3;
use std::collections::{HashMap, VecDeque};

/// One chart: its faces (global ids) and its local mesh.
pub struct ChartMesh {
    /// Global face ids.
    pub faces: Vec<u32>,
    /// Local vertex ids per face corner (same corner order as the input face).
    pub tris: Vec<[u32; 3]>,
    /// Local vertex positions.
    pub positions: Vec<DVec3>,
    /// Neighbour (local face index) across edge k, or `NONE`.
    pub adjacent: Vec<[u32; 3]>,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

impl ChartMesh {
    /// Builds the local mesh of the chart made of `faces` (global ids, none degenerate).
    pub fn build(topo: &Topology, faces: Vec<u32>) -> ChartMesh {
        let local: HashMap<u32, u32> = faces.iter().enumerate().map(|(i, &f)| (f, i as u32)).collect();
        let n = faces.len();
        let mut parent: Vec<u32> = (0..(n * 3) as u32).collect();
        let mut adjacent = vec![[NONE; 3]; n];
        for (i, &f) in faces.iter().enumerate() {
            let gf = topo.faces[f as usize];
            for k in 0..3 {
                let a = topo.adjacent[f as usize][k];
                let Some(&j) = (a != NONE).then(|| local.get(&a)).flatten() else { continue };
                adjacent[i][k] = j;
                let ga = topo.faces[a as usize];
                for (corner, v) in [(k, gf[k]), ((k + 1) % 3, gf[(k + 1) % 3])] {
                    let other =
                        (0..3).find(|&m| ga[m] == v).expect("adjacent faces share the edge's vertices");
                    let (x, y) =
                        (find(&mut parent, (i * 3 + corner) as u32), find(&mut parent, j * 3 + other as u32));
                    if x != y {
                        parent[x.max(y) as usize] = x.min(y);
                    }
                }
            }
        }
        let mut id = vec![NONE; n * 3];
        let mut positions = Vec::new();
        let mut tris = vec![[0u32; 3]; n];
        for i in 0..n {
            for k in 0..3 {
                let r = find(&mut parent, (i * 3 + k) as u32) as usize;
                if id[r] == NONE {
                    id[r] = positions.len() as u32;
                    positions.push(topo.positions[topo.faces[faces[i] as usize][k] as usize]);
                }
                tris[i][k] = id[r];
            }
        }
        ChartMesh { faces, tris, positions, adjacent }
    }

    /// Whether the chart is a topological disk: connected through its internal edges, with Euler
    /// characteristic V − E + F = 1 (one boundary loop, no handles). Charts with holes, handles
    /// or several pieces are not, and LSCM's free boundary is only well-posed on a disk.
    pub fn is_disk(&self) -> bool {
        let f = self.faces.len();
        let boundary: usize = self.adjacent.iter().flatten().filter(|&&a| a == NONE).count();
        // Every internal edge is counted from both of its faces, every boundary edge once.
        let edges = (3 * f + boundary) / 2;
        if self.positions.len() + f != edges + 1 {
            return false;
        }
        let mut seen = vec![false; f];
        let mut stack = vec![0usize];
        seen[0] = true;
        let mut reached = 1;
        while let Some(i) = stack.pop() {
            for &a in &self.adjacent[i] {
                if a != NONE && !seen[a as usize] {
                    seen[a as usize] = true;
                    reached += 1;
                    stack.push(a as usize);
                }
            }
        }
        reached == f
    }

    /// Splits the chart's faces into two connected halves (the chart must have ≥ 2 faces).
    pub fn split(&self) -> (Vec<u32>, Vec<u32>) {
        let n = self.faces.len();
        let bfs = |starts: &[usize], owner: &mut Vec<u32>| -> usize {
            let mut queue: VecDeque<usize> = VecDeque::new();
            for (o, &s) in starts.iter().enumerate() {
                owner[s] = o as u32;
                queue.push_back(s);
            }
            let mut last = starts[0];
            while let Some(f) = queue.pop_front() {
                last = f;
                for &a in &self.adjacent[f] {
                    if a != NONE && owner[a as usize] == NONE {
                        owner[a as usize] = owner[f];
                        queue.push_back(a as usize);
                    }
                }
            }
            last
        };
        let mut owner = vec![NONE; n];
        let a = bfs(&[0], &mut owner);
        owner.fill(NONE);
        let b = bfs(&[a], &mut owner);
        owner.fill(NONE);
        let (a, b) = if a == b { (0, n - 1) } else { (a, b) };
        bfs(&[a, b], &mut owner);
        let (mut left, mut right) = (Vec::new(), Vec::new());
        for i in 0..n {
            // Faces the search did not reach (disconnected pieces) go to the smaller side.
            let side = if owner[i] == NONE { u32::from(left.len() > right.len()) } else { owner[i] };
            if side == 0 {
                left.push(self.faces[i]);
            } else {
                right.push(self.faces[i]);
            }
        }
        (left, right)
    }
}
