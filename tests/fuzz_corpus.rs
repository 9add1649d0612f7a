//! Replays every file of `fuzz/corpus/<target>/` through the checks the fuzz targets run
//! (`fuzz/src/lib.rs`, included here), without a fuzzer: the corpus (seeds, minimised fuzzer
//! finds and frozen crash inputs) becomes a regular test CI runs on stable.

#[path = "../fuzz/src/lib.rs"]
mod checks;

use std::path::Path;

/// Runs `check` on every file of `fuzz/corpus/<target>`; fails when the folder is empty.
fn replay(target: &str, check: fn(&[u8])) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus").join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: no corpus files", dir.display());
    for f in &files {
        let data = std::fs::read(f).unwrap();
        let result = std::panic::catch_unwind(|| check(&data));
        assert!(result.is_ok(), "{target}: corpus file {} fails its check", f.display());
    }
    eprintln!("{target}: {} corpus files replayed", files.len());
}

/// One test per fuzz target, `<target>_corpus_replays_clean`, replaying `fuzz/corpus/<target>`
/// through `checks::<target>`.
macro_rules! corpus_tests {
    ($($test:ident => $target:ident),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                replay(stringify!($target), checks::$target);
            }
        )*
    };
}

corpus_tests! {
    obj_corpus_replays_clean => obj,
    gltf_corpus_replays_clean => gltf,
    raster_corpus_replays_clean => raster,
    dds_corpus_replays_clean => dds,
    ktx2_corpus_replays_clean => ktx2,
    bc_corpus_replays_clean => bc,
    atlas_corpus_replays_clean => atlas,
}
