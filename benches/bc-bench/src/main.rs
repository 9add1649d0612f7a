//! Same-run benchmark of kiln's BC encoders against intel_tex_2 (ISPC), texpresso (libsquish)
//! and dds (image-rs): every format × profile on the anchor images of
//! `shared/reference/bc/anchors.md`, PSNR by one definition for all (see `quality`) and Mpix/s
//! on rayon pools of 1 and 2 threads (see `encoders` for how each peer is threaded). Not a test.
//!
//! ```sh
//! # everything: ~6 min for BC1–BC5 and ~10 min for BC7 on the loaded 2-core machine of
//! # BENCHMARKS.md (kiln's BC7 best dominates: one sample of ~10–40 s per image and pool)
//! cargo run --release -p kiln-bc-bench -- run --json target/bc-bench/all.json
//! # a subset: formats, images, encoders (crate or crate:profile), threads, runs
//! cargo run --release -p kiln-bc-bench -- run --formats bc1,bc4 --images astronaut,brick \
//!     --skip kiln:best --threads 1,2 --runs 3 --json target/bc-bench/part.json
//! # the tables and the chart from one or more runs (a format in a later file replaces it in earlier ones)
//! cargo run --release -p kiln-bc-bench -- render --md benches/bc.md --svg benches/bc.svg \
//!     target/bc-bench/*.json
//! ```
//!
//! Timing: encode calls only (images are loaded and laid out before; no file IO). One *sample*
//! is one call, or a batch of calls lasting at least `--min-sample` seconds for fast encoders
//! (time / calls); the figure is the best of `--runs` samples, taken round-robin over the
//! encoders of one image so that load changes hit all of them alike. An encoder whose samples
//! have used `--budget` seconds takes no more (kiln's BC7 best gets one sample). The 1-minute
//! load average is recorded per image.

mod blocks;
mod encoders;
mod hdr;
mod quality;
mod render;

use encoders::{Bc7Profile, Encoder, Input};
use kiln_bake::bc::Quality;
use kiln_bake::texture::TextureFormat;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The anchors' images per format (`shared/reference/bc/anchors.json`).
fn default_images(format: TextureFormat) -> &'static [&'static str] {
    const PHOTOS_AND_ALPHA: &[&str] = &[
        "astronaut",
        "chelsea",
        "coffee",
        "ihc",
        "motorcycle_left",
        "logo",
        "horse",
        "astronaut_brickalpha",
    ];
    match format {
        TextureFormat::Bc1 | TextureFormat::Bc7 => PHOTOS_AND_ALPHA,
        TextureFormat::Bc3 => &["logo", "horse", "astronaut_brickalpha"],
        TextureFormat::Bc4 => &["brick", "grass", "gravel"],
        _ => &["astronaut", "chelsea", "coffee", "ihc", "motorcycle_left", "brick_normal", "gravel_normal"],
    }
}

const FORMATS: [TextureFormat; 5] =
    [TextureFormat::Bc1, TextureFormat::Bc3, TextureFormat::Bc4, TextureFormat::Bc5, TextureFormat::Bc7];

/// Timing of one encoder on one pool size.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Timing {
    pub threads: usize,
    /// Best seconds per whole-image encode.
    pub best_s: f64,
    pub samples: usize,
    /// Calls per sample.
    pub calls: usize,
}

/// One encoder on one image.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Record {
    pub format: String,
    pub image: String,
    /// rgb, rgba, gray or normal.
    pub kind: String,
    pub width: u32,
    pub height: u32,
    pub encoder: String,
    pub profile: String,
    /// PSNR (dB) of the headline channels by the exact decode (BC7: integer decode);
    /// `None` = lossless.
    pub psnr: Option<f64>,
    /// The same with kiln's 8-bit decoder (= texture2ddecoder).
    pub psnr_8bit: Option<f64>,
    /// Alpha PSNR for BC3/BC7 on images with alpha (`None` inside = lossless).
    pub psnr_a: Option<Option<f64>>,
    /// BC5 normal maps: mean and max angle (degrees) of the reconstructed normal.
    pub normal_deg: Option<(f64, f64)>,
    pub timings: Vec<Timing>,
    /// Whether every pool size produced the same bytes.
    pub identical_across_threads: bool,
    /// 1-minute load average when this image's measurements started.
    pub load_avg: f64,
}

