//! Reconstruction filters and the per-axis polyphase tap tables built from them.
//!
//! Coordinates: texel `j` of an axis of `n` texels covers the interval `[j, j+1)`, its centre is
//! `j + 0.5` (the glTF convention of DESIGN.md). Downsampling `n → m` texels maps output texel `i`
//! to the input interval `[i·s, (i+1)·s)` with `s = n/m`, so the first and last output texels
//! cover exactly the first and last input texels: no half-texel shift for odd sizes (a 5-texel
//! axis goes to 2 texels of 2.5 input texels each). The filter is stretched by `s` and evaluated
//! at each input texel centre; the weights of one output texel are normalised to sum to 1
//! ("polyphase": every output texel has its own phase and its own weights).
//!
//! The box filter is integrated exactly over each input texel (area overlap), which makes it the
//! 2×2 average on even sizes and the exact area average on odd ones. The others are
//! point-sampled at texel centres:
//! - Kaiser-windowed sinc, half-width 3, α = 4, stretch 1 (nvtt's parameters; Kaiser 1966).
//! - Lanczos3: `sinc(x)·sinc(x/3)`, |x| < 3 (Turkowski 1990, "Filters for common resampling tasks").
//! - Mitchell–Netravali cubic with B = C = 1/3, |x| < 2 (Mitchell & Netravali 1988).
//!
//! Taps that fall outside the axis are folded back in by the axis's [`WrapMode`]. Building a table
//! costs O(m · taps); tables are tiny next to the images they filter.

use serde::{Deserialize, Serialize};

/// The mip filter (CLI `--filter`, TOML `filter`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum MipFilter {
    /// Area average: the 2×2 box of the textbook mip map (exact area weights on odd sizes).
    Box,
    /// Kaiser-windowed sinc (half-width 3, α = 4), nvtt's choice for quality mips.
    #[default]
    Kaiser,
    /// Lanczos, three lobes.
    #[serde(alias = "lanczos3")]
    #[cfg_attr(feature = "cli", value(alias = "lanczos3"))]
    Lanczos,
    /// Mitchell–Netravali cubic, B = C = 1/3.
    Mitchell,
}

impl MipFilter {
    /// All filters, in CLI order.
    pub const ALL: [MipFilter; 4] =
        [MipFilter::Box, MipFilter::Kaiser, MipFilter::Lanczos, MipFilter::Mitchell];

    /// The name used on the command line and in TOML.
    pub fn name(self) -> &'static str {
        match self {
            MipFilter::Box => "box",
            MipFilter::Kaiser => "kaiser",
            MipFilter::Lanczos => "lanczos",
            MipFilter::Mitchell => "mitchell",
        }
    }

    /// Half-width of the filter in units of output texels.
    pub fn support(self) -> f64 {
        match self {
            MipFilter::Box => 0.5,
            MipFilter::Kaiser | MipFilter::Lanczos => 3.0,
            MipFilter::Mitchell => 2.0,
        }
    }

    /// The filter's value at `x` (output-texel units). For the box this is the indicator of
    /// [-0.5, 0.5); the tap builder integrates it instead of sampling it.
    pub fn evaluate(self, x: f64) -> f64 {
        let x = x.abs();
        match self {
            MipFilter::Box => {
                if x < 0.5 {
                    1.0
                } else {
                    0.0
                }
            }
            MipFilter::Kaiser => {
                const WIDTH: f64 = 3.0;
                const ALPHA: f64 = 4.0;
                let t = x / WIDTH;
                if t >= 1.0 {
                    0.0
                } else {
                    sinc(x) * bessel_i0(ALPHA * (1.0 - t * t).sqrt()) / bessel_i0(ALPHA)
                }
            }
            MipFilter::Lanczos => {
                if x >= 3.0 {
                    0.0
                } else {
                    sinc(x) * sinc(x / 3.0)
                }
            }
            MipFilter::Mitchell => {
                const B: f64 = 1.0 / 3.0;
                const C: f64 = 1.0 / 3.0;
                let (x2, x3) = (x * x, x * x * x);
                let v = if x < 1.0 {
                    (12.0 - 9.0 * B - 6.0 * C) * x3 + (-18.0 + 12.0 * B + 6.0 * C) * x2 + (6.0 - 2.0 * B)
                } else if x < 2.0 {
                    (-B - 6.0 * C) * x3
                        + (6.0 * B + 30.0 * C) * x2
                        + (-12.0 * B - 48.0 * C) * x
                        + (8.0 * B + 24.0 * C)
                } else {
                    0.0
                };
                v / 6.0
            }
        }
    }
}

