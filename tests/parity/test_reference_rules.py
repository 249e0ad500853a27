"""The rules of docs/parity.md, checked on the reference's source and constants.

The reference may call the core only for sin, cos, atan2 and log; it may not use
operations whose rounding NumPy does not pin down (BLAS products, pairwise
sums, hypot, powers).
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import ddmr
from ddmr import reference
from ddmr.reference import math, params, tracking
from ddmr.reference.vectors import Pose

SOURCES = sorted(Path(reference.__file__).parent.glob("*.py"))

#: Calls whose rounding differs from a sequential, unfused evaluation.
FORBIDDEN_CALLS = {
    "dot", "vdot", "matmul", "einsum", "inner", "outer", "tensordot", "linalg",
    "sum", "nansum", "prod", "cumsum", "cumprod", "mean", "average", "fsum",
    "hypot", "power", "float_power", "fma", "fmadd", "exp", "log", "expm1",
    "sin", "cos", "tan", "arctan2", "arcsin", "arccos", "arctan", "sinc",
}  # fmt: skip
LIBM = ("libm_sin", "libm_cos", "libm_atan2", "libm_log")
#: Where NumPy's own transcendentals are allowed: the platform backend table.
PLATFORM_BACKEND = {"sin", "cos", "arctan2", "log"}


def _tree(path: Path) -> ast.AST:
    return ast.parse(path.read_text(), filename=str(path))


def test_sources_were_found():
    names = {p.stem for p in SOURCES}
    assert {"math", "kinematics", "tracking", "gains", "law", "saturation"} <= names
    assert {"trajectory", "integrate", "controller", "sim"} <= names


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_no_matmul_power_or_reduction(path):
    for node in ast.walk(_tree(path)):
        assert not isinstance(node, ast.BinOp) or not isinstance(node.op, (ast.MatMult, ast.Pow)), (
            f"{path.name}:{node.lineno}: '@' or '**'"
        )
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            if name == "sum" and isinstance(f, ast.Name):
                raise AssertionError(f"{path.name}:{node.lineno}: builtin sum()")
            if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                if f.value.id in ("np", "numpy") and name in FORBIDDEN_CALLS:
                    raise AssertionError(f"{path.name}:{node.lineno}: np.{name}")
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            if node.value.id == "np" and node.attr in FORBIDDEN_CALLS:
                # Only the platform backend may name NumPy's transcendentals.
                assert path.stem == "math" and node.attr in PLATFORM_BACKEND, (
                    f"{path.name}:{node.lineno}: np.{node.attr}"
                )


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_only_the_libm_primitives_of_the_core_are_called(path):
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.ImportFrom) and node.module == "ddmr._core":
            raise AssertionError(f"{path.name}: imports from ddmr._core")
        if isinstance(node, ast.ImportFrom) and node.module == "ddmr":
            if any(a.name == "_core" for a in node.names):
                assert path.stem == "math", f"{path.name} imports _core"
        if isinstance(node, ast.Attribute) and getattr(node.value, "id", None) == "_core":
            assert path.stem == "math" and node.attr in LIBM, f"{path.name}: _core.{node.attr}"
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            if node.value.startswith("libm_"):
                assert node.value in LIBM


def test_libm_backend_calls_exactly_the_three_primitives(monkeypatch):
    calls = []
    for name in ("libm_sin", "libm_cos", "libm_atan2"):
        original = getattr(ddmr._core, name)

        def spy(*args, _f=original, _n=name):
            calls.append(_n)
            return _f(*args)

        monkeypatch.setattr(ddmr._core, name, spy)
    reference.simulate(
        ddmr.trajectories.figure_eight(period=45.0), ddmr.Gains.scheduled(0.9, 85.0), duration=0.05
    )
    # The reference is sampled once on the whole time grid (sin and cos of Ωt
    # and 2Ωt, one atan2); then for each of the 6 samples: sin/cos θ in the
    # tracking error, cos e3 in the law, sin/cos θ in each of 4 RK4 stages.
    assert calls.count("libm_atan2") == 1
    assert calls.count("libm_sin") == 2 + 6 * (1 + 4)
    assert calls.count("libm_cos") == 2 + 6 * (1 + 1 + 4)


@pytest.mark.parametrize(
    ("dtype", "pi", "tau"),
    [
        (np.float64, 0x400921FB54442D18, 0x401921FB54442D18),  # core::f64::consts
        (np.float32, 0x40490FDB, 0x40C90FDB),  # core::f32::consts
    ],
)
def test_constants_are_rusts(dtype, pi, tau):
    c = math.consts(dtype)
    u = np.uint64 if dtype is np.float64 else np.uint32
    assert np.asarray(c.PI).view(u) == pi and np.asarray(c.TAU).view(u) == tau
    for name in ("ZERO", "ONE", "TWO", "FOUR", "SIX", "HALF", "PI", "TAU"):
        assert type(getattr(c, name)) is dtype, name


def test_sign_and_maximum_follow_the_core():
    x = np.array([-0.0, 0.0, np.nan, -2.0, 3.0, 5e-324])
    assert math.sign(x).tolist() == [0.0, 0.0, 0.0, -1.0, 1.0, 1.0]
    assert not np.signbit(math.sign(x)[:3]).any()  # sign(±0) = sign(NaN) = +0
    a = np.array([1.0, np.nan, 2.0, 0.0])
    b = np.array([np.nan, 1.0, 2.0, -0.0])
    m = math.maximum(a, b)
    assert m[0] == 1.0 and np.isnan(m[1]) and m[2] == 2.0
    assert not np.signbit(m[3])  # ties return a


def test_default_robot_is_the_cores_burger():
    core = ddmr.Robot.turtlebot3_burger()
    for name in ("wheel_radius", "half_track", "max_wheel_speed"):
        assert np.float64(getattr(params.BURGER, name)).view(np.uint64) == np.float64(
            getattr(core, name)
        ).view(np.uint64)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_batches_of_any_shape_equal_row_by_row(dtype):
    rng = np.random.default_rng(5)
    q_ref = rng.uniform(-10, 10, (4, 5, 3)).astype(dtype)
    q = rng.uniform(-10, 10, (4, 5, 3)).astype(dtype)
    batched = tracking.tracking_error(
        Pose(*np.moveaxis(q_ref, -1, 0)), Pose(*np.moveaxis(q, -1, 0))
    )
    for i in range(4):
        for j in range(5):
            one = tracking.tracking_error(Pose(*q_ref[i, j]), Pose(*q[i, j]))
            for k in range(3):
                assert np.asarray(one[k]).tobytes() == np.asarray(batched[k][i, j]).tobytes()