/// One invocation of `run`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Run {
    pub started_utc: String,
    pub command: String,
    pub cpu: String,
    pub load_avg_start: [f64; 3],
    pub load_avg_end: [f64; 3],
    pub records: Vec<Record>,
}

struct RunArgs {
    formats: Vec<TextureFormat>,
    images: Option<Vec<String>>,
    skip: Vec<String>,
    only: Vec<String>,
    threads: Vec<usize>,
    runs: usize,
    budget: f64,
    min_sample: f64,
    json: PathBuf,
}

fn usage() -> ! {
    eprintln!(
        "usage: bc-bench run [--formats bc1,bc3,bc4,bc5,bc7] [--images a,b] [--only crate[:profile],..] \
         [--skip crate[:profile],..] [--threads 1,2] [--runs 3] [--budget 2.0] [--min-sample 0.05] \
         [--json out.json]\n       bc-bench blocks --image NAME [--quality best] [--against slow] [--top 8] [--dump kiln.bin]\n       bc-bench dump --format F --image NAME --quality Q OUT.bin\n       bc-bench hdr IMAGE.exr... [--threads 1,2]\n       bc-bench render [--md out.md] [--svg out.svg] RUN.json..."
    );
    std::process::exit(2)
}

fn list(v: &str) -> Vec<String> {
    v.split(',').filter(|s| !s.is_empty()).map(|s| s.trim().to_ascii_lowercase()).collect()
}

fn parse_format(name: &str) -> TextureFormat {
    match name {
        "bc1" => TextureFormat::Bc1,
        "bc3" => TextureFormat::Bc3,
        "bc4" => TextureFormat::Bc4,
        "bc5" => TextureFormat::Bc5,
        "bc7" => TextureFormat::Bc7,
        _ => usage(),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("run") => run(parse_run(&args[1..]), &args),
        Some("render") => {
            let (mut md, mut svg, mut inputs) = (None, None, Vec::new());
            let mut it = args[1..].iter();
            while let Some(a) = it.next() {
                match a.as_str() {
                    "--md" => md = it.next().map(PathBuf::from),
                    "--svg" => svg = it.next().map(PathBuf::from),
                    _ => inputs.push(PathBuf::from(a)),
                }
            }
            if inputs.is_empty() {
                usage();
            }
            let mut runs: Vec<Run> = inputs
                .iter()
                .map(|p| {
                    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
                })
                .collect();
            // A format measured again in a later file replaces its earlier rows, so that every
            // format's rows come from one run.
            for i in 1..runs.len() {
                let later: Vec<String> = runs[i].records.iter().map(|r| r.format.clone()).collect();
                for earlier in &mut runs[..i] {
                    earlier.records.retain(|r| !later.contains(&r.format));
                }
            }
            runs.retain(|r| !r.records.is_empty());
            let text = render::markdown(&runs);
            match md {
                Some(p) => std::fs::write(&p, &text).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
                None => print!("{text}"),
            }
            if let Some(p) = svg {
                std::fs::write(&p, render::svg(&runs)).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            }
        }
        Some("blocks") => blocks_cmd(&args[1..]),
        Some("dump") => dump_cmd(&args[1..]),
        Some("hdr") => hdr::run(&args[1..]),
        _ => usage(),
    }
}

/// `blocks --image NAME [--quality best] [--against slow] [--top 8] [--dump kiln.bin]`: see [`blocks`].
fn blocks_cmd(args: &[String]) {
    let (mut image, mut quality, mut profile, mut top, mut dump) =
        (None, Quality::Best, Bc7Profile::Slow, 8, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let v = it.next().unwrap_or_else(|| usage());
        match a.as_str() {
            "--image" => image = Some(v.clone()),
            "--quality" => quality = Quality::from_name(v).unwrap_or_else(|| usage()),
            "--against" => {
                profile = *Bc7Profile::ALL.iter().find(|p| p.name() == v).unwrap_or_else(|| usage())
            }
            "--top" => top = v.parse().unwrap_or_else(|_| usage()),
            "--dump" => dump = Some(PathBuf::from(v)),
            _ => usage(),
        }
    }
    let name = image.unwrap_or_else(|| usage());
    let path = find_image(&name).unwrap_or_else(|| panic!("{name}.png not found"));
    let (rgba, w, h, has_alpha, _) = load(&path);
    blocks::compare(&Input::new(rgba, w, h, has_alpha), quality, profile, top, dump.as_deref());
}

