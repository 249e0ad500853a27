"""``ddmr run --firmware ELF --emulate``: the wheel loop as firmware, in the loop.

The ELF (``ddmr firmware build``'s ``qemu`` board) runs under
qemu-system-arm against ``--driver``'s emulated drives, reached through the
driver registry as ``ddmr run --emulate`` reaches its emulator, in one of
two modes (``firmware_sim.qemu`` says how):

- lockstep (the default): the emulator is the clock, and every command the
  firmware sends is compared with the host's own controller in f32 on the
  same feedback;
- ``--realtime``: the firmware ticks on its own SysTick, the emulator runs
  on the wall clock; what can be judged is what a bus shows (commands a
  second, their period's jitter, tracking) and the firmware's own figures.

The robot, law and trajectory words must be those the ELF was built with:
the run compares what the firmware says it runs with them.
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ddmr.can.runner import RunConfig
    from ddmr.robotfile import RobotFile

__all__ = ["run_firmware"]

#: Exit status of a run whose commands differ from the host's twin, or
#: whose firmware runs another configuration than the command's.
MISMATCH = 1
#: Processor-in-the-loop reports flag a task past this share of its period.
LOAD_FLAG = 0.7
#: The STM32F446's clock (Hz), for the load estimate.
STM32F446_HZ = 180e6


def _numbers(text: str) -> list[float]:
    return [float(x) for x in re.split(r"[^-+0-9.eE]+", re.sub(r"[a-z_]+:", " ", text)) if x]


def _differences(run: Any, rf: RobotFile, cfg: RunConfig) -> list[str]:
    """Where the firmware's configuration line differs from the command's."""
    from ddmr import laws

    c = run.config
    want: dict[str, list[float]] = {
        "wheel_radius": [rf.robot.wheel_radius],
        "half_track": [rf.robot.half_track],
        "gear_ratio": [rf.gear_ratio],
        "rate": [rf.rate],
        "steps": [float(max(1, round(cfg.duration * cfg.rate)))],
        "start": list(cfg.start),
        "right": [rf.right.node, rf.right.direction],
        "left": [rf.left.node, rf.left.direction],
    }
    out = [
        f"{key} {c.get(key)} (the command's {', '.join(f'{v:g}' for v in values)})"
        for key, values in want.items()
        if _numbers(c.get(key, "").replace("/", ",")) != [float(v) for v in values]
    ]
    traj = cfg.trajectory
    kind = c.get("reference", "").split(":", 1)[0]
    if kind != traj.kind:
        out.append(f"reference {kind} (the command's {traj.kind})")
    if traj.kind == "sampled" and c.get("reference") != f"sampled:{len(traj.params['t'])}":
        out.append(
            f"reference {c.get('reference')} (the command's {len(traj.params['t'])} samples)"
        )
    law_kind = laws.kind_of(cfg.law)
    if c.get("law", "").split(":", 1)[0] != law_kind:
        out.append(f"law {c.get('law')} (the command's {cfg.law.kind})")
    return out


def _reason(status: int, node: int, rf: RobotFile) -> str:
    """The firmware's fault in the host's words, with the axis it names."""
    from ddmr.can.supervision import FAULT_HELP, Fault

    try:
        words = FAULT_HELP[Fault(status)]
    except ValueError:
        words = f"exit status {status}"
    side = {rf.right.node: "right", rf.left.node: "left"}.get(node)
    return f"{words}" + (f": {side} (node {node})" if side else "")


def run_firmware(args: argparse.Namespace, rf: RobotFile, cfg: RunConfig) -> int:
    """One lockstep run of ``args.firmware``; prints its summary and returns
    the firmware's exit status (``ddmr run``'s: 0 finished, 3-7 a supervised
    fault), or 1 when its commands or configuration are not the command's."""
    from ddmr.can.drivers import emulator
    from ddmr.firmware.build import footprint

    if not args.emulate:
        raise ValueError("firmware runs against the emulator only so far: give --emulate")
    for flag in ("log", "trace"):
        if getattr(args, flag, None):
            raise ValueError(f"--{flag} does not apply to --firmware")
    if shutil.which("qemu-system-arm") is None:
        raise OSError("qemu-system-arm is not installed (Debian: apt-get install qemu-system-arm)")
    size = footprint(args.firmware)  # an ELF at all, before QEMU starts
    emulated = emulator(args.driver)
    if getattr(args, "realtime", False):
        if args.fault is not None:
            raise ValueError("--fault applies to the lockstep run, not to --realtime")
        return _run_realtime(args, rf, cfg, emulated, size)
    run = emulated.lockstep_firmware(
        args.firmware,
        rf=rf,
        trajectory=cfg.trajectory,
        law=cfg.law,
        start=cfg.start,
        dynamics=args.drive_dynamics,
        fault=args.fault,
    )
    e = run.end
    status = int(e["fault"])
    say = print
    diffs = _said_differences(run, rf, cfg)
    # Every tick but the last answered with two commands; the last stopped.
    steps = e["ticks"] - 1
    matching = run.matching_steps(steps)
    verdict = "finished" if status == 0 else f"stopped by supervision (exit status {status})"
    if status != 0:
        print(f"ddmr run: stopped: {_reason(status, e.get('node', -1), rf)}", file=sys.stderr)
    say(
        f"firmware {args.firmware}: {verdict} after {e['ticks']} ticks "
        f"({(e['ticks'] - 1) / rf.rate:.2f} s at {rf.rate:g} Hz, lockstep under QEMU)"
    )
    say(
        f"frames: firmware received {e['rx']} ({e['malformed']} malformed), sent {e['tx']}; "
        f"{e.get('stale', 0)} stale encoder ticks; "
        f"the emulator sent {run.sent} ({e['ticks']} of them ticks)"
    )
    say(
        f"commands: {2 * matching} of {2 * steps} Set_Input_Vel equal to the host's f32 "
        "controller on the same feedback, bit for bit"
        + ("" if matching == steps else f" (first difference at step {matching})")
    )
    say(
        f"tracking: final position error {run.final_odometry * 100:.2f} cm by odometry, "
        f"{run.final_truth * 100:.2f} cm by ground truth (emulator), "
        f"max {run.max_truth * 100:.2f} cm"
    )
    mean, worst = run.instructions()
    period = 1.0 / rf.rate
    load = worst / STM32F446_HZ / period  # one instruction a cycle: an estimate
    say(
        f"firmware figures: {mean:.0f} instructions per step mean, {worst:.0f} max (exact under "
        f"-icount); stack high-water {e['stack']} B; flash {size.flash} B, "
        f"RAM {size.ram} B static; "
        f"est. load on an STM32F446 at 180 MHz: {load * 100:.2f} % of the period at the max"
        + (" (over 70 %)" if load > LOAD_FLAG else "")
    )
    if diffs or matching != steps:
        return MISMATCH
    return status


