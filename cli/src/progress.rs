//! Progress bars: shown on a terminal, silent in CI (no TTY) or with `--quiet`.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::collections::HashMap;
use std::io::IsTerminal;
use std::sync::Mutex;

/// A progress bar over `total` units, hidden when stderr is not a terminal or `quiet` is set.
pub fn bar(total: u64, label: &str, quiet: bool) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    if quiet || !std::io::stderr().is_terminal() {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) = ProgressStyle::with_template("{prefix:>10} [{bar:40}] {pos}/{len} {elapsed} {msg}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(label.to_string());
    pb
}

/// One bar per asset being baked, stacked ([`kiln::pipeline::Progress`]).
pub struct AssetBars {
    multi: MultiProgress,
    bars: Mutex<HashMap<String, ProgressBar>>,
}

impl AssetBars {
    /// Bars on stderr, hidden when it is not a terminal or `quiet` is set.
    pub fn new(quiet: bool) -> AssetBars {
        let multi = if quiet || !std::io::stderr().is_terminal() {
            MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
        } else {
            MultiProgress::new()
        };
        AssetBars { multi, bars: Mutex::new(HashMap::new()) }
    }

    /// Removes every bar from the terminal.
    pub fn clear(&self) {
        let _ = self.multi.clear();
    }

    fn with(&self, asset: &str, f: impl FnOnce(&ProgressBar)) {
        if let Some(b) = self.bars.lock().ok().as_ref().and_then(|m| m.get(asset)) {
            f(b);
        }
    }
}

impl kiln::pipeline::Progress for AssetBars {
    fn start(&self, asset: &str, stages: u64) {
        let b = self.multi.add(bar(stages, asset, false));
        if let Ok(mut m) = self.bars.lock() {
            m.insert(asset.to_string(), b);
        }
    }

    fn stage(&self, asset: &str, name: &str) {
        self.with(asset, |b| b.set_message(name.to_string()));
    }

    fn advance(&self, asset: &str) {
        self.with(asset, |b| b.inc(1));
    }

    fn finish(&self, asset: &str) {
        if let Some(b) = self.bars.lock().ok().and_then(|mut m| m.remove(asset)) {
            b.finish_and_clear();
        }
    }
}

/// One bar driven by a library computation ([`kiln::tools::Meter`]).
pub struct BarMeter(ProgressBar);

impl BarMeter {
    /// A bar labelled `label`, hidden when stderr is not a terminal or `quiet` is set.
    pub fn new(label: &str, quiet: bool) -> BarMeter {
        BarMeter(bar(0, label, quiet))
    }
}

impl kiln::tools::Meter for BarMeter {
    fn begin(&self, total: u64) {
        self.0.set_length(total);
    }

    fn add(&self, n: u64) {
        self.0.inc(n);
    }

    fn end(&self) {
        self.0.finish_and_clear();
    }
}