/// `dump --format F --image NAME --quality Q OUT`: kiln's blocks of one image, as written by
/// the `run` encoders (to check that a change leaves the output byte-identical).
fn dump_cmd(args: &[String]) {
    let (mut format, mut image, mut quality, mut out) = (TextureFormat::Bc7, None, Quality::Normal, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--format" => format = parse_format(it.next().unwrap_or_else(|| usage())),
            "--image" => image = it.next().cloned(),
            "--quality" => quality = it.next().and_then(|q| Quality::from_name(q)).unwrap_or_else(|| usage()),
            _ => out = Some(PathBuf::from(a)),
        }
    }
    let (Some(name), Some(out)) = (image, out) else { usage() };
    let path = find_image(&name).unwrap_or_else(|| panic!("{name}.png not found"));
    let (mut rgba, w, h, has_alpha, _) = load(&path);
    if format == TextureFormat::Bc1 {
        rgba.chunks_exact_mut(4).for_each(|p| p[3] = 255);
    }
    let blocks = Encoder::Kiln(quality).encode(format, &Input::new(rgba, w, h, has_alpha));
    std::fs::write(&out, blocks).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
}

fn parse_run(args: &[String]) -> RunArgs {
    let mut r = RunArgs {
        formats: FORMATS.to_vec(),
        images: None,
        skip: Vec::new(),
        only: Vec::new(),
        threads: vec![1, 2],
        runs: 3,
        budget: 2.0,
        min_sample: 0.05,
        json: PathBuf::from("target/bc-bench/run.json"),
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let v = it.next().unwrap_or_else(|| usage());
        match a.as_str() {
            "--formats" => r.formats = list(v).iter().map(|f| parse_format(f)).collect(),
            "--images" => r.images = Some(list(v)),
            "--skip" => r.skip = list(v),
            "--only" => r.only = list(v),
            "--threads" => {
                r.threads = list(v).iter().map(|t| t.parse().unwrap_or_else(|_| usage())).collect()
            }
            "--runs" => r.runs = v.parse().unwrap_or_else(|_| usage()),
            "--budget" => r.budget = v.parse().unwrap_or_else(|_| usage()),
            "--min-sample" => r.min_sample = v.parse().unwrap_or_else(|_| usage()),
            "--json" => r.json = PathBuf::from(v),
            _ => usage(),
        }
    }
    if r.threads.is_empty() || r.runs == 0 {
        usage();
    }
    r
}

/// `crate` or `crate:profile` matches.
fn matches(filters: &[String], e: &Encoder) -> bool {
    filters.iter().any(|f| match f.split_once(':') {
        Some((c, p)) => c == e.crate_name() && p == e.profile(),
        None => f == e.crate_name(),
    })
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `shared/fixtures/images/NAME.png` or `shared/reference/bc/inputs/NAME.png`.
fn find_image(name: &str) -> Option<PathBuf> {
    let shared = workspace_root().join("../shared");
    ["fixtures/images", "reference/bc/inputs"]
        .iter()
        .map(|d| shared.join(d).join(format!("{name}.png")))
        .find(|p| p.exists())
}

fn load_avg() -> [f64; 3] {
    let s = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let v: Vec<f64> = s.split_whitespace().take(3).filter_map(|x| x.parse().ok()).collect();
    [
        v.first().copied().unwrap_or(f64::NAN),
        v.get(1).copied().unwrap_or(f64::NAN),
        v.get(2).copied().unwrap_or(f64::NAN),
    ]
}

fn cpu_model() -> String {
    let s = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model =
        s.lines().find_map(|l| l.strip_prefix("model name")).map(|l| l.trim_start_matches([' ', '\t', ':']));
    let n = s.lines().filter(|l| l.starts_with("processor")).count();
    format!("{} × {n}", model.unwrap_or("unknown"))
}

/// `YYYY-MM-DD HH:MM` (UTC) of the system clock.
fn utc_now() -> String {
    let secs =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02}", rem / 3600, rem % 3600 / 60)
}

