//! AO benchmark (not a test): kiln's bake time and error against a converged kiln bake, per sample
//! count (fixed sampling) and per noise threshold (adaptive sampling), beside Blender Cycles'
//! errors (measured here from its reference bakes) and times (from the reference README); ray
//! throughput beside the obvhs/Embree figures; optionally the rays of one bake dumped for
//! `benches/ao_embree.py`, which times Embree on exactly those rays.
//!
//! ```sh
//! cargo run --release -p kiln-bake --example ao_bench -- [--resolution 512] [--samples 16,64,256,1024]
//!     [--adaptive 0.002] [--adaptive-max 64,256,1024] [--converged 4096] [--cases spot,monkey]
//!     [--json target/ao-bench/ao.json] [--svg benches/ao.svg] [--dump-rays target/ao-bench/rays]
//!     [--rays-only]
//! ```
//! `--rays-only` skips the bakes and only dumps the rays (with `--dump-rays`): seconds, not the
//! minutes a converged bake takes.
//! Converged bakes (fixed sampling, never adaptive) are cached in `target/ao-bench/` (delete to
//! recompute). Times are wall clock and process CPU seconds (`/proc/self/stat`), so figures from
//! a loaded machine can be read per CPU-second. At resolutions other than 512² Cycles' errors are
//! its 512² ones (a texel's noise does not depend on the map size) and its times the README's
//! measured 1024² 256-spp time, scaled with samples.

use kiln_bake::ao::{bake_ao_map, texel_rays, AoMap, AoSettings};
use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::{read_image, write_image, BitDepth};
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::raster::Rasterizer;
use kiln_bake::ray::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[path = "support/cpu_time.rs"]
mod cpu_time;
use cpu_time::{process_cpu_seconds, thread_cpu_seconds};

struct Case {
    name: &'static str,
    mesh: &'static str,
    distance: f32,
    /// Cycles' idle-machine 256-spp bake seconds at 512² (reference README, median of 3).
    cycles_idle_256: f64,
    /// The same at 1024² (reference README, "Higher resolutions", median of 2).
    cycles_idle_256_1k: f64,
}

impl Case {
    /// Cycles' idle 256-spp seconds at `res`² (measured at 512² and 1024², else ∝ texels).
    fn cycles_seconds_256(&self, res: u32) -> f64 {
        match res {
            512 => self.cycles_idle_256,
            1024 => self.cycles_idle_256_1k,
            _ => self.cycles_idle_256 * (res as f64 / 512.0).powi(2),
        }
    }
}

const CASES: [Case; 2] = [
    Case {
        name: "spot",
        mesh: "ao/spot.glb",
        distance: 0.6,
        cycles_idle_256: 10.155,
        cycles_idle_256_1k: 40.76,
    },
    Case {
        name: "monkey",
        mesh: "pairs/monkey_low.glb",
        distance: 1.0,
        cycles_idle_256: 8.723,
        cycles_idle_256_1k: 33.62,
    },
];

fn rmse(a: &[f32], b: &[f32], mask: &[bool]) -> f64 {
    let (mut se, mut n) = (0.0f64, 0usize);
    for i in 0..mask.len() {
        if mask[i] {
            let d = a[i] as f64 - b[i] as f64;
            se += d * d;
            n += 1;
        }
    }
    (se / n.max(1) as f64).sqrt()
}

fn gray(img: &Image) -> Vec<f32> {
    img.data.iter().step_by(img.channels as usize).copied().collect()
}

/// One case on the chart.
struct ChartCase<'a> {
    name: &'a str,
    /// kiln fixed sampling, (seconds, RMSE).
    fixed: Vec<(f64, f64)>,
    /// kiln adaptive sampling, (seconds, RMSE).
    adaptive: Vec<(f64, f64)>,
    /// Cycles, (seconds, RMSE).
    cycles: Vec<(f64, f64)>,
}

struct Run {
    samples: u32,
    /// Adaptive sampling's noise threshold (0: fixed sampling).
    threshold: f32,
    texels: u64,
    wall: f64,
    cpu: f64,
    bake_seconds: f64,
    rays: u64,
    rmse: f64,
    rmse_vs_cycles_top: Option<f64>,
}

