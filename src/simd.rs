//! Which instruction set the hot passes run on.
//!
//! The step's passes are written lane by lane over coordinate arrays (see
//! `sheet/link_kernel.rs`) and compiled twice: for the x86-64 baseline
//! (SSE2, two lanes per register) and for x86-64-v3 (AVX2 and FMA, four),
//! chosen once at run time. Both give the same results bit for bit: the
//! arithmetic is the same IEEE operations in the same order (Rust never
//! fuses a multiply and an add on its own), only the register width
//! differs.

use std::sync::OnceLock;

/// The instruction set of the hot passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorPath {
    /// x86-64 baseline (SSE2), or another architecture's baseline.
    Baseline,
    /// AVX2 and FMA (x86-64-v3).
    Avx2,
}

/// The instruction set the hot passes use in this process: AVX2 where the
/// CPU has it, unless the environment variable `MAILLE_SIMD` is `baseline`
/// (read once, at the first step).
pub fn vector_path() -> VectorPath {
    static PATH: OnceLock<VectorPath> = OnceLock::new();
    *PATH.get_or_init(|| {
        if std::env::var("MAILLE_SIMD").is_ok_and(|v| v == "baseline") {
            return VectorPath::Baseline;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return VectorPath::Avx2;
        }
        VectorPath::Baseline
    })
}

/// Runs `f` compiled for the vector path of this process: `f` is inlined
/// into a function built for AVX2 and FMA when the CPU has them. For the
/// work a thread of the pool takes (the step itself is dispatched once, in
/// the integrator).
#[inline(always)]
pub(crate) fn run<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if vector_path() == VectorPath::Avx2 {
        // SAFETY: the CPU has AVX2 and FMA (checked by `vector_path`).
        return unsafe { run_avx2(f) };
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}
