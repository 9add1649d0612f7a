//! Issue 17: two bakes of one output folder at once never interleave (the `.kiln.lock` beside
//! the stamp), and a bake whose write fails (EFBIG under a file-size limit) exits 2 naming the
//! file and leaves the previous outputs and stamp exactly as they were (everything is staged,
//! then renamed into place, the stamp last).

mod support;
use std::path::{Path, PathBuf};
use support::*;

/// An asset `dir/a/a.bake.toml` (the crate's low mesh with its UVs, a small AO map, so a bake
/// takes a moment and writes several files).
fn asset(tag: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(&format!("staging-{tag}"));
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::copy(fixtures().join("crate/crate_low.obj"), dir.join("a/low.obj")).unwrap();
    let config = write(
        &dir,
        "a/a.bake.toml",
        "schema = 1\n[inputs]\nlow = \"low.obj\"\n[atlas]\nuse_existing_uvs = true\n\
         [maps.ao]\nsamples = 8\nresolution = 128\n",
    );
    (dir, config)
}

/// The files of a baked folder whose bytes do not depend on timing (the reports hold bake times).
fn timeless(snapshot: Vec<(String, Vec<u8>)>) -> Vec<(String, String)> {
    snapshot
        .into_iter()
        .filter(|(name, _)| {
            !name.ends_with("report.json")
                && !name.ends_with("report.html")
                && !name.ends_with(".kiln-stamp.json")
        })
        .map(|(name, bytes)| (name, format!("{:x}", fnv(&bytes))))
        .collect()
}

/// A cheap fingerprint for comparing files (FNV-1a, 64-bit).
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x100000001b3))
}

fn stamp(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("a/.kiln-stamp.json")).unwrap()).unwrap()
}

#[test]
fn two_bakes_of_one_folder_at_once_end_as_one_bake() {
    let (dir, config) = asset("concurrent");
    let reference = dir.join("reference");
    run_expect(&dir, &["bake", config.to_str().unwrap(), "--out", reference.to_str().unwrap()], 0);
    let shared = dir.join("shared");
    for round in 0..3 {
        let spawn = || {
            kiln()
                .current_dir(&dir)
                .args(["bake", config.to_str().unwrap(), "--out", shared.to_str().unwrap(), "--force"])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (first, second) = (spawn(), spawn());
        for child in [first, second] {
            let o = child.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            match o.status.code() {
                Some(0) => {}
                Some(2) => assert!(stderr.contains("another kiln bake is writing this folder"), "{stderr}"),
                _ => panic!("round {round}: {:?} {stderr}", o.status),
            }
        }
        let ours = snapshot(&shared.join("a"));
        let names: Vec<&str> = ours.iter().map(|(n, _)| n.as_str()).collect();
        assert!(!names.iter().any(|n| n.starts_with(".kiln-staging") || *n == ".kiln.lock"), "{names:?}");
        assert_eq!(timeless(ours), timeless(snapshot(&reference.join("a"))), "round {round}");
        assert_eq!(stamp(&shared)["input_hash"], stamp(&reference)["input_hash"]);
        // The stamp describes the files now there: a further run skips, and the gates pass.
        let o = run_in(&dir, &["bake", config.to_str().unwrap(), "--out", shared.to_str().unwrap()]);
        assert!(String::from_utf8_lossy(&o.stdout).contains("unchanged, skipped"), "{}", text(&o));
        run_expect(&dir, &["check", config.to_str().unwrap(), "--out", shared.to_str().unwrap()], 0);
    }
}

#[test]
fn a_bake_whose_write_fails_leaves_the_previous_outputs_and_stamp() {
    let (dir, config) = asset("full-disk");
    let out = dir.join("out");
    run_expect(&dir, &["bake", config.to_str().unwrap(), "--out", out.to_str().unwrap()], 0);
    let before = snapshot(&out);
    let largest = before.iter().map(|(_, b)| b.len()).max().unwrap() as u64;
    // A changed input, so the bake writes; a file-size limit below the largest output.
    let low = dir.join("a/low.obj");
    let mut bytes = std::fs::read(&low).unwrap();
    bytes.extend_from_slice(b"# edited\n");
    std::fs::write(&low, bytes).unwrap();
    let limit = largest / 2;
    let mut command = kiln();
    command.current_dir(&dir).args(["bake", config.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    // SAFETY: between fork and exec only async-signal-safe calls (setrlimit, signal) are made.
    unsafe {
        use std::os::unix::process::CommandExt;
        command.pre_exec(move || {
            let rlim = libc::rlimit { rlim_cur: limit, rlim_max: limit };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &rlim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            Ok(())
        });
    }
    let o = command.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let prefix = format!("kiln: {}/", out.join("a").display());
    assert!(stderr.starts_with(&prefix), "expected '{prefix}...': {stderr}");
    assert!(stderr.contains("cannot write: File too large"), "{stderr}");
    assert!(snapshot(&out) == before, "the previous outputs and stamp changed");
    // Without the limit the same bake goes through.
    let o = run_in(&dir, &["bake", config.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("a: baked"), "{}", text(&o));
}

#[test]
fn a_failed_first_bake_leaves_no_folder() {
    let (dir, config) = asset("first-fails");
    let out = dir.join("out");
    let mut command = kiln();
    command.current_dir(&dir).args(["bake", config.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    // SAFETY: as above.
    unsafe {
        use std::os::unix::process::CommandExt;
        command.pre_exec(|| {
            let rlim = libc::rlimit { rlim_cur: 16, rlim_max: 16 };
            libc::setrlimit(libc::RLIMIT_FSIZE, &rlim);
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            Ok(())
        });
    }
    let o = command.output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("File too large"), "{}", text(&o));
    let left: Vec<_> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().path()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// Gates are judged on the staged files; no row names the staging folder, which is gone after.
#[test]
fn golden_gate_rows_name_the_output_folder_not_the_staging_one() {
    let (dir, _) = asset("golden-subject");
    let golden = dir.join("golden");
    let first = write(
        &dir,
        "a/a.bake.toml",
        "schema = 1\n[inputs]\nlow = \"low.obj\"\n[atlas]\nuse_existing_uvs = true\n\
         [maps.ao]\nsamples = 8\nresolution = 128\n[output]\npng = true\n",
    );
    run_expect(&dir, &["bake", first.to_str().unwrap(), "--out", golden.to_str().unwrap()], 0);
    let gated = write(
        &dir,
        "a/a.bake.toml",
        "schema = 1\n[inputs]\nlow = \"low.obj\"\n[atlas]\nuse_existing_uvs = true\n\
         [maps.ao]\nsamples = 8\nresolution = 128\n[output]\npng = true\n\
         [gates.golden]\ndir = \"../golden/a\"\nmin_psnr = 30.0\n",
    );
    let out = dir.join("out");
    run_expect(&dir, &["bake", gated.to_str().unwrap(), "--out", out.to_str().unwrap()], 0);
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("a/report.json")).unwrap()).unwrap();
    let rows: Vec<&serde_json::Value> = report["gates"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|g| g["gate"].as_str().is_some_and(|n| n.starts_with("golden.")))
        .collect();
    assert!(!rows.is_empty(), "no golden gate rows: {}", report["gates"]);
    for g in rows {
        assert!(!g.to_string().contains(".kiln-staging"), "{g}");
        assert_eq!(g["passed"], true, "{g}");
    }
}
