"""What tests/arch_boxes.py runs inside a Debian tree under qemu-user.

Run by that distribution's own Python with the wheel installed: it only
computes and writes what it got (NumPy archives, JSON), and the host, with
its own core, the NumPy reference and ODrive's DBC, judges it. It imports
nothing of the source tree, only the installed ``ddmr``.

    python cross_guest.py digests OUT.npz DURATION
    python cross_guest.py controller OUT.npz DURATION
    python cross_guest.py codec IN.json OUT.json
"""

from __future__ import annotations

import json
import platform
import sys
from typing import Any

import can  # python-can, installed with the wheel
import numpy as np

import ddmr
from ddmr import parity
from ddmr.can.drivers.odrive.protocol import decode, encode, set_input_vel

DTYPES = ("float32", "float64")


def digests(out: str, duration: float) -> None:
    """Per-step digests of every run of the standard matrix, in both dtypes."""
    arrays = {}
    for dtype in DTYPES:
        for name, run in parity.standard_runs(duration=duration):
            res, err = parity.run_core(run, dtype)
            arrays[f"{dtype}|{name}"] = parity.step_digests(res)
            arrays[f"{dtype}|{name}|refused"] = np.array(err is not None)
    np.savez(out, **arrays)


def own_plant_runs(duration: float) -> list[tuple[str, Any]]:
    """The standard runs whose plant is the controller's own robot: there the
    controller's body velocity ``u`` is the run's (the others' plant has a
    larger wheel)."""
    return [(n, r) for n, r in parity.standard_runs(duration=duration) if r.plant is None]


def controller(out: str, duration: float) -> None:
    """Controller.step_many over each run's own poses, and Controller.step over
    its first 50, every output field kept (the host compares the bits)."""
    arrays = {}
    for dtype in DTYPES:
        for name, run in own_plant_runs(duration):
            res, _ = parity.run_core(run, dtype)
            ctl = ddmr.Controller(run.robot, run.law, run.trajectory, dt=run.dt, dtype=dtype)
            for field, a in ctl.step_many(res.q, res.t).items():
                arrays[f"{dtype}|{name}|many|{field}"] = np.asarray(a)
            ctl.reset()
            poses = zip(res.q[:50].tolist(), res.t[:50].tolist())
            wheels = [tuple(ctl.step(tuple(q), t).wheel) for q, t in poses]
            arrays[f"{dtype}|{name}|step|wheel"] = np.array(wheels)
    np.savez(out, **arrays)


def codec(inp: str, out: str) -> None:
    """Each case encoded by the core, and the host's (cantools') bytes decoded."""
    with open(inp) as f:
        cases = json.load(f)
    got = []
    for case in cases["messages"]:
        msg = encode(case["name"], case["node"], **case["fields"])
        wire = bytes.fromhex(case["data"])
        back = decode(encode(case["name"], case["node"], **case["fields"]))
        dec = decode(
            can.Message(arbitration_id=msg.arbitration_id, data=wire, is_extended_id=False)
        )
        got.append(
            {
                "id": msg.arbitration_id,
                "data": bytes(msg.data).hex(),
                "decoded": [dec.node, dec.name, dec.is_request, dec.fields],
                "round_trip": back.fields,
            }
        )
    vel = [
        [bytes(set_input_vel(c["node"], c["w"], dtype=d).data).hex() for d in DTYPES]
        for c in cases["set_input_vel"]
    ]
    with open(out, "w") as f:
        json.dump({"machine": platform.machine(), "messages": got, "set_input_vel": vel}, f)


if __name__ == "__main__":
    cmd, *args = sys.argv[1:]
    if cmd == "digests":
        digests(args[0], float(args[1]))
    elif cmd == "controller":
        controller(args[0], float(args[1]))
    elif cmd == "codec":
        codec(args[0], args[1])
    else:
        raise SystemExit(f"unknown command {cmd!r}")
