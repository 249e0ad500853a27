"""ddmr: trajectory-tracking control for differential-drive mobile robots.

The controller of Nurmaini et al. (2017): a unicycle kinematic model, the
tracking error in the robot frame, feed-forward of the reference speeds plus
linear feedback, and gains by pole placement. The numbers come from a
``no_std`` Rust core (``ddmr._core``) that a microcontroller can run as is;
this package gives it a Python front.

A few lines do what the paper did::

    import ddmr
    ref = ddmr.trajectories.constant(0.01, 0.02, start=(0, 0, 0))
    res = ddmr.simulate(ref, ddmr.Gains.pole_placement(0.6, 2.0),
                        robot=ddmr.Robot.turtlebot3_burger(),
                        q0=(0, 0, 0.78), duration=20)
    res.e[-1]          # final tracking error (e1, e2, e3)
"""

from ddmr import controllers, errors, kinds, trajectories
from ddmr._core import Controller, ControlStep, Gains, Law, Robot, Trajectory, WheelPair
from ddmr._core import __version__ as __version__
from ddmr.analysis import closed_loop_matrix, closed_loop_poles, desired_poles
from ddmr.batch import BatchResult, simulate_batch
from ddmr.errors import ParameterError, SimulationError
from ddmr.metrics import Metrics
from ddmr.primitives import (
    body_to_wheels,
    tracking_error,
    unicycle_rk4,
    wheels_to_body,
    wrap_angle,
)
from ddmr.simulation import SimResult, simulate

__all__ = [
    "BatchResult",
    "ControlStep",
    "Controller",
    "Gains",
    "Law",
    "Metrics",
    "ParameterError",
    "Robot",
    "SimResult",
    "SimulationError",
    "Trajectory",
    "WheelPair",
    "body_to_wheels",
    "closed_loop_matrix",
    "closed_loop_poles",
    "controllers",
    "desired_poles",
    "errors",
    "kinds",
    "simulate",
    "simulate_batch",
    "tracking_error",
    "trajectories",
    "unicycle_rk4",
    "wheels_to_body",
    "wrap_angle",
]
