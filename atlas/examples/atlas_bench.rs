//! Benchmark (not a test): every fixture mesh through kiln-atlas and the PyPI xatlas in the same run,
//! at 1024² with 4 texels of padding, both measured by `../shared/tools/atlas_metrics.py`
//! (xatlas on its own W × H atlas). Prints a Markdown table for BENCHMARKS.md and writes an SVG of
//! wall time against utilization over kiln's chart-flatness setting (`max_normal_deviation`).
//!
//! Times: each side runs `--repeat` times (default 3; xatlas stops repeating after a run over
//! 10 s) and the table shows the best wall time of `generate` and the least CPU time (all
//! threads), since the machine is shared and a single run can be stretched several-fold by other
//! jobs; the speed-up is the ratio of the best wall times from the same run.
//!
//! `cargo run --release -p kiln-atlas --example atlas_bench -- [--svg benches/atlas.svg] [--skip-xatlas] [--repeat N] [mesh ...]`

#[path = "../tests/common/mod.rs"]
mod common;

use kiln_atlas::{generate, AtlasInput, AtlasOptions};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

struct Row {
    util: f64,
    l2: f64,
    linf: f64,
    charts: f64,
    seconds: f64,
    cpu: f64,
    overlaps: f64,
    mirrored: f64,
}

/// CPU time of this process so far (seconds, all threads): the sum of the per-thread run times in
/// `/proc/self/task/*/schedstat` (nanoseconds); NaN where that is not available.
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return f64::NAN };
    let mut ns = 0u64;
    for t in tasks.flatten() {
        let stat = std::fs::read_to_string(t.path().join("schedstat")).unwrap_or_default();
        ns += stat.split_whitespace().next().and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
    }
    ns as f64 * 1e-9
}

