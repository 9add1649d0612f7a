//! `--max-memory`: `kiln ao`, `kiln normal` and `kiln bake` (per asset) estimate a bake's peak memory before baking and
//! refuse it when the estimate is over the limit (exit 2, one line giving both figures, nothing
//! written); and the estimate is honest: on real bakes of a fully covered map it is at least the
//! measured peak RSS (`wait4` `ru_maxrss`) and at most [`K`] times it.
//!
//! The pair is procedural: a unit quad whose UVs fill the map (every texel baked: the worst case
//! for the per-texel buffers) and a 150×150-quad bumpy grid (45k triangles) above it.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;
use support::rss;
use support::*;

/// The estimate may exceed the measured peak by at most this factor.
const K: f64 = 3.0;

/// A scratch folder `name` with a unit quad (`low.obj`, UVs 0..1), a 150² wavy grid over it
/// (`high.obj`) and an empty `out/`: (folder, low, high, out).
fn quad_and_grid(name: &str) -> (PathBuf, PathBuf, PathBuf, PathBuf) {
    let dir = scratch(name);
    let out_dir = dir.join("out");
    std::fs::create_dir_all(&out_dir).unwrap();
    let low = write(
        &dir,
        "low.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    );
    let n = 150;
    let mut s = String::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            s += &format!("v {x} {y} {}\n", 0.01 * (12.0 * x).sin() * (9.0 * y).cos());
        }
    }
    for j in 0..n {
        for i in 0..n {
            let q = j * (n + 1) + i + 1;
            s += &format!("f {q} {} {}\nf {q} {} {}\n", q + 1, q + n + 2, q + n + 2, q + n + 1);
        }
    }
    let high = write(&dir, "high.obj", &s);
    (dir, low, high, out_dir)
}

fn normal_args(low: &Path, high: &Path, out: &Path, resolution: &str) -> Vec<String> {
    let p = |name: &str| out.join(name).display().to_string();
    [
        "normal",
        "--low",
        low.to_str().unwrap(),
        "--high",
        high.to_str().unwrap(),
        "-o",
        &p("n.png"),
        "--height",
        &p("h.exr"),
        "--miss-mask",
        &p("miss.png"),
        "--report",
        &p("r.json"),
        "--resolution",
        resolution,
        "--quiet",
    ]
    .map(String::from)
    .to_vec()
}

fn ao_args(low: &Path, out: &Path, resolution: &str) -> Vec<String> {
    let p = |name: &str| out.join(name).display().to_string();
    [
        "ao",
        low.to_str().unwrap(),
        "-o",
        &p("ao.png"),
        "--report",
        &p("r.json"),
        "--resolution",
        resolution,
        "--samples",
        "1",
        "--quiet",
    ]
    .map(String::from)
    .to_vec()
}

/// A `kiln bake` asset of the pair: its own UVs, AO (1 sample), normal and height maps at
/// `resolution`; returns the bake arguments (outputs under `out`).
fn bake_args(dir: &Path, out: &Path, resolution: u32) -> Vec<String> {
    let config = write(
        dir,
        "pair.bake.toml",
        &format!(
            "schema = 1\nname = \"pair\"\n[inputs]\nlow = \"low.obj\"\nhigh = \"high.obj\"\n\
             [atlas]\nuse_existing_uvs = true\nresolution = {resolution}\n[maps.ao]\nsamples = 1\n\
             [maps.normal]\n[maps.height]\n"
        ),
    );
    ["bake", config.to_str().unwrap(), "--force", "--quiet", "--out", out.to_str().unwrap()]
        .map(String::from)
        .to_vec()
}

fn run(args: &[String], extra: &[&str]) -> Output {
    kiln().env("RAYON_NUM_THREADS", "2").args(args).args(extra).output().unwrap()
}

