//! What this CPU can run, asked once, and the one way kiln compiles a kernel for more than the
//! x86-64 baseline.
//!
//! kiln's release binaries are built for the x86-64 baseline, so they run on any x86-64 CPU.
//! Hot kernels exist a second time, compiled for **x86-64-v3** (AVX, AVX2, FMA, BMI1/2, LZCNT,
//! POPCNT: every x86-64 CPU since Haswell / Zen 1), and the BC1/BC3 colour kernel a third time
//! for **AVX-512F**; the copy that runs is chosen at run time from [`level`], detected once per
//! process. Setting the environment variable `KILN_PORTABLE_KERNEL` (to anything) keeps every
//! kernel on the baseline copy, for comparisons and for testing that copy on a wide CPU.
//!
//! Two ways a kernel exists twice, both through this module:
//! - **The same Rust compiled twice** (`compile_twice!`): a function body written once is
//!   compiled for the baseline and for x86-64-v3, and a dispatcher calls the v3 copy when the
//!   CPU has it. LLVM vectorizes the v3 copy with 256-bit registers; both copies perform the same
//!   IEEE operations in the same order (Rust never contracts `a * b + c` into an FMA, and LLVM
//!   does not reassociate float sums without fast-math), so they return the same bits.
//! - **Hand-written intrinsics**, each in a file of its own named for its instruction set
//!   (`ray/kernel/avx2.rs`, `bc/bc1/rows/avx2.rs`, …) beside the portable code it mirrors and
//!   must equal bit for bit (a test beside each compares them). Those files take a token
//!   ([`X86_64V3`], [`Avx512`]) that only this module hands out, and which proves the CPU has the
//!   features their `unsafe` intrinsic calls need; their `#[target_feature]` functions are
//!   written with `with_x86_64_v3!` / `with_avx512!`, so the feature list is spelled once.
//!
//! `unsafe` for SIMD lives only here and in those files.

use std::sync::OnceLock;

/// The widest instruction set kiln's kernels use on this CPU (ordered: each includes the one
/// before).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// The x86-64 baseline (SSE2), or any other architecture: the portable kernels.
    Portable,
    /// x86-64-v3: AVX, AVX2, FMA, BMI1, BMI2, LZCNT and POPCNT.
    X86_64V3,
    /// x86-64-v3 and AVX-512F (only where the compiler has the AVX-512 intrinsics, see
    /// `bake/build.rs`; only the BC1/BC3 colour kernel has an AVX-512 copy).
    Avx512,
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Level::Portable => "portable",
            Level::X86_64V3 => "x86-64-v3",
            Level::Avx512 => "avx-512",
        })
    }
}

/// The name of the environment variable that keeps every kernel on its portable copy.
pub const PORTABLE_ENV: &str = "KILN_PORTABLE_KERNEL";

/// The instruction set the kernels use: the CPU's, or [`Level::Portable`] when
/// [`PORTABLE_ENV`] is set. Detected on the first call; the same for the whole process.
pub fn level() -> Level {
    static LEVEL: OnceLock<Level> = OnceLock::new();
    *LEVEL.get_or_init(|| if std::env::var_os(PORTABLE_ENV).is_some() { Level::Portable } else { detect() })
}

#[cfg(target_arch = "x86_64")]
fn detect() -> Level {
    let v3 = is_x86_feature_detected!("avx")
        && is_x86_feature_detected!("avx2")
        && is_x86_feature_detected!("fma")
        && is_x86_feature_detected!("bmi1")
        && is_x86_feature_detected!("bmi2")
        && is_x86_feature_detected!("lzcnt")
        && is_x86_feature_detected!("popcnt");
    if !v3 {
        return Level::Portable;
    }
    #[cfg(kiln_avx512)]
    {
        #[allow(clippy::incompatible_msrv)] // only built by compilers that have it (build.rs)
        let avx512 = is_x86_feature_detected!("avx512f");
        if avx512 {
            return Level::Avx512;
        }
    }
    Level::X86_64V3
}

#[cfg(not(target_arch = "x86_64"))]
fn detect() -> Level {
    Level::Portable
}

/// Proof that the CPU runs x86-64-v3 code and the kernels may use it ([`level`] is at least
/// [`Level::X86_64V3`]). Only [`x86_64_v3`] makes one, so a function taking it may call
/// functions compiled `with_x86_64_v3!`.
#[derive(Debug, Clone, Copy)]
pub struct X86_64V3(());

/// The x86-64-v3 token, when [`level`] allows it.
#[inline]
pub fn x86_64_v3() -> Option<X86_64V3> {
    (level() >= Level::X86_64V3).then_some(X86_64V3(()))
}

/// Proof that the CPU runs AVX-512F code (and x86-64-v3) and the kernels may use it. Only
/// [`avx512`] makes one.
#[derive(Debug, Clone, Copy)]
pub struct Avx512(());

/// The AVX-512 token, when [`level`] allows it.
#[inline]
pub fn avx512() -> Option<Avx512> {
    (level() >= Level::Avx512).then_some(Avx512(()))
}

impl Avx512 {
    /// AVX-512 includes x86-64-v3.
    #[inline]
    pub fn x86_64_v3(self) -> X86_64V3 {
        X86_64V3(())
    }
}

