"""The same closed loop written the ways users would write it instead of ddmr, timed side by side.

The loop: Klančar's figure-eight (period 30 s, start (1.1, 0.8, 0)), the
paper's law with scheduled gains (ζ = 0.9, g = 85), a unicycle plant, the
command held over each 10 ms step, 6000 steps, no wheel limit. Written as

- ``ddmr.simulate`` (the Rust core, one call);
- a plain Python loop with the ``math`` module and RK4, as a
  PythonRobotics-style script would have it;
- the same loop on NumPy scalars (``np.float64``, ``np.sin``...);
- SciPy's ``solve_ivp`` (RK45) over each step with the command held;
- python-control's ``input_output_response`` of the interconnected loop
  (continuous feedback: python-control cannot hold a discrete command over a
  continuous plant inside one interconnection, so this one has no
  zero-order hold).

Each is checked against ``ddmr.simulate`` (the Python loops to 1e-9 m: the
same arithmetic in another order) before it is timed. Every variant runs
``--repeat`` times, interleaved round by round so that a load change hits
them alike; the table gives medians and their ratios to ``ddmr.simulate``.

    python benches/alternatives.py [--repeat 5] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np

import ddmr
from ddmr import Gains, Robot, trajectories

DT = 0.01
STEPS = 6000
START = (1.1, 0.8, 0.0)
ZETA, G = 0.9, 85.0
CX, CY, AX, AY, PERIOD = 1.1, 0.9, 0.7, 0.7, 30.0


# --- plain Python ------------------------------------------------------------------------


def reference_py(t: float) -> tuple[float, float, float, float, float]:
    """Klančar's figure-eight at t: x_r, y_r, θ_r, v_r, ω_r."""
    om = 2 * math.pi / PERIOD
    s1, c1 = math.sin(om * t), math.cos(om * t)
    s2, c2 = math.sin(2 * om * t), math.cos(2 * om * t)
    dx, dy = AX * om * c1, AY * 2 * om * c2
    ddx, ddy = -AX * om * om * s1, -AY * 4 * om * om * s2
    v2 = dx * dx + dy * dy
    return CX + AX * s1, CY + AY * s2, math.atan2(dy, dx), math.sqrt(v2), (dx * ddy - dy * ddx) / v2


def control_py(q: tuple[float, float, float], t: float) -> tuple[float, float]:
    xr, yr, thr, vr, wr = reference_py(t)
    c, s = math.cos(q[2]), math.sin(q[2])
    dx, dy = xr - q[0], yr - q[1]
    e1, e2 = c * dx + s * dy, -s * dx + c * dy
    e3 = (thr - q[2] + math.pi) % (2 * math.pi) - math.pi
    k = 2 * ZETA * math.sqrt(wr * wr + G * vr * vr)
    v = vr * math.cos(e3) + k * e1
    w = wr + math.copysign(1.0, vr) * G * abs(vr) * e2 + k * e3
    return v, w


def rk4_py(q, v, w, h):
    def f(x):
        return (v * math.cos(x[2]), v * math.sin(x[2]), w)

    k1 = f(q)
    k2 = f([q[i] + 0.5 * h * k1[i] for i in range(3)])
    k3 = f([q[i] + 0.5 * h * k2[i] for i in range(3)])
    k4 = f([q[i] + h * k3[i] for i in range(3)])
    return tuple(q[i] + h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(3))


def loop_python() -> np.ndarray:
    q = START
    out = [q]
    for k in range(STEPS):
        v, w = control_py(q, k * DT)
        q = rk4_py(q, v, w, DT)
        out.append(q)
    return np.array(out)


# --- NumPy scalars -----------------------------------------------------------------------


def loop_numpy_scalars() -> np.ndarray:
    f8 = np.float64
    om = f8(2 * np.pi / PERIOD)
    q = np.array(START, dtype=f8)
    out = [q.copy()]
    for k in range(STEPS):
        t = f8(k * DT)
        s1, c1, s2, c2 = np.sin(om * t), np.cos(om * t), np.sin(2 * om * t), np.cos(2 * om * t)
        dx, dy = AX * om * c1, AY * 2 * om * c2
        ddx, ddy = -AX * om * om * s1, -AY * 4 * om * om * s2
        v2 = dx * dx + dy * dy
        xr, yr, thr = CX + AX * s1, CY + AY * s2, np.arctan2(dy, dx)
        vr, wr = np.sqrt(v2), (dx * ddy - dy * ddx) / v2
        c, s = np.cos(q[2]), np.sin(q[2])
        ex, ey = xr - q[0], yr - q[1]
        e1, e2 = c * ex + s * ey, -s * ex + c * ey
        e3 = np.mod(thr - q[2] + np.pi, 2 * np.pi) - np.pi
        kk = 2 * ZETA * np.sqrt(wr * wr + G * vr * vr)
        v = vr * np.cos(e3) + kk * e1
        w = wr + np.sign(vr) * G * np.abs(vr) * e2 + kk * e3

        def f(x, v=v, w=w):
            return np.array([v * np.cos(x[2]), v * np.sin(x[2]), w])

        k1 = f(q)
        k2 = f(q + 0.5 * DT * k1)
        k3 = f(q + 0.5 * DT * k2)
        k4 = f(q + DT * k3)
        q = q + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(q.copy())
    return np.array(out)


# --- SciPy and python-control ------------------------------------------------------------