impl std::str::FromStr for MipFilter {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "box" => Ok(MipFilter::Box),
            "kaiser" => Ok(MipFilter::Kaiser),
            "lanczos" | "lanczos3" => Ok(MipFilter::Lanczos),
            "mitchell" => Ok(MipFilter::Mitchell),
            _ => Err(format!("unknown filter '{s}' (use box, kaiser, lanczos or mitchell)")),
        }
    }
}

/// What a filter tap beyond an edge reads (CLI `--wrap`, `--wrap-u`, `--wrap-v`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum WrapMode {
    /// The opposite edge (tileable textures stay tileable).
    #[serde(alias = "wrap")]
    #[cfg_attr(feature = "cli", value(alias = "wrap"))]
    Repeat,
    /// The edge texel.
    Clamp,
    /// The image mirrored about its edge, edge texel included once (GL `MIRRORED_REPEAT`:
    /// texel −1 reads texel 0). nvtt's default, and the safe choice for non-tiling textures.
    #[default]
    Mirror,
}

impl WrapMode {
    /// The name used on the command line and in TOML.
    pub fn name(self) -> &'static str {
        match self {
            WrapMode::Repeat => "repeat",
            WrapMode::Clamp => "clamp",
            WrapMode::Mirror => "mirror",
        }
    }

    /// Folds texel index `j` (any integer) into `0..n` (`n ≥ 1`).
    #[inline]
    pub fn resolve(self, j: i64, n: i64) -> i64 {
        match self {
            WrapMode::Repeat => j.rem_euclid(n),
            WrapMode::Clamp => j.clamp(0, n - 1),
            WrapMode::Mirror => {
                let period = 2 * n;
                let k = j.rem_euclid(period);
                if k < n {
                    k
                } else {
                    period - 1 - k
                }
            }
        }
    }
}

impl std::str::FromStr for WrapMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "repeat" | "wrap" => Ok(WrapMode::Repeat),
            "clamp" => Ok(WrapMode::Clamp),
            "mirror" => Ok(WrapMode::Mirror),
            _ => Err(format!("unknown wrap mode '{s}' (use repeat, clamp or mirror)")),
        }
    }
}

/// Both enums print as their [`MipFilter::name`] / [`WrapMode::name`].
macro_rules! display_by_name {
    ($($t:ty),*) => {$(
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    )*};
}
display_by_name!(MipFilter, WrapMode);

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-9 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        px.sin() / px
    }
}

