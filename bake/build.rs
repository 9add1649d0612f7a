//! Sets the cfg `kiln_avx512` when the compiler has the AVX-512 intrinsics and target
//! feature (stable since Rust 1.89; the workspace's MSRV is 1.85), for the AVX-512 build of
//! the BC1/BC3 colour kernel (`bc/bc1/rows/avx512.rs`) and the `Avx512` level of `simd`. Older compilers build everything else.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(kiln_avx512)");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-env-changed=RUSTC");
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let minor = std::process::Command::new(rustc)
        .arg("--version")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|v| v.split_whitespace().nth(1)?.split('.').nth(1)?.parse::<u32>().ok());
    if minor.is_some_and(|m| m >= 89) {
        println!("cargo::rustc-cfg=kiln_avx512");
    }
}
