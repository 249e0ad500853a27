"""Random single-step cases for every primitive (for ``ddmr parity``; the tests use hypothesis)."""

from __future__ import annotations

from typing import Any

import numpy as np

import ddmr
from ddmr import laws, trajectories
from ddmr._typing import FloatArray

#: The keyword arguments of one primitive call (arrays and ddmr objects).
Kwargs = dict[str, Any]


def _edge_values(dtype: str) -> FloatArray:
    t = np.dtype(dtype).type
    pi = t(np.pi)
    near = [np.nextafter(x, y) for x in (pi, -pi) for y in (t(0), t(10))]
    huge = 1e300 if dtype == "float64" else 1e37
    tiny = np.finfo(t).smallest_subnormal
    vals = [0.0, -0.0, pi, -pi, *near, 2 * pi, 3 * pi, -3 * pi, tiny, -tiny, 1e-30, huge, -huge]
    return np.array(vals, dtype=t)


def _mixed(
    rng: np.random.Generator, shape: tuple[int, ...], scale: float, dtype: str
) -> FloatArray:
    """Uniform in ±scale with about one value in ten replaced by an edge case."""
    t = np.dtype(dtype).type
    a = rng.uniform(-scale, scale, shape).astype(t)
    edges = _edge_values(dtype)
    mask = rng.random(shape) < 0.1
    a[mask] = rng.choice(edges, size=int(mask.sum()))
    return a


def random_robot(rng: np.random.Generator) -> Any:
    """A random valid robot, limited or not."""
    limit = None if rng.random() < 0.3 else float(rng.uniform(0.5, 20.0))
    return ddmr.Robot(float(rng.uniform(0.01, 0.2)), float(rng.uniform(0.05, 0.5)), limit)


def random_gains(rng: np.random.Generator) -> Any:
    """A random gain set of a random form."""
    forms = list(laws.GAIN_FORMS.values())
    return forms[int(rng.integers(len(forms)))].random(rng)


#: Every kind of law the core has, in its order.
LAW_KINDS = tuple(laws.FAMILIES)


def random_law(rng: np.random.Generator, kind: int | None = None) -> Any:
    """A random law of a random kind, or of kind ``LAW_KINDS[kind]``."""
    kind = int(rng.integers(len(LAW_KINDS))) if kind is None else kind
    return laws.FAMILIES[LAW_KINDS[kind]].random(rng)


#: Every analytic kind of trajectory (a sampled path has its own cases).
ANALYTIC_KINDS = tuple(k for k in trajectories.FAMILIES if k != "sampled")


def random_trajectory(rng: np.random.Generator) -> Any:
    """A random analytic trajectory of a random kind."""
    kind = ANALYTIC_KINDS[int(rng.integers(len(ANALYTIC_KINDS)))]
    return trajectories.FAMILIES[kind].random(rng)


def random_sampled(rng: np.random.Generator) -> Any:
    """A sampled path with random columns (θ wandering beyond ±π)."""
    return trajectories.FAMILIES["sampled"].random(rng)


def random_derive(rng: np.random.Generator, m: int) -> Kwargs:
    """``m`` positions over time, with or without headings."""
    t, x, y = trajectories.random_walk(rng, m)
    theta = None if rng.random() < 0.5 else np.cumsum(rng.uniform(-3, 3, m))
    return {"t": t, "x": x, "y": y, "theta": theta}


def random_plan(rng: np.random.Generator, samples: int) -> Kwargs:
    """Waypoints, limits and a robot for a plan of ``samples`` samples."""
    m = int(rng.integers(2, 12))
    pts = np.cumsum(rng.uniform(-1.0, 1.0, (m, 2)) + 0.05, axis=0)
    return {
        "x": pts[:, 0],
        "y": pts[:, 1],
        "robot": random_robot(rng),
        "max_speed": float(rng.uniform(0.05, 2.0)),
        "max_accel": float(rng.uniform(0.05, 3.0)),
        "wheel_fraction": float(rng.uniform(0.1, 1.0)),
        "samples": samples,
    }


def random_cases(rng: np.random.Generator, n: int, dtype: str) -> list[tuple[str, Kwargs]]:
    """Batches of ``n`` random rows for every primitive in :data:`PRIMITIVES`
    (``law_command`` and ``controller_step`` once per kind of law)."""

    def m(shape: tuple[int, ...], scale: float) -> FloatArray:
        return _mixed(rng, shape, scale, dtype)

    t = np.dtype(dtype).type
    dt = rng.uniform(1e-4, 0.1, n).astype(t)
    steps = rng.integers(0, 100_000, n).astype(t) * t(0.01)
    cases: list[tuple[str, Kwargs]] = [
        ("wrap_angle", {"a": m((n,), 20.0)}),
        ("tracking_error", {"q_ref": m((n, 3), 10.0), "q": m((n, 3), 10.0)}),
        ("unicycle_rk4", {"q": m((n, 3), 10.0), "u": m((n, 2), 2.0), "dt": dt}),
        ("body_to_wheels", {"robot": random_robot(rng), "x": m((n, 2), 2.0)}),
        ("wheels_to_body", {"robot": random_robot(rng), "x": m((n, 2), 30.0)}),
        ("saturate", {"robot": random_robot(rng), "wheels": m((n, 2), 30.0)}),
        ("gains_at", {"gains": random_gains(rng), "v_r": m((n,), 1.0), "w_r": m((n,), 2.0)}),
    ]
    for kind in range(len(LAW_KINDS)):  # every law, each on its own batch
        law = random_law(rng, kind)
        e, v_r, w_r = m((n, 3), 1.0), m((n,), 1.0), m((n,), 2.0)
        cases.append(("law_command", {"law": law, "e": e, "v_r": v_r, "w_r": w_r}))
    cases.append(("trajectory_sample", {"trajectory": random_trajectory(rng), "t": steps}))
    path = random_sampled(rng)
    span = path.params["t"]
    t_path = rng.uniform(span[0] - 1.0, span[-1] + 1.0, n).astype(t)
    t_path[: min(n, len(span))] = span[: min(n, len(span))]  # on the samples, too
    cases.append(("trajectory_sample", {"trajectory": path, "t": t_path}))
    cases.append(("sampled_derive", random_derive(rng, max(n, 2))))
    cases.append(("plan_waypoints", random_plan(rng, max(n, 3))))
    for kind in range(len(LAW_KINDS)):
        step = {
            "robot": random_robot(rng),
            "law": random_law(rng, kind),
            "trajectory": random_trajectory(rng),
            "dt": 0.01,
            "q": rng.uniform(-5, 5, (n, 3)).astype(t),
            "t": steps,
        }
        cases.append(("controller_step", step))
    # Encoder positions (rev) of a robot driving about: random increments.
    start = tuple(float(x) for x in rng.uniform(-5, 5, 3))
    steps_rev = rng.normal(0.0, 0.05, (n, 2)) + rng.uniform(-0.02, 0.02, 2)
    positions = (np.cumsum(steps_rev, axis=0) + rng.uniform(-100, 100, 2)).astype(t)
    cases.append(
        ("odometry_track", {"robot": random_robot(rng), "q0": start, "positions": positions})
    )
    cases.append(
        (
            "can_set_input_vel",
            {
                "node": int(rng.integers(0, 64)),
                "wheel_rad_s": m((n,), 30.0).astype(np.float64),
                "torque_ff": rng.uniform(-1, 1, n),
            },
        )
    )
    return cases
