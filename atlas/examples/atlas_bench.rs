//! Benchmark (not a test): every fixture mesh through kiln-atlas and the PyPI xatlas in the same run,
//! at 1024² with 4 texels of padding, both measured by `../shared/tools/atlas_metrics.py` at 1024²
//! (as the issue targets are stated; xatlas squeezes its W × H atlas into the square). Prints a
//! Markdown table for BENCHMARKS.md (utilization, L2/L∞ stretch, seam ratio, output vertices,
//! charts, time) and writes an SVG of mean seam ratio against mean utilization, one point per
//! setting of kiln's seam/stretch exchange rate (`stretch_per_seam`; 0 = no merging) and one for
//! xatlas, each labelled with its mean L2 stretch. Mesh arguments are fixture names or OBJ paths
//! (e.g. the meshes `benches/atlas_meshes.py` generates).
//!
//! Times: each side runs `--repeat` times (default 3; xatlas stops repeating after a run over
//! 10 s) and the table shows the best wall time of `generate` and the least CPU time (all
//! threads), since the machine is shared and a single run can be stretched several-fold by other
//! jobs; the speed-up is the ratio of the best wall times from the same run.
//!
//! `cargo run --release -p kiln-atlas --example atlas_bench -- [--svg benches/atlas.svg] [--skip-xatlas] [--repeat N] [mesh|file.obj ...]`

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
    seams: f64,
    vertices: f64,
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

