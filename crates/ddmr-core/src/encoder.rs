//! The incremental wheel encoder: one quantiser with seeded Gaussian noise.
//!
//! Why in the core: the batch scorer's "encoder feedback", the motor-driver
//! emulator and the NumPy reference must read the same counts from the same
//! wheel position, bit for bit, or a comparison of controllers under encoder
//! feedback would not be about the encoder a robot has. One model, here.
//!
//! An incremental encoder counts edges, so its count is the *floor* of the
//! position in counts: a wheel at 0.9 count has not produced its first edge
//! yet. Noise (in counts, standard deviation σ) models jitter of the edge
//! positions; it is drawn only when σ > 0, so a noiseless encoder consumes
//! no random numbers.
//!
//! The noise generator is PCG XSL-RR 128/64 ([`rand_pcg::Pcg64`], the
//! generator NumPy's `PCG64` also implements), seeded with
//! `SeedableRng::seed_from_u64`, and each standard normal comes from one
//! Box–Muller pair: z = sqrt(−2·ln u1)·cos(τ·u2) with u1 = (a≫11 + 1)·2⁻⁵³
//! in (0, 1] and u2 = (b≫11)·2⁻⁵³ in [0, 1), a and b two consecutive 64-bit
//! outputs (the sine half of the pair is not used, so every draw costs
//! exactly two outputs). Written out rather than taken from `rand_distr`:
//! its ziggurat's tables and rejection loop have no second implementation a
//! NumPy reference could be checked against, while these four libm calls do.

use crate::error::Error;
use crate::kinematics::rad_to_rev;
use crate::math;
use crate::odometry::Odometry;
use crate::real::Real;
use crate::robot::Robot;
use crate::{Pose, WheelSpeeds};
use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// 2⁻⁵³: one unit in the last place of a double in [0.5, 1).
const EPS53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// The seeded noise source of one or more encoders.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Noise {
    rng: Pcg64,
}

impl Noise {
    /// The stream of `seed` (`Pcg64::seed_from_u64`).
    pub fn seeded(seed: u64) -> Self {
        Self {
            rng: Pcg64::seed_from_u64(seed),
        }
    }

    /// One standard normal from the next two 64-bit outputs a, b.
    ///
    /// Operation order (mirrored by the reference): u1 = ((a≫11) + 1)·2⁻⁵³,
    /// u2 = (b≫11)·2⁻⁵³, z = sqrt(−2·ln u1)·cos(τ·u2); the integer-to-double
    /// conversions and the products by 2⁻⁵³ are exact.
    #[inline]
    pub fn standard_normal(&mut self) -> f64 {
        let a = self.rng.next_u64();
        let b = self.rng.next_u64();
        let u1 = ((a >> 11) + 1) as f64 * EPS53;
        let u2 = (b >> 11) as f64 * EPS53;
        math::sqrt(-2.0 * math::ln(u1)) * math::cos(core::f64::consts::TAU * u2)
    }
}

/// An incremental encoder of `cpr` counts per revolution with Gaussian
/// edge noise of `noise_counts` counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder<T> {
    cpr: T,
    noise: T,
}

impl<T: Real> Encoder<T> {
    /// `cpr` counts a revolution (finite, ≥ 1), noise of `noise_counts`
    /// counts standard deviation (finite, ≥ 0).
    pub fn new(cpr: T, noise_counts: T) -> Result<Self, Error> {
        if !(cpr.finite() && cpr >= T::ONE) {
            return Err(Error::invalid("cpr", "finite and >= 1", cpr.widen()));
        }
        if !(noise_counts.finite() && noise_counts >= T::ZERO) {
            return Err(Error::invalid(
                "noise_counts",
                "finite and >= 0",
                noise_counts.widen(),
            ));
        }
        Ok(Self {
            cpr,
            noise: noise_counts,
        })
    }

    /// Counts a revolution.
    pub fn cpr(&self) -> T {
        self.cpr
    }

    /// Noise standard deviation (counts).
    pub fn noise_counts(&self) -> T {
        self.noise
    }

    /// The count at wheel position `position_rev` (rev), as a whole number
    /// in `T`; noise, if any, drawn from `noise`.
    ///
    /// Operation order (mirrored by the reference): x = position·cpr; if
    /// σ > 0, x = x + σ·z with z = [`Noise::standard_normal`] rounded once
    /// to `T`; then floor(x). Non-finite positions give a non-finite count.
    #[inline]
    pub fn count(&self, position_rev: T, noise: &mut Noise) -> T {
        let mut x = position_rev * self.cpr;
        if self.noise > T::ZERO {
            x += self.noise * T::of_f64(noise.standard_normal());
        }
        crate::math::floor(x)
    }

