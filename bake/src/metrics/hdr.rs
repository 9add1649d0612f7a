//! Quality of HDR (float) images, as the published BC6H comparisons measure it.
//!
//! - **RMSLE**: the root mean square over texels and R, G, B of `log2(1 + x)` decoded minus
//!   source (per channel; signed values as `sign(x)·log2(1 + |x|)`, so negatives count too).
//! - **Tone-mapped PSNR** at an exposure of `ev` stops: both images mapped by
//!   `255 · clamp((2^ev · x)^(1/2.2), 0, 1)` (no quantization), PSNR over R, G, B with peak 255.
//!   −4, 0 and +4 EV together see the darks, the mid-tones and the highlights.
//! - **Max relative error**: the largest `|decoded − source| / max(|source|, 2^-10)` over texels
//!   and channels (the floor keeps values near zero from dominating).
//!
//! Inputs are RGB triples (`3 · texels` values). Cost: one pass per figure.

/// The exposures at which [`HdrQuality::tone_mapped_psnr`] is measured.
pub const EXPOSURES: [f32; 3] = [-4.0, 0.0, 4.0];

/// The figures of a decoded HDR image against its source.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HdrQuality {
    /// RMSLE on `log2(1 + x)` per channel.
    pub rmsle: f64,
    /// Tone-mapped PSNR (dB) at [`EXPOSURES`]; `f64::INFINITY` when equal.
    pub tone_mapped_psnr: [f64; 3],
    /// Largest relative error.
    pub max_relative_error: f64,
}

fn log_value(x: f32) -> f64 {
    let x = x as f64;
    x.signum() * (1.0 + x.abs()).log2()
}

fn tone_map(x: f32, scale: f64) -> f64 {
    255.0 * (x as f64 * scale).max(0.0).powf(1.0 / 2.2).min(1.0)
}

/// The figures of `decoded` against `source` (both RGB, same length, finite).
pub fn hdr_quality(source: &[f32], decoded: &[f32]) -> HdrQuality {
    assert_eq!(source.len(), decoded.len(), "hdr_quality: images differ in size");
    let n = source.len().max(1) as f64;
    let mut sq_log = 0f64;
    let mut sq_tm = [0f64; 3];
    let mut max_rel = 0f64;
    let scales = EXPOSURES.map(|ev| 2f64.powf(ev as f64));
    for (&s, &d) in source.iter().zip(decoded) {
        let dl = log_value(d) - log_value(s);
        sq_log += dl * dl;
        for (k, &scale) in scales.iter().enumerate() {
            let dt = tone_map(d, scale) - tone_map(s, scale);
            sq_tm[k] += dt * dt;
        }
        let rel = (d as f64 - s as f64).abs() / (s.abs() as f64).max(1.0 / 1024.0);
        max_rel = max_rel.max(rel);
    }
    HdrQuality {
        rmsle: (sq_log / n).sqrt(),
        tone_mapped_psnr: sq_tm.map(|e| super::psnr_of_mse(e / n, 255.0)),
        max_relative_error: max_rel,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_answers() {
        let same = hdr_quality(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]);
        assert_eq!(same.rmsle, 0.0);
        assert!(same.tone_mapped_psnr.iter().all(|p| p.is_infinite()));
        assert_eq!(same.max_relative_error, 0.0);
        // log2(1 + 3) - log2(1 + 1) = 1 on one of three values.
        let q = hdr_quality(&[1.0, 0.0, 0.0], &[3.0, 0.0, 0.0]);
        assert!((q.rmsle - (1.0f64 / 3.0).sqrt()).abs() < 1e-12, "{}", q.rmsle);
        assert!((q.max_relative_error - 2.0).abs() < 1e-12);
        // At 0 EV both 1 and 3 saturate (255): no error; at -4 EV they differ.
        assert!(q.tone_mapped_psnr[1].is_infinite());
        assert!(q.tone_mapped_psnr[0].is_finite());
    }
}