/// Loads an image as RGBA8; also whether it has alpha and whether it is gray.
fn load(path: &Path) -> (Vec<u8>, u32, u32, bool, bool) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let color = img.color();
    let rgba = img.to_rgba8();
    let (w, h) = rgba.dimensions();
    (rgba.into_raw(), w, h, color.has_alpha(), !color.has_color())
}

fn run(args: RunArgs, argv: &[String]) {
    let shared = workspace_root().join("../shared");
    if !shared.exists() {
        eprintln!("bc-bench: {} is absent: nothing to measure", shared.display());
        return;
    }
    let pools: Vec<rayon::ThreadPool> = args
        .threads
        .iter()
        .map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().expect("rayon pool"))
        .collect();
    let mut out = Run {
        started_utc: utc_now(),
        command: format!("bc-bench {}", argv.join(" ")),
        cpu: cpu_model(),
        load_avg_start: load_avg(),
        load_avg_end: [0.0; 3],
        records: Vec::new(),
    };
    eprintln!("bc-bench: {} UTC, load average {:?}, {}", out.started_utc, out.load_avg_start, out.cpu);
    for &format in &args.formats {
        let encoders: Vec<Encoder> = Encoder::all_for(format)
            .into_iter()
            .filter(|e| (args.only.is_empty() || matches(&args.only, e)) && !matches(&args.skip, e))
            .collect();
        let names: Vec<String> = match &args.images {
            Some(v) => v.iter().filter(|n| default_images(format).contains(&n.as_str())).cloned().collect(),
            None => default_images(format).iter().map(|s| s.to_string()).collect(),
        };
        for name in names {
            let Some(path) = find_image(&name) else {
                eprintln!("bc-bench: {name}.png not found under {}: skipped", shared.display());
                continue;
            };
            let (mut rgba, w, h, has_alpha, gray) = load(&path);
            if format == TextureFormat::Bc1 {
                // The anchors encode BC1 opaque (A = 255): no punch-through blocks from the peers.
                rgba.chunks_exact_mut(4).for_each(|p| p[3] = 255);
            }
            let kind = if name.ends_with("_normal") {
                "normal"
            } else if gray {
                "gray"
            } else if has_alpha {
                "rgba"
            } else {
                "rgb"
            };
            let input = Input::new(rgba, w, h, has_alpha);
            let load_now = load_avg()[0];
            let results = measure(format, &input, &encoders, &pools, &args);
            for (e, (timings, outputs)) in encoders.iter().zip(results) {
                let rec = score(format, &name, kind, &input, e, timings, &outputs, load_now);
                let t: Vec<String> = rec
                    .timings
                    .iter()
                    .map(|t| format!("{}T {:.3} Mpix/s", t.threads, (w * h) as f64 / t.best_s / 1e6))
                    .collect();
                eprintln!(
                    "{} {name:<21} {:<12} {:<17} psnr {:>6} {}{}",
                    rec.format,
                    rec.encoder,
                    rec.profile,
                    render::db(rec.psnr),
                    t.join("  "),
                    if rec.identical_across_threads { "" } else { "  (output differs across threads)" }
                );
                out.records.push(rec);
            }
        }
    }
    out.load_avg_end = load_avg();
    eprintln!("bc-bench: done, load average {:?}", out.load_avg_end);
    if let Some(dir) = args.json.parent() {
        std::fs::create_dir_all(dir).ok();
    }
    let text = serde_json::to_string_pretty(&out).expect("json");
    std::fs::write(&args.json, text).unwrap_or_else(|e| panic!("{}: {e}", args.json.display()));
    eprintln!("bc-bench: wrote {}", args.json.display());
}

