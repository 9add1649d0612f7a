//! intel_tex_2 0.5.0's prebuilt ISPC kernels reference the C++ runtime (`__gxx_personality_v0`)
//! but the crate does not link it; with rustc 1.95 the link fails unless a crate that uses it
//! asks for libstdc++.
fn main() {
    println!("cargo:rustc-link-lib=stdc++");
}