def loop_scipy() -> np.ndarray:
    from scipy.integrate import solve_ivp

    q = np.array(START)
    out = [q]
    for k in range(STEPS):
        v, w = control_py(tuple(q), k * DT)
        sol = solve_ivp(
            lambda _t, x, v=v, w=w: [v * math.cos(x[2]), v * math.sin(x[2]), w],
            (k * DT, (k + 1) * DT),
            q,
            rtol=1e-9,
            atol=1e-12,
        )
        q = sol.y[:, -1]
        out.append(q)
    return np.array(out)


def loop_control() -> np.ndarray:
    import control as ct

    plant = ct.nlsys(
        lambda _t, x, u, _p: [u[0] * math.cos(x[2]), u[0] * math.sin(x[2]), u[1]],
        None,
        inputs=("v", "w"),
        states=3,
        outputs=("x", "y", "theta"),
        name="plant",
    )
    law = ct.nlsys(
        None,
        lambda t, _x, u, _p: control_py((u[0], u[1], u[2]), t),
        inputs=("x", "y", "theta"),
        outputs=("v", "w"),
        name="law",
    )
    loop = ct.interconnect(
        (plant, law), inplist=[], outlist=["plant.x", "plant.y", "plant.theta"], outputs=3
    )
    t = np.arange(STEPS + 1) * DT
    res = ct.input_output_response(
        loop, t, X0=list(START), solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-12}
    )
    return np.asarray(res.outputs).T


def loop_controller_step() -> np.ndarray:
    """``ddmr.Controller.step`` in the user's own loop, with the user's own plant
    (the plain-Python RK4 above, wheel speeds to body speeds by eq. (4))."""
    r, b = 0.033, 0.08
    ctl = ddmr.Controller(
        Robot(r, b), Gains.scheduled(ZETA, G), trajectories.klancar_figure_eight(), DT
    )
    q = START
    out = [q]
    for _ in range(STEPS):
        w = ctl.step(q).wheel
        v, om = r * (w.right + w.left) / 2, r * (w.right - w.left) / (2 * b)
        q = rk4_py(q, v, om, DT)
        out.append(q)
    return np.array(out)


_POSES: dict[str, np.ndarray] = {}


def loop_step_many() -> np.ndarray:
    """``Controller.step_many`` over the 6001 poses of a recorded run (no plant:
    what a replay or an offline evaluation costs per row)."""
    if "q" not in _POSES:
        res = ddmr.simulate(
            trajectories.klancar_figure_eight(),
            Gains.scheduled(ZETA, G),
            robot=Robot(0.033, 0.08),
            q0=START,
            duration=STEPS * DT,
        )
        _POSES["q"], _POSES["t"] = res.q, res.t
    ctl = ddmr.Controller(
        Robot(0.033, 0.08), Gains.scheduled(ZETA, G), trajectories.klancar_figure_eight(), DT
    )
    ctl.step_many(_POSES["q"], _POSES["t"])
    return _POSES["q"]


def loop_ddmr() -> np.ndarray:
    res = ddmr.simulate(
        trajectories.klancar_figure_eight(),
        Gains.scheduled(ZETA, G),
        robot=Robot(0.033, 0.08),
        q0=START,
        duration=STEPS * DT,
    )
    return res.q


VARIANTS: dict[str, tuple[Callable[[], np.ndarray], float, str]] = {
    # name: (loop, largest position difference from ddmr.simulate allowed (m), what it is)
    "ddmr.simulate": (loop_ddmr, 0.0, "Rust core, one call"),
    "plain Python": (loop_python, 1e-9, "math module, RK4"),
    "NumPy scalars": (loop_numpy_scalars, 1e-9, "np.float64 scalars, RK4"),
    "Controller.step": (loop_controller_step, 1e-9, "one call a step, the user's own plant"),
    "Controller.step_many": (loop_step_many, 0.0, "a recorded run's poses, one call"),
    "SciPy solve_ivp": (loop_scipy, 1e-6, "RK45 per step, command held"),
    "python-control": (loop_control, 5e-2, "input_output_response, continuous feedback"),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="rounds (default 5); medians reported")
    ap.add_argument("--only", nargs="*", default=None, help="variants to run (default: all)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    names = [n for n in VARIANTS if args.only is None or n in args.only or n == "ddmr.simulate"]

    truth = loop_ddmr()
    for name in names:
        q = VARIANTS[name][0]()
        dev = float(np.abs(q[:, :2] - truth[:, :2]).max())
        if dev > VARIANTS[name][1]:
            print(f"{name}: differs from ddmr.simulate by {dev:.3g} m", file=sys.stderr)
            return 1
    times: dict[str, list[float]] = {n: [] for n in names}
    for _ in range(args.repeat):
        for name in names:
            t0 = time.perf_counter()
            VARIANTS[name][0]()
            times[name].append(time.perf_counter() - t0)
    base = statistics.median(times["ddmr.simulate"])
    rows = []
    for name in names:
        med = statistics.median(times[name])
        rows.append(
            {
                "loop": name,
                "what": VARIANTS[name][2],
                "ns_per_step": med / STEPS * 1e9,
                "ratio": med / base,
                "runs": len(times[name]),
            }
        )
    if args.json:
        meta = {"python": platform.python_version(), "machine": platform.machine()}
        print(json.dumps({"meta": meta, "rows": rows}, indent=2))
        return 0
    print(f"{'loop':18} {'ns per step':>12} {'ratio':>8}  what")
    for r in rows:
        print(f"{r['loop']:18} {r['ns_per_step']:12.0f} {r['ratio']:7.1f}×  {r['what']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