/// Modified Bessel function of the first kind, order 0, by its power series (converges fast for
/// the arguments ≤ 4 the Kaiser window uses).
fn bessel_i0(x: f64) -> f64 {
    let q = x * x / 4.0;
    let (mut sum, mut term, mut k) = (1.0, 1.0, 1.0);
    while term > sum * 1e-17 {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// The taps of every output texel of one axis: output `i` reads input texels
/// `index[start[i]..start[i+1]]` with weights `weight[start[i]..start[i+1]]` (summing to 1).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisTaps {
    /// Offsets into `index`/`weight`, one more than there are output texels.
    pub start: Vec<u32>,
    /// Input texel indices, already folded by the wrap mode, ascending within one output.
    pub index: Vec<u32>,
    /// Normalised weights.
    pub weight: Vec<f32>,
}

impl AxisTaps {
    /// Number of output texels.
    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// Whether there are no output texels (never, for tables built by [`AxisTaps::new`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The (indices, weights) of output texel `i`.
    #[inline]
    pub fn taps(&self, i: usize) -> (&[u32], &[f32]) {
        let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
        (&self.index[a..b], &self.weight[a..b])
    }

    /// The table for resampling `src` texels to `dst` texels (`1 ≤ dst ≤ src`) with `filter`,
    /// folding out-of-range taps by `wrap`.
    pub fn new(src: u32, dst: u32, filter: MipFilter, wrap: WrapMode) -> AxisTaps {
        assert!(src >= 1 && dst >= 1 && dst <= src, "AxisTaps::new({src}, {dst})");
        let mut start = Vec::with_capacity(dst as usize + 1);
        let mut index = Vec::new();
        let mut weight = Vec::new();
        start.push(0u32);
        for i in 0..dst as i64 {
            let mut taps: Vec<(i64, f64)> = unfolded_taps(src, dst, filter, i)
                .into_iter()
                .map(|(j, w)| (wrap.resolve(j, src as i64), w))
                .collect();
            // Merge taps that wrap onto the same texel, keep ascending order for locality.
            taps.sort_by_key(|t| t.0);
            let mut merged: Vec<(i64, f64)> = Vec::with_capacity(taps.len());
            for &(j, w) in &taps {
                match merged.last_mut() {
                    Some(last) if last.0 == j => last.1 += w,
                    _ => merged.push((j, w)),
                }
            }
            merged.retain(|t| t.1 != 0.0);
            let sum: f64 = merged.iter().map(|t| t.1).sum();
            for &(j, w) in &merged {
                index.push(j as u32);
                weight.push((w / sum) as f32);
            }
            start.push(index.len() as u32);
        }
        AxisTaps { start, index, weight }
    }
}

/// The non-zero filter weights of output texel `i` of an `src → dst` axis, at *unfolded* input
/// texel indices `j` (ascending, possibly outside `0..src`), not yet normalised.
fn unfolded_taps(src: u32, dst: u32, filter: MipFilter, i: i64) -> Vec<(i64, f64)> {
    let scale = src as f64 / dst as f64;
    let radius = filter.support() * scale;
    let centre = (i as f64 + 0.5) * scale;
    let lo = (centre - radius).floor() as i64 - 1;
    let hi = (centre + radius).ceil() as i64 + 1;
    (lo..=hi)
        .filter_map(|j| {
            let w = match filter {
                MipFilter::Box => {
                    let (a, b) = (centre - 0.5 * scale, centre + 0.5 * scale);
                    let overlap = (b.min(j as f64 + 1.0) - a.max(j as f64)).max(0.0);
                    overlap / scale
                }
                _ => filter.evaluate((j as f64 + 0.5 - centre) / scale),
            };
            (w != 0.0).then_some((j, w))
        })
        .collect()
}

/// The taps of one axis as fixed-length runs over a *padded* row: every output texel `i` reads
/// the `taps` consecutive texels starting at `first[i]` of the row extended by `pad` texels on
/// the left and enough on the right ([`TapRuns::padded_len`]), the extension filled by the wrap
/// mode. Weights are stored `taps` per output texel (zero where a texel's run is shorter).
///
/// Compared with [`AxisTaps`], taps that fold onto the same texel stay separate (the padded row
/// holds the texel twice), so every output texel has the same tap count and a contiguous run:
/// the inner loops need no index loads. On a 2:1 axis every output texel has the same phase,
/// so one weight set serves the whole axis ([`TapRuns::uniform_stride`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TapRuns {
    /// Input texels.
    pub src: usize,
    /// Output texels.
    pub dst: usize,
    /// Taps per output texel.
    pub taps: usize,
    /// Padding texels before input texel 0.
    pub pad: usize,
    /// Padding texels after the last input texel.
    pub pad_right: usize,
    /// First padded texel of each output texel's run.
    pub first: Vec<u32>,
    /// `taps` normalised weights per output texel.
    pub weight: Vec<f32>,
    /// Wrap mode the padding follows.
    pub wrap: WrapMode,
}

impl TapRuns {
    /// The runs for resampling `src` texels to `dst` texels (`1 ≤ dst ≤ src`) with `filter`. A
    /// 1-texel axis is the identity (every tap folds onto its only texel).
    pub fn new(src: u32, dst: u32, filter: MipFilter, wrap: WrapMode) -> TapRuns {
        assert!(src >= 1 && dst >= 1 && dst <= src, "TapRuns::new({src}, {dst})");
        let (n, m) = (src as usize, dst as usize);
        if src == dst {
            return TapRuns {
                src: n,
                dst: m,
                taps: 1,
                pad: 0,
                pad_right: 0,
                first: (0..dst).collect(),
                weight: vec![1.0; m],
                wrap,
            };
        }
        let all: Vec<Vec<(i64, f64)>> = (0..m as i64).map(|i| unfolded_taps(src, dst, filter, i)).collect();
        let taps = all.iter().map(|t| (t.last().unwrap().0 - t[0].0 + 1) as usize).max().unwrap_or(1);
        let lowest = all.iter().map(|t| t[0].0).min().unwrap_or(0);
        let highest = all.iter().map(|t| t[0].0 + taps as i64).max().unwrap_or(0);
        let pad = (-lowest).max(0) as usize;
        let pad_right = (highest - n as i64).max(0) as usize;
        let mut first = Vec::with_capacity(m);
        let mut weight = vec![0f32; m * taps];
        for (i, t) in all.iter().enumerate() {
            let j0 = t[0].0;
            first.push((j0 + pad as i64) as u32);
            let sum: f64 = t.iter().map(|x| x.1).sum();
            for &(j, w) in t {
                weight[i * taps + (j - j0) as usize] = (w / sum) as f32;
            }
        }
        TapRuns { src: n, dst: m, taps, pad, pad_right, first, weight, wrap }
    }

    /// Length in texels of a padded row.
    pub fn padded_len(&self) -> usize {
        self.pad + self.src + self.pad_right
    }

