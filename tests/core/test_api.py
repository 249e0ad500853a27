"""The Python API's arguments: good ones work, bad ones raise clear errors."""

import math

import numpy as np
import pytest

import ddmr
from ddmr import Gains, Robot, trajectories

BAD_POSITIVE = [0.0, -1.0, math.nan, math.inf, -math.inf]


@pytest.mark.parametrize("bad", BAD_POSITIVE)
@pytest.mark.parametrize("arg", ["wheel_radius", "half_track", "max_wheel_speed"])
def test_robot_rejects_non_positive_or_non_finite(arg, bad):
    kwargs = {"wheel_radius": 0.033, "half_track": 0.08, "max_wheel_speed": 6.0, arg: bad}
    with pytest.raises(ValueError, match=rf"^{arg} must be finite and > 0, got"):
        Robot(**kwargs)


def test_burger_preset():
    b = Robot.turtlebot3_burger()
    assert (b.wheel_radius, b.half_track) == (0.033, 0.080)
    assert b.max_wheel_speed * b.wheel_radius == pytest.approx(0.22, rel=1e-15)
    assert Robot(0.033, 0.08).max_wheel_speed is None
    assert b.unlimited().max_wheel_speed is None
    assert b == Robot.turtlebot3_burger()
    assert "Robot(wheel_radius=0.033" in repr(b)


@pytest.mark.parametrize("zeta", [0.0, -0.5, 1.01, math.nan])
def test_gains_reject_zeta_outside_0_1(zeta):
    with pytest.raises(ValueError, match=r"^zeta must be in \(0, 1\], got"):
        Gains.pole_placement(zeta, 2.0)
    with pytest.raises(ValueError, match=r"^zeta must be in \(0, 1\]"):
        Gains.scheduled(zeta, 1.0)


@pytest.mark.parametrize("bad", BAD_POSITIVE)
def test_gains_reject_bad_omega_n_g_and_k(bad):
    with pytest.raises(ValueError, match=r"^omega_n must be finite and > 0"):
        Gains.pole_placement(0.6, bad)
    with pytest.raises(ValueError, match=r"^g must be finite and > 0"):
        Gains.scheduled(0.6, bad)
    with pytest.raises(ValueError, match=r"^k2 must be finite and > 0"):
        Gains.explicit(1.0, bad, 1.0)
    with pytest.raises(ValueError, match=r"^v_min must be finite and > 0"):
        Gains.pole_placement(0.6, 2.0, v_min=bad)


def test_gain_forms_follow_their_formulas():
    assert Gains.explicit(2.4, 0.8, 2.4).at(0.3, 0.1) == (2.4, 0.8, 2.4)
    k1, k2, k3 = Gains.pole_placement(0.6, 2.0).at(0.01, 0.02)
    assert (k1, k3) == (pytest.approx(2.4), pytest.approx(2.4))
    assert k2 == pytest.approx((4 - 0.02**2) / 0.01)
    k1, k2, k3 = Gains.scheduled(0.6, 1.0).at(0.01, 0.02)
    assert k1 == pytest.approx(2 * 0.6 * math.sqrt(0.02**2 + 0.01**2))
    assert k2 == pytest.approx(0.01)
    assert Gains.pole_placement(0.6, 2.0).kind == "pole_placement"
    assert Gains.scheduled(0.6, 1.0).params == {"zeta": 0.6, "g": 1.0}


def test_trajectory_factories_and_their_errors():
    assert trajectories.constant(0.1, 0.2, start=(1, 2, 3)).sample(0.0) == (1.0, 2.0, 3.0, 0.1, 0.2)
    x, y, _th, v, w = trajectories.line(0.5, heading=math.pi / 2, start=(1, 1)).sample(2.0)
    assert (x, y, v, w) == (pytest.approx(1.0), pytest.approx(2.0), 0.5, 0.0)
    assert trajectories.circle(2.0, 0.4).sample(0.0)[4] == pytest.approx(0.2)
    assert trajectories.figure_eight().params["period"] == 30.0
    assert trajectories.lemniscate(a=2.0).kind == "lemniscate"
    with pytest.raises(ValueError, match=r"^radius must be finite and > 0"):
        trajectories.circle(-1.0, 0.4)
    with pytest.raises(ValueError, match=r"^period must be finite and > 0"):
        trajectories.figure_eight(period=0.0)
    with pytest.raises(ValueError, match=r"^start must be a sequence of 3 finite numbers"):
        trajectories.constant(0.1, 0.0, start=(0, 0))
    with pytest.raises(ValueError, match=r"^center must be a sequence of 2 finite numbers"):
        trajectories.lemniscate(center=(0, math.nan))


def _ok():
    return trajectories.line(0.1), Gains.scheduled(0.7, 1.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"duration": 0.0}, "^duration must be finite and > 0"),
        ({"duration": math.inf}, "^duration must be finite and > 0"),
        ({"dt": -0.01}, "^dt must be finite and > 0"),
        ({"q0": (0, 0)}, "^q0 must be a sequence of 3 finite numbers"),
        ({"q0": (0, 0, math.nan)}, "^q0 must be a sequence of 3 finite numbers"),
        ({"dtype": np.int32}, "^dtype must be float64 or float32"),
        ({"duration": 1e9, "dt": 1e-3}, "^duration/dt must give between 1 and"),
        ({"duration": 1e-4}, "^duration/dt must give between 1 and"),
    ],
)
def test_simulate_rejects_bad_arguments(kwargs, message):
    traj, gains = _ok()
    with pytest.raises(ValueError, match=message):
        ddmr.simulate(traj, gains, **kwargs)


def test_simulate_rejects_wrong_types():
    traj, gains = _ok()
    with pytest.raises(TypeError, match=r"trajectory must be a ddmr.Trajectory"):
        ddmr.simulate("circle", gains)
    with pytest.raises(TypeError, match=r"law must be a ddmr.Gains"):
        ddmr.simulate(traj, (1, 2, 3))


def test_refused_step_keeps_the_samples_before_it():
    # k1·e1 = 1e38 m/s still fits float32, but the wheel speed v/r = 3e39
    # rad/s does not: the core refuses the very first step.
    traj = trajectories.line(0.1)
    gains = Gains.explicit(1e37, 1.0, 1.0)
    message = r"^step 0: wheel-speed command is not finite"
    with pytest.raises(ddmr.SimulationError, match=message) as info:
        ddmr.simulate(traj, gains, q0=(-10, 0, 0), duration=1.0, dtype=np.float32)
    assert info.value.step == 0
    assert len(info.value.result) == 0
    assert isinstance(info.value, ValueError)


def test_refused_step_mid_run():
    # Unlimited wheels and k1 = 3e38 (near float32's max): step 0's 1 cm
    # error commands 3e36 m/s, which throws the robot 3e34 m; at step 1
    # k1·e1 overflows and the core refuses the step.
    robot = Robot(0.033, 0.08)
    traj = trajectories.line(0.1)
    gains = Gains.explicit(3e38, 1.0, 1.0)
    with pytest.raises(ddmr.SimulationError, match=r"^step 1: ") as info:
        ddmr.simulate(traj, gains, robot=robot, q0=(-0.01, 0, 0), duration=1, dtype=np.float32)
    err = info.value
    assert err.step == 1
    assert len(err.result) == 1
    assert err.result.e[0, 0] == pytest.approx(0.01)
