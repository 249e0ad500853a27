//! Sine and cosine of N arguments at once, bit for bit the pinned `libm`'s.
//!
//! Why: the analytic references' phases do not depend on the robot, so a
//! loop can take the sines and cosines of several samples ahead of time.
//! Scalar `libm::sincos` branches on the argument's size at every step
//! (tiny, |x| ≤ π/4, the fixed multiples of π/2 below 9π/4, the "medium"
//! reduction below 2^20·π/2, the large one); here every lane takes every
//! cheap path and keeps its own by a select, which is straight-line array
//! code LLVM can put in SIMD registers for whatever the target has (SSE2 on
//! a baseline x86-64, NEON on aarch64), without `std` and without runtime
//! CPU detection.
//!
//! What it mirrors, operation for operation: `libm` **0.2.16** (the
//! workspace pins it with `=0.2.16`; a new version must be read again
//! before the pin moves), `sincos` → `rem_pio2`'s small-argument paths →
//! `k_sin`/`k_cos`, each formula written as that crate writes it, so that
//! each lane rounds exactly where the scalar code rounds. A lane the vector
//! path does not cover computes its result with scalar `libm::sincos`: the
//! large-argument reduction (|x| ≥ 2^20·π/2, Payne–Hanek), infinities and
//! NaN, and the medium reduction's second and third rounds (an argument
//! within about 2^-16 relative of a multiple of π/2, where libm refines
//! n·π/2 to 118 or 151 bits). Whatever the lanes take, their bits are the
//! scalar function's: `tests` check every lane against `libm::sincos`.
//!
//! Never fused: every product is rounded before the sum it enters, as in
//! libm's portable code. A fused multiply-add (`mul_add`, or building with
//! `-C target-feature=+fma` and letting LLVM contract, which Rust never does
//! on its own) skips that rounding, so `x·INV_PIO2 + TO_INT` could pick the
//! other n next to a half-integer, and every polynomial step (`z·r`, `v·S1`)
//! would differ from libm in its last bits: the results would no longer be
//! the scalar crate's, nor the Cortex-M4F build's.

// libm's own decimal literals, digit for digit (more than f64 holds, and
// 2/π written out as libm writes it).
#![allow(clippy::excessive_precision, clippy::approx_constant)]

/// The `libm` version whose `sincos` [`sincos_lanes`] reproduces.
pub const LIBM_VERSION: &str = "0.2.16";

// libm 0.2.16's constants as it writes them (the words of each beside it;
// `tests` checks them).
// rem_pio2.rs
const TO_INT: f64 = 1.5 / f64::EPSILON; // libm's 1.5 / EPS, EPS = 2^-52
const INV_PIO2: f64 = 6.36619772367581382433e-01; // 0x3FE45F30, 0x6DC9C883
const PIO2_1: f64 = 1.57079632673412561417e+00; // 0x3FF921FB, 0x54400000
const PIO2_1T: f64 = 6.07710050650619224932e-11; // 0x3DD0B461, 0x1A626331
                                                 // k_sin.rs
const S1: f64 = -1.66666666666666324348e-01; // 0xBFC55555, 0x55555549
const S2: f64 = 8.33333333332248946124e-03; // 0x3F811111, 0x1110F8A6
const S3: f64 = -1.98412698298579493134e-04; // 0xBF2A01A0, 0x19C161D5
const S4: f64 = 2.75573137070700676789e-06; // 0x3EC71DE3, 0x57B1FE7D
const S5: f64 = -2.50507602534068634195e-08; // 0xBE5AE5E6, 0x8A2B9CEB
const S6: f64 = 1.58969099521155010221e-10; // 0x3DE5D93A, 0x5ACFD57C
                                            // k_cos.rs
