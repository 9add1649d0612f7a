//! Ray-kernel benchmark (not a test): kiln's any-hit and closest-hit throughput and BVH build time
//! on dumped rays, driven by `benches/ao_embree.py`, which interleaves it with Embree on the same
//! rays.
//!
//! ```sh
//! # time one query on one thread (DIR/CASE.rays, DIR/CASE.tris as written by ao_bench --dump-rays)
//! cargo run --release -p kiln-bake --example ray_bench -- time DIR CASE any|closest [sah|fast]
//! # write bake-like ray sets for any mesh: DIR/NAME_ao.rays (AO: origin 1e-4·diag off a random
//! # surface point, cosine-weighted about the face normal, tmax 0.1·diag) and DIR/NAME_nbake.rays
//! # (cage: 0.01·diag out along the vertex normal, straight back in, tmax 0.02·diag)
//! cargo run --release -p kiln-bake --example ray_bench -- gen MESH DIR NAME [RAYS]
//! ```
//! The optional last word of `time` picks the BVH builder (`kiln_bake::ray::BuildQuality`;
//! default `sah`). `time` prints one JSON line: Mrays per CPU-second of the tracing thread, the build time (ms of
//! CPU time summed over all threads, median of 3, which the kernel accounts in scheduler ticks:
//! ±4 ms; and the least wall time of the 3; the build forks over rayon's threads, so run with
//! `RAYON_NUM_THREADS=1` to time it on one core) and the fraction of rays that hit; it writes kiln's answers to
//! DIR/CASE.<query>.kiln (any: one byte per ray; closest: i32 triangle id, -1 for a miss).

use glam::Vec3;
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::ray::{BuildQuality, Scene};
use kiln_bake::Mesh;
use std::path::Path;
use std::time::Instant;

#[path = "support/cpu_time.rs"]
mod cpu_time;
use cpu_time::{thread_cpu_seconds, threads_cpu_seconds};

fn floats(path: &Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

fn write_floats(path: &Path, v: &[f32]) {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("time") if args.len() == 4 || args.len() == 5 => {
            let quality = match args.get(4).map(String::as_str) {
                None | Some("sah") => BuildQuality::Sah,
                Some("fast") => BuildQuality::Fast,
                Some(q) => panic!("unknown build quality {q} (sah or fast)"),
            };
            time(Path::new(&args[1]), &args[2], &args[3], quality)
        }
        Some("gen") if args.len() >= 4 => {
            let n = args.get(4).map(|v| v.parse().expect("RAYS")).unwrap_or(2_000_000);
            generate(Path::new(&args[1]), Path::new(&args[2]), &args[3], n)
        }
        _ => {
            eprintln!(
                "usage: ray_bench time DIR CASE any|closest [sah|fast] | ray_bench gen MESH DIR NAME [RAYS]"
            );
            std::process::exit(2);
        }
    }
}

fn time(dir: &Path, case: &str, query: &str, quality: BuildQuality) {
    let t = floats(&dir.join(format!("{case}.tris")));
    let positions: Vec<Vec3> = t.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
    let indices = (0..positions.len() as u32 / 3).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
    let mesh = Mesh { positions, normals: None, uvs: None, tangents: None, indices, ranges: vec![] };
    let (mut builds, mut walls) = (Vec::new(), Vec::new());
    let mut scene = None;
    for _ in 0..3 {
        let (c0, t0) = (threads_cpu_seconds(), Instant::now());
        scene = Some(Scene::with_quality(&[&mesh], quality));
        walls.push(t0.elapsed().as_secs_f64() * 1e3);
        builds.push((threads_cpu_seconds() - c0) * 1e3);
    }
    builds.sort_by(f64::total_cmp);
    walls.sort_by(f64::total_cmp);
    let scene = scene.expect("scene");
    let r = floats(&dir.join(format!("{case}.rays")));
    let rays: Vec<(Vec3, Vec3, f32)> =
        r.chunks_exact(7).map(|c| (Vec3::new(c[0], c[1], c[2]), Vec3::new(c[3], c[4], c[5]), c[6])).collect();
    let (seconds, hits) = match query {
        "any" => {
            let c0 = thread_cpu_seconds();
            let h = scene.occluded_batch(&rays, u32::MAX);
            let s = thread_cpu_seconds() - c0;
            let n = h.iter().filter(|&&x| x).count();
            std::fs::write(
                dir.join(format!("{case}.any.kiln")),
                h.iter().map(|&b| b as u8).collect::<Vec<u8>>(),
            )
            .expect("write");
            (s, n)
        }
        "closest" => {
            let c0 = thread_cpu_seconds();
            let h = scene.closest_hit_batch(&rays, u32::MAX);
            let s = thread_cpu_seconds() - c0;
            let n = h.iter().filter(|x| x.is_some()).count();
            let ids: Vec<u8> =
                h.iter().flat_map(|x| x.map(|h| h.triangle as i32).unwrap_or(-1).to_le_bytes()).collect();
            std::fs::write(dir.join(format!("{case}.closest.kiln")), ids).expect("write");
            (s, n)
        }
        _ => panic!("query must be any or closest"),
    };
    println!(
        "{{\"case\": \"{case}\", \"query\": \"{query}\", \"rays\": {}, \"mrays\": {:.4}, \"build_ms\": {:.3}, \"build_wall_ms_min\": {:.3}, \"hit_fraction\": {:.6}, \"wide_kernel\": {}}}",
        rays.len(),
        rays.len() as f64 / seconds.max(1e-9) / 1e6,
        builds[1],
        walls[0],
        hits as f64 / rays.len().max(1) as f64,
        kiln_bake::simd::x86_64_v3().is_some()
    );
}

