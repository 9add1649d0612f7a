//! The single-file subcommands (`kiln ao`, `kiln normal`, `kiln atlas`, `kiln compress`,
//! `kiln mips`, `kiln decode`, `kiln info`) as library calls: each takes a request of plain
//! settings, checks it, reads, computes, writes its outputs atomically and returns the figures
//! of its report. The CLI maps its flags onto the request and prints the figures.

pub mod ao;
pub mod atlas;
pub mod compress;
pub mod decode;
pub mod info;
pub mod mips;
pub mod normal;

/// Told how far a long computation is, e.g. to drive a progress bar. Every method has an empty
/// default; `()` is the silent implementation.
pub trait Meter: Sync {
    /// The work has `total` units.
    fn begin(&self, _total: u64) {}
    /// `n` more units are done.
    fn add(&self, _n: u64) {}
    /// The work is over.
    fn end(&self) {}
}

impl Meter for () {}

/// The lower-cased extension of `path` ("" without one).
pub(crate) fn extension(path: &std::path::Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// Refuses a map edge outside what the rasterizer supports.
pub(crate) fn check_resolution(resolution: u32) -> Result<(), crate::Error> {
    if resolution == 0 || resolution > kiln_bake::raster::MAX_RESOLUTION {
        return Err(crate::Error::Input(format!(
            "--resolution: {resolution} is out of range (1..={})",
            kiln_bake::raster::MAX_RESOLUTION
        )));
    }
    Ok(())
}