    /// The position the encoder reports (rev): [`Encoder::count`] / cpr.
    #[inline]
    pub fn read(&self, position_rev: T, noise: &mut Noise) -> T {
        self.count(position_rev, noise) / self.cpr
    }
}

/// Closing a simulated loop through wheel encoders instead of the true
/// pose: the wheels' true angles, one encoder model for both wheels (one
/// noise stream, right wheel drawn first), and the core's odometry with the
/// controller's robot model turning the readings into the pose the
/// controller sees.
#[derive(Debug, Clone)]
pub struct EncoderFeedback<T> {
    /// True wheel angles (right, left; rad), in `f64` whatever `T`: the
    /// plant's truth, not a controller quantity.
    angle: [f64; 2],
    encoder: Encoder<f64>,
    noise: Noise,
    odometry: Odometry<T>,
}

impl<T: Real> EncoderFeedback<T> {
    /// Wheels at angle 0 with the robot at `q0`; the first reading sets the
    /// odometry's origin.
    pub fn new(
        encoder: Encoder<f64>,
        seed: u64,
        robot: Robot<T>,
        q0: Pose<T>,
    ) -> Result<Self, Error> {
        let mut f = Self {
            angle: [0.0; 2],
            encoder,
            noise: Noise::seeded(seed),
            odometry: Odometry::new(robot, q0)?,
        };
        f.read()?;
        Ok(f)
    }

    /// The pose the odometry estimates.
    #[inline]
    pub fn pose(&self) -> Pose<T> {
        self.odometry.pose()
    }

    /// Reads both encoders (rev = angle/τ) into the odometry.
    fn read(&mut self) -> Result<(), Error> {
        let right = self
            .encoder
            .read(rad_to_rev(self.angle[0]), &mut self.noise);
        let left = self
            .encoder
            .read(rad_to_rev(self.angle[1]), &mut self.noise);
        self.odometry
            .update(T::of_f64(right), T::of_f64(left))
            .map(|_| ())
    }

    /// The wheels turn at `wheels` (rad/s) for `dt` s (angle += ω·dt in
    /// `f64`), then both encoders are read.
    #[inline]
    pub fn advance(&mut self, wheels: &WheelSpeeds<T>, dt: f64) -> Result<(), Error> {
        self.angle[0] += wheels[0].widen() * dt;
        self.angle[1] += wheels[1].widen() * dt;
        self.read()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floors_like_an_edge_counter() {
        let mut n = Noise::seeded(0);
        let e = Encoder::<f64>::new(4.0, 0.0).unwrap();
        assert_eq!(e.count(0.0, &mut n), 0.0);
        assert_eq!(e.count(0.249, &mut n), 0.0);
        assert_eq!(e.count(0.25, &mut n), 1.0);
        assert_eq!(e.count(-0.01, &mut n), -1.0);
        assert_eq!(e.read(1.3, &mut n), 1.25);
        let f = Encoder::<f32>::new(8192.0, 0.0).unwrap();
        assert_eq!(f.count(-1.0, &mut n), -8192.0);
    }

    #[test]
    fn refuses_bad_parameters() {
        assert!(Encoder::<f64>::new(0.5, 0.0).is_err());
        assert!(Encoder::<f64>::new(f64::NAN, 0.0).is_err());
        assert!(Encoder::<f64>::new(8.0, -1.0).is_err());
        assert!(Encoder::<f32>::new(8.0, f32::INFINITY).is_err());
    }

    #[test]
    fn noise_is_seeded_and_standard() {
        // The same seed repeats; the draws have mean 0 and variance 1 to
        // within what 20 000 samples resolve (5 standard errors).
        let (mut a, mut b) = (Noise::seeded(7), Noise::seeded(7));
        let n = 20_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let z = a.standard_normal();
            assert_eq!(z.to_bits(), b.standard_normal().to_bits());
            s += z;
            s2 += z * z;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 5.0 / libm::sqrt(n as f64), "{mean}");
        assert!(
            (var - 1.0).abs() < 5.0 * libm::sqrt(2.0 / n as f64),
            "{var}"
        );
    }

    #[test]
    fn noiseless_encoder_draws_nothing() {
        let mut n = Noise::seeded(3);
        let before = n.clone();
        Encoder::<f64>::new(100.0, 0.0)
            .unwrap()
            .count(1.234, &mut n);
        assert_eq!(n, before);
    }
}