fn measure(
    python: &std::path::Path,
    path: &std::path::Path,
    res: &str,
    (seconds, cpu): (f64, f64),
    vertices: f64,
) -> Row {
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
        seams: f("seams", "length_ratio"),
        vertices,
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
        "| mesh | tris | kiln s | xatlas s | kiln CPU s | xatlas CPU s | kiln util | xatlas util | kiln L2 | xatlas L2 | kiln L∞ | xatlas L∞ | kiln seam ratio | xatlas seam ratio | kiln vertices | xatlas vertices | kiln charts | xatlas charts | kiln overlaps / mirrored | xatlas overlaps / mirrored |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    // Per setting of `stretch_per_seam` (0 = no merging): sums of utilization, seam ratio, L2.
    let rates = [0.0, 0.1, 0.4, 1.0];
    let mut per_rate: Vec<[f64; 3]> = vec![[0.0; 3]; rates.len()];
    let mut xatlas_sum = [0.0; 3];
    for name in &meshes {
        let src = if name.ends_with(".obj") { PathBuf::from(name) } else { dir.join(format!("{name}.obj")) };
        let name = src.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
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
        let k = measure(&python, &kobj, "1024", (ks, kc), atlas.vertices.len() as f64);
        let x = if skip_xatlas {
            None
        } else {
            let xobj = tmp.join(format!("{name}.xatlas.obj"));
            let (mut xs, mut xc, mut xv) = (f64::INFINITY, f64::INFINITY, f64::NAN);
            for _ in 0..repeat {
                let out = Command::new(&python)
                    .arg("-c")
                    .arg(common::XATLAS_SCRIPT)
                    .arg(&src)
                    .arg(&xobj)
                    .output()
                    .expect("xatlas");
                let info: serde_json::Value = serde_json::from_slice(&out.stdout).expect("xatlas JSON");
                xv = info["vertices"].as_f64().unwrap_or(f64::NAN);
                let s = info["seconds"].as_f64().unwrap_or(f64::NAN);
                xs = xs.min(s);
                xc = xc.min(info["cpu_seconds"].as_f64().unwrap_or(f64::NAN));
                if s > 10.0 {
                    break;
                }
            }
            Some(measure(&python, &xobj, "1024", (xs, xc), xv))
        };
        let xs = |f: fn(&Row) -> f64, digits: usize| {
            x.as_ref().map_or("-".to_string(), |r| format!("{:.*}", digits, f(r)))
        };
        writeln!(
            table,
            "| {name} | {} | {:.3} | {} | {:.3} | {} | {:.3} | {} | {:.4} | {} | {:.2} | {} | {:.3} | {} | {} | {} | {} | {} | {} / {} | {} |",
            mesh.indices.len(),
            k.seconds,
            xs(|r| r.seconds, 3),
            k.cpu,
            xs(|r| r.cpu, 3),
            k.util,
            xs(|r| r.util, 3),
            k.l2,
            xs(|r| r.l2, 4),
            k.linf,
            xs(|r| r.linf, 2),
            k.seams,
            xs(|r| r.seams, 3),
            k.vertices,
            xs(|r| r.vertices, 0),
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
        if let Some(x) = &x {
            xatlas_sum[0] += x.util;
            xatlas_sum[1] += x.seams;
            xatlas_sum[2] += x.l2;
        }
        for (i, &rate) in rates.iter().enumerate() {
            let mut o = AtlasOptions::default();
            if rate == 0.0 {
                o.charts.merge_max_l2 = 0.0;
            } else {
                o.charts.stretch_per_seam = rate;
            }
            let a = generate(&input, &o).expect("atlas");
            per_rate[i][0] += a.stats.utilization;
            per_rate[i][1] += a.stats.seam_ratio;
            per_rate[i][2] += a.stats.stretch.l2;
        }
    }
    let n = meshes.len().max(1) as f64;
    let mut points: Vec<(String, [f64; 3])> =
        rates.iter().zip(&per_rate).map(|(r, s)| (format!("kiln {r}"), s.map(|v| v / n))).collect();
    if !skip_xatlas {
        points.push(("xatlas".to_string(), xatlas_sum.map(|v| v / n)));
    }
    println!("{table}");
    println!("Seams against utilization and stretch (means over the meshes; kiln by `stretch_per_seam`, 0 = no merging):\n");
    println!("| setting | mean util | mean seam ratio | mean L2 |\n|---|---|---|---|");
    for (label, [u, s, l]) in &points {
        println!("| {label} | {u:.3} | {s:.3} | {l:.4} |");
    }
    if let Some(path) = svg {
        std::fs::write(&path, chart(&points)).expect("write svg");
        eprintln!("wrote {}", path.display());
    }
    let _ = std::fs::remove_dir_all(&tmp);
}

/// A small scatter plot: mean seam ratio (x) against mean utilization (y), one labelled point per
/// setting, the label giving its mean L2 stretch.
fn chart(points: &[(String, [f64; 3])]) -> String {
    let (w, h, m) = (520.0, 340.0, 56.0);
    let smax = points.iter().map(|p| p.1[1]).fold(0.0, f64::max) * 1.15;
    let (umin, umax) = (
        points.iter().map(|p| p.1[0]).fold(1.0, f64::min) - 0.02,
        points.iter().map(|p| p.1[0]).fold(0.0, f64::max) + 0.02,
    );
    let x = |t: f64| m + (t / smax) * (w - 2.0 * m);
    let y = |u: f64| h - m - (u - umin) / (umax - umin) * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>\n<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">mean seam ratio (UV-seam edge length / all edge length; lower is better)</text>\n<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">mean utilization at 1024², padding 4</text>\n",
        h - m, w - m, h - m, h - m, w / 2.0, h - 12.0, h / 2.0, h / 2.0
    );
    for k in 0..=4 {
        let t = smax * k as f64 / 4.0;
        writeln!(s, "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{t:.3}</text>", x(t), h - m + 14.0)
            .unwrap();
        let u = umin + (umax - umin) * k as f64 / 4.0;
        writeln!(s, "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{u:.2}</text>", m - 4.0, y(u) + 4.0)
            .unwrap();
    }
    let kiln: Vec<String> = points
        .iter()
        .filter(|p| p.0.starts_with("kiln"))
        .map(|p| format!("{:.1},{:.1}", x(p.1[1]), y(p.1[0])))
        .collect();
    writeln!(s, "<polyline points=\"{}\" fill=\"none\" stroke=\"#3366cc\"/>", kiln.join(" ")).unwrap();
    for (label, [u, seams, l2]) in points {
        let colour = if label.starts_with("kiln") { "#3366cc" } else { "#cc3333" };
        writeln!(s, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"{colour}\"/>", x(*seams), y(*u))
            .unwrap();
        writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\">{label} (L2 {l2:.4})</text>",
            x(*seams) + 6.0,
            y(*u) - 6.0
        )
        .unwrap();
    }
    s.push_str("</svg>\n");
    s
}