fn bake(mesh: &kiln_bake::Mesh, res: u32, samples: u32, threshold: f32, distance: f32) -> (AoMap, f64, f64) {
    let settings = AoSettings {
        samples,
        max_distance: Some(distance),
        dilate: 8,
        noise_threshold: threshold,
        terminator_offset: kiln_bake::ao::DEFAULT_TERMINATOR_OFFSET,
    };
    let (c0, t0) = (process_cpu_seconds(), Instant::now());
    let ao = bake_ao_map(mesh, &[], res, res, &settings, &|_| {}).expect("bake");
    (ao, t0.elapsed().as_secs_f64(), process_cpu_seconds() - c0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let opt = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let res: u32 = opt("--resolution").map(|v| v.parse().expect("--resolution")).unwrap_or(512);
    let counts: Vec<u32> = opt("--samples")
        .unwrap_or_else(|| "16,64,256,1024".into())
        .split(',')
        .map(|v| v.parse().expect("--samples"))
        .collect();
    let thresholds: Vec<f32> = opt("--adaptive")
        .map(|v| v.split(',').map(|t| t.parse().expect("--adaptive")).collect())
        .unwrap_or_default();
    let adaptive_max: Vec<u32> = opt("--adaptive-max")
        .map(|v| v.split(',').map(|s| s.parse().expect("--adaptive-max")).collect())
        .unwrap_or_else(|| vec![counts.iter().copied().max().unwrap_or(1024)]);
    let converged: u32 = opt("--converged").map(|v| v.parse().expect("--converged")).unwrap_or(4096);
    let cases: Vec<String> =
        opt("--cases").unwrap_or_else(|| "spot,monkey".into()).split(',').map(String::from).collect();
    let reference = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference/blender");
    if !reference.join("ao").is_dir() {
        eprintln!("ao_bench: {} is absent", reference.display());
        std::process::exit(2);
    }
    let cache = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/ao-bench");
    std::fs::create_dir_all(&cache).expect("cache dir");
    let mut json_cases = Vec::new();
    let mut chart = Vec::new();
    println!("kiln AO benchmark, {res}x{res}, kernels: {}", kiln_bake::simd::level());
    let rays_only = args.iter().any(|a| a == "--rays-only");
    for case in CASES.iter().filter(|c| cases.iter().any(|n| n == c.name)) {
        let mesh = read_mesh(&reference.join(case.mesh)).expect("mesh");
        if rays_only {
            match opt("--dump-rays") {
                Some(dir) => dump_rays(&mesh, res, case, Path::new(&dir)),
                None => eprintln!("ao_bench: --rays-only needs --dump-rays DIR"),
            }
            continue;
        }
        let mask_path = if res == 512 {
            reference.join(format!("ao/{}_mask_raster.png", case.name))
        } else {
            reference.join(format!("ao_{}k/{}_mask_raster.png", res / 1024, case.name))
        };
        let mask: Option<Vec<bool>> = read_image(&mask_path, ColorSpace::Linear)
            .ok()
            .filter(|(m, _)| m.width == res)
            .map(|(m, _)| gray(&m).iter().map(|&v| v > 0.5).collect());
        let conv_path: PathBuf = cache.join(format!("{}-{res}-{converged}spp.exr", case.name));
        let conv = match read_image(&conv_path, ColorSpace::Linear) {
            Ok((img, _)) => gray(&img),
            Err(_) => {
                eprintln!(
                    "{}: baking the converged {converged}-spp map (cached in {})",
                    case.name,
                    conv_path.display()
                );
                let (ao, wall, cpu) = bake(&mesh, res, converged, 0.0, case.distance);
                eprintln!("  {wall:.1} s wall, {cpu:.1} CPU s");
                write_image(&conv_path, &ao.image, BitDepth::Sixteen).expect("cache write");
                ao.image.data
            }
        };
        let cycles_top = (res == 512)
            .then(|| {
                read_image(&reference.join(format!("ao/{}_ao_4096spp.png", case.name)), ColorSpace::Linear)
                    .ok()
            })
            .flatten()
            .map(|(img, _)| gray(&img));
        // Cycles' map at this resolution (256 spp only at 1024²), to compare against kiln's converged one.
        let cycles_here = (res != 512)
            .then(|| {
                read_image(
                    &reference.join(format!("ao_{}k/{}_ao_256spp.png", res / 1024, case.name)),
                    ColorSpace::Linear,
                )
                .ok()
            })
            .flatten()
            .filter(|(img, _)| img.width == res)
            .map(|(img, _)| gray(&img));
        let mut runs = Vec::new();
        let adaptive_jobs = thresholds.iter().flat_map(|&t| adaptive_max.iter().map(move |&s| (s, t)));
        let jobs: Vec<(u32, f32)> = counts.iter().map(|&s| (s, 0.0)).chain(adaptive_jobs).collect();
        for (spp, threshold) in jobs {
            let (ao, wall, cpu) = bake(&mesh, res, spp, threshold, case.distance);
            let m: Vec<bool> = mask.clone().unwrap_or_else(|| ao.baked.clone());
            runs.push(Run {
                samples: spp,
                threshold,
                texels: ao.texels,
                wall,
                cpu,
                bake_seconds: ao.timings.bake_seconds(),
                rays: ao.rays,
                rmse: rmse(&ao.image.data, &conv, &m),
                rmse_vs_cycles_top: cycles_top.as_ref().map(|c| rmse(&ao.image.data, c, &m)),
            });
        }
        // Cycles' own convergence: its bakes against its 4096-spp bake, over its mask.
        let mut cycles = Vec::new();
        if let (Some(top), Some(m)) = (&cycles_top, &mask) {
            for spp in [16u32, 64, 256, 1024] {
                if let Ok((img, _)) = read_image(
                    &reference.join(format!("ao/{}_ao_{spp}spp.png", case.name)),
                    ColorSpace::Linear,
                ) {
                    cycles.push((spp, rmse(&gray(&img), top, m)));
                }
            }
        }
        let cycles_256_here = cycles_here.as_ref().zip(mask.as_ref()).map(|(c, m)| rmse(c, &conv, m));
        let cycles_256 = case.cycles_seconds_256(res);
        println!("\n{} ({} triangles, AO distance {}):", case.name, mesh.indices.len(), case.distance);
        println!("| sampling | rays / texel | kiln wall s | kiln CPU s | kiln CPU s / 2 | Mrays / CPU-s | RMSE vs kiln {converged} spp | RMSE vs Cycles 4096 spp | Cycles RMSE vs its 4096 spp (512²) | Cycles s (idle) |");
        println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &runs {
            let (mode, cyc, cyc_s) = if r.threshold == 0.0 {
                (
                    format!("fixed {}", r.samples),
                    cycles
                        .iter()
                        .find(|c| c.0 == r.samples)
                        .map(|c| format!("{:.4}", c.1))
                        .unwrap_or("-".into()),
                    format!(
                        "{}{:.2}",
                        if r.samples == 256 { "" } else { "≈ " },
                        cycles_256 * r.samples as f64 / 256.0
                    ),
                )
            } else {
                (format!("adaptive {} (max {})", r.threshold, r.samples), "-".into(), "-".into())
            };
            println!(
                "| {mode} | {:.1} | {:.2} | {:.2} | {:.2} | {:.2} | {:.4} | {} | {cyc} | {cyc_s} |",
                r.rays as f64 / r.texels.max(1) as f64,
                r.wall,
                r.cpu,
                r.cpu / 2.0,
                r.rays as f64 / r.cpu.max(1e-9) / 1e6,
                r.rmse,
                r.rmse_vs_cycles_top.map(|v| format!("{v:.4}")).unwrap_or("-".into()),
            );
        }
        if let Some(e) = cycles_256_here {
            println!("Cycles' {res}² 256-spp map vs kiln's converged map: RMSE {e:.4} (noise plus definition differences)");
        }
        let fixed: Vec<&Run> = runs.iter().filter(|r| r.threshold == 0.0).collect();
        let adaptive: Vec<&Run> = runs.iter().filter(|r| r.threshold > 0.0).collect();
        // Equal-RMSE comparison with Cycles at 256 spp: its error (512²) and idle time at this size.
        let mut equal = serde_json::Value::Null;
        if let Some(&(_, target)) = cycles.iter().find(|c| c.0 == 256) {
            let at_fixed = interpolate_cost(&fixed, target);
            let at_adaptive = interpolate_cost(&adaptive, target);
            for (name, at) in [("fixed", at_fixed), ("adaptive", at_adaptive)] {
                if let Some(cpu_at) = at {
                    println!(
                        "equal RMSE {target:.4} (Cycles 256 spp), kiln {name}: {:.2} CPU s = {:.2} s on 2 idle cores, Cycles {:.2} s idle -> ratio {:.3}",
                        cpu_at,
                        cpu_at / 2.0,
                        cycles_256,
                        cpu_at / 2.0 / cycles_256
                    );
                }
            }
            let rays_fixed = interpolate_rays(&fixed, target);
            let rays_adaptive = interpolate_rays(&adaptive, target);
            if let (Some(f), Some(a)) = (rays_fixed, rays_adaptive) {
                println!("  rays per texel at that RMSE: fixed {f:.1}, adaptive {a:.1} ({:.3}x)", a / f);
            }
            equal = serde_json::json!({
                "target_rmse": target, "cycles_seconds": cycles_256,
                "fixed_cpu_seconds": at_fixed, "adaptive_cpu_seconds": at_adaptive,
                "fixed_rays_per_texel": rays_fixed, "adaptive_rays_per_texel": rays_adaptive,
            });
        }
        let idle_points = |rs: &[&Run]| rs.iter().map(|r| (r.cpu / 2.0, r.rmse)).collect::<Vec<_>>();
        chart.push(ChartCase {
            name: case.name,
            fixed: idle_points(&fixed),
            adaptive: idle_points(&adaptive),
            cycles: cycles.iter().map(|&(spp, e)| (cycles_256 * spp as f64 / 256.0, e)).collect(),
        });
        json_cases.push(serde_json::json!({
            "case": case.name, "resolution": res, "converged_samples": converged, "triangles": mesh.indices.len(),
            "runs": runs.iter().map(|r| serde_json::json!({
                "samples": r.samples, "noise_threshold": r.threshold, "texels": r.texels,
                "mean_rays_per_texel": r.rays as f64 / r.texels.max(1) as f64,
                "wall_seconds": r.wall, "cpu_seconds": r.cpu, "bake_seconds": r.bake_seconds,
                "rays": r.rays, "rmse_vs_converged": r.rmse, "rmse_vs_cycles_4096": r.rmse_vs_cycles_top,
            })).collect::<Vec<_>>(),
            "cycles_rmse_vs_its_4096": cycles.iter().map(|c| serde_json::json!({"samples": c.0, "rmse": c.1})).collect::<Vec<_>>(),
            "cycles_idle_256spp_seconds": cycles_256,
            "cycles_256spp_rmse_vs_kiln_converged": cycles_256_here,
            "equal_rmse": equal,
            "load_average": std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim(),
        }));
        if let Some(dir) = opt("--dump-rays") {
            dump_rays(&mesh, res, case, Path::new(&dir));
        }
    }
    if let Some(path) = opt("--json") {
        let text = serde_json::to_string_pretty(&serde_json::json!({ "cases": json_cases })).unwrap();
        kiln_bake::io::write_atomic(Path::new(&path), text.as_bytes()).expect("json");
    }
    if let Some(path) = opt("--svg") {
        kiln_bake::io::write_atomic(Path::new(&path), svg_chart(&chart, res).as_bytes()).expect("svg");
    }
}

/// CPU seconds at which kiln reaches RMSE `target`, by log-log interpolation between runs.
fn interpolate_cost(runs: &[&Run], target: f64) -> Option<f64> {
    interpolate(runs.iter().map(|r| (r.rmse, r.cpu)).collect(), target)
}

/// Mean rays per texel at which kiln reaches RMSE `target` (log-log interpolation).
fn interpolate_rays(runs: &[&Run], target: f64) -> Option<f64> {
    interpolate(runs.iter().map(|r| (r.rmse, r.rays as f64 / r.texels.max(1) as f64)).collect(), target)
}

/// The cost at error `target` on the (error, cost) curve `pts`, log-log interpolated.
fn interpolate(mut pts: Vec<(f64, f64)>, target: f64) -> Option<f64> {
    pts.sort_by(|a, b| b.0.total_cmp(&a.0));
    pts.windows(2).find(|w| w[0].0 >= target && w[1].0 <= target).map(|w| {
        let (e0, c0, e1, c1) = (w[0].0.ln(), w[0].1.ln(), w[1].0.ln(), w[1].1.ln());
        let f = if e1 == e0 { 0.0 } else { (target.ln() - e0) / (e1 - e0) };
        (c0 + f * (c1 - c0)).exp()
    })
}

/// Writes every 16th texel's 256-spp rays of `case` (f32 ox oy oz dx dy dz tmax), the scene's
/// triangles (f32 ×9) and kiln's hit flags, and times kiln on them on one thread.
fn dump_rays(mesh: &kiln_bake::Mesh, res: u32, case: &Case, dir: &Path) {
    std::fs::create_dir_all(dir).expect("dump dir");
    let scene = Scene::new(&[mesh]);
    let raster = Rasterizer::new(mesh, res, res, 1).expect("raster");
    let texels = raster.rasterize_all();
    let mut rays = Vec::new();
    for s in texels.iter().step_by(16) {
        for (o, d) in texel_rays(&scene, s, res, 256) {
            rays.push((o, d, case.distance));
        }
    }
    let mut best = f64::INFINITY;
    let mut hits = Vec::new();
    for _ in 0..3 {
        let c0 = thread_cpu_seconds();
        hits = scene.occluded_batch(&rays, u32::MAX);
        best = best.min(thread_cpu_seconds() - c0);
    }
    let occluded = hits.iter().filter(|&&h| h).count();
    println!(
        "{}: {} rays dumped; kiln any-hit on 1 thread: {:.2} Mrays/CPU-s (best of 3), {:.1}% occluded",
        case.name,
        rays.len(),
        rays.len() as f64 / best / 1e6,
        100.0 * occluded as f64 / rays.len() as f64
    );
    let mut r = Vec::with_capacity(rays.len() * 28);
    for (o, d, t) in &rays {
        for v in [o.x, o.y, o.z, d.x, d.y, d.z, *t] {
            r.extend_from_slice(&v.to_le_bytes());
        }
    }
    let mut tri = Vec::new();
    for t in 0..mesh.indices.len() {
        for p in mesh.triangle(t) {
            for v in [p.x, p.y, p.z] {
                tri.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    let h: Vec<u8> = hits.iter().map(|&b| b as u8).collect();
    std::fs::write(dir.join(format!("{}.rays", case.name)), r).expect("rays");
    std::fs::write(dir.join(format!("{}.tris", case.name)), tri).expect("tris");
    std::fs::write(dir.join(format!("{}.hits", case.name)), h).expect("hits");
    std::fs::write(
        dir.join(format!("{}.kiln_mrays", case.name)),
        format!("{}\n", rays.len() as f64 / best / 1e6),
    )
    .expect("figure");
}

/// A log-log chart of RMSE against idle-equivalent seconds (CPU s / 2): kiln's fixed-sampling
/// (solid) and adaptive (dashed) lines, Cycles' points (its errors at 16..1024 spp, its times
/// from the idle 256-spp time ∝ samples).
fn svg_chart(cases: &[ChartCase], res: u32) -> String {
    let (w, h, m) = (640.0, 420.0, 60.0);
    let (x0, x1, y0, y1) = (0.01f64.log10(), 1000f64.log10(), 0.0005f64.log10(), 0.1f64.log10());
    let px = |s: f64| m + (s.max(1e-3).log10() - x0) / (x1 - x0) * (w - 2.0 * m);
    let py = |e: f64| h - m - (e.max(1e-5).log10() - y0) / (y1 - y0) * (h - 2.0 * m);
    let mut s = format!("<svg xmlns='http://www.w3.org/2000/svg' width='{w}' height='{h}' font-family='sans-serif' font-size='11'>\n<rect width='100%' height='100%' fill='white'/>\n");
    s += &format!("<text x='{}' y='20' text-anchor='middle' font-size='13'>AO {res}²: RMSE vs converged against bake time (log-log)</text>\n", w / 2.0);
    for dec in -2..=3 {
        let x = px(10f64.powi(dec));
        s += &format!("<line x1='{x}' y1='{}' x2='{x}' y2='{}' stroke='#ddd'/><text x='{x}' y='{}' text-anchor='middle'>{}</text>\n", m, h - m, h - m + 15.0, 10f64.powi(dec));
    }
    for e in [0.001, 0.003, 0.01, 0.03, 0.1] {
        let y = py(e);
        s += &format!("<line x1='{m}' y1='{y}' x2='{}' y2='{y}' stroke='#ddd'/><text x='{}' y='{}' text-anchor='end'>{e}</text>\n", w - m, m - 5.0, y + 4.0);
    }
    s += &format!(
        "<text x='{}' y='{}' text-anchor='middle'>seconds on 2 idle cores (kiln: CPU s / 2)</text>\n",
        w / 2.0,
        h - 15.0
    );
    let colours = ["#1f77b4", "#d62728"];
    for (k, case) in cases.iter().enumerate() {
        let c = colours[k % 2];
        for (pts, dash) in [(&case.fixed, ""), (&case.adaptive, " stroke-dasharray='6,4'")] {
            let line: Vec<String> = pts.iter().map(|&(t, e)| format!("{:.1},{:.1}", px(t), py(e))).collect();
            s += &format!(
                "<polyline points='{}' fill='none' stroke='{c}' stroke-width='2'{dash}/>\n",
                line.join(" ")
            );
            for &(t, e) in pts.iter() {
                s += &format!("<circle cx='{:.1}' cy='{:.1}' r='3' fill='{c}'/>\n", px(t), py(e));
            }
        }
        for &(t, e) in &case.cycles {
            s += &format!(
                "<rect x='{:.1}' y='{:.1}' width='6' height='6' fill='none' stroke='{c}'/>\n",
                px(t) - 3.0,
                py(e) - 3.0
            );
        }
        s += &format!("<text x='{}' y='{}' fill='{c}'>{}: kiln fixed (solid), kiln adaptive (dashed), Cycles (squares, time ∝ samples)</text>\n", m + 10.0, m + 15.0 + 15.0 * k as f64, case.name);
    }
    s + "</svg>\n"
}
