"""ddmr's Rust core against the loop a Python user would JIT: Numba and JAX, side by side.

The loop (the same as ``benches/alternatives.py``): Klančar's figure-eight
(period 30 s, start (1.1, 0.8, 0)), the paper's law with scheduled gains
(ζ = 0.9, g = 85), the TurtleBot3 Burger's wheels (r = 0.033 m,
b = 0.08 m), the command held over each 10 ms step by an RK4 step of the
unicycle, no wheel limit, 6000 steps. Every contender writes the nine
columns ``ddmr.simulate`` returns (t, q, q_ref, u_ref, e, u_cmd, wheel, u,
saturated), so none is spared the stores ddmr pays for. Contenders:

- ``ddmr.simulate`` (one call into the core);
- a Numba ``@njit`` loop in the core's operation order (so it agrees to
  within the last bits: glibc's sin/cos against the pinned libm);
- a JAX ``jit(lax.scan)`` loop (float64), the same formulas;
- plain Python and NumPy scalars (``benches/alternatives.py``'s loops).

``--batch N`` adds the batch: N runs × ``--batch-steps`` steps from N
start poses spread about the figure-eight's start: ``ddmr.simulate_batch``
(the (N, 3) starts and one set-up, one parallel region on a persistent
pool; the batch rows' ratios are to it), ``run_batch`` (one ``Run`` a
start) and ``run_starts``, against a Numba ``prange`` over runs and JAX
``jit(vmap(scan))``, each writing every run's final pose (ddmr's scored
batch also keeps the metrics; the peers keep less, which favours them).

Before anything is timed, each contender's poses are compared with
``ddmr.simulate``'s (the JIT loops to 1e-12 m, the interpreted ones to
1e-9 m); a contender that disagrees stops the bench with status 1. Then
every contender runs once per round, the contenders interleaved in each
round so that a load change hits them alike, for ``--repeat`` rounds
(≥ 5); the table gives medians and each one's ratio to ddmr.

    python benches/peers.py [--repeat 5] [--batch 2000] [--json]

Needs the ``bench`` extra (``pip install -e '.[bench]'`` or
``pip install numba jax``), which the test suite does not.
"""

from __future__ import annotations

import argparse
import json
import math
import os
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
R, B = 0.033, 0.08


def loop_ddmr(steps: int = STEPS) -> np.ndarray:
    res = ddmr.simulate(
        trajectories.klancar_figure_eight(),
        Gains.scheduled(ZETA, G),
        robot=Robot(R, B),
        q0=START,
        duration=steps * DT,
    )
    return res.q


# --- Numba -------------------------------------------------------------------------------


