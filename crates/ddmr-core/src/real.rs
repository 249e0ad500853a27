//! The scalar type the whole core is generic over.
//!
//! `f64` for hosts and simulation; `f32` because a Cortex-M4F has only a
//! single-precision FPU. The trait routes every transcendental to the pinned
//! `libm` crate (see [`crate::math`]): std's float methods call the platform
//! libm (glibc on a Linux host), which gives different bits from the
//! microcontroller build in a few percent of calls.

use nalgebra::RealField;

/// A floating-point scalar the controller can run on: `f32` or `f64`.
pub trait Real: RealField + Copy + Default + core::fmt::Debug {
    /// π rounded to this type.
    const PI: Self;
    /// 2π rounded to this type.
    const TAU: Self;
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// 2.
    const TWO: Self;
    /// 1/2.
    const HALF: Self;

    /// Rounds an `f64` to this type (nearest-even, as Rust's `as`).
    fn of_f64(x: f64) -> Self;
    /// Widens to `f64` (exact for both types).
    fn widen(self) -> f64;
    /// Converts a step count; exact below 2^24 for f32, 2^53 for f64.
    fn of_count(n: u64) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn finite(self) -> bool;

    /// libm `sin`/`sinf`.
    fn libm_sin(self) -> Self;
    /// libm `cos`/`cosf`.
    fn libm_cos(self) -> Self;
    /// libm `sincos`/`sincosf`: (sin, cos) from one argument reduction,
    /// each bit for bit what `libm_sin`/`libm_cos` give (musl's sincos runs
    /// the same reduction and kernels; `sim`'s tests check it).
    fn libm_sincos(self) -> (Self, Self);
    /// Whether [`Real::libm_sincos_lanes`] is the lane-wise port (several
    /// arguments per SIMD register) rather than scalar calls lane by lane:
    /// where it is not, sampling ahead in lanes only adds the block's cost.
    const SINCOS_IN_LANES: bool;

    /// `libm_sincos` of every lane: for `f64` the lane-wise port
    /// [`crate::lanes::sincos_lanes`] (libm's bits, several arguments per
    /// SIMD register); for `f32` scalar `sincosf` lane by lane.
    fn libm_sincos_lanes<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]);
    /// libm `atan2`/`atan2f` with `self` as y.
    fn libm_atan2(self, x: Self) -> Self;
    /// libm `sqrt`/`sqrtf` (correctly rounded, like IEEE hardware sqrt).
    fn libm_sqrt(self) -> Self;
    /// libm `floor`/`floorf` (exact).
    fn libm_floor(self) -> Self;
    /// libm `ceil`/`ceilf` (exact).
    fn libm_ceil(self) -> Self;
    /// libm `fabs`/`fabsf`: clears the sign bit, so `|-0| = +0` as in NumPy.
    fn libm_fabs(self) -> Self;
}

macro_rules! impl_real {
    ($t:ty, $consts:ident, $sin:ident, $cos:ident, $sincos:ident, $lanes:path, $in_lanes:expr, $atan2:ident, $sqrt:ident, $floor:ident, $ceil:ident, $fabs:ident) => {
        impl Real for $t {
            const PI: Self = core::$consts::consts::PI;
            const TAU: Self = core::$consts::consts::TAU;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const TWO: Self = 2.0;
            const HALF: Self = 0.5;
            const SINCOS_IN_LANES: bool = $in_lanes;

            #[inline]
            fn of_f64(x: f64) -> Self {
                x as $t
            }
            #[inline]
            fn widen(self) -> f64 {
                self as f64
            }
            #[inline]
            fn of_count(n: u64) -> Self {
                n as $t
            }
            #[inline]
            fn finite(self) -> bool {
                <$t>::is_finite(self)
            }
            #[inline]
            fn libm_sin(self) -> Self {
                libm::$sin(self)
            }
            #[inline]
            fn libm_cos(self) -> Self {
                libm::$cos(self)
            }
            #[inline]
            fn libm_sincos(self) -> (Self, Self) {
                libm::$sincos(self)
            }
            #[inline(always)]
            fn libm_sincos_lanes<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]) {
                $lanes(x)
            }
            #[inline]
            fn libm_atan2(self, x: Self) -> Self {
                libm::$atan2(self, x)
            }
            #[inline]
            fn libm_sqrt(self) -> Self {
                libm::$sqrt(self)
            }
            #[inline]
            fn libm_floor(self) -> Self {
                libm::$floor(self)
            }
            #[inline]
            fn libm_ceil(self) -> Self {
                libm::$ceil(self)
            }
            #[inline]
            fn libm_fabs(self) -> Self {
                libm::$fabs(self)
            }
        }
    };
}

impl_real!(
    f64,
    f64,
    sin,
    cos,
    sincos,
    crate::lanes::sincos_lanes,
    true,
    atan2,
    sqrt,
    floor,
    ceil,
    fabs
);
impl_real!(
    f32,
    f32,
    sinf,
    cosf,
    sincosf,
    sincosf_each,
    false,
    atan2f,
    sqrtf,
    floorf,
    ceilf,
    fabsf
);

/// `libm::sincosf` of every lane, one at a time: the `f32` path has no
/// lane-wise port (a Cortex-M4F has no SIMD unit to put it in).
#[inline(always)]
fn sincosf_each<const N: usize>(x: [f32; N]) -> ([f32; N], [f32; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    for i in 0..N {
        (s[i], c[i]) = libm::sincosf(x[i]);
    }
    (s, c)
}
