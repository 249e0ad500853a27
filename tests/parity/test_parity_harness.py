"""The harness catches what it must: one reordered operation, reported where it first shows.

A reference function is replaced by a mathematically equal expression in
another order; the harness must report a mismatch, at the first step and in
the field that formula produces, with everything before it still identical.
"""

from __future__ import annotations

import numpy as np
import pytest

import ddmr
from ddmr import cli, parity
from ddmr.reference import integrate, law, math, trajectory
from ddmr.reference.sim import Run
from ddmr.reference.vectors import BodySpeed

DTYPES = ("float64", "float32")


def _run(name: str, duration: float = 20.0) -> list[tuple[str, Run]]:
    return [
        (n, Run(r.trajectory, r.law, r.robot, r.q0, duration, r.dt, r.plant))
        for n, r in parity.standard_runs()
        if n == name
    ]


def _first_row_differing(core, ref, field: str) -> int:
    a, b = parity.bits(getattr(core, field)), parity.bits(getattr(ref, field))
    rows = np.flatnonzero((a != b).reshape(len(a), -1).any(axis=1))
    return int(rows[0])


def _check_report(runs, dtype, field, column):
    [c] = parity.check_runs(runs, dtype)
    assert not c.identical
    d = c.difference
    assert d.field == field, str(d)
    assert column is None or d.column == column, str(d)
    assert d.core_bits != d.reference_bits
    assert f"step {d.step}, {field}[{d.column}]" in str(c)
    # The reported step is the first row where that field differs, and every
    # field before it (in step order) is identical up to and including it.
    core, _ = parity.run_core(runs[0][1], dtype)
    [(ref, _)] = ddmr.reference.simulate_many([runs[0][1]], dtype=dtype)
    assert _first_row_differing(core, ref, field) == d.step
    for name in parity.RESULT_FIELDS[: parity.RESULT_FIELDS.index(field)]:
        a = parity.bits(getattr(core, name)[: d.step + 1])
        b = parity.bits(getattr(ref, name)[: d.step + 1])
        assert np.array_equal(a, b), name
    return d


@pytest.mark.parametrize("dtype", DTYPES)
def test_reassociated_law_is_caught_in_u_cmd(monkeypatch, dtype):
    def reordered(e, v_r, w_r, k):
        v = v_r * math.cos(e.e3) + k.k1 * e.e1
        w = w_r + (math.sign(v_r) * k.k2 * e.e2 + k.k3 * e.e3)  # (a + b) + c → a + (b + c)
        return BodySpeed(v, w)

    monkeypatch.setattr(law, "linear_feedback", reordered)
    d = _check_report(_run("figure_eight/scheduled"), dtype, "u_cmd", 1)
    assert d.step < 100


@pytest.mark.parametrize("dtype", DTYPES)
def test_reassociated_rk4_sum_is_caught_in_q(monkeypatch, dtype):
    def rk4(f, x, u, h):
        c = math.consts(np.asarray(h))
        half, sixth = h * c.HALF, h / c.SIX
        k1 = f(x, u)
        k2 = f(integrate._plus_scaled(x, k1, half), u)
        k3 = f(integrate._plus_scaled(x, k2, half), u)
        k4 = f(integrate._plus_scaled(x, k3, h), u)
        return type(x)(
            *(
                xi + ((a + b * c.TWO) + (d * c.TWO + e)) * sixth  # regrouped sum
                for xi, a, b, d, e in zip(x, k1, k2, k3, k4)
            )
        )

    monkeypatch.setattr(integrate, "rk4_step", rk4)
    d = _check_report(_run("lemniscate/pole_placement"), dtype, "q", None)
    assert d.step >= 1  # q[0] is the start pose; the plant's first output is q[1]


@pytest.mark.parametrize("dtype", DTYPES)
def test_regrouped_matrix_gain_row_is_caught(monkeypatch, dtype):
    # K·e row by hand as K00·e1 + (K01·e2 + K02·e3): not nalgebra's order.
    def matrix_gain(e, v_r, w_r, k):
        (k00, k01, k02), (k10, k11, k12) = k
        ke0 = k00 * e.e1 + (k01 * e.e2 + k02 * e.e3)
        ke1 = k10 * e.e1 + (k11 * e.e2 + k12 * e.e3)
        return BodySpeed(v_r * math.cos(e.e3) + ke0, w_r + ke1)

    monkeypatch.setattr(law, "matrix_gain", matrix_gain)
    _check_report(_run("figure_eight/matrix_gain"), dtype, "u_cmd", None)


@pytest.mark.parametrize("dtype", DTYPES)
def test_regrouped_arc_chord_is_caught_in_q_ref(monkeypatch, dtype):
    def constant(x0, y0, theta0, v, w, t):
        c = math.consts(t)
        half = w * t * c.HALF
        dist = v * (t * trajectory.sinc(half))  # (v·t)·sinc → v·(t·sinc)
        mid = theta0 + half
        pose = trajectory.Pose(x0 + dist * math.cos(mid), y0 + dist * math.sin(mid), theta0 + w * t)
        return trajectory.RefPoint(pose, trajectory._full(v, t), trajectory._full(w, t))

    monkeypatch.setattr(trajectory, "constant", constant)
    _check_report(_run("arc/explicit"), dtype, "q_ref", 0)