fn measure(python: &std::path::Path, path: &std::path::Path, res: &str, (seconds, cpu): (f64, f64)) -> Row {
    let m = common::metrics_at(python, path, res, 4);
    let f = |a: &str, b: &str| m[a][b].as_f64().unwrap_or(f64::NAN);
    Row {
        util: f("utilization", "texel_coverage"),
        l2: f("stretch", "l2"),
        linf: f("stretch", "linf"),
        charts: m["charts"].as_f64().unwrap_or(f64::NAN),
        seconds,
        cpu,
        overlaps: f("overlap", "triangle_pairs_same_chart") + f("overlap", "triangle_pairs_cross_chart"),
        mirrored: m["charts_mirrored"].as_f64().unwrap_or(f64::NAN),
    }
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut svg: Option<PathBuf> = None;
    if let Some(i) = args.iter().position(|a| a == "--svg") {
        svg = Some(PathBuf::from(args.remove(i + 1)));
        args.remove(i);
    }
    let skip_xatlas = args.iter().position(|a| a == "--skip-xatlas").map(|i| args.remove(i)).is_some();
    let mut repeat = 3usize;
    if let Some(i) = args.iter().position(|a| a == "--repeat") {
        repeat = args.remove(i + 1).parse::<usize>().expect("--repeat N").max(1);
        args.remove(i);
    }
    let dir = common::fixtures().expect("../shared/fixtures/meshes");
    let python = common::python().expect(".venv/bin/python or KILN_PYTHON");
    let meshes: Vec<String> = if args.is_empty() {
        ["cow", "fandisk", "rocker-arm", "spot", "stanford-bunny", "suzanne", "teapot"]
            .map(String::from)
            .to_vec()
    } else {
        args
    };
    let tmp = std::env::temp_dir().join(format!("kiln-atlas-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut table = String::from(
        "| mesh | tris | kiln s | xatlas s | speed-up | kiln CPU s | xatlas CPU s | kiln util | xatlas util | kiln L2 | xatlas L2 | kiln L∞ | xatlas L∞ | kiln charts | xatlas charts | kiln overlaps / mirrored | xatlas overlaps / mirrored |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut sweep: Vec<(f64, f64, f64)> = Vec::new(); // (deviation, total seconds, mean util)
    let deviations = [0.05, 0.1, 0.2, 0.35, 0.5];
    let mut per_dev: Vec<(f64, f64, usize)> = vec![(0.0, 0.0, 0); deviations.len()];
    for name in &meshes {
        let src = dir.join(format!("{name}.obj"));
        let mesh = common::load_obj(&src);
        let input =
            AtlasInput { positions: &mesh.positions, indices: &mesh.indices, normals: None, uvs: None };
        let (mut ks, mut kc) = (f64::INFINITY, f64::INFINITY);
        let mut atlas = None;
        for _ in 0..repeat {
            let (t, c) = (Instant::now(), cpu_seconds());
            let a = generate(&input, &AtlasOptions::default()).expect("atlas");
            ks = ks.min(t.elapsed().as_secs_f64());
            kc = kc.min(cpu_seconds() - c);
            atlas = Some(a);
        }
        let atlas = atlas.expect("one run");
        let kobj = tmp.join(format!("{name}.kiln.obj"));
        common::write_obj(&kobj, &mesh.positions, &atlas);
        let k = measure(&python, &kobj, "1024", (ks, kc));
        let x = if skip_xatlas {
            None
        } else {
            let xobj = tmp.join(format!("{name}.xatlas.obj"));
            let (mut xs, mut xc, mut res) = (f64::INFINITY, f64::INFINITY, String::new());
            for _ in 0..repeat {
                let out = Command::new(&python)
                    .arg("-c")
                    .arg(common::XATLAS_SCRIPT)
                    .arg(&src)
                    .arg(&xobj)
                    .output()
                    .expect("xatlas");
                let info: serde_json::Value = serde_json::from_slice(&out.stdout).expect("xatlas JSON");
                res = format!("{}x{}", info["width"], info["height"]);
                let s = info["seconds"].as_f64().unwrap_or(f64::NAN);
                xs = xs.min(s);
                xc = xc.min(info["cpu_seconds"].as_f64().unwrap_or(f64::NAN));
                if s > 10.0 {
                    break;
                }
            }
            Some(measure(&python, &xobj, &res, (xs, xc)))
        };
        let xs = |f: fn(&Row) -> f64, digits: usize| {
            x.as_ref().map_or("-".to_string(), |r| format!("{:.*}", digits, f(r)))
        };
        writeln!(
            table,
            "| {name} | {} | {:.3} | {} | {} | {:.3} | {} | {:.3} | {} | {:.4} | {} | {:.2} | {} | {} | {} | {} / {} | {} |",
            mesh.indices.len(),
            k.seconds,
            xs(|r| r.seconds, 3),
            x.as_ref().map_or("-".to_string(), |r| format!("{:.2}×", r.seconds / k.seconds)),
            k.cpu,
            xs(|r| r.cpu, 3),
            k.util,
            xs(|r| r.util, 3),
            k.l2,
            xs(|r| r.l2, 4),
            k.linf,
            xs(|r| r.linf, 2),
            k.charts,
            xs(|r| r.charts, 0),
            k.overlaps,
            k.mirrored,
            x.as_ref().map_or("-".to_string(), |r| format!("{} / {}", r.overlaps, r.mirrored)),
        )
        .unwrap();
        eprintln!(
            "{name}: kiln {:.3} s ({:.3} CPU s), xatlas {} s, util {:.3}",
            k.seconds,
            k.cpu,
            xs(|r| r.seconds, 3),
            k.util
        );
        for (i, &dev) in deviations.iter().enumerate() {
            let mut o = AtlasOptions::default();
            o.charts.max_normal_deviation = dev;
            let t = Instant::now();
            let a = generate(&input, &o).expect("atlas");
            per_dev[i].0 += t.elapsed().as_secs_f64();
            per_dev[i].1 += a.stats.utilization;
            per_dev[i].2 += 1;
        }
    }
    for (i, &dev) in deviations.iter().enumerate() {
        sweep.push((dev, per_dev[i].0, per_dev[i].1 / per_dev[i].2.max(1) as f64));
    }
    println!("{table}");
    println!("Quality sweep (sum of wall time over the meshes, mean utilization):\n");
    println!("| max_normal_deviation | total s | mean util |\n|---|---|---|");
    for (d, s, u) in &sweep {
        println!("| {d} | {s:.2} | {u:.3} |");
    }
    if let Some(path) = svg {
        std::fs::write(&path, chart(&sweep)).expect("write svg");
        eprintln!("wrote {}", path.display());
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

/// A small scatter plot: total time (x) against mean utilization (y), one labelled point per setting.
fn chart(points: &[(f64, f64, f64)]) -> String {
    let (w, h, m) = (480.0, 320.0, 50.0);
    let tmax = points.iter().map(|p| p.1).fold(0.0, f64::max) * 1.1;
    let (umin, umax) = (
        points.iter().map(|p| p.2).fold(1.0, f64::min) - 0.02,
        points.iter().map(|p| p.2).fold(0.0, f64::max) + 0.02,
    );
    let x = |t: f64| m + (t / tmax) * (w - 2.0 * m);
    let y = |u: f64| h - m - (u - umin) / (umax - umin) * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>\n<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">kiln-atlas wall time, all fixture meshes (s)</text>\n<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">mean utilization at 1024², padding 4</text>\n",
        h - m, w - m, h - m, h - m, w / 2.0, h - 12.0, h / 2.0, h / 2.0
    );
    for k in 0..=4 {
        let t = tmax * k as f64 / 4.0;
        writeln!(s, "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{t:.1}</text>", x(t), h - m + 14.0)
            .unwrap();
        let u = umin + (umax - umin) * k as f64 / 4.0;
        writeln!(s, "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{u:.2}</text>", m - 4.0, y(u) + 4.0)
            .unwrap();
    }
    let path: Vec<String> = points.iter().map(|p| format!("{:.1},{:.1}", x(p.1), y(p.2))).collect();
    writeln!(s, "<polyline points=\"{}\" fill=\"none\" stroke=\"#3366cc\"/>", path.join(" ")).unwrap();
    for p in points {
        writeln!(s, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"#3366cc\"/>", x(p.1), y(p.2)).unwrap();
        writeln!(s, "<text x=\"{:.1}\" y=\"{:.1}\">dev {}</text>", x(p.1) + 6.0, y(p.2) - 6.0, p.0).unwrap();
    }
    s.push_str("</svg>\n");
    s
}