/// The refusal contract; returns the estimate in MiB that the message gives.
fn assert_refused(out: &Output, file: &Path, limit_mib: u64, out_dir: &Path) -> u64 {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    assert!(stderr.starts_with(&format!("kiln: {}: ", file.display())), "{stderr}");
    assert!(stderr.contains(&format!("over the limit of {limit_mib} MiB")), "{stderr}");
    let left: Vec<_> = std::fs::read_dir(out_dir).unwrap().map(|e| e.unwrap().path()).collect();
    assert!(left.is_empty(), "a refused bake wrote {left:?}");
    let need = stderr.split("needs about ").nth(1).and_then(|r| r.split(' ').next()).unwrap();
    need.parse().unwrap_or_else(|_| panic!("no estimate in MiB in: {stderr}"))
}

#[test]
fn bakes_over_max_memory_are_refused_up_front_with_exit_2_and_nothing_written() {
    let (dir, low, high, out_dir) = quad_and_grid("max-memory-refused");
    // 8192² normal map: ~4.6 GiB of buffers, far over 64 MiB; refused in well under a second.
    let start = std::time::Instant::now();
    let o = run(&normal_args(&low, &high, &out_dir, "8192"), &["--max-memory", "64M"]);
    let need = assert_refused(&o, &low, 64, &out_dir);
    assert!(need > 4000, "an 8192² normal bake is estimated at {need} MiB");
    let o = run(&ao_args(&low, &out_dir, "8192"), &["--max-memory", "64M"]);
    let need = assert_refused(&o, &low, 64, &out_dir);
    assert!(need > 1000, "an 8192² AO bake is estimated at {need} MiB");
    let o = run(&bake_args(&dir, &out_dir, 8192), &["--max-memory", "64M"]);
    let need = assert_refused(&o, &dir.join("pair.bake.toml"), 64, &out_dir);
    assert!(need > 4000, "an 8192² asset with AO, normal and height maps is estimated at {need} MiB");
    assert!(start.elapsed().as_secs() < 20, "refusals must not bake first");
    // Within the limit, the same commands bake.
    let o = run(&normal_args(&low, &high, &out_dir, "32"), &["--max-memory", "1G"]);
    assert!(o.status.success(), "{}", text(&o));
    let o = run(&normal_args(&low, &high, &out_dir, "32"), &["--max-memory", "lots"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--max-memory: cannot read 'lots'"));
}

/// The estimate as the binary computes it: the MiB figure of its refusal under a 1 MiB limit.
fn estimate_mib(args: &[String], file: &Path, out_dir: &Path) -> u64 {
    let o = run(args, &["--max-memory", "1M"]);
    assert_refused(&o, file, 1, out_dir)
}

#[test]
fn the_memory_estimate_bounds_the_measured_peak_rss() {
    let (dir, low, high, out_dir) = quad_and_grid("max-memory-rss");
    let cases = [
        ("normal 512²", normal_args(&low, &high, &out_dir, "512")),
        ("ao 512²", ao_args(&low, &out_dir, "512")),
        ("bake 256² (ao, normal, height)", bake_args(&dir, &out_dir, 256)),
        (
            "ao per vertex, 45k triangles",
            ["ao", high.to_str().unwrap(), "-o", out_dir.join("v.glb").to_str().unwrap(), "--per-vertex"]
                .into_iter()
                .chain(["--samples", "1", "--quiet"])
                .map(String::from)
                .collect(),
        ),
    ];
    for (what, args) in cases {
        let file = match args[0].as_str() {
            "bake" => dir.join("pair.bake.toml"),
            "ao" => PathBuf::from(&args[1]),
            _ => low.clone(),
        };
        let estimate = estimate_mib(&args, &file, &out_dir) as f64;
        let (o, peak) = rss::run_measured(kiln().env("RAYON_NUM_THREADS", "2").args(&args));
        assert!(o.status.success(), "{what}: {}", text(&o));
        let measured = peak as f64 / (1u64 << 20) as f64;
        println!("{what}: estimate {estimate} MiB, measured peak RSS {measured:.1} MiB");
        assert!(estimate >= measured, "{what}: estimate {estimate} MiB under the measured {measured:.1} MiB");
        assert!(
            estimate <= K * measured,
            "{what}: estimate {estimate} MiB over {K}x the measured {measured:.1} MiB"
        );
        std::fs::remove_dir_all(&out_dir).unwrap();
        std::fs::create_dir_all(&out_dir).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
