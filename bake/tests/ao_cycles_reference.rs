//! kiln's AO against Blender Cycles' AO bakes of spot and the monkey (`../shared/reference/blender/ao/`):
//! same mesh, 512², AO distance 0.6 (spot) / 1.0 (monkey), 256 samples; compared with Cycles'
//! 4096-sample bake over Cycles' raster mask. Skips when `../shared` is absent.

mod support;

use kiln_bake::ao::{bake_ao_map, AoSettings};
use kiln_bake::io::image::read_image;
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::ColorSpace;
use std::path::PathBuf;

fn reference_dir() -> Option<PathBuf> {
    support::shared_path("reference/blender/ao/spot_ao_4096spp.png")?;
    support::shared_path("reference/blender")
}

/// RMSE and mean signed difference (kiln − Cycles) over Cycles' raster mask.
fn compare(case: &str, mesh: &str, distance: f32) -> (f64, f64, usize) {
    let dir = reference_dir().unwrap();
    let mesh = read_mesh(&dir.join(mesh)).unwrap();
    let settings = AoSettings::fixed(256, distance);
    let ao = bake_ao_map(&mesh, &[], 512, 512, &settings, &|_| {}).unwrap();
    let (reference, _) =
        read_image(&dir.join(format!("ao/{case}_ao_4096spp.png")), ColorSpace::Linear).unwrap();
    let (mask, _) = read_image(&dir.join(format!("ao/{case}_mask_raster.png")), ColorSpace::Linear).unwrap();
    assert_eq!((reference.width, reference.height), (512, 512));
    let (mut se, mut sd, mut n, mut unbaked) = (0.0f64, 0.0f64, 0usize, 0usize);
    for i in 0..512 * 512 {
        if mask.data[i * mask.channels as usize] < 0.5 {
            continue;
        }
        if !ao.baked[i] {
            unbaked += 1;
        }
        let d = ao.image.data[i] as f64 - reference.data[i * reference.channels as usize] as f64;
        se += d * d;
        sd += d;
        n += 1;
    }
    let rmse = (se / n as f64).sqrt();
    eprintln!("{case}: RMSE {rmse:.4}, mean diff {:+.4} over {n} mask texels ({unbaked} not baked by kiln), {:.2} s", sd / n as f64, ao.timings.bake_seconds());
    (rmse, sd / n as f64, unbaked)
}

/// kiln's AO of `case` is within RMSE 0.02 and mean difference 0.005 of Cycles' bake, and
/// bakes all but a few of Cycles' mask texels.
fn assert_matches_cycles(case: &str, low: &str, distance: f32) {
    if reference_dir().is_none() {
        return;
    }
    let (rmse, bias, unbaked) = compare(case, low, distance);
    assert!(rmse <= 0.02, "RMSE {rmse}");
    assert!(bias.abs() <= 0.005, "mean difference {bias}");
    assert!(unbaked < 50, "{unbaked} mask texels not baked");
}

#[test]
fn spot_matches_cycles_within_rmse_0_02() {
    assert_matches_cycles("spot", "ao/spot.glb", 0.6);
}

#[test]
fn monkey_matches_cycles_within_rmse_0_02() {
    assert_matches_cycles("monkey", "pairs/monkey_low.glb", 1.0);
}