def make_numba() -> tuple[Callable[..., None], Callable[..., None]]:
    """The core's step written as a Python user would for Numba: one function,
    the core's operation order, ``math.sin``/``math.cos`` (glibc), ``np.fmod``."""
    from numba import njit, prange

    tau = 2.0 * math.pi
    pi = math.pi

    @njit(inline="always")
    def step(k, row, q0, q1, q2, o_t, o_q, o_qr, o_ur, o_e, o_uc, o_wh, o_u, o_sat):
        """Step k of the loop from pose (q0, q1, q2), its record in row ``row``."""
        t = k * DT
        tr = np.fmod(t, PERIOD)
        omega = tau / PERIOD
        ph = omega * tr
        ph2 = ph * 2.0
        w2 = omega * 2.0
        s1, c1 = math.sin(ph), math.cos(ph)
        s2, c2 = math.sin(ph2), math.cos(ph2)
        xr, yr = CX + AX * s1, CY + AY * s2
        dx, dy = AX * omega * c1, AY * w2 * c2
        ddx, ddy = -(AX * omega * omega * s1), -(AY * w2 * w2 * s2)
        v2 = dx * dx + dy * dy
        thr = math.atan2(dy, dx)
        vr = math.sqrt(v2)
        wr = (dx * ddy - dy * ddx) / v2
        # tracking error, eq. (10), e3 wrapped to (-pi, pi]
        ex, ey, e3 = xr - q0, yr - q1, thr - q2
        s, c = math.sin(q2), math.cos(q2)
        e1, e2 = c * ex + s * ey, c * ey - s * ex
        if not (e3 > -pi and e3 <= pi):
            e3 = e3 - tau * math.ceil((e3 - pi) / tau)
            if e3 > pi:
                e3 -= tau
            elif e3 <= -pi:
                e3 += tau
        # scheduled gains and the linear law
        k13 = 2.0 * ZETA * math.sqrt(wr * wr + G * (vr * vr))
        k2 = G * abs(vr)
        sg = 1.0 if vr > 0 else (-1.0 if vr < 0 else 0.0)
        v = vr * math.cos(e3) + k13 * e1
        w = wr + sg * k2 * e2 + k13 * e3
        # wheel speeds, and the body speeds the plant's wheels give back
        bw = B * w
        th_r, th_l = (v + bw) / R, (v - bw) / R
        v_r, v_l = R * th_r, R * th_l
        uv, uw = (v_r + v_l) * 0.5, (v_r - v_l) / (B * 2.0)
        o_t[row] = t
        o_q[row, 0], o_q[row, 1], o_q[row, 2] = q0, q1, q2
        o_qr[row, 0], o_qr[row, 1], o_qr[row, 2] = xr, yr, thr
        o_ur[row, 0], o_ur[row, 1] = vr, wr
        o_e[row, 0], o_e[row, 1], o_e[row, 2] = e1, e2, e3
        o_uc[row, 0], o_uc[row, 1] = v, w
        o_wh[row, 0], o_wh[row, 1] = th_r, th_l
        o_u[row, 0], o_u[row, 1] = uv, uw
        o_sat[row] = False
        # RK4 of the unicycle with k3 = k2 (the heading does not depend on x, y)
        half = DT * 0.5
        sixth = DT / 6.0
        th2 = q2 + uw * half
        th4 = q2 + uw * DT
        a2, b2 = uv * math.cos(th2), uv * math.sin(th2)
        a4, b4 = uv * math.cos(th4), uv * math.sin(th4)
        n0 = q0 + (((uv * c + a2 * 2.0) + a2 * 2.0) + a4) * sixth
        n1 = q1 + (((uv * s + b2 * 2.0) + b2 * 2.0) + b4) * sixth
        n2 = q2 + (((uw + uw * 2.0) + uw * 2.0) + uw) * sixth
        return n0, n1, n2

    @njit
    def run(q0, q1, q2, o_t, o_q, o_qr, o_ur, o_e, o_uc, o_wh, o_u, o_sat):
        # As ddmr.simulate: a command at every sample, the last one included.
        for k in range(o_t.shape[0]):
            q0, q1, q2 = step(k, k, q0, q1, q2, o_t, o_q, o_qr, o_ur, o_e, o_uc, o_wh, o_u, o_sat)

    @njit(parallel=True)
    def run_many(starts, steps, final):
        for i in prange(starts.shape[0]):
            # One row of scratch columns per run: a batch keeps each run's end.
            t = np.empty(1)
            q, qr, e = np.empty((1, 3)), np.empty((1, 3)), np.empty((1, 3))
            ur, uc, wh, u = np.empty((1, 2)), np.empty((1, 2)), np.empty((1, 2)), np.empty((1, 2))
            sat = np.empty(1, dtype=np.bool_)
            a, b, c = starts[i, 0], starts[i, 1], starts[i, 2]
            for k in range(steps):
                a, b, c = step(k, 0, a, b, c, t, q, qr, ur, e, uc, wh, u, sat)
            final[i, 0], final[i, 1], final[i, 2] = a, b, c

    return run, run_many


def numba_columns(run: Callable[..., None], steps: int = STEPS) -> dict[str, np.ndarray]:
    """The Numba loop's nine columns, allocated as ddmr allocates its own."""
    n = steps + 1
    cols = {
        "t": np.empty(n),
        "q": np.empty((n, 3)),
        "q_ref": np.empty((n, 3)),
        "u_ref": np.empty((n, 2)),
        "e": np.empty((n, 3)),
        "u_cmd": np.empty((n, 2)),
        "wheel": np.empty((n, 2)),
        "u": np.empty((n, 2)),
        "saturated": np.empty(n, dtype=np.bool_),
    }
    run(*START, *cols.values())
    return cols


# --- JAX ---------------------------------------------------------------------------------


