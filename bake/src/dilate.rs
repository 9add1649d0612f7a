//! Dilation: texels outside every chart take the value of the nearest chart texel, up to a given
//! number of texels away, so bilinear filtering and mip-mapping never pull background colour
//! into a chart (the "edge padding" every baker applies).
//!
//! Method: nearest-seed propagation (Danielsson 1980, *Euclidean Distance Mapping*, in its
//! propagating form). Each pass grows the filled region by one texel (8-connected); a new texel
//! adopts, among the seeds of its already-filled 8 neighbours, the chart texel nearest to it in
//! Euclidean distance (ties: the lowest texel index). After `radius` passes every texel within
//! chessboard distance `radius` of a chart is filled, with the value of (almost always exactly)
//! its nearest chart texel. Values are copied, never averaged, so data maps (normals, AO, masks)
//! stay valid.
//!
//! Deterministic for any thread count (each pass reads only the previous pass). Cost: one scan of
//! the image for the chart borders, then O(texels filled) neighbour tests (each pass visits only
//! the neighbours of the texels the pass before filled); memory 5 bytes per texel.

use crate::image::Image;
use rayon::prelude::*;

const NONE: u32 = u32::MAX;

/// Fills the texels of `image` where `covered` is false from the nearest covered texel within
/// `radius` texels (chessboard distance), and marks them covered. `covered` is row-major, one
/// entry per texel. Texels farther than `radius` from every chart keep their value.
///
/// # Panics
/// If `covered.len()` is not `width * height`.
pub fn dilate(image: &mut Image, covered: &mut [bool], radius: u32) {
    let (w, h) = (image.width as usize, image.height as usize);
    assert_eq!(covered.len(), w * h, "coverage mask size does not match the image");
    let seeds = nearest_seeds(covered, w, h, radius);
    let c = image.channels as usize;
    for (i, &s) in seeds.iter().enumerate() {
        if !covered[i] && s != NONE {
            let s = s as usize;
            for k in 0..c {
                image.data[i * c + k] = image.data[s * c + k];
            }
            covered[i] = true;
        }
    }
}

/// For each texel: the index of the chart texel whose value it takes (itself when covered),
/// or `u32::MAX` when it lies more than `radius` texels from every chart.
///
/// Pass k only has to look at the empty neighbours of the texels pass k−1 filled (a texel next
/// to an older one was filled by pass k−1 already), so after one scan for the chart borders
/// the work is proportional to the dilated band, not to `radius` × the whole image. Within a
/// pass every candidate reads only the state the previous pass left: the result does not
/// depend on the order of the candidates or on the thread count.
pub fn nearest_seeds(covered: &[bool], width: usize, height: usize, radius: u32) -> Vec<u32> {
    let mut seeds: Vec<u32> =
        covered.iter().enumerate().map(|(i, &c)| if c { i as u32 } else { NONE }).collect();
    if radius == 0 || width == 0 || height == 0 {
        return seeds;
    }
    // Pass 0's frontier: chart texels with an empty neighbour, found row by row (rows in
    // parallel, each in index order, so the list comes out sorted).
    let mut frontier: Vec<usize> = (0..height)
        .into_par_iter()
        .flat_map_iter(|y| {
            let row = |r: usize| &covered[r * width..(r + 1) * width];
            let here = row(y);
            // Texels beyond the image border are not neighbours: a missing row or column stands
            // in as the texel's own, which `here` already requires covered.
            let above = if y > 0 { row(y - 1) } else { here };
            let below = if y + 1 < height { row(y + 1) } else { here };
            // Column x of the 3-row band is full when all its texels are covered; a texel is on
            // the frontier when it is covered and a column of its 3×3 block is not full. Byte
            // ANDs instead of per-texel slice scans (the hot spot of the scan).
            let full: Vec<bool> = here.iter().zip(above).zip(below).map(|((&h, &a), &b)| h & a & b).collect();
            (0..width)
                .filter(move |&x| {
                    let left = full[x.saturating_sub(1)];
                    let right = full[(x + 1).min(width - 1)];
                    here[x] && !(left & full[x] & right)
                })
                .map(move |x| y * width + x)
        })
        .collect();
    let mut queued = vec![false; seeds.len()];
    // Texel indices fit in u32 (seeds are u32), so row and column come from one multiply.
    let div = DivWidth::new(width as u32);
    for _ in 0..radius {
        let mut candidates: Vec<usize> = Vec::new();
        for &f in &frontier {
            for_each_neighbour(f, width, height, &div, |j| {
                if seeds[j] == NONE && !queued[j] {
                    queued[j] = true;
                    candidates.push(j);
                }
            });
        }
        if candidates.is_empty() {
            break;
        }
        // No sort: each candidate's seed depends only on the previous pass's state, so the
        // order of the list (itself the same on every run) changes nothing.
        let chosen: Vec<u32> = candidates
            .par_iter()
            .with_min_len(1024)
            .map(|&i| {
                let (x, y) = div.column_row(i as u32);
                let (x, y) = (x as i64, y as i64);
                let mut best = (u64::MAX, NONE);
                for_each_neighbour(i, width, height, &div, |j| {
                    let s = seeds[j];
                    if s == NONE {
                        return;
                    }
                    let (sx, sy) = div.column_row(s);
                    let (sx, sy) = (sx as i64, sy as i64);
                    let d2 = ((sx - x).pow(2) + (sy - y).pow(2)) as u64;
                    if (d2, s) < best {
                        best = (d2, s);
                    }
                });
                best.1
            })
            .collect();
        for (&i, &s) in candidates.iter().zip(&chosen) {
            seeds[i] = s;
            queued[i] = false;
        }
        frontier = candidates;
    }
    seeds
}

