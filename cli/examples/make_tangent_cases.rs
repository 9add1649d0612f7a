//! Writes the tangent cases (generated low meshes and their `*.bake.toml`) into the folder given
//! as the first argument; `refgen/blender/tangents.sh` bakes them and makes Blender's reference.
//! The cases are defined in `cli/tests/support/tangent_cases.rs`.
//!
//! `cargo run -p kiln-cli --example make_tangent_cases DIR`

#[path = "../tests/support/tangent_cases.rs"]
mod tangent_cases;

fn main() {
    let Some(dir) = std::env::args_os().nth(1).map(std::path::PathBuf::from) else {
        eprintln!("kiln: make_tangent_cases: give the folder to write into");
        std::process::exit(2);
    };
    match tangent_cases::write_cases(&dir) {
        Ok(configs) => configs.iter().for_each(|c| println!("{}", c.display())),
        Err(e) => {
            eprintln!("kiln: {e}");
            std::process::exit(2);
        }
    }
}