def make_jax() -> tuple[Callable[..., object], Callable[..., object]]:
    """The same step for ``jax.lax.scan`` (float64), and its ``vmap`` over runs."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    tau, pi = 2.0 * math.pi, math.pi

    def step(q, k):
        q0, q1, q2 = q[0], q[1], q[2]
        t = k * DT
        omega = tau / PERIOD
        ph = omega * jnp.fmod(t, PERIOD)
        ph2, w2 = ph * 2.0, omega * 2.0
        s1, c1, s2, c2 = jnp.sin(ph), jnp.cos(ph), jnp.sin(ph2), jnp.cos(ph2)
        xr, yr = CX + AX * s1, CY + AY * s2
        dx, dy = AX * omega * c1, AY * w2 * c2
        ddx, ddy = -(AX * omega * omega * s1), -(AY * w2 * w2 * s2)
        v2 = dx * dx + dy * dy
        thr, vr, wr = jnp.arctan2(dy, dx), jnp.sqrt(v2), (dx * ddy - dy * ddx) / v2
        ex, ey, e3 = xr - q0, yr - q1, thr - q2
        s, c = jnp.sin(q2), jnp.cos(q2)
        e1, e2 = c * ex + s * ey, c * ey - s * ex
        w_ = e3 - tau * jnp.ceil((e3 - pi) / tau)
        w_ = jnp.where(w_ > pi, w_ - tau, jnp.where(w_ <= -pi, w_ + tau, w_))
        e3 = jnp.where((e3 > -pi) & (e3 <= pi), e3, w_)
        k13 = 2.0 * ZETA * jnp.sqrt(wr * wr + G * (vr * vr))
        v = vr * jnp.cos(e3) + k13 * e1
        w = wr + jnp.sign(vr) * (G * jnp.abs(vr)) * e2 + k13 * e3
        bw = B * w
        th_r, th_l = (v + bw) / R, (v - bw) / R
        v_r, v_l = R * th_r, R * th_l
        uv, uw = (v_r + v_l) * 0.5, (v_r - v_l) / (B * 2.0)
        half, sixth = DT * 0.5, DT / 6.0
        th2, th4 = q2 + uw * half, q2 + uw * DT
        a2, b2 = uv * jnp.cos(th2), uv * jnp.sin(th2)
        a4, b4 = uv * jnp.cos(th4), uv * jnp.sin(th4)
        n = jnp.stack(
            [
                q0 + (((uv * c + a2 * 2.0) + a2 * 2.0) + a4) * sixth,
                q1 + (((uv * s + b2 * 2.0) + b2 * 2.0) + b4) * sixth,
                q2 + (((uw + uw * 2.0) + uw * 2.0) + uw) * sixth,
            ]
        )
        row = (
            t,
            q,
            jnp.stack([xr, yr, thr]),
            jnp.stack([vr, wr]),
            jnp.stack([e1, e2, e3]),
            jnp.stack([v, w]),
            jnp.stack([th_r, th_l]),
            jnp.stack([uv, uw]),
            jnp.zeros((), dtype=bool),
        )
        return n, row

    @jax.jit
    def run(q, ks):
        return jax.lax.scan(step, q, ks)[1]

    @jax.jit
    def run_many(qs, ks):
        return jax.vmap(lambda q: jax.lax.scan(lambda a, k: (step(a, k)[0], None), q, ks)[0])(qs)

    return run, run_many


def jax_columns(run: Callable[..., object], steps: int = STEPS) -> dict[str, np.ndarray]:
    """The JAX loop's nine columns, brought back as NumPy arrays."""
    names = ("t", "q", "q_ref", "u_ref", "e", "u_cmd", "wheel", "u", "saturated")
    out = run(np.array(START), np.arange(steps + 1, dtype=np.float64))
    return {n: np.asarray(c) for n, c in zip(names, out)}  # type: ignore[call-overload]


# --- the batch ---------------------------------------------------------------------------


def batch_starts(n: int) -> np.ndarray:
    """N start poses about the figure-eight's start (seeded: every contender gets the same)."""
    rng = np.random.default_rng(19)
    return np.array(START) + rng.uniform(-0.1, 0.1, size=(n, 3))


def ddmr_batch(starts: np.ndarray, steps: int) -> object:
    """``run_batch``: one ``Run`` a start, scored."""
    from ddmr.experiments.batch import Run, run_batch

    law, robot, traj = Gains.scheduled(ZETA, G), Robot(R, B), trajectories.klancar_figure_eight()
    runs = [Run(traj, law, robot, (float(a), float(b), float(c))) for a, b, c in starts]
    return run_batch(runs, duration=steps * DT)


def ddmr_starts(starts: np.ndarray, steps: int) -> object:
    """``run_starts``: one template and the (N, 3) starts, scored (absent before it existed)."""
    from ddmr.experiments import batch

    law, robot, traj = Gains.scheduled(ZETA, G), Robot(R, B), trajectories.klancar_figure_eight()
    return batch.run_starts(batch.Run(traj, law, robot, START), starts, duration=steps * DT)


