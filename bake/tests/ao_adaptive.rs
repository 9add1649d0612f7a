//! Adaptive sampling (`AoSettings::noise_threshold`): against fixed sampling and a converged
//! fixed-sampling bake on small scenes — error, bias next to a small occluder the first rays
//! miss, ray savings, thread-count independence, settings checks.

use glam::Vec3;
use kiln_bake::ao::{bake_ao_map, AoMap, AoSettings, DEFAULT_NOISE_THRESHOLD};
use kiln_bake::mesh::Mesh;

#[path = "support/quad.rs"]
mod quad;
use quad::quad;

fn bake(receiver: &Mesh, occluders: &[&Mesh], res: u32, samples: u32, threshold: f32, d: f32) -> AoMap {
    let settings = AoSettings {
        samples,
        max_distance: Some(d),
        dilate: 0,
        noise_threshold: threshold,
        terminator_offset: 0.0,
    };
    bake_ao_map(receiver, occluders, res, res, &settings, &|_| {}).unwrap()
}

/// (RMSE, mean signed difference) of `a` against `b` over the baked texels.
fn compare(a: &AoMap, b: &AoMap) -> (f64, f64) {
    let (mut se, mut sd, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..a.baked.len() {
        if a.baked[i] {
            let d = a.image.data[i] as f64 - b.image.data[i] as f64;
            se += d * d;
            sd += d;
            n += 1;
        }
    }
    ((se / n as f64).sqrt(), sd / n as f64)
}

#[test]
fn adaptive_keeps_the_error_of_fixed_sampling_with_fewer_rays() {
    // A floor beside a wall: AO from 0.5 at the wall's foot to exactly 1 a distance D away.
    let floor = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 5);
    let wall = quad(Vec3::new(-1.0, 0.0, 0.0), Vec3::Y, Vec3::Z * 0.7, 3);
    let converged = bake(&floor, &[&wall], 32, 4096, 0.0, 1.0);
    let fixed = bake(&floor, &[&wall], 32, 256, 0.0, 1.0);
    let adaptive = bake(&floor, &[&wall], 32, 256, DEFAULT_NOISE_THRESHOLD, 1.0);
    let (e_fixed, _) = compare(&fixed, &converged);
    let (e_adaptive, bias) = compare(&adaptive, &converged);
    let saving = fixed.rays as f64 / adaptive.rays as f64;
    eprintln!("fixed RMSE {e_fixed:.5}, adaptive {e_adaptive:.5} (bias {bias:+.5}), {saving:.2}x fewer rays");
    assert_eq!(fixed.rays, fixed.texels * 256);
    // Measured: RMSE 0.00312 vs 0.00311, 1.35x fewer rays.
    assert!(e_adaptive <= e_fixed * 1.05, "adaptive RMSE {e_adaptive} vs fixed {e_fixed}");
    assert!(bias.abs() < 0.0005, "bias {bias}");
    assert!(saving > 1.25, "only {saving:.2}x fewer rays");
}

#[test]
fn a_small_occluder_the_first_rays_miss_is_not_lost() {
    // An open floor under a small plate and a thin blade: most texels see them in a few per cent
    // of their directions or fewer, often in none of their first 16-32 rays. A rule that stopped
    // every texel whose rays were all unoccluded so far would bake those texels 1.0.
    let floor = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 4);
    let plate = quad(Vec3::new(0.3, 0.2, 0.35), Vec3::Y * 0.06, Vec3::X * 0.06, 1);
    let blade = quad(Vec3::new(-0.4, -0.3, 0.3), Vec3::X * 0.25, Vec3::Z * 0.004, 1);
    let occ = [&plate, &blade];
    let converged = bake(&floor, &occ, 32, 8192, 0.0, 4.0);
    let fixed = bake(&floor, &occ, 32, 256, 0.0, 4.0);
    let fixed_128 = bake(&floor, &occ, 32, 128, 0.0, 4.0);
    let adaptive = bake(&floor, &occ, 32, 256, DEFAULT_NOISE_THRESHOLD, 4.0);
    let (e_fixed, bias_fixed) = compare(&fixed, &converged);
    let (e_fixed_128, _) = compare(&fixed_128, &converged);
    let (e_adaptive, bias) = compare(&adaptive, &converged);
    let occluded = converged.image.data.iter().zip(&converged.baked).filter(|(&v, &b)| b && v < 1.0).count();
    let rays = adaptive.rays as f64 / adaptive.texels as f64;
    eprintln!(
        "{occluded} of {} texels see an occluder; fixed 256 RMSE {e_fixed:.5} (bias {bias_fixed:+.5}), \
         fixed 128 {e_fixed_128:.5}, adaptive {e_adaptive:.5} (bias {bias:+.5}), {rays:.1} rays per texel",
        converged.texels
    );
    assert!(occluded as u64 > converged.texels * 9 / 10, "the scene should shadow most texels a little");
    // Measured: fixed 256 RMSE 0.00264 (bias -0.00006), adaptive 0.00278 (bias +0.00063) with
    // 169 rays per texel. Stopping unanimous texels at 16 rays would bake many of them 1.0 where
    // the converged AO is ~0.98: a bias of the order of 0.01.
    assert!(e_adaptive <= e_fixed * 1.10, "adaptive RMSE {e_adaptive} vs fixed {e_fixed}");
    assert!(e_adaptive < e_fixed_128, "adaptive RMSE {e_adaptive} vs fixed 128 spp {e_fixed_128}");
    assert!(bias.abs() <= 0.001, "bias {bias} vs fixed {bias_fixed}");
    assert!(rays < 200.0, "{rays} rays per texel");
}

#[test]
fn adaptive_output_is_identical_on_one_and_two_threads() {
    let floor = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 5);
    let wall = quad(Vec3::new(-1.0, 0.0, 0.0), Vec3::Y, Vec3::Z * 0.7, 3);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| bake(&floor, &[&wall], 48, 128, 0.004, 1.0))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.rays, b.rays);
    assert!(a.rays < a.texels * 128, "adaptive sampling stopped no texel early");
    assert!(a.image.data.iter().zip(&b.image.data).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn threshold_is_checked_and_zero_means_fixed_sampling() {
    let floor = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 1);
    for t in [-0.01, 1.0, f32::NAN, f32::INFINITY] {
        let settings = AoSettings { noise_threshold: t, ..AoSettings::default() };
        let e = bake_ao_map(&floor, &[], 8, 8, &settings, &|_| {}).unwrap_err().to_string();
        assert!(e.contains("--noise-threshold"), "{t}: {e}");
    }
    // An open floor: every ray escapes. Fixed sampling traces all 300; adaptive sampling, kept
    // going by the ½ prior, stops at the 128-ray round.
    let fixed = bake(&floor, &[], 8, 300, 0.0, 1.0);
    assert_eq!(fixed.rays, fixed.texels * 300);
    let adaptive = bake(&floor, &[], 8, 300, DEFAULT_NOISE_THRESHOLD, 1.0);
    assert_eq!(adaptive.rays, adaptive.texels * 128);
    assert!(adaptive.image.data.iter().all(|&v| v == 1.0));
    assert!(AoSettings::default().noise_threshold > 0.0);
}
