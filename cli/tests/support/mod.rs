//! Helpers shared by the CLI's end-to-end tests.
#![allow(dead_code)]

pub mod example_asset;
pub mod rss;
pub mod tangent_cases;

// Where ../shared, the Python checkers and a browser are, and what a test does without them, is
// kiln-bake's test helper, included rather than copied.
#[path = "../../../bake/tests/support/mod.rs"]
mod bake_support;
#[allow(unused_imports)] // not every test binary that includes this module needs external inputs
pub use bake_support::{checker, missing, shared_path};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `kiln` binary under test.
pub fn kiln() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kiln"));
    c.env_remove("RAYON_NUM_THREADS");
    c
}

/// The subcommands `kiln --help` lists (without `help`), in its order.
pub fn subcommands() -> Vec<String> {
    let o = kiln().arg("--help").output().expect("kiln runs");
    assert!(o.status.success(), "{}", text(&o));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|c| c != "help")
        .collect()
}

/// Runs kiln with `args` in `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    kiln().current_dir(dir).args(args).output().expect("kiln runs")
}

/// Runs kiln with `args` in `dir` and asserts its exit code (printing its output when it differs).
pub fn run_expect(dir: &Path, args: &[&str], code: i32) -> Output {
    let o = run_in(dir, args);
    assert_eq!(o.status.code(), Some(code), "kiln {}: {}", args.join(" "), text(&o));
    o
}

/// Runs kiln with `args` in `dir` and asserts that it refuses: exit 2, `message` in its output.
pub fn assert_refused_in(dir: &Path, args: &[&str], message: &str) {
    let o = run_expect(dir, args, 2);
    assert!(text(&o).contains(message), "{}", text(&o));
}

/// A fresh, empty scratch folder for one test (with a `.git` marker so kiln.toml search stops
/// there).
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kiln-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(".git"), "").unwrap();
    dir
}

/// The repository's `fixtures/` folder.
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

/// stdout + stderr as text.
pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Writes `content` to `dir/rel`, creating folders.
pub fn write(dir: &Path, rel: &str, content: &str) -> PathBuf {
    let p = dir.join(rel);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, content).unwrap();
    p
}

/// Every file below `dir` (relative path, bytes), sorted.
pub fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        let Ok(rd) = std::fs::read_dir(dir) else { return };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.push((p.strip_prefix(base).unwrap().display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// `node` and an npm package of the repository's `node_modules` (`package.json`; `.ci/run`
/// installs them with `npm ci`), else [`missing`]: the node binary and the script
/// `tests/node/<script>` that uses the package.
pub fn node_checker(script: &str, package: &str) -> Option<(PathBuf, PathBuf)> {
    let root = bake_support::workspace();
    let Some(node) = std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())
        .map(|d| d.join("node"))
        .find(|p| p.is_file())
    else {
        return missing("node (apt-get install -y nodejs)");
    };
    if !root.join("node_modules").join(package).join("package.json").is_file() {
        return missing(&format!("the npm package {package} in node_modules (npm ci)"));
    }
    Some((node, root.join("tests/node").join(script)))
}
