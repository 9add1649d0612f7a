//! Normal-map baking benchmark (not a test): every Blender reference pair at 1024² and 2048²
//! (and 512² with `--with-512`), 1/4/9 samples per texel; kiln's bake time (median of `--runs`,
//! file reading excluded, BVH build and tangents included, as Blender's operator time) beside
//! Blender's idle-machine bake time from `shared/reference/blender/retimed_idle.json`, and the
//! mean angular error of the map (16-bit) measured by the independent verifier. Blender's own
//! map, where the reference has one at that size, is verified the same way.
//!
//! ```sh
//! cargo run --release -p kiln-bake --example normal_bench -- [--runs 3] [--with-512] [--svg out.svg]
//!     [--only <pair>] [--res <size>] [--spp <n>] [--time-only] [--hash] [--hit-nearest]
//!     [--ignore-backfaces]
//! ```
//! `--hash` also prints a hash of each map's float bits, to check that a change keeps the output
//! identical; `--hit-nearest` and `--ignore-backfaces` bake with those settings instead of the
//! reference's (for such checks).
//! Prints a Markdown table (the BENCHMARKS.md section) and optionally writes an SVG chart of time
//! against mean angular error.

use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::read_image;
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::normal::{bake_normal_map, HitSelection, NormalBakeOptions, RayNormals};
use kiln_bake::normal_verify::{verify_normal_map, HighReference, VerifyOptions};
use std::path::{Path, PathBuf};

#[path = "support/cpu_time.rs"]
mod cpu_time;
use cpu_time::process_cpu_seconds;

struct Pair {
    case: &'static str,
    low: &'static str,
    high: &'static str,
    extrusion: f32,
    max_ray_distance: f32,
    ray_normals: RayNormals,
}

const PAIRS: &[Pair] = &[
    Pair {
        case: "bumpyplane",
        low: "bumpyplane_low",
        high: "bumpyplane_high",
        extrusion: 0.1,
        max_ray_distance: 0.2,
        ray_normals: RayNormals::Interpolated,
    },
    Pair {
        case: "monkey",
        low: "monkey_low",
        high: "monkey_high",
        extrusion: 0.05,
        max_ray_distance: 0.15,
        ray_normals: RayNormals::Interpolated,
    },
    Pair {
        case: "roundbox_smooth",
        low: "roundbox_low_smooth",
        high: "roundbox_high",
        extrusion: 0.05,
        max_ray_distance: 0.5,
        ray_normals: RayNormals::Interpolated,
    },
    Pair {
        case: "roundbox_hard",
        low: "roundbox_low_hard",
        high: "roundbox_high",
        extrusion: 0.05,
        max_ray_distance: 0.5,
        ray_normals: RayNormals::Interpolated,
    },
    Pair {
        case: "roundbox_hardedges",
        low: "roundbox_low_hardedges",
        high: "roundbox_high",
        extrusion: 0.05,
        max_ray_distance: 0.5,
        ray_normals: RayNormals::Averaged,
    },
];

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// FNV-1a over the map's f32 bits.
fn map_hash(img: &Image) -> u64 {
    img.data
        .iter()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, v| (h ^ v.to_bits() as u64).wrapping_mul(0x100_0000_01b3))
}

fn quantize16(img: &Image) -> Image {
    let mut out = img.clone();
    for v in &mut out.data {
        *v = (v.clamp(0.0, 1.0) * 65535.0).round() / 65535.0;
    }
    out
}

/// Blender's median 1-spp bake seconds for `case` at `res`, from the idle re-timing.
fn blender_seconds(json: &serde_json::Value, case: &str, res: u32) -> Option<f64> {
    let key = match res {
        512 => "normal_seconds",
        1024 => "normal_seconds_1024",
        2048 => "normal_seconds_2048",
        _ => return None,
    };
    let runs = json.get(key)?.get(case)?.get("1spp")?.as_array()?;
    let mut v: Vec<f64> = runs.iter().filter_map(|x| x.as_f64()).collect();
    (!v.is_empty()).then(|| median(&mut v))
}