const C1: f64 = 4.16666666666666019037e-02; // 0x3FA55555, 0x5555554C
const C2: f64 = -1.38888888888741095749e-03; // 0xBF56C16C, 0x16C15177
const C3: f64 = 2.48015872894767294178e-05; // 0x3EFA01A0, 0x19CB1590
const C4: f64 = -2.75573143513906633035e-07; // 0xBE927E4F, 0x809C52AD
const C5: f64 = 2.08757232129817482790e-09; // 0x3E21EE9E, 0xBDB4B1C4
const C6: f64 = -1.13596475577881948265e-11; // 0xBDA8FAE9, 0xBE8838D4

/// All ones where `c`, else zero: a lane mask, so that selects are bit
/// operations (`&`, `|`), which SIMD units have for every width, rather than
/// branches.
#[inline(always)]
fn mask(c: bool) -> u64 {
    0u64.wrapping_sub(c as u64)
}

/// |x| below the argument whose high word (libm's `ix`, sign cleared) is
/// `h`: `ix < h` as a float comparison (false for NaN).
#[inline(always)]
fn below(ax: f64, h: u64) -> u64 {
    mask(ax < f64::from_bits(h << 32))
}

/// `a` where `m` is all ones, `b` where it is zero.
#[inline(always)]
fn sel(m: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// One lane of `libm::sincos` without its branches: the lane's multiple n
/// of π/2 is chosen as libm chooses it, then one reduction, both kernels
/// and the quadrant's swap, for every lane alike. The third value is all
/// ones if the lane needs scalar libm (its first two are then meaningless).
///
/// Why one reduction serves all three of libm's cheap paths: rem_pio2's
/// fixed multiples (π/4 < |x| ~<= 9π/4) compute z = x ∓ k·PIO2_1,
/// y0 = z ∓ k·PIO2_1T, y1 = (z − y0) ∓ k·PIO2_1T, and its medium case's
/// first round computes r = x − n·PIO2_1, w = n·PIO2_1T, y0 = r − w,
/// y1 = (r − y0) − w: the same operations with n = ±k (k·PIO2_1 is exact,
/// PIO2_1 having 33 significant bits; (−k)·c is −(k·c) exactly; and
/// k·PIO2_1T rounds once, as libm's constant expression does). With n = 0
/// they give y0 = x, y1 = +0, which is sincos's unreduced |x| ~< π/4 (there
/// k_sin takes its iy = 0 form).
#[inline(always)]
fn lane(x: f64) -> (f64, f64, u64) {
    let ax = f64::from_bits(x.to_bits() & 0x7fff_ffff_ffff_ffff);
    // sincos: |x| ~< π/4 (ix <= 0x3fe921fb) needs no reduction;
    // |x| < 2^-27·√2 (ix < 0x3e46a09e) gives (x, 1).
    let small = below(ax, 0x3fe9_21fc);
    let tiny = below(ax, 0x3e46_a09e);
    // rem_pio2's fixed multiples, ix <= 0x401c463b: k = 1 to ix <= 0x4002d97c,
    // 2 to 0x400f6a7a, 3 to 0x4015fdbc, 4 beyond; except the high words
    // where x ∓ k·π/2 cancels (|x| ~= π/2, π, 3π/2, 2π), which take the
    // medium case.
    let in_hi = |h: u64| !below(ax, h) & below(ax, h + 1);
    let cancels = in_hi(0x3ff9_21fb) | in_hi(0x4009_21fb) | in_hi(0x4012_d97c) | in_hi(0x4019_21fb);
    let fixed = !small & below(ax, 0x401c_463c) & !cancels;
    let k = sel(
        below(ax, 0x4002_d97d),
        1.0,
        sel(
            below(ax, 0x400f_6a7b),
            2.0,
            sel(below(ax, 0x4015_fdbd), 3.0, 4.0),
        ),
    );
    // ±k with x's sign.
    let kf = f64::from_bits(k.to_bits() | (x.to_bits() & 0x8000_0000_0000_0000));
    // The medium case's n: rint(x/(π/2)), assuming round to nearest.
    let tmp = x * INV_PIO2 + TO_INT;
    let f_m = tmp - TO_INT;
    let f_n = sel(small, 0.0, sel(fixed, kf, f_m));

    let r = x - f_n * PIO2_1;
    let w = f_n * PIO2_1T;
    let y0 = r - w;
    let y1 = (r - y0) - w;
    // Scalar libm: |x| ~>= 2^20·π/2 (ix >= 0x413921fb), inf and NaN, and a
    // medium lane whose first round lost more than 16 bits (ex − ey > 16,
    // i.e. |y0| < 2^(ex−16)), for which libm runs a second round.
    let scale = f64::from_bits(ax.to_bits() & 0x7ff0_0000_0000_0000)
        * f64::from_bits(0x3ef0_0000_0000_0000);
    let ay0 = f64::from_bits(y0.to_bits() & 0x7fff_ffff_ffff_ffff);
    let scalar = !below(ax, 0x4139_21fb) | (!small & !fixed & mask(ay0 < scale));

    // k_sin(y0, y1, iy): iy = 0 (no tail) for |x| ~< π/4, 1 after a reduction.
    let z = y0 * y0;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * y0;
    let sin0 = y0 + v * (S1 + z * r);
    let sin1 = y0 - ((z * (0.5 * y1 - v * r) - y1) - v * S1);
    let s = sel(small, sin0, sin1);

    // k_cos(y0, y1).
    let rc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let wc = 1.0 - hz;
    let c = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1));

    // The quadrant n & 3: (s, c), (c, −s), (−s, −c), (−c, s). n + TO_INT
    // (exact) has a unit last place, so its low bits are n in two's
    // complement; the swap and the signs are bit operations.
    let n = (f_n + TO_INT).to_bits();
    let swap = 0u64.wrapping_sub(n & 1);
    let a = sel(swap, c, s);
    let b = sel(swap, s, c);
    let sin = f64::from_bits(a.to_bits() ^ ((n & 2) << 62));
    let cos = f64::from_bits(b.to_bits() ^ ((n.wrapping_add(1) & 2) << 62));

    (sel(tiny, x, sin), sel(tiny, 1.0, cos), !tiny & scalar)
}