/// `unsafe fn` items compiled for x86-64-v3: the one place the feature list is written. Each
/// item's callers must hold an [`X86_64V3`] token (that is the safety condition).
///
/// ```ignore
/// crate::simd::with_x86_64_v3! {
///     unsafe fn sum8(a: __m256, b: __m256) -> __m256 { unsafe { _mm256_add_ps(a, b) } }
/// }
/// ```
macro_rules! with_x86_64_v3 {
    ($($(#[$attr:meta])* $vis:vis unsafe fn $name:ident $(<const $cg:ident: $cgty:ty>)? ($($params:tt)*) $(-> $ret:ty)? $body:block)*) => {
        $(
            $(#[$attr])*
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
            $vis unsafe fn $name $(<const $cg: $cgty>)? ($($params)*) $(-> $ret)? $body
        )*
    };
}
pub(crate) use with_x86_64_v3;

/// `unsafe fn` items compiled for AVX-512F (and AVX2 and FMA); callers must hold an [`Avx512`]
/// token.
#[cfg(kiln_avx512)]
macro_rules! with_avx512 {
    ($($(#[$attr:meta])* $vis:vis unsafe fn $name:ident ($($params:tt)*) $(-> $ret:ty)? $body:block)*) => {
        $(
            $(#[$attr])*
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx,avx2,fma,avx512f")]
            $vis unsafe fn $name ($($params)*) $(-> $ret)? $body
        )*
    };
}
#[cfg(kiln_avx512)]
pub(crate) use with_avx512;

/// A function whose body is compiled twice, for the x86-64 baseline and for x86-64-v3, and that
/// runs the v3 copy when the CPU has it (see the module doc: both copies return the same bits).
///
/// `fn name(args) -> R = body;` defines `name`, which calls `body(args)` (an `#[inline(always)]`
/// function, so that it is compiled into each copy) from either copy;
/// `fn name(args) -> R = portable, wide;` calls `wide(args)` in the v3 copy instead (e.g. a
/// `const WIDE: bool` instance of the same body). Arguments are `ident: Type`.
///
/// ```ignore
/// crate::simd::compile_twice! {
///     /// Doc of the dispatcher.
///     fn shade(scene: &Scene, texels: &[TexelSample]) -> Vec<f32> = shade_body;
/// }
/// ```
macro_rules! compile_twice {
    ($(#[$attr:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? = $body:expr;) => {
        $crate::simd::compile_twice! {
            $(#[$attr])* $vis fn $name($($arg: $ty),*) $(-> $ret)? = $body, $body;
        }
    };
    ($(#[$attr:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? = $body:expr, $wide:expr;) => {
        $(#[$attr])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if $crate::simd::x86_64_v3().is_some() {
                $crate::simd::with_x86_64_v3! {
                    unsafe fn wide(($($arg,)*): ($($ty,)*)) $(-> $ret)? {
                        $wide($($arg),*)
                    }
                }
                let args = ($($arg,)*);
                // SAFETY: the CPU has every feature `wide` is compiled with (the token exists).
                return unsafe { wide(args) };
            }
            $body($($arg),*)
        }
    };
}
pub(crate) use compile_twice;

/// `v` clamped to `0..=HI` (NaN to 0) and truncated toward zero, as a float: what `v as i32 as
/// f32` gives there, in one instruction per lane when vectorized (Rust's `as` saturates, which
/// LLVM does not vectorize).
#[inline(always)]
pub(crate) fn trunc_clamped<const HI: u16>(v: f32) -> f32 {
    let v = if v > 0.0 { v } else { 0.0 };
    let v = if v < HI as f32 { v } else { HI as f32 };
    // SAFETY: `v` is finite and in 0..=65535, so it fits an i32.
    unsafe { v.to_int_unchecked::<i32>() as f32 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_follow_the_level() {
        assert_eq!(x86_64_v3().is_some(), level() >= Level::X86_64V3);
        assert_eq!(avx512().is_some(), level() == Level::Avx512);
        if std::env::var_os(PORTABLE_ENV).is_some() {
            assert_eq!(level(), Level::Portable);
        }
    }

    #[test]
    fn trunc_clamped_is_the_saturating_cast_in_range() {
        for v in [-1.0f32, -0.0, 0.0, 0.49, 1.0, 7.999, 15.5, 16.0, 17.0, 1e9, f32::NAN, f32::INFINITY] {
            let want = (v.clamp(0.0, 16.0) as i32) as f32;
            let want = if v.is_nan() { 0.0 } else { want };
            assert_eq!(trunc_clamped::<16>(v).to_bits(), want.to_bits(), "{v}");
        }
    }

    compile_twice! {
        fn twice(a: &[f32], b: f32) -> f32 = sum_scaled;
    }

    #[inline(always)]
    fn sum_scaled(a: &[f32], b: f32) -> f32 {
        a.iter().fold(0.0, |s, &x| s + x * b)
    }

    #[test]
    fn a_function_compiled_twice_gives_the_bits_of_its_body() {
        let a: Vec<f32> = (0..1000).map(|i| (i as f32 * 0.37).sin()).collect();
        assert_eq!(twice(&a, 1.7).to_bits(), sum_scaled(&a, 1.7).to_bits());
    }
}
