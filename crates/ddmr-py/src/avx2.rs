//! The lane-wise sines and cosines compiled for AVX2, chosen at run time:
//! the reference's look-ahead block (`ddmr.simulate`) and a batch group's
//! headings across its runs (`ddmr_core::sim::step_lanes`).
//!
//! Why here: the core is `no_std` and free of `unsafe`, so it can neither
//! detect the CPU nor call a `#[target_feature]` function; its lane-wise
//! sine and cosine (`ddmr_core::lanes`) are plain array code that LLVM puts
//! in whatever vectors the function it is compiled into may use. On the
//! baseline x86-64 (SSE2, two doubles a register) the lanes cost what
//! scalar libm costs, so looking ahead does not pay; with AVX2 (four) it
//! takes some 90 instructions off a `ddmr.simulate` step of the
//! figure-eight (BENCHMARKS.md). AVX2 is not FMA, which is a feature of its
//! own and is never enabled: the AVX2 build performs the same IEEE
//! operations, so it gives the same bits (the parity suite runs it).

use ddmr_core::lookahead::Sampler;
use ddmr_core::reference::Source;
use ddmr_core::Real;
#[cfg(target_arch = "x86_64")]
use ddmr_core::{reference::Reference, RefPoint};

/// Steps sampled ahead at once: two AVX2 registers of doubles.
pub const LANES: usize = 8;

/// The sampler of a look-ahead block, if looking ahead pays on this CPU
/// for this reference: an analytic trajectory in a scalar type whose sine
/// and cosine run in lanes, on a CPU with AVX2.
pub fn sampler<'a, T: Real>(source: &Source<'a, T>) -> Option<Sampler<T, Source<'a, T>, LANES>> {
    if !T::SINCOS_IN_LANES || !matches!(source, Source::Analytic(_)) {
        return None;
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        return Some(sample::<T>);
    }
    None
}

/// `sample_clock_lanes` compiled for AVX2; only ever returned by
/// [`sampler`] after the CPU was found to have it.
#[cfg(target_arch = "x86_64")]
fn sample<T: Real>(r: &Source<'_, T>, t: [f64; LANES]) -> [RefPoint<T>; LANES] {
    #[target_feature(enable = "avx2")]
    unsafe fn avx2<T: Real>(r: &Source<'_, T>, t: [f64; LANES]) -> [RefPoint<T>; LANES] {
        r.sample_clock_lanes(t)
    }
    // SAFETY: `sampler` hands this out only where the CPU has AVX2.
    unsafe { avx2(r, t) }
}

/// A batch group's sine and cosine of [`LANES`] headings at once, if that
/// pays on this CPU: `ddmr_core::math::sin_cos_lanes` compiled for AVX2,
/// for a scalar type whose sine and cosine run in lanes. Without it the
/// group steps its runs one at a time (the same bits either way).
pub fn sincos<T: Real>() -> Option<SinCos<T>> {
    if !T::SINCOS_IN_LANES {
        return None;
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        return Some(sincos_avx2::<T>);
    }
    None
}

/// (sin, cos) of [`LANES`] arguments, lane for lane `ddmr_core::math::sin_cos`.
pub type SinCos<T> = fn([T; LANES]) -> ([T; LANES], [T; LANES]);

/// `sin_cos_lanes` compiled for AVX2; only ever returned by [`sincos`]
/// after the CPU was found to have it.
#[cfg(target_arch = "x86_64")]
fn sincos_avx2<T: Real>(x: [T; LANES]) -> ([T; LANES], [T; LANES]) {
    #[target_feature(enable = "avx2")]
    unsafe fn avx2<T: Real>(x: [T; LANES]) -> ([T; LANES], [T; LANES]) {
        ddmr_core::math::sin_cos_lanes(x)
    }
    // SAFETY: `sincos` hands this out only where the CPU has AVX2.
    unsafe { avx2(x) }
}