def ddmr_simulate_batch(starts: np.ndarray, steps: int) -> np.ndarray:
    """``ddmr.simulate_batch``: the (N, 3) starts and one set-up; each run's final pose."""
    res = ddmr.simulate_batch(
        starts,
        trajectories.klancar_figure_eight(),
        Gains.scheduled(ZETA, G),
        Robot(R, B),
        duration=steps * DT,
    )
    return res.final_pose


def once(name: str, steps: int, calls: int, runs: int = 200) -> int:
    """Compiles and warms ``name`` up, then makes ``calls`` calls of ``steps`` steps:
    what ``benches/step_cost.sh`` counts under callgrind (the difference of two
    step counts cancels the start-up and the compilation)."""
    if name == "ddmr":
        call: Callable[[], object] = lambda: loop_ddmr(steps)  # noqa: E731
    elif name == "numba":
        run, _ = make_numba()
        call = lambda: numba_columns(run, steps)  # noqa: E731
    elif name == "jax":
        jrun, _ = make_jax()
        call = lambda: jax_columns(jrun, steps)  # noqa: E731
    elif name == "step":
        ctl = ddmr.Controller(
            Robot(R, B), Gains.scheduled(ZETA, G), trajectories.klancar_figure_eight(), DT
        )

        def call() -> object:
            # Controller.step once a step with a tuple pose, as a user's loop calls it.
            for _ in range(steps):
                ctl.step(START)
            return ctl

    elif name in ("batch", "prange"):
        # A batch of `runs` runs of `steps` steps a call: simulate_batch, or
        # Numba's prange over runs (its final poses only).
        starts = batch_starts(runs)
        if name == "batch":
            call = lambda: ddmr_simulate_batch(starts, steps)  # noqa: E731
        else:
            _, many = make_numba()
            final = np.empty((runs, 3))
            call = lambda: many(starts, steps, final)  # noqa: E731
    else:
        print(
            f"--once must be one of ddmr, numba, jax, step, batch, prange, got {name!r}",
            file=sys.stderr,
        )
        return 2
    call()
    for _ in range(calls):
        call()
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--once",
        help="ddmr, numba, jax, step (Controller.step), batch (simulate_batch) or prange"
        " (Numba's batch): only run it (for callgrind)",
    )
    ap.add_argument("--steps", type=int, default=STEPS, help="steps a call with --once")
    ap.add_argument("--calls", type=int, default=10, help="calls after the warm-up with --once")
    ap.add_argument("--runs", type=int, default=200, help="runs a call with --once batch/prange")
    ap.add_argument("--repeat", type=int, default=5, help="rounds, >= 5 (default 5); medians")
    ap.add_argument("--batch", type=int, nargs="*", default=[], help="batch sizes (runs)")
    ap.add_argument("--batch-steps", type=int, default=500, help="steps a batch run (500)")
    ap.add_argument("--no-python", action="store_true", help="leave out plain Python and NumPy")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    if args.once:
        return once(args.once, args.steps, args.calls, args.runs)
    if args.repeat < 5:
        print("--repeat must be >= 5", file=sys.stderr)
        return 2
    import jax
    import numba
    from alternatives import loop_numpy_scalars, loop_python

    nb_run, nb_many = make_numba()
    jx_run, jx_many = make_jax()

    truth = ddmr.simulate(
        trajectories.klancar_figure_eight(),
        Gains.scheduled(ZETA, G),
        robot=Robot(R, B),
        q0=START,
        duration=STEPS * DT,
    )
    single: dict[str, tuple[Callable[[], object], Callable[[], np.ndarray], float]] = {
        # name: (timed call, its poses, largest position difference from ddmr allowed (m))
        "ddmr.simulate": (loop_ddmr, loop_ddmr, 0.0),
        "Numba @njit": (lambda: numba_columns(nb_run), lambda: numba_columns(nb_run)["q"], 1e-12),
        "JAX jit(lax.scan)": (lambda: jax_columns(jx_run), lambda: jax_columns(jx_run)["q"], 1e-12),
    }
    if not args.no_python:
        single["plain Python"] = (loop_python, loop_python, 1e-9)
        single["NumPy scalars"] = (loop_numpy_scalars, loop_numpy_scalars, 1e-9)
    for name, (_, poses, tol) in single.items():
        dev = float(np.abs(poses()[:, :2] - truth.q[:, :2]).max())
        if not dev <= tol:
            print(f"{name}: differs from ddmr.simulate by {dev:.3g} m", file=sys.stderr)
            return 1
    cols = numba_columns(nb_run)
    for name in ("q_ref", "u_ref", "e", "u_cmd", "wheel", "u"):
        dev = float(np.abs(cols[name] - getattr(truth, name)).max())
        if not dev <= 1e-9:
            print(f"Numba's {name} differs from ddmr's by {dev:.3g}", file=sys.stderr)
            return 1

    batch: dict[int, dict[str, Callable[[], object]]] = {}
    ks = np.arange(args.batch_steps, dtype=np.float64)
    for n in args.batch:
        starts = batch_starts(n)
        final = np.empty((n, 3))
        nb_many(starts[:3], args.batch_steps, final[:3])
        jx = np.asarray(jx_many(starts[:3], ks))
        for i in range(3):
            q = ddmr.simulate(
                trajectories.klancar_figure_eight(),
                Gains.scheduled(ZETA, G),
                robot=Robot(R, B),
                q0=tuple(starts[i]),
                duration=args.batch_steps * DT,
            ).q[-1]
            for who, got in (("Numba prange", final[i]), ("JAX vmap", jx[i])):
                if not float(np.abs(got[:2] - q[:2]).max()) <= 1e-12:
                    print(f"{who}: run {i} differs from ddmr.simulate", file=sys.stderr)
                    return 1
        if hasattr(ddmr, "simulate_batch"):
            # ddmr's own batch, bit for bit against ddmr.simulate (the last sample's pose).
            got = ddmr_simulate_batch(starts[:3], args.batch_steps)
            for i in range(3):
                q = ddmr.simulate(
                    trajectories.klancar_figure_eight(),
                    Gains.scheduled(ZETA, G),
                    robot=Robot(R, B),
                    q0=tuple(starts[i]),
                    duration=args.batch_steps * DT,
                ).q[-1]
                if got[i].tobytes() != q.tobytes():
                    print(f"simulate_batch: run {i} differs from ddmr.simulate", file=sys.stderr)
                    return 1
        batch[n] = {
            "simulate_batch": lambda s=starts: ddmr_simulate_batch(s, args.batch_steps),
            "run_batch": lambda s=starts: ddmr_batch(s, args.batch_steps),
            "run_starts": lambda s=starts: ddmr_starts(s, args.batch_steps),
            "Numba prange": lambda s=starts, f=final: nb_many(s, args.batch_steps, f),
            "JAX jit(vmap(scan))": lambda s=starts: np.asarray(jx_many(s, ks)),
        }
        from ddmr.experiments import batch as ddmr_batch_module

        if not hasattr(ddmr_batch_module, "run_starts"):
            del batch[n]["run_starts"]
        if not hasattr(ddmr, "simulate_batch"):
            del batch[n]["simulate_batch"]
        for f in batch[n].values():
            f()  # compile and warm up at this size

    times: dict[str, list[float]] = {n: [] for n in single}
    for n in batch:
        for name in batch[n]:
            times[f"{name}, {n}"] = []
    for _ in range(args.repeat):
        for name, (call, _, _) in single.items():
            t0 = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - t0)
        for n, contenders in batch.items():
            for name, call in contenders.items():
                t0 = time.perf_counter()
                call()
                times[f"{name}, {n}"].append(time.perf_counter() - t0)

    rows = []
    base = statistics.median(times["ddmr.simulate"])
    for name in single:
        med = statistics.median(times[name])
        per = med / (STEPS + 1) * 1e9
        rows.append({"contender": name, "ns_per_step": per, "ratio": med / base})
    for n, contenders in batch.items():
        # Against ddmr's array entry point where it exists (run_batch before it).
        first = "simulate_batch" if "simulate_batch" in contenders else "run_batch"
        base = statistics.median(times[f"{first}, {n}"])
        for name in contenders:
            med = statistics.median(times[f"{name}, {n}"])
            per = med / (n * args.batch_steps) * 1e9
            what = f"{name}, {n} runs × {args.batch_steps}"
            rows.append({"contender": what, "ns_per_step": per, "ratio": med / base})
    meta = {
        "python": platform.python_version(),
        "numba": numba.__version__,
        "jax": jax.__version__,
        "cpus": os.cpu_count(),
        "load": os.getloadavg(),
        "rounds": args.repeat,
    }
    if args.json:
        print(json.dumps({"meta": meta, "rows": rows}, indent=2))
        return 0
    print(f"{'contender':34} {'ns per step':>12} {'× ddmr time':>12}")
    for r in rows:
        print(f"{r['contender']:34} {r['ns_per_step']:12.0f} {r['ratio']:12.2f}")
    print(f"# {meta}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
