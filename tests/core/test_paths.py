"""References from data: sampled paths and waypoint planning."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import ddmr
from ddmr import _core, parity
from ddmr.trajectories import from_csv, sampled, through_waypoints

BURGER = ddmr.Robot.turtlebot3_burger()
WP = {"robot": BURGER}
PAPER = ddmr.Gains.pole_placement(0.6, 2.0)
# Six segments and a hairpin (about 150°) at (2.6, 0.3).
HAIRPIN = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.6, 0.3), (2.0, 0.6), (1.0, 0.7), (0.2, 1.2)]


def _recorded(duration: float = 30.0) -> ddmr.SimResult:
    traj = ddmr.trajectories.figure_eight(period=45.0)
    return ddmr.simulate(traj, PAPER, q0=(1.1, 0.8, 0.0), duration=duration)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_a_recorded_run_is_tracked_back(dtype: str) -> None:
    res = _recorded()
    path = sampled(res.t, res.q[:, 0], res.q[:, 1], res.q[:, 2], res.u[:, 0], res.u[:, 1])
    back = ddmr.simulate(path, PAPER, q0=tuple(res.q[0]), duration=30.0, dtype=dtype)
    tol = 1e-6 if dtype == "float64" else 1e-4  # float32 resolves 1e-7 of a 2 m figure
    assert back.position_error.max() < tol
    if dtype == "float64":
        assert np.abs(back.q - res.q).max() < 1e-6


def test_end_rules_and_interpolation() -> None:
    t = np.array([1.0, 2.0, 4.0])
    x, y, th = np.array([0.0, 1.0, 3.0]), np.array([0.0, 0.5, 0.5]), np.array([0.0, 0.4, 0.0])
    v, w = np.array([0.5, 1.0, 1.0]), np.array([0.4, 0.0, -0.2])
    p = sampled(t, x, y, th, v, w)
    assert p.sample(0.5) == (0.0, 0.0, 0.0, 0.0, 0.0)  # waits at the first pose
    assert p.sample(9.0) == (3.0, 0.5, 0.0, 0.0, 0.0)  # rests at the last pose
    for i in range(3):  # exactly the samples at the sample times
        assert p.sample(float(t[i])) == (x[i], y[i], th[i], v[i], w[i])
    mid = p.sample(3.0)  # halfway between samples 1 and 2
    np.testing.assert_allclose(mid, (2.0, 0.5, 0.2, 1.0, -0.1), rtol=0, atol=1e-15)


def test_sample_takes_arrays_of_times() -> None:
    for traj in (ddmr.trajectories.figure_eight(), through_waypoints(HAIRPIN, 0.2, 0.3, BURGER)):
        times = np.array([0.0, 1.0, 2.5])
        rows = traj.sample(times)
        assert rows.shape == (3, 5)
        for k, tk in enumerate(times):
            assert tuple(rows[k]) == traj.sample(float(tk))
        np.testing.assert_array_equal(traj.sample([0.0, 1.0, 2.5]), rows)
    with pytest.raises(ValueError, match="t must be a number or a 1-D array"):
        ddmr.trajectories.line(0.1).sample("soon")


def test_derived_speeds_of_a_circle() -> None:
    # Uniform motion on a circle of radius R at speed V: v = V, ω = V/R.
    radius, speed, h = 1.5, 0.3, 0.05
    t = np.arange(0.0, 20.0, h)
    phi = speed / radius * t
    x, y = radius * np.cos(phi), radius * np.sin(phi)
    p = sampled(t, x, y)
    inner = slice(2, -2)  # the ends' one-sided differences reach two samples in
    rows = p.sample(t[inner])
    # Central differences: chord/(2h) = V·sinc(ωh), so relative error (ωh)²/6;
    # the heading of a chord is the tangent's at its middle, exactly.
    assert np.abs(rows[:, 3] / speed - 1).max() < (speed / radius * h) ** 2 / 6 * 1.01
    np.testing.assert_allclose(rows[:, 4], speed / radius, rtol=1e-9)
    np.testing.assert_allclose(rows[:, 2], phi[inner] + np.pi / 2, atol=1e-12)
    # A given heading driven backwards: v comes out negative.
    back = sampled(t, x, y, theta=phi - np.pi / 2)
    assert np.all(back.sample(t[1:-1])[:, 3] < 0)


def test_the_spline_is_scipys_natural_cubic_spline() -> None:
    pts = np.array(HAIRPIN)
    d = _core.plan_waypoints(pts[:, 0], pts[:, 1], BURGER, 0.2, 0.3, 0.8, 400, "float64")
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
    sigma = s[-1] * np.arange(400) / 399
    for col, c in (("x", 0), ("y", 1)):
        spline = CubicSpline(s, pts[:, c], bc_type="natural")
        np.testing.assert_allclose(d[col], spline(sigma), rtol=0, atol=1e-12)
    sx, sy = (
        CubicSpline(s, pts[:, 0], bc_type="natural"),
        CubicSpline(s, pts[:, 1], bc_type="natural"),
    )
    heading = np.unwrap(np.arctan2(sy(sigma, 1), sx(sigma, 1)))
    np.testing.assert_allclose(d["theta"], heading, atol=1e-12)


def test_the_profile_keeps_every_limit() -> None:
    pts = np.array(HAIRPIN)
    fraction, vmax, amax = 0.8, 0.2, 0.3
    d = _core.plan_waypoints(pts[:, 0], pts[:, 1], BURGER, vmax, amax, fraction, 600, "float64")
    t, v, w = d["t"], d["v"], d["w"]
    assert v[0] == 0.0 and v[-1] == 0.0 and np.all(np.diff(t) > 0)
    top = min(vmax, fraction * BURGER.max_wheel_speed * BURGER.wheel_radius)  # 0.176 m/s
    assert v.max() <= top * (1 + 1e-12) and v.max() > 0.99 * top  # reached on the straights
    wheels = ddmr.body_to_wheels(BURGER, np.stack([v, w], axis=1))
    assert np.abs(wheels).max() <= fraction * BURGER.max_wheel_speed * (1 + 1e-12)
    dl = np.hypot(np.diff(d["x"]), np.diff(d["y"]))
    accel = np.diff(v * v) / (2 * dl)
    assert np.abs(accel).max() <= amax * (1 + 1e-9)


def test_a_hairpin_is_tracked_within_burger_limits() -> None:
    path = through_waypoints(HAIRPIN, max_speed=0.2, max_accel=0.3, robot=BURGER)
    t_end = float(path.params["t"][-1])
    start = (0.0, 0.0, float(path.params["theta"][0]))
    res = ddmr.simulate(path, PAPER, robot=BURGER, q0=start, duration=t_end + 2.0)
    late = res.saturated[res.t > 1.0]  # past the start-up transient: never saturated
    assert not late.any()
    assert res.position_error.max() < 0.01
    final = res.q[-1, :2]
    assert np.hypot(*(final - np.array(HAIRPIN[-1]))) < 0.005


def test_the_controller_steps_a_sampled_path_as_simulate() -> None:
    path = through_waypoints(HAIRPIN, 0.2, 0.3, BURGER)
    res = ddmr.simulate(path, PAPER, q0=(0.0, 0.05, 0.0), duration=10.0)
    out = ddmr.Controller(BURGER, PAPER, path).step_many(res.q, res.t)
    for f in ("q_ref", "u_ref", "e", "wheel", "saturated"):
        np.testing.assert_array_equal(out[f], getattr(res, f), err_msg=f)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_runs_on_paths_are_bit_identical_to_the_reference(dtype: str) -> None:
    res = _recorded(10.0)
    paths = {
        "waypoints": through_waypoints(HAIRPIN, 0.2, 0.3, BURGER),
        "recorded": sampled(res.t[::5], res.q[::5, 0], res.q[::5, 1]),
    }
    runs = [
        (name, parity.standard.Run(p, law, BURGER, (0.0, 0.05, 0.1), 40.0))
        for name, p in paths.items()
        for law in (PAPER, ddmr.controllers.ramsete())
    ]
    for c in parity.check_runs(runs, dtype):
        assert c.difference is None, f"{c.name}: {c.difference}"


def test_csv_paths(tmp_path) -> None:
    res = _recorded(10.0)
    f = tmp_path / "path.csv"
    cols = np.column_stack([res.t, res.q, res.u])
    np.savetxt(f, cols, delimiter=",", header="t,x,y,theta,v,w", comments="")
    p = from_csv(f)
    np.testing.assert_array_equal(p.params["x"], res.q[:, 0])
    np.savetxt(f, cols[:, :3], delimiter=",", header="t,x,y", comments="")
    assert from_csv(f).kind == "sampled"
    np.savetxt(f, cols[:, :2], delimiter=",", header="t,x", comments="")
    with pytest.raises(ValueError, match="missing y"):
        from_csv(f)
    with pytest.raises(ValueError, match="trajectory file"):
        from_csv(tmp_path / "nope.csv")


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: sampled([0, 1, 1], [0, 1, 2], [0, 0, 0]), "t must be strictly increasing"),
        (lambda: sampled([0], [0], [0]), "t must be at least 2 samples"),
        (lambda: sampled([0, 1], [0, 1, 2], [0, 0]), "x must have as many samples as t"),
        (lambda: sampled([0, 1], [0, np.nan], [0, 0]), "x must be finite"),
        (
            lambda: through_waypoints([(0, 0)], 0.2, 0.3, **WP),
            r"points must be an \(m, 2\) array",
        ),
        (lambda: through_waypoints([(0, 0), (0, 0)], 0.2, 0.3, **WP), "distinct consecutive"),
        (lambda: through_waypoints(HAIRPIN, 0.0, 0.3, BURGER), "max_speed must be finite and > 0"),
        (lambda: through_waypoints(HAIRPIN, 0.2, -1, BURGER), "max_accel must be finite and > 0"),
        (
            lambda: through_waypoints(HAIRPIN, 0.2, 0.3, BURGER, wheel_fraction=1.5),
            "wheel_fraction",
        ),
        (lambda: through_waypoints(HAIRPIN, 0.2, 0.3, BURGER, spacing=0), "spacing must be"),
    ],
)
def test_bad_input_names_the_argument(call, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call()


def _write_path(tmp_path, name: str = "path.csv"):
    pts = [(1.1, 0.8), (1.6, 0.8), (2.0, 1.1), (1.6, 1.4), (1.1, 1.4), (0.8, 1.1)]
    p = through_waypoints(pts, 0.15, 0.3, BURGER).params
    f = tmp_path / name
    cols = np.column_stack([p[k] for k in ("t", "x", "y", "theta", "v", "w")])
    np.savetxt(f, cols, delimiter=",", header="t,x,y,theta,v,w", comments="")
    return f


def _ddmr(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ddmr", *args], capture_output=True, text=True, timeout=300
    )


@pytest.mark.slow
def test_cli_takes_a_path_file(tmp_path) -> None:
    f = _write_path(tmp_path)
    out = _ddmr("compare", "--duration", "5", "--no-progress", "--trajectory", str(f))
    assert out.returncode == 0, out.stderr
    assert "path " in out.stdout and "LTV (LQR)" in out.stdout
    out = _ddmr("sweep", "--zeta", "0.6", "--omega-n", "2", "--no-progress", "--duration", "5",
                "--trajectory", str(f))  # fmt: skip
    assert out.returncode == 0, out.stderr
    out = _ddmr("run", "--interface", "virtual", "--channel", "paths", "--emulate", "--quiet",
                "--duration", "1", "--trajectory", str(f))  # fmt: skip
    assert out.returncode == 0, out.stderr


@pytest.mark.parametrize("command", ["run", "compare", "sweep"])
def test_cli_answers_a_bad_path_file_in_one_line(tmp_path, command: str) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,0\n1,1\n")
    extra = ["--interface", "virtual"] if command == "run" else []
    out = _ddmr(command, *extra, "--trajectory", str(bad))
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "missing y" in out.stderr
