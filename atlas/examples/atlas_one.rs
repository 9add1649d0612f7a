//! Atlas one OBJ and print the statistics: `cargo run --release -p kiln-atlas --example atlas_one -- mesh.obj [out.obj]`.
#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mesh = common::load_obj(std::path::Path::new(&args[1]));
    let input = kiln_atlas::AtlasInput {
        positions: &mesh.positions,
        indices: &mesh.indices,
        normals: None,
        uvs: None,
    };
    let mut opts = kiln_atlas::AtlasOptions::default();
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    if let Some(v) = env("DEV") {
        opts.charts.max_normal_deviation = v;
    }
    if let Some(v) = env("COST") {
        opts.charts.max_cost = v;
    }
    if let Some(v) = env("MERGE_L2") {
        opts.charts.merge_max_l2 = v;
    }
    if let Some(v) = env("MAX_STRETCH") {
        opts.charts.max_stretch = v;
    }
    if let Some(v) = env("ATLAS_L2") {
        opts.charts.merge_atlas_l2 = v;
    }
    if let Some(v) = env("RATE") {
        opts.charts.stretch_per_seam = v;
    }
    if let Some(v) = env("MIN_FILL") {
        opts.charts.merge_min_fill = v;
    }
    if let Some(v) = env("MERGE") {
        opts.charts.merge_fraction = v;
    }
    let atlas = kiln_atlas::generate(&input, &opts).expect("atlas");
    println!("{:#?}", atlas.stats);
    if std::env::var_os("PER_CHART").is_some() {
        per_chart(&mesh, &atlas);
    }
    if let Some(out) = args.get(2) {
        common::write_obj(std::path::Path::new(out), &mesh.positions, &atlas);
    }
}

#[allow(dead_code)]
fn per_chart(mesh: &common::ObjMesh, atlas: &kiln_atlas::Atlas) {
    use glam::{DVec2, DVec3};
    let n = atlas.charts.len();
    let mut uv: Vec<Vec<[DVec2; 3]>> = vec![Vec::new(); n];
    let mut pos: Vec<Vec<[DVec3; 3]>> = vec![Vec::new(); n];
    for f in &atlas.indices {
        let c = atlas.vertices[f[0] as usize].chart as usize;
        uv[c].push(f.map(|i| {
            let t = atlas.vertices[i as usize].uv;
            DVec2::new(t[0] as f64, t[1] as f64)
        }));
        pos[c].push(f.map(|i| {
            let p = mesh.positions[atlas.vertices[i as usize].xref as usize];
            DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
        }));
    }
    for c in 0..n {
        let s = kiln_atlas::stats::stretch(&uv[c], &pos[c]);
        let a3: f64 = pos[c].iter().map(|p| 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()).sum();
        let auv: f64 = uv[c].iter().map(|q| 0.5 * (q[1] - q[0]).perp_dot(q[2] - q[0]).abs()).sum();
        println!(
            "chart {c} {:?} faces {} l2 {:.3} linf {:.2} density {:.1}",
            atlas.charts[c].kind,
            atlas.charts[c].faces,
            s.l2,
            s.linf,
            (auv / a3).sqrt() * 1024.0
        );
    }
}