    /// The `taps` weights of output texel `i`.
    #[inline]
    pub fn weights(&self, i: usize) -> &[f32] {
        &self.weight[i * self.taps..(i + 1) * self.taps]
    }

    /// The input texel (in `0..src`) that padded texel `p` holds.
    #[inline]
    pub fn source(&self, p: usize) -> usize {
        self.wrap.resolve(p as i64 - self.pad as i64, self.src as i64) as usize
    }

    /// Whether the axis is one fixed stencil of stride 2: all output texels share one weight set
    /// and output `i` starts at `first[0] + 2i` (every 2:1 axis, and any axis with one output).
    pub fn is_uniform_halving(&self) -> bool {
        let w0 = self.weights(0);
        (1..self.dst).all(|i| {
            self.first[i] as usize == self.first[0] as usize + 2 * i
                && self.weights(i).iter().zip(w0).all(|(a, b)| a.to_bits() == b.to_bits())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_on_even_axis_is_pairwise_average() {
        let t = AxisTaps::new(8, 4, MipFilter::Box, WrapMode::Mirror);
        for i in 0..4 {
            let (idx, w) = t.taps(i);
            assert_eq!(idx, &[2 * i as u32, 2 * i as u32 + 1]);
            assert_eq!(w, &[0.5, 0.5]);
        }
    }

    #[test]
    fn box_on_odd_axis_uses_area_weights() {
        // 5 → 2: output 0 covers [0, 2.5): texels 0, 1 fully and half of 2.
        let t = AxisTaps::new(5, 2, MipFilter::Box, WrapMode::Clamp);
        let (idx, w) = t.taps(0);
        assert_eq!(idx, &[0, 1, 2]);
        assert!((w[0] - 0.4).abs() < 1e-7 && (w[1] - 0.4).abs() < 1e-7 && (w[2] - 0.2).abs() < 1e-7);
        let (idx, _) = t.taps(1);
        assert_eq!(idx, &[2, 3, 4]);
    }

    #[test]
    fn weights_are_symmetric_and_normalised() {
        for f in MipFilter::ALL {
            for (src, dst) in [(16u32, 8u32), (7, 3), (1023, 511), (3, 1)] {
                let t = AxisTaps::new(src, dst, f, WrapMode::Mirror);
                for i in 0..dst as usize {
                    let s: f32 = t.taps(i).1.iter().sum();
                    assert!((s - 1.0).abs() < 1e-5, "{f} {src}->{dst} texel {i}: sum {s}");
                }
                // Mirror symmetry of the whole table: output i and output dst-1-i are reflections.
                let a = t.taps(0);
                let b = t.taps(dst as usize - 1);
                let mut wa: Vec<f32> = a.1.to_vec();
                let mut wb: Vec<f32> = b.1.to_vec();
                wb.reverse();
                wa.iter_mut().zip(&wb).for_each(|(x, y)| *x -= y);
                assert!(wa.iter().all(|d| d.abs() < 1e-6), "{f} {src}->{dst} is shifted");
            }
        }
    }

    #[test]
    fn filter_shapes() {
        assert!((MipFilter::Lanczos.evaluate(0.0) - 1.0).abs() < 1e-12);
        assert!(MipFilter::Lanczos.evaluate(1.0).abs() < 1e-12);
        assert!((MipFilter::Mitchell.evaluate(0.0) - 8.0 / 9.0).abs() < 1e-12);
        assert!(MipFilter::Mitchell.evaluate(2.0).abs() < 1e-12);
        assert!((MipFilter::Kaiser.evaluate(0.0) - 1.0).abs() < 1e-12);
        assert!(MipFilter::Kaiser.evaluate(3.0).abs() < 1e-12);
        assert!((bessel_i0(1.0) - 1.266_065_877_752_008).abs() < 1e-12);
    }

    #[test]
    fn wrap_modes_fold_indices() {
        assert_eq!(WrapMode::Repeat.resolve(-1, 4), 3);
        assert_eq!(WrapMode::Repeat.resolve(4, 4), 0);
        assert_eq!(WrapMode::Clamp.resolve(-3, 4), 0);
        assert_eq!(WrapMode::Mirror.resolve(-1, 4), 0);
        assert_eq!(WrapMode::Mirror.resolve(-2, 4), 1);
        assert_eq!(WrapMode::Mirror.resolve(4, 4), 3);
        assert_eq!(WrapMode::Mirror.resolve(9, 4), 1);
        assert_eq!(WrapMode::Mirror.resolve(0, 1), 0);
        assert_eq!(WrapMode::Mirror.resolve(-5, 1), 0);
    }
}