def test_widened_f32_intermediate_is_caught(monkeypatch):
    # ẍ = −(((ax·Ω)·Ω)·sin) evaluated in float64 and rounded once: more
    # accurate, but not what the f32 core computes (three f32 roundings).
    def widened(cx, cy, ax, ay, period, t):
        c = math.consts(t)
        omega = c.TAU / period
        ph = omega * t
        ph2 = ph * c.TWO
        w2 = omega * c.TWO
        s1, c1 = math.sin(ph), math.cos(ph)
        s2, c2 = math.sin(ph2), math.cos(ph2)
        wide = np.float64(ax) * np.float64(omega) * np.float64(omega) * s1.astype(np.float64)
        ddx = (-wide).astype(t.dtype)
        return trajectory.from_derivatives(
            cx + ax * s1, cy + ay * s2, ax * omega * c1, ay * w2 * c2, ddx, -(ay * w2 * w2 * s2)
        )

    monkeypatch.setattr(trajectory, "figure_eight", widened)
    runs = _run("figure_eight/explicit")
    assert parity.check_runs(runs, "float64")[0].identical  # exact in f64: nothing widens
    _check_report(runs, "float32", "u_ref", 1)  # ẍ enters ω_r only


def test_commuted_operands_are_still_bit_identical(monkeypatch):
    # IEEE + and × are commutative exactly; only grouping changes bits.
    def commuted(e, v_r, w_r, k):
        v = k.k1 * e.e1 + math.cos(e.e3) * v_r
        w = w_r + e.e2 * (k.k2 * math.sign(v_r)) + e.e3 * k.k3
        return BodySpeed(v, w)

    monkeypatch.setattr(law, "linear_feedback", commuted)
    for dtype in DTYPES:
        [c] = parity.check_runs(_run("circle/pole_placement"), dtype)
        assert c.identical, str(c)


def test_odometry_difference_in_rad_is_caught(monkeypatch):
    # Converting each absolute position to rad before subtracting loses the
    # exactness of close positions: mathematically equal, different bits.
    from ddmr.reference import kinematics, odometry

    rng = np.random.default_rng(11)
    case = dict(parity.random_cases(rng, 500, "float32"))["odometry_track"]
    assert parity.check_primitive("odometry_track", "float32", **case).identical

    def track(robot, q0, positions):
        q, last, out = q0, None, []
        for right, left in positions:
            if last is not None:
                d_r = kinematics.rev_to_rad(right) - kinematics.rev_to_rad(last[0])
                d_l = kinematics.rev_to_rad(left) - kinematics.rev_to_rad(last[1])
                q = odometry.arc_step(robot, q, d_r, d_l)
            last = (right, left)
            out.append(q)
        return out, None

    monkeypatch.setattr(odometry, "track", track)
    c = parity.check_primitive("odometry_track", "float32", **case)
    assert not c.identical and c.difference.field == "q" and c.difference.step >= 1, str(c)


def test_perturbed_primitive_is_caught(monkeypatch):
    rng = np.random.default_rng(7)
    cases = dict(parity.random_cases(rng, 400, "float64"))
    assert parity.check_primitive("wheels_to_body", "float64", **cases["wheels_to_body"]).identical

    def w2b(robot, wheels):
        c = math.consts(wheels.right)
        r, b = robot.wheel_radius, robot.half_track
        return BodySpeed(
            (r * wheels.right + r * wheels.left) * c.HALF,
            (r * (wheels.right - wheels.left)) / (b * c.TWO),
        )

    from ddmr.reference import kinematics

    monkeypatch.setattr(kinematics, "wheels_to_body", w2b)
    c = parity.check_primitive("wheels_to_body", "float64", **cases["wheels_to_body"])
    assert not c.identical
    assert (c.difference.field, c.difference.column) == ("u", 1)


def test_cli_passes_and_fails_loudly(monkeypatch, capsys):
    argv = ["parity", "--duration", "2", "--rows", "50", "--only", "lemniscate"]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "all bit-identical" in out
    runs = [n for n, _ in parity.standard_runs() if "lemniscate" in n]
    cases = parity.random_cases(np.random.default_rng(0), 10, "float64")
    assert out.count("bit-identical") == 2 * len(runs) + 2 * len(cases) + 1

    def reordered(e, v_r, w_r, k):
        return BodySpeed(v_r * math.cos(e.e3) + k.k1 * e.e1, w_r + (k.k2 * e.e2 + k.k3 * e.e3))

    monkeypatch.setattr(law, "linear_feedback", reordered)
    assert cli.main(argv) == 1
    out = capsys.readouterr().out
    assert "DIFFERS at step" in out and "u_cmd[1]" in out


def test_compare_arrays_reports_the_earliest_row_then_field_order():
    a = {"x": np.zeros((5, 2)), "y": np.zeros(5)}
    b = {"x": np.zeros((5, 2)), "y": np.zeros(5)}
    b["x"][3, 1] = 1e-300
    b["y"][3] = -0.0  # differs from +0.0 in the sign bit only
    d, count, rows = parity.compare_arrays(a, b, ["y", "x"])
    assert (d.step, d.field, d.column) == (3, "y", None)
    assert (count, rows) == (15, 5)
    assert d.core_bits == "0x0000000000000000" and d.reference_bits == "0x8000000000000000"
    d, _, _ = parity.compare_arrays(a, b, ["x", "y"])
    assert (d.step, d.field, d.column) == (3, "x", 1)
    b["y"][3] = 0.0
    b["x"][1, 0] = 2.0
    d, _, _ = parity.compare_arrays(a, b, ["y", "x"])
    assert (d.step, d.field, d.column) == (1, "x", 0)


def test_compare_arrays_length_and_nan():
    a = {"x": np.array([1.0, np.nan, 3.0], np.float32)}
    b = {"x": np.array([1.0, -np.nan], np.float32)}  # NaN sign is not compared
    d, count, _ = parity.compare_arrays(a, b, ["x"])
    assert (d.step, d.field) == (2, "<length>")
    assert count == 2
    b = {"x": np.array([1.0, 2.0, 3.0], np.float32)}
    d, _, _ = parity.compare_arrays(a, b, ["x"])
    assert (d.step, d.field) == (1, "x")
