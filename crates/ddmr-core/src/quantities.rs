//! Named wrapper types for the vectors the controller passes around: a pose,
//! a tracking error, body speeds and wheel speeds.
//!
//! Why: as aliases of nalgebra's `Vector3`/`Vector2`, a pose passed where a
//! tracking error goes, or wheel speeds where body speeds go, compiled and
//! computed nonsense. As distinct types the compiler refuses the swap:
//!
//! ```compile_fail
//! use ddmr_core::{kinematics, Robot, WheelSpeeds};
//! let robot = Robot::<f64>::turtlebot3_burger();
//! // Wheel speeds where the body speeds (v, ω) go: no longer compiles.
//! let _ = kinematics::body_to_wheels(&robot, &WheelSpeeds::new(1.0, 2.0));
//! ```
//!
//! ```compile_fail
//! use ddmr_core::{tracking, Pose, TrackingError};
//! // A tracking error where a pose goes: no longer compiles.
//! let _ = tracking::tracking_error(&Pose::new(1.0, 2.0, 0.5), &TrackingError::new(0.1, 0.0, 0.0));
//! ```
//!
//! The same calls with the right types compile:
//!
//! ```
//! use ddmr_core::{kinematics, tracking, BodySpeed, Pose, Robot};
//! let robot = Robot::<f64>::turtlebot3_burger();
//! let wheels = kinematics::body_to_wheels(&robot, &BodySpeed::new(0.1, 0.2));
//! let e = tracking::tracking_error(&Pose::new(1.0, 2.0, 0.5), &Pose::new(0.9, 2.0, 0.5));
//! assert!(wheels[0] > wheels[1] && e[0] > 0.0);
//! ```
//!
//! Each wraps the nalgebra vector it used to be (`new(..)` takes the
//! components in the same order, indexing and nalgebra's methods work
//! through `Deref`, and `From` converts both ways), so the arithmetic, and
//! with it every bit of every result, is unchanged.

use core::ops::{Deref, DerefMut, Sub};
use nalgebra::{ClosedSubAssign, Scalar, Vector2, Vector3};

macro_rules! wrapper {
    ($(#[$doc:meta])* $name:ident($vec:ident) { $($f:ident),+ }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[repr(transparent)]
        pub struct $name<T>($vec<T>);

        impl<T: Scalar> $name<T> {
            /// From its components, in the order the type's documentation gives.
            #[inline]
            pub fn new($($f: T),+) -> Self {
                Self($vec::new($($f),+))
            }

            /// The nalgebra vector it wraps.
            #[inline]
            pub fn as_vector(&self) -> &$vec<T> {
                &self.0
            }

            /// Into the nalgebra vector it wraps.
            #[inline]
            pub fn into_vector(self) -> $vec<T> {
                self.0
            }
        }

        impl<T: crate::Real> $name<T> {
            /// Every component zero.
            #[inline]
            pub fn zeros() -> Self {
                Self($vec::zeros())
            }
        }

        impl<T> Deref for $name<T> {
            type Target = $vec<T>;
            #[inline]
            fn deref(&self) -> &$vec<T> {
                &self.0
            }
        }

        impl<T> DerefMut for $name<T> {
            #[inline]
            fn deref_mut(&mut self) -> &mut $vec<T> {
                &mut self.0
            }
        }

        impl<T> From<$vec<T>> for $name<T> {
            #[inline]
            fn from(v: $vec<T>) -> Self {
                Self(v)
            }
        }

        impl<T> From<$name<T>> for $vec<T> {
            #[inline]
            fn from(v: $name<T>) -> Self {
                v.0
            }
        }

        /// The difference of two is a plain vector (a displacement, not one of them).
        impl<T: Scalar + ClosedSubAssign> Sub for $name<T> {
            type Output = $vec<T>;
            #[inline]
            fn sub(self, other: Self) -> $vec<T> {
                self.0 - other.0
            }
        }
    };
}

wrapper! {
    /// Pose `(x, y, θ)` in m, m, rad: the state `q` of eq. (1).
    Pose(Vector3) { x, y, theta }
}

wrapper! {
    /// Body speeds `(v, ω)` in m/s and rad/s: the input `u` of eq. (9).
    BodySpeed(Vector2) { v, w }
}

wrapper! {
    /// Wheel angular speeds `(θ̇_R, θ̇_L)` in rad/s: right first, as eq. (1).
    WheelSpeeds(Vector2) { right, left }
}

wrapper! {
    /// Tracking error `(e1, e2, e3)` in the robot frame, eq. (10).
    TrackingError(Vector3) { e1, e2, e3 }
}