/// Times every encoder on every pool, round-robin; returns per encoder its timings and the
/// output of each pool.
fn measure(
    format: TextureFormat,
    input: &Input,
    encoders: &[Encoder],
    pools: &[rayon::ThreadPool],
    args: &RunArgs,
) -> Vec<(Vec<Timing>, Vec<Vec<u8>>)> {
    let mut results: Vec<(Vec<Timing>, Vec<Vec<u8>>)> =
        encoders.iter().map(|_| (Vec::new(), Vec::new())).collect();
    for (pool, &threads) in pools.iter().zip(&args.threads) {
        let mut best = vec![f64::INFINITY; encoders.len()];
        let mut spent = vec![0f64; encoders.len()];
        let mut samples = vec![0usize; encoders.len()];
        let mut calls = vec![1usize; encoders.len()];
        let mut first: Vec<Option<Vec<u8>>> = vec![None; encoders.len()];
        for s in 0..args.runs {
            for (i, e) in encoders.iter().enumerate() {
                if s > 0 && spent[i] >= args.budget {
                    continue;
                }
                let (secs, blocks) = sample(pool, calls[i], || e.encode(format, input));
                spent[i] += secs * calls[i] as f64;
                if first[i].is_none() {
                    first[i] = Some(blocks);
                    if secs < args.min_sample {
                        // A fast encoder: the first call was a warm-up; from now on a sample is
                        // a batch of calls lasting at least min_sample.
                        calls[i] = ((args.min_sample / secs.max(1e-9)).ceil() as usize).clamp(1, 100_000);
                        let (secs, _) = sample(pool, calls[i], || e.encode(format, input));
                        spent[i] += secs * calls[i] as f64;
                        best[i] = secs;
                        samples[i] += 1;
                        continue;
                    }
                }
                best[i] = best[i].min(secs);
                samples[i] += 1;
            }
        }
        for i in 0..encoders.len() {
            results[i].0.push(Timing { threads, best_s: best[i], samples: samples[i], calls: calls[i] });
            results[i].1.push(first[i].take().expect("one sample"));
        }
    }
    results
}

/// Seconds per call of a batch of `calls` calls of `f` in `pool`, and the last output.
fn sample(pool: &rayon::ThreadPool, calls: usize, f: impl Fn() -> Vec<u8> + Send + Sync) -> (f64, Vec<u8>) {
    let t0 = Instant::now();
    let mut out = Vec::new();
    pool.install(|| {
        for _ in 0..calls {
            out = std::hint::black_box(f());
        }
    });
    (t0.elapsed().as_secs_f64() / calls as f64, out)
}

#[allow(clippy::too_many_arguments)]
fn score(
    format: TextureFormat,
    name: &str,
    kind: &str,
    input: &Input,
    e: &Encoder,
    timings: Vec<Timing>,
    outputs: &[Vec<u8>],
    load_avg: f64,
) -> Record {
    let blocks = &outputs[0];
    let (pw, ph) = (input.padded_width as usize, input.padded_height as usize);
    assert_eq!(
        blocks.len(),
        format.level_bytes(pw as u32, ph as u32),
        "{} {} output size",
        e.crate_name(),
        e.profile()
    );
    let (w, h) = (input.width as usize, input.height as usize);
    let crop = |v: &[f32]| -> Vec<f32> {
        (0..h).flat_map(|y| v[y * pw * 4..(y * pw + w) * 4].iter().copied()).collect()
    };
    let exact = crop(&quality::decode_exact(format, blocks, pw, ph));
    let u8s: Vec<f32> = kiln_bake::bc::decode(format, blocks, pw as u32, ph as u32)
        .expect("decode")
        .iter()
        .map(|&v| v as f32)
        .collect();
    let u8s = crop(&u8s);
    let chans: &[usize] = match format {
        TextureFormat::Bc4 => &[0],
        TextureFormat::Bc5 => &[0, 1],
        _ => &[0, 1, 2],
    };
    let alpha = matches!(format, TextureFormat::Bc3 | TextureFormat::Bc7) && input.has_alpha;
    Record {
        format: format.name().to_ascii_uppercase(),
        image: name.to_string(),
        kind: kind.to_string(),
        width: input.width,
        height: input.height,
        encoder: e.crate_name().to_string(),
        profile: e.profile().to_string(),
        psnr: quality::psnr(&input.rgba, &exact, chans),
        psnr_8bit: quality::psnr(&input.rgba, &u8s, chans),
        psnr_a: alpha.then(|| quality::psnr(&input.rgba, &exact, &[3])),
        normal_deg: (kind == "normal" && format == TextureFormat::Bc5)
            .then(|| quality::normal_angle_deg(&input.rgba, &exact)),
        timings,
        identical_across_threads: outputs.iter().all(|o| o == blocks),
        load_avg,
    }
}