/// A small deterministic generator (splitmix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn generate(mesh_path: &Path, dir: &Path, name: &str, n: usize) {
    let mesh = read_mesh(mesh_path).expect("mesh");
    std::fs::create_dir_all(dir).expect("dir");
    let tris: Vec<[Vec3; 3]> = (0..mesh.indices.len()).map(|t| mesh.triangle(t)).collect();
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for t in &tris {
        for p in t {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let diag = (hi - lo).length();
    // Area-weighted vertex normals.
    let mut vn = vec![Vec3::ZERO; mesh.positions.len()];
    for (t, idx) in tris.iter().zip(&mesh.indices) {
        let c = (t[1] - t[0]).cross(t[2] - t[0]);
        for &i in idx {
            vn[i as usize] += c;
        }
    }
    // Area-weighted triangle picking by a cumulative table.
    let mut cum = Vec::with_capacity(tris.len());
    let mut total = 0.0f64;
    for t in &tris {
        total += (t[1] - t[0]).cross(t[2] - t[0]).length() as f64;
        cum.push(total);
    }
    let mut rng = Rng(20240611);
    let (mut ao, mut nb) = (Vec::with_capacity(n * 7), Vec::with_capacity(n * 7));
    while ao.len() < n * 7 {
        let x = rng.next() as f64 * total;
        let k = cum.partition_point(|&c| c < x).min(tris.len() - 1);
        let t = tris[k];
        let ng = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
        if ng == Vec3::ZERO {
            continue;
        }
        let (mut a, mut b) = (rng.next(), rng.next());
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let p = t[0] + (t[1] - t[0]) * a + (t[2] - t[0]) * b;
        let (u1, u2) = (rng.next(), rng.next());
        let (r, phi) = (u1.sqrt(), std::f32::consts::TAU * u2);
        let local = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt());
        let (tx, ty) = ng.any_orthonormal_pair();
        let d = (tx * local.x + ty * local.y + ng * local.z).normalize();
        let o = p + ng * (1e-4 * diag);
        ao.extend([o.x, o.y, o.z, d.x, d.y, d.z, 0.1 * diag]);
        let idx = mesh.indices[k];
        let nv = (vn[idx[0] as usize] * (1.0 - a - b) + vn[idx[1] as usize] * a + vn[idx[2] as usize] * b)
            .normalize_or(ng);
        let o = p + nv * (0.01 * diag);
        nb.extend([o.x, o.y, o.z, -nv.x, -nv.y, -nv.z, 0.02 * diag]);
    }
    let flat: Vec<f32> = tris.iter().flat_map(|t| t.iter().flat_map(|p| [p.x, p.y, p.z])).collect();
    for set in ["ao", "nbake"] {
        write_floats(&dir.join(format!("{name}_{set}.tris")), &flat);
    }
    write_floats(&dir.join(format!("{name}_ao.rays")), &ao);
    write_floats(&dir.join(format!("{name}_nbake.rays")), &nb);
    println!("{name}: {} triangles, diagonal {diag}, {n} rays per set", tris.len());
}