/// `(sin x[i], cos x[i])` for every lane, bit for bit `libm::sincos(x[i])`
/// (libm 0.2.16; see the module's documentation for what runs where).
///
/// `#[inline(always)]`, as every function between it and a loop that uses
/// it: a caller compiled for wider vectors (the binding's loop under
/// `#[target_feature(enable = "avx2")]`) then compiles it for them too.
#[inline(always)]
pub fn sincos_lanes<const N: usize>(x: [f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    let mut scalar = [0u64; N];
    for i in 0..N {
        (s[i], c[i], scalar[i]) = lane(x[i]);
    }
    if scalar.iter().fold(0, |a, &b| a | b) != 0 {
        for i in 0..N {
            if scalar[i] != 0 {
                (s[i], c[i]) = libm::sincos(x[i]);
            }
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use proptest::prelude::*;
    use std::vec::Vec;

    /// The constants are libm's words (its comments give each one's bits).
    #[test]
    fn constants_are_libms_words() {
        let words = [
            (INV_PIO2, 0x3fe4_5f30_6dc9_c883u64),
            (PIO2_1, 0x3ff9_21fb_5440_0000),
            (PIO2_1T, 0x3dd0_b461_1a62_6331),
            (S1, 0xbfc5_5555_5555_5549),
            (S2, 0x3f81_1111_1110_f8a6),
            (S3, 0xbf2a_01a0_19c1_61d5),
            (S4, 0x3ec7_1de3_57b1_fe7d),
            (S5, 0xbe5a_e5e6_8a2b_9ceb),
            (S6, 0x3de5_d93a_5acf_d57c),
            (C1, 0x3fa5_5555_5555_554c),
            (C2, 0xbf56_c16c_16c1_5177),
            (C3, 0x3efa_01a0_19cb_1590),
            (C4, 0xbe92_7e4f_809c_52ad),
            (C5, 0x3e21_ee9e_bdb4_b1c4),
            (C6, 0xbda8_fae9_be88_38d4),
            (TO_INT, 0x4338_0000_0000_0000),
        ];
        for (c, w) in words {
            assert_eq!(c.to_bits(), w, "{c:e}");
        }
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Every lane of `xs` (taken 8 at a time, and 1 and 3 at a time so that
    /// a lane meets neighbours of every kind) against scalar libm.
    fn check(xs: &[f64]) {
        fn chunks<const N: usize>(xs: &[f64]) {
            for chunk in xs.chunks(N) {
                let mut a = [0.0; N];
                a[..chunk.len()].copy_from_slice(chunk);
                let (s, c) = sincos_lanes(a);
                for i in 0..N {
                    let (es, ec) = libm::sincos(a[i]);
                    assert!(
                        same(s[i], es) && same(c[i], ec),
                        "sincos({:e} = {:#018x}): lanes ({:e}, {:e}), libm ({:e}, {:e})",
                        a[i],
                        a[i].to_bits(),
                        s[i],
                        c[i],
                        es,
                        ec
                    );
                }
            }
        }
        chunks::<8>(xs);
        chunks::<3>(xs);
        chunks::<1>(xs);
    }

    /// The edges: ±0, subnormals, the tiny threshold 2^-27·√2, ±π/4, every
    /// threshold of rem_pio2's branches (3π/4, 5π/4, 7π/4, 9π/4, 2^20·π/2)
    /// and the arguments it sends to the medium case, the multiples of π/2
    /// up to 2^20 of them (where the second and third rounds start), huge,
    /// infinite and NaN, each with its neighbours a few ulps either side.
    #[test]
    fn edges_are_libm_bit_for_bit() {
        let mut xs: Vec<f64> = std::vec![
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            1e-310,
            f64::MIN_POSITIVE,
            1e-300,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
            1e22,
            1e300,
        ];
        // Each threshold of the high word, at its first and last low word.
        let highs = [
            0x0010_0000u64,
            0x3e46_a09e,
            0x3fe9_21fb,
            0x4002_d97c,
            0x400f_6a7a,
            0x4012_d97c,
            0x4015_fdbc,
            0x4019_21fb,
            0x401c_463b,
            0x4139_21fb,
            0x7ff0_0000,
        ];
        let mut edges: Vec<f64> = Vec::new();
        for h in highs {
            for hh in [h - 1, h, h + 1] {
                for lo in [0u64, 1, 0x5444_2d18, 0xffff_fffe, 0xffff_ffff] {
                    edges.push(f64::from_bits(hh << 32 | lo));
                }
            }
        }
        // Every high word that ends in 0x921fb below 5π/4 (sent to medium).
        for top in 0..0x400u64 {
            let h = top << 20 | 0x921fb;
            if h <= 0x400f_6a7a {
                for lo in [0u64, 0x5444_2d18, 0xffff_ffff] {
                    edges.push(f64::from_bits(h << 32 | lo));
                }
            }
        }
        // Multiples of π/4 and π/2 near and far, where cancellation is worst.
        let mut k = 1.0f64;
        while k < 2.0e6 {
            edges.push(k * core::f64::consts::FRAC_PI_4);
            edges.push(k * core::f64::consts::FRAC_PI_2);
            k = if k < 64.0 {
                k + 1.0
            } else {
                (k * 1.37).floor()
            };
        }
        for e in edges {
            let b = e.to_bits();
            for d in 0..4u64 {
                for y in [
                    f64::from_bits(b.wrapping_add(d)),
                    f64::from_bits(b.wrapping_sub(d)),
                ] {
                    xs.push(y);
                    xs.push(-y);
                }
            }
        }
        check(&xs);
    }

    /// The phases a reference meets over its cycle and the headings a robot
    /// has, densely: 10^6 random arguments in [−8π, 8π] plus uniform bits.
    #[test]
    fn random_arguments_are_libm_bit_for_bit() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let unit = |r: u64| (r >> 11) as f64 / (1u64 << 53) as f64;
        let mut xs = Vec::new();
        for _ in 0..500_000 {
            xs.push((unit(next()) * 2.0 - 1.0) * 8.0 * core::f64::consts::PI);
            xs.push(f64::from_bits(next()));
        }
        check(&xs);
    }

    /// The lanes do the work: of 10^6 phases in [0, 4π] (a reference's over
    /// one cycle, doubled) fewer than one in 10^4 falls back to scalar libm
    /// (those within 2^-16 relative of a multiple of π/2, and none of the
    /// tiny ones), so the vector path is what the tests above compare.
    #[test]
    fn few_lanes_fall_back_to_scalar_libm() {
        let n = 1_000_000;
        let fallbacks = (0..n)
            .filter(|&i| {
                let x = i as f64 / n as f64 * 4.0 * core::f64::consts::PI;
                lane(x).2 != 0
            })
            .count();
        assert!(fallbacks * 10_000 < n, "{fallbacks} of {n}");
        for x in [0.0, -0.0, 1e-300, 1e-9, 0.5, 2.0, 3.0, 5.0, 7.0, 100.0] {
            assert_eq!(lane(x).2, 0, "{x:e}");
        }
        for x in [
            1e7,
            1e300,
            f64::INFINITY,
            f64::NAN,
            core::f64::consts::FRAC_PI_2 * 3.0,
        ] {
            assert_ne!(lane(x).2, 0, "{x:e}");
        }
    }

    proptest! {
        /// Random lanes: the reference's phases (below 4π, the doubled
        /// phase of one cycle), the robot's headings, arguments up to the
        /// medium case's end, and any bits.
        #[test]
        fn lanes_are_libm_bit_for_bit(
            phases in proptest::array::uniform4(0.0f64..4.0 * core::f64::consts::PI),
            headings in proptest::array::uniform4(-200.0f64..200.0),
            medium in proptest::array::uniform4(-1.7e6f64..1.7e6),
            bits in proptest::array::uniform4(any::<u64>()),
        ) {
            let mut xs = Vec::new();
            xs.extend(phases);
            xs.extend(headings);
            xs.extend(medium);
            xs.extend(bits.map(f64::from_bits));
            check(&xs);
        }
    }

    /// 10^9 random arguments (and more with `DDMR_LANES_COUNT`), on every
    /// core: `cargo test --release -p ddmr-core lanes -- --ignored`.
    /// Three in four are drawn in |x| < 8π (the reference's phases and the
    /// robot's headings), one in four uniformly in the bits.
    #[test]
    #[ignore = "10^9 arguments: minutes in a release build"]
    fn a_billion_random_arguments_are_libm_bit_for_bit() {
        let total: u64 = std::env::var("DDMR_LANES_COUNT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(1_000_000_000);
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
        let per = total.div_ceil(threads * 8) * 8;
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                std::thread::spawn(move || {
                    let mut seed =
                        0x2545_F491_4F6C_DD1Du64 ^ (t + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
                    let mut next = || {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        seed
                    };
                    let mut a = [0.0f64; 8];
                    let mut done = 0u64;
                    while done < per {
                        for (i, x) in a.iter_mut().enumerate() {
                            let r = next();
                            *x = if i % 4 == 3 {
                                f64::from_bits(r)
                            } else {
                                ((r >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
                                    * 8.0
                                    * core::f64::consts::PI
                            };
                        }
                        let (s, c) = sincos_lanes(a);
                        for i in 0..8 {
                            let (es, ec) = libm::sincos(a[i]);
                            assert!(same(s[i], es) && same(c[i], ec), "{:#018x}", a[i].to_bits());
                        }
                        done += 8;
                    }
                    done
                })
            })
            .collect();
        let n: u64 = handles.into_iter().map(|h| h.join().unwrap()).sum();
        std::println!("{n} arguments, every lane libm's bits");
    }
}
