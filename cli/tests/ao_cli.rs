//! `kiln ao` end to end on spot (its own UVs): PNG/EXR/per-vertex glb outputs, the report,
//! byte-identical output on 1 and 2 threads, and the bad-input contract (exit 2, one line naming
//! the file, no partial output).

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kiln(args: &[&str], threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kiln")).args(args).env("RAYON_NUM_THREADS", threads).output().unwrap()
}

fn spot() -> Option<PathBuf> {
    support::shared_path("reference/blender/ao/spot.glb")
}

fn tmp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kiln-ao-cli-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `kiln ao <mesh> -o <output> <extra> --quiet` on two threads; it must succeed.
fn ao_on_two_threads(mesh: &Path, output: &Path, extra: &[&str]) {
    let mut args = vec!["ao", mesh.to_str().unwrap(), "-o", output.to_str().unwrap()];
    args.extend(extra);
    args.push("--quiet");
    let out = kiln(&args, "2");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn ao_png_is_identical_on_one_and_two_threads_and_reports() {
    let Some(spot) = spot() else { return };
    let dir = tmp_dir("png");
    let (a, b, r) = (dir.join("a.png"), dir.join("b.png"), dir.join("r.json"));
    let common = ["--resolution", "128", "--samples", "16", "--max-distance", "0.6", "--quiet"];
    let mut args =
        vec!["ao", spot.to_str().unwrap(), "-o", a.to_str().unwrap(), "--report", r.to_str().unwrap()];
    args.extend(common);
    let out = kiln(&args, "1");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut args = vec!["ao", spot.to_str().unwrap(), "-o", b.to_str().unwrap()];
    args.extend(common);
    assert!(kiln(&args, "2").status.success());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "thread count changed the output");
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&r).unwrap()).unwrap();
    let texels = report["texels"].as_u64().unwrap();
    assert!(texels > 5000 && texels < 128 * 128, "{texels}");
    assert_eq!(report["rays"].as_u64().unwrap(), texels * 16);
    assert!(report["bake_seconds"].as_f64().unwrap() > 0.0);
    let mean = report["mean_ao"].as_f64().unwrap();
    assert!((0.85..0.95).contains(&mean), "mean AO {mean} (Cycles: 0.909)");
    let (img, _) = kiln_bake::io::image::read_image(&a, kiln_bake::ColorSpace::Linear).unwrap();
    assert_eq!((img.width, img.height, img.channels), (128, 128, 1));
}

#[test]
fn ao_exr_and_per_vertex_glb() {
    let Some(spot) = spot() else { return };
    let dir = tmp_dir("exr");
    let exr = dir.join("ao.exr");
    ao_on_two_threads(&spot, &exr, &["--resolution", "64", "--samples", "8"]);
    let (img, _) = kiln_bake::io::image::read_image(&exr, kiln_bake::ColorSpace::Linear).unwrap();
    assert_eq!((img.width, img.height), (64, 64));
    let glb = dir.join("ao.glb");
    ao_on_two_threads(&spot, &glb, &["--per-vertex", "--samples", "32"]);
    let bytes = std::fs::read(&glb).unwrap();
    assert!(bytes.windows(7).any(|w| w == b"COLOR_0"), "COLOR_0 missing");
}

#[test]
fn bad_inputs_exit_2_with_one_line_and_no_output() {
    let dir = tmp_dir("bad");
    let out_png = dir.join("never.png");
    // A mesh without UVs.
    let obj = dir.join("no_uvs.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![obj.display().to_string()], "run `kiln atlas` first, or use --per-vertex"),
        (vec![dir.join("missing.glb").display().to_string()], "missing.glb"),
        (vec![obj.display().to_string(), "--samples".into(), "0".into()], "--samples"),
        (vec![obj.display().to_string(), "--max-memory".into(), "lots".into()], "--max-memory"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["ao".to_string()];
        args.extend(extra);
        args.extend(["-o".to_string(), out_png.display().to_string(), "--quiet".to_string()]);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = kiln(&refs, "2");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.starts_with("kiln: ") && err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!out_png.exists(), "partial output left behind");
    }
    // A resolution over the memory budget is refused up front with the estimate.
    if let Some(spot) = spot() {
        let (spot, png) = (spot.to_str().unwrap(), out_png.to_str().unwrap());
        let out = kiln(&["ao", spot, "-o", png, "--resolution", "16384", "--max-memory", "64M"], "2");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains("MiB") && err.contains("--max-memory"), "{err}");
        assert!(!out_png.exists());
    }
}

#[test]
fn ao_from_a_high_mesh_reports_its_misses_and_matches_the_self_bake_of_a_mesh_on_itself() {
    // `--high` with the mesh itself as the high: every normal-bake ray finds the surface it left,
    // so the AO is the mesh's own (up to the hit points' rounding), no texel is missed, and the
    // report names the high mesh. `--per-vertex --high` is refused (exit 2).
    let low = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/coarse/spot_r10_smooth_low.glb");
    let dir = tmp_dir("high");
    let (own, high, r) = (dir.join("own.png"), dir.join("high.png"), dir.join("r.json"));
    let common = ["--resolution", "128", "--samples", "64", "--max-distance", "0.5"];
    ao_on_two_threads(&low, &own, &common);
    let mut extra = common.to_vec();
    extra.extend(["--high", low.to_str().unwrap(), "--report", r.to_str().unwrap()]);
    ao_on_two_threads(&low, &high, &extra);
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(&r).unwrap()).unwrap();
    assert_eq!(report["missed_texels"].as_u64(), Some(0));
    assert!(report["high"].as_str().unwrap().ends_with("spot_r10_smooth_low.glb"));
    let read = |p: &Path| kiln_bake::io::image::read_image(p, kiln_bake::ColorSpace::Linear).unwrap().0;
    let (a, b) = (read(&own), read(&high));
    let mean_diff =
        a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs() as f64).sum::<f64>() / a.data.len() as f64;
    assert!(mean_diff < 0.005, "mean |own - from high| {mean_diff}");
    let glb = dir.join("v.glb");
    let out = kiln(
        &[
            "ao",
            low.to_str().unwrap(),
            "-o",
            glb.to_str().unwrap(),
            "--per-vertex",
            "--high",
            low.to_str().unwrap(),
        ],
        "1",
    );
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!glb.exists());
}
