//! Robot parameters: what the kinematics need to know about the hardware.

use crate::error::{positive, Error};
use crate::real::Real;

/// A differential-drive robot: two driven wheels on one axle.
///
/// Fields are private so that every `Robot` in existence has passed
/// validation; a zero wheel radius would otherwise turn into infinite wheel
/// speeds deep inside the control loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot<T> {
    wheel_radius: T,
    half_track: T,
    max_wheel_speed: Option<T>,
}

impl<T: Real> Robot<T> {
    /// A robot with wheel radius `r` (m), half-track `b` (m; the paper's b,
    /// the wheels are 2b apart) and an optional wheel-speed limit (rad/s;
    /// `None` means unlimited).
    pub fn new(wheel_radius: T, half_track: T, max_wheel_speed: Option<T>) -> Result<Self, Error> {
        Ok(Self {
            wheel_radius: positive("wheel_radius", wheel_radius)?,
            half_track: positive("half_track", half_track)?,
            max_wheel_speed: match max_wheel_speed {
                Some(w) => Some(positive("max_wheel_speed", w)?),
                None => None,
            },
        })
    }

    /// ROBOTIS TurtleBot3 Burger: r = 0.033 m, track 0.160 m, and a wheel
    /// limit of 0.22/0.033 rad/s, the published 0.22 m/s top speed at the wheel.
    pub fn turtlebot3_burger() -> Self {
        Self {
            wheel_radius: T::of_f64(0.033),
            half_track: T::of_f64(0.080),
            max_wheel_speed: Some(T::of_f64(0.22 / 0.033)),
        }
    }

    /// Wheel radius r (m).
    pub fn wheel_radius(&self) -> T {
        self.wheel_radius
    }
    /// Half-track b (m).
    pub fn half_track(&self) -> T {
        self.half_track
    }
    /// Wheel-speed limit (rad/s), `None` if unlimited.
    pub fn max_wheel_speed(&self) -> Option<T> {
        self.max_wheel_speed
    }

    /// The same robot with another wheel radius: the plant of a
    /// wheel-radius-mismatch experiment.
    pub fn with_wheel_radius(&self, wheel_radius: T) -> Result<Self, Error> {
        Self::new(wheel_radius, self.half_track, self.max_wheel_speed)
    }

    /// The same robot without a wheel-speed limit.
    pub fn unlimited(&self) -> Self {
        Self {
            max_wheel_speed: None,
            ..*self
        }
    }

    /// Converts to another scalar type, validating again (an `f64` value can
    /// overflow or underflow `f32`).
    pub fn cast<U: Real>(&self) -> Result<Robot<U>, Error> {
        Robot::new(
            U::of_f64(self.wheel_radius.widen()),
            U::of_f64(self.half_track.widen()),
            self.max_wheel_speed.map(|w| U::of_f64(w.widen())),
        )
    }
}