def _said_differences(run: Any, rf: RobotFile, cfg: RunConfig) -> list[str]:
    """:func:`_differences`, said on stderr in one line when there are any."""
    diffs = _differences(run, rf, cfg)
    if diffs:
        print(
            "ddmr run: the firmware runs another configuration than this command: "
            + "; ".join(diffs)
            + " (build it with the same words: ddmr firmware build)",
            file=sys.stderr,
        )
    return diffs


def _run_realtime(args: argparse.Namespace, rf: RobotFile, cfg: RunConfig, emulated: Any,
                  size: Any) -> int:  # fmt: skip
    """The real-time run and its summary. Exit status: the firmware's (0
    finished, 3-7 a supervised fault), or 1 when it runs another
    configuration or left a step without its two commands. Timing is
    reported, never judged: QEMU's speed is not the board's."""
    from ddmr.commands.can_options import use_realtime

    use_realtime(args, "ddmr run")  # the emulator's thread inherits it
    run = emulated.realtime_firmware(
        args.firmware,
        rf=rf,
        trajectory=cfg.trajectory,
        start=cfg.start,
        duration=cfg.duration,
        dynamics=args.drive_dynamics,
    )
    e = run.end
    status = int(e["fault"])
    diffs = _said_differences(run, rf, cfg)
    period = 1.0 / rf.rate
    steps = e["ticks"] - 1  # every tick but the last answers with two commands
    pairs = min(len(run.command_times(rf.right.node)), len(run.command_times(rf.left.node)))
    answered = pairs - 1 if status == 0 or pairs > steps else pairs  # the stop's zeros
    verdict = "finished" if status == 0 else f"stopped by supervision (exit status {status})"
    if status != 0:
        print(f"ddmr run: stopped: {_reason(status, e.get('node', -1), rf)}", file=sys.stderr)
    print(
        f"firmware {args.firmware}: {verdict} after {e['ticks']} ticks "
        f"({steps / rf.rate:.2f} s at {rf.rate:g} Hz, real time: its SysTick under QEMU, "
        "the emulator on the wall clock)"
    )
    print(
        f"frames: firmware received {e['rx']} ({e['malformed']} malformed, "
        f"{e['rx_lost']} bytes lost), sent {e['tx']}; the emulator sent {run.sent}"
    )
    p99, worst = run.period_jitter(rf.right.node, period)
    print(
        f"commands: {answered} of {steps} steps answered with two Set_Input_Vel, "
        f"{run.command_rate(rf.right.node):.1f} a second by the wall clock; their interval "
        f"strayed from {period * 1e3:g} ms by {p99 * 1e3:.2f} ms at the 99th percentile, "
        f"{worst * 1e3:.2f} ms at most"
    )
    print(
        f"tracking: final position error {run.final_odometry * 100:.2f} cm by odometry "
        f"(the host's, on the estimates sent), {run.final_truth * 100:.2f} cm by ground truth "
        f"(emulator), max {run.max_truth * 100:.2f} cm"
    )
    us = 1e6 / e["systick_hz"]  # one SysTick count in µs of QEMU's clock
    ticks = max(e["ticks"], 1)
    late, spent = e["late_systick_sum"] / ticks * us, e["step_systick_sum"] / ticks * us
    print(
        f"firmware figures: tick latency after SysTick's wrap {late:.0f} µs mean, "
        f"{e['late_systick_max'] * us:.0f} µs max; compute per step {spent:.0f} µs mean, "
        f"{e['step_systick_max'] * us:.0f} µs "
        f"max (QEMU's speed on this host, not the chip's: lockstep gives instructions); "
        f"overruns {e['overruns']}; stack high-water {e['stack']} B; flash {size.flash} B, "
        f"RAM {size.ram} B static"
    )
    if diffs or answered < steps:
        return MISMATCH
    return status
