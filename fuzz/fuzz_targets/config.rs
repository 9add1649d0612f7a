//! libFuzzer target: arbitrary bytes as an asset's `*.bake.toml`, through the config loader
//! `kiln bake` uses (`kiln::config`).
//! Checks: no panic; an error's first line names the file (`kiln config` prints it as
//! `kiln: <file>:<line>:<col>: ...`; further lines are source context starting with `   |`); an
//! accepted config re-serialises to TOML.
//! The same corpus is replayed through `kiln config` by `cli/tests/fuzz_config_corpus.rs`.
#![no_main]

use kiln::config;
use std::path::PathBuf;
use std::sync::OnceLock;

/// A private folder for the file under test (no `kiln.toml` or `.git` above it in /dev/shm or
/// the temp folder, so only the input itself is read).
fn file() -> &'static PathBuf {
    static FILE: OnceLock<PathBuf> = OnceLock::new();
    FILE.get_or_init(|| {
        let base =
            if std::path::Path::new("/dev/shm").is_dir() { "/dev/shm".into() } else { std::env::temp_dir() };
        let dir = base.join(format!("kiln-fuzz-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("asset.bake.toml")
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let file = file();
    std::fs::write(file, data).unwrap();
    match config::load_asset(file, &[]) {
        Ok(asset) => {
            toml::to_string_pretty(&asset.config).expect("a resolved config serialises");
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with(&file.display().to_string()), "error does not name the file: {msg:?}");
            assert!(msg.lines().skip(1).all(|l| l.starts_with("   |")), "error spans lines: {msg:?}");
        }
    }
});