/// Calls `f` with the index of each of the (up to 8) neighbours of texel `i` inside the image.
#[inline(always)]
fn for_each_neighbour(i: usize, width: usize, height: usize, div: &DivWidth, mut f: impl FnMut(usize)) {
    let (x, y) = div.column_row(i as u32);
    let (x, y) = (x as usize, y as usize);
    let (x0, x1) = (x.saturating_sub(1), (x + 1).min(width - 1));
    let (y0, y1) = (y.saturating_sub(1), (y + 1).min(height - 1));
    for ny in y0..=y1 {
        for nx in x0..=x1 {
            if (nx, ny) != (x, y) {
                f(ny * width + nx);
            }
        }
    }
}

/// Division by the image width without a divide instruction (the hot spot of the passes):
/// `q = ⌊M·n / 2⁶⁴⌋` with `M = ⌈2⁶⁴ / d⌉` is exact for every 32-bit `n` and `d` (Lemire, Kaser &
/// Kurz 2019, *Faster Remainder by Direct Computation*).
struct DivWidth {
    d: u32,
    m: u128,
}

impl DivWidth {
    fn new(d: u32) -> DivWidth {
        let d = d.max(1);
        DivWidth { d, m: (1u128 << 64).div_ceil(d as u128) }
    }

    /// `(n % d, n / d)`: column and row of texel `n`.
    #[inline(always)]
    fn column_row(&self, n: u32) -> (u32, u32) {
        let q = ((self.m * n as u128) >> 64) as u32;
        (n - q * self.d, q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn width_division_is_exact() {
        let mut rng = crate::test_rng::XorShift32(0x1234_5678);
        let mut next = || rng.next();
        let widths = [1, 2, 3, 7, 512, 1000, 4095, 65535, 65536, 99_991, u32::MAX - 1, u32::MAX];
        for &d in widths.iter().chain(&[next(), next() >> 8, next() >> 20]) {
            let div = DivWidth::new(d);
            for n in [0, 1, d - 1, d, d.wrapping_add(1), u32::MAX, u32::MAX - 1]
                .into_iter()
                .chain((0..2000).map(|_| next()))
            {
                assert_eq!(div.column_row(n), (n % d, n / d), "{n} / {d}");
            }
        }
    }
    use crate::image::ColorSpace;

    #[test]
    fn fills_within_radius_only() {
        let mut img = Image::new(9, 1, 1, ColorSpace::Linear, 0.0);
        img.data[4] = 0.5;
        let mut cov = vec![false; 9];
        cov[4] = true;
        dilate(&mut img, &mut cov, 2);
        assert_eq!(img.data, vec![0.0, 0.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0]);
        assert_eq!(cov, vec![false, false, true, true, true, true, true, false, false]);
    }

    #[test]
    fn takes_the_nearest_chart_texel() {
        // Two seeds on a row; texels between take the nearer one, the middle tie the lower index.
        let mut img = Image::new(7, 1, 1, ColorSpace::Linear, 0.0);
        let mut cov = vec![false; 7];
        img.data[0] = 1.0;
        img.data[6] = 2.0;
        cov[0] = true;
        cov[6] = true;
        dilate(&mut img, &mut cov, 8);
        assert_eq!(img.data, vec![1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0]);
    }

    /// The definition, pass by pass over the whole image: every empty texel with a filled
    /// 8-neighbour takes the nearest of their seeds (ties: the lowest index).
    fn reference_seeds(covered: &[bool], w: usize, h: usize, radius: u32) -> Vec<u32> {
        let mut seeds: Vec<u32> =
            covered.iter().enumerate().map(|(i, &c)| if c { i as u32 } else { NONE }).collect();
        for _ in 0..radius {
            let prev = seeds.clone();
            for y in 0..h as i64 {
                for x in 0..w as i64 {
                    let i = y as usize * w + x as usize;
                    if prev[i] != NONE {
                        continue;
                    }
                    let mut best = (u64::MAX, NONE);
                    for (dx, dy) in (-1..=1).flat_map(|dy| (-1..=1).map(move |dx| (dx, dy))) {
                        let (nx, ny) = (x + dx, y + dy);
                        if (dx, dy) == (0, 0) || nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                            continue;
                        }
                        let s = prev[ny as usize * w + nx as usize];
                        if s != NONE {
                            let (sx, sy) = ((s as usize % w) as i64, (s as usize / w) as i64);
                            best = best.min((((sx - x).pow(2) + (sy - y).pow(2)) as u64, s));
                        }
                    }
                    seeds[i] = best.1;
                }
            }
        }
        seeds
    }

    #[test]
    fn frontier_propagation_equals_the_whole_image_definition() {
        let mut rng = crate::test_rng::XorShift64(0x2545_f491_4f6c_dd1d);
        let mut next = || rng.next();
        for (w, h, density) in [(37, 23, 2u64), (64, 64, 20), (1, 50, 10), (50, 1, 10), (17, 9, 97)] {
            let covered: Vec<bool> = (0..w * h).map(|_| next() % 100 < density).collect();
            for radius in [0, 1, 2, 5, 16] {
                assert_eq!(
                    nearest_seeds(&covered, w, h, radius),
                    reference_seeds(&covered, w, h, radius),
                    "{w}x{h}, {density}% covered, radius {radius}"
                );
            }
        }
    }
}