fn blender_map(refdir: &Path, case: &str, res: u32) -> Option<Image> {
    let sub = match res {
        512 => "normal",
        1024 => "normal_1k",
        _ => return None,
    };
    let p = refdir.join(sub).join(format!("{case}_normal_1spp.png"));
    p.is_file().then(|| read_image(&p, ColorSpace::Linear).ok().map(|(i, _)| i)).flatten()
}

struct Row {
    case: &'static str,
    res: u32,
    spp: u32,
    seconds: f64,
    /// Process CPU seconds (user + system, all threads) of the bake.
    cpu_seconds: f64,
    blender: Option<f64>,
    error: f64,
    blender_error: Option<f64>,
    miss_percent: f64,
}

fn svg_chart(rows: &[Row]) -> String {
    let (w, h, m) = (720.0, 440.0, 60.0);
    let tmax = rows.iter().map(|r| r.seconds).fold(1e-3, f64::max) * 1.1;
    let emax = rows.iter().map(|r| r.error).fold(1e-3, f64::max) * 1.1;
    let x = |t: f64| m + (w - 2.0 * m) * t / tmax;
    let y = |e: f64| h - m - (h - 2.0 * m) * e / emax;
    let colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"];
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n\
         <line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"middle\">kiln bake time, s (1, 4, 9 spp along each line)</text>\n\
         <text x=\"15\" y=\"{}\" transform=\"rotate(-90 15 {})\" text-anchor=\"middle\">mean angular error vs high-poly normal, deg</text>\n\
         <text x=\"{m}\" y=\"{}\">0</text><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{tmax:.2}</text>\n\
         <text x=\"{}\" y=\"{m}\" text-anchor=\"end\">{emax:.3}</text>\n",
        h - m,
        w - m,
        h - m,
        h - m,
        w / 2.0,
        h - 20.0,
        h / 2.0,
        h / 2.0,
        h - m + 15.0,
        w - m,
        h - m + 15.0,
        m - 5.0,
    );
    let mut series: Vec<(&str, u32)> = rows.iter().map(|r| (r.case, r.res)).collect();
    series.dedup();
    for (k, (case, res)) in series.iter().enumerate() {
        let c = colours[k % colours.len()];
        let pts: Vec<String> = rows
            .iter()
            .filter(|r| r.case == *case && r.res == *res)
            .map(|r| format!("{:.1},{:.1}", x(r.seconds), y(r.error)))
            .collect();
        s += &format!(
            "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"2\" points=\"{}\"/>\n",
            pts.join(" ")
        );
        for p in &pts {
            let (px, py) = p.split_once(',').unwrap_or(("0", "0"));
            s += &format!("<circle cx=\"{px}\" cy=\"{py}\" r=\"3\" fill=\"{c}\"/>\n");
        }
        s += &format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{c}\">{case} {res}²</text>\n",
            w - m - 150.0,
            m + 16.0 * k as f64
        );
    }
    s + "</svg>\n"
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs: usize = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let svg = args.iter().position(|a| a == "--svg").and_then(|i| args.get(i + 1)).map(PathBuf::from);
    let with_512 = args.iter().any(|a| a == "--with-512");
    // Bakes only, without the verifier's closest-point tree and checks (for profilers).
    let time_only = args.iter().any(|a| a == "--time-only");
    let hash = args.iter().any(|a| a == "--hash");
    // Other bake settings than the reference's, to check that a change keeps those maps too.
    let hit_selection = if args.iter().any(|a| a == "--hit-nearest") {
        HitSelection::NearestToSurface
    } else {
        HitSelection::FirstFromCage
    };
    let ignore_backfaces = args.iter().any(|a| a == "--ignore-backfaces");
    let only = args.iter().position(|a| a == "--only").and_then(|i| args.get(i + 1)).cloned();
    let only_res: Option<u32> =
        args.iter().position(|a| a == "--res").and_then(|i| args.get(i + 1)).and_then(|s| s.parse().ok());
    let only_spp: Option<u32> =
        args.iter().position(|a| a == "--spp").and_then(|i| args.get(i + 1)).and_then(|s| s.parse().ok());
    let refdir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference/blender");
    if !refdir.join("pairs").is_dir() {
        eprintln!("normal_bench: {} not found", refdir.display());
        std::process::exit(2);
    }
    let timing: serde_json::Value = std::fs::read(refdir.join("retimed_idle.json"))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or(serde_json::Value::Null);
    let resolutions: Vec<u32> = if with_512 { vec![512, 1024, 2048] } else { vec![1024, 2048] };
    let mut rows = Vec::new();
    for pair in PAIRS.iter().filter(|p| only.as_deref().is_none_or(|o| o == p.case)) {
        let low = read_mesh(&refdir.join(format!("pairs/{}.glb", pair.low))).expect("low mesh");
        let high = read_mesh(&refdir.join(format!("pairs/{}.glb", pair.high))).expect("high mesh");
        let reference = (!time_only).then(|| HighReference::new(&high));
        let front = pair.extrusion;
        let back = pair.max_ray_distance - pair.extrusion;
        for &res in resolutions.iter().filter(|&&r| only_res.is_none_or(|o| o == r)) {
            // About 65k verified texels whatever the resolution.
            let vopts = VerifyOptions {
                front,
                back,
                stride: (res / 256).max(1),
                ray_normals: pair.ray_normals,
                ..Default::default()
            };
            let blender_error = reference.as_ref().and_then(|reference| {
                blender_map(&refdir, pair.case, res).map(|m| {
                    verify_normal_map(&low, reference, &m, None, &vopts).expect("verify").error.mean_deg
                })
            });
            for spp in [1u32, 4, 9].into_iter().filter(|&s| only_spp.is_none_or(|o| o == s)) {
                let opts = NormalBakeOptions {
                    width: res,
                    height: res,
                    max_front: Some(front),
                    max_back: Some(back),
                    samples_per_texel: spp,
                    ray_normals: pair.ray_normals,
                    hit_selection,
                    ignore_backfaces,
                    ..Default::default()
                };
                let mut times = Vec::new();
                let mut cpu = Vec::new();
                let mut last = None;
                for _ in 0..runs.max(1) {
                    let c0 = process_cpu_seconds();
                    let baked = bake_normal_map(&low, &high, None, &opts).expect("bake");
                    cpu.push(process_cpu_seconds() - c0);
                    times.push(baked.stats.bake_seconds);
                    eprintln!("  {:?}", baked.stats.seconds);
                    last = Some(baked);
                }
                let baked = last.expect("at least one run");
                if hash {
                    eprintln!("{} {res}² {spp} spp: map hash {:016x}", pair.case, map_hash(&baked.normal));
                }
                let map = quantize16(&baked.normal);
                let error = match &reference {
                    Some(reference) => {
                        verify_normal_map(&low, reference, &map, None, &vopts).expect("verify").error.mean_deg
                    }
                    None => f64::NAN,
                };
                let row = Row {
                    case: pair.case,
                    res,
                    spp,
                    seconds: median(&mut times),
                    cpu_seconds: median(&mut cpu),
                    blender: if spp == 1 { blender_seconds(&timing, pair.case, res) } else { None },
                    error,
                    blender_error: if spp == 1 { blender_error } else { None },
                    miss_percent: baked.stats.miss_percent,
                };
                eprintln!(
                    "{} {}² {} spp: {:.3} s wall, {:.3} s CPU, {:.4} deg, {:.3}% missed",
                    row.case, row.res, row.spp, row.seconds, row.cpu_seconds, row.error, row.miss_percent
                );
                rows.push(row);
            }
        }
    }
    println!(
        "| pair | size | spp | kiln s (median of {runs}) | Blender s (idle, 1 spp) | kiln / Blender | kiln mean error ° | Blender mean error ° | kiln texels missed % |"
    );
    println!("|---|---|---|---:|---:|---:|---:|---:|---:|");
    let opt = |v: Option<f64>, p: usize| v.map(|v| format!("{v:.p$}")).unwrap_or_else(|| "-".into());
    for r in &rows {
        println!(
            "| {} | {}² | {} | {:.3} | {} | {} | {:.4} | {} | {:.3} |",
            r.case,
            r.res,
            r.spp,
            r.seconds,
            opt(r.blender, 3),
            opt(r.blender.map(|b| r.seconds / b), 2),
            r.error,
            opt(r.blender_error, 4),
            r.miss_percent
        );
    }
    if let Some(path) = svg {
        kiln_bake::io::write_atomic(&path, svg_chart(&rows).as_bytes()).expect("write svg");
        eprintln!("wrote {}", path.display());
    }
}
