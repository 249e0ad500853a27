"""Firmware in the loop: ``crates/ddmr-fw`` on QEMU's Cortex-M4F, closing the
loop over CAN with the project's motor-driver emulator.

The firmware's UART carries SLCAN text; QEMU puts it on a TCP socket, where
python-can's ``slcan`` interface turns it into a CAN bus. The emulated
drives run in lockstep with the firmware: each period the test advances
them to t = k·Ts, sends their encoder estimates (and every 100 ms their
heartbeats), then the firmware's tick frame, and applies the two commands
that come back. No wall clock enters the result, so the run is the same on
any machine.

Needs ``qemu-system-arm`` and the ``thumbv7em-none-eabihf`` Rust target;
skipped, with the reason, where either is missing. Every QEMU runs under a
timeout and is killed; a firmware that stops answering fails the test with
the tail of its semihosting output.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path

import can
import numpy as np
import pytest
from firmware_build import check_config, wheel_loop_elf_or_skip
from robot_bounds import final_error_bound

from ddmr.can.drivers.odrive.protocol import AxisError, AxisState, decode, encode
from ddmr.can.presets import START, preset
from ddmr.can.supervision import Fault
from ddmr.cli import main
from ddmr.robotfile import RobotFile, load
from firmware_sim import Emulator
from firmware_sim.faults import FAULTS, injection, parse_fault
from firmware_sim.qemu import Inject, LockstepRun, Sends, lockstep

pytestmark = pytest.mark.qemu

ROOT = Path(__file__).resolve().parents[2]
GEARED = ROOT / "examples" / "geared_robot.toml"
#: The host loop's defaults, which the firmware's supervision uses too
#: (docs/fault-matrix.md): stale-ticks 20, heartbeat timeout 0.5 s, a wheel
#: off its command for 0.5 s.
STALE_TICKS = 20
HEARTBEAT_TICKS = 50
FOLLOW_TICKS = 50


@pytest.fixture(scope="module")
def elf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return wheel_loop_elf_or_skip(tmp_path_factory.mktemp("fw") / "ddmr-fw.elf")


def run_in_loop(elf: Path, rf: RobotFile, inject: Inject | None = None) -> LockstepRun:
    """The lockstep run of :mod:`firmware_sim.qemu` with the firmware's own
    configuration: the example robot, its law, the figure-eight."""
    extra = {} if inject is None else {"inject": inject}
    return lockstep(elf, rf, preset("figure-eight"), rf.law(), START, **extra)


def _every_command_is_the_hosts(run: LockstepRun, steps: int) -> None:
    """Two Set_Input_Vel a step, each, bit for bit, the host core's in f32 on
    the same feedback."""
    per_step = [k for k, m in run.frames if decode(m).name == "Set_Input_Vel"]
    assert per_step[: 2 * steps] == [k for k in range(steps) for _ in range(2)]
    fw = [bytes(m.data) for _, m in run.frames if decode(m).name == "Set_Input_Vel"]
    host = [p for pair in run.host[:steps] for p in pair]
    assert fw[: 2 * steps] == host


def _stops_both_axes(run: LockstepRun, rf: RobotFile) -> None:
    """The last four frames: each axis commanded to zero, then to IDLE."""
    last = [decode(m) for _, m in run.frames[-4:]]
    assert [(d.name, d.node) for d in last] == [
        ("Set_Input_Vel", rf.right.node), ("Set_Axis_State", rf.right.node),
        ("Set_Input_Vel", rf.left.node), ("Set_Axis_State", rf.left.node),
    ]  # fmt: skip
    assert last[0].fields["vel"] == 0.0 and last[2].fields["vel"] == 0.0
    assert last[1].fields["state"] == AxisState.IDLE == last[3].fields["state"]


@pytest.fixture(scope="module")
def geared() -> RobotFile:
    return load(GEARED)


def _estop_at(step: int) -> Inject:
    def inject(k: int, emu: Emulator) -> tuple[bool, bool, bool]:
        if k == step:  # a third node's Estop to the right axis: it disarms
            node, d = emu.driver.route(encode("Estop", emu.right.node))
            emu.axes[node].on_message(d, emu.sim_t)
        return True, True, True

    return inject


def test_the_firmware_runs_the_robot_file_it_says(elf: Path, geared: RobotFile) -> None:
    """The configuration the firmware prints is the example robot file's."""
    run = run_in_loop(elf, geared, _estop_at(5))
    check_config(run.config, geared, geared.law(), preset("figure-eight"), START)
    assert int(run.config["steps"]) == 60 * geared.rate


@pytest.mark.slow
def test_the_firmware_tracks_the_figure_eight_on_the_geared_robot(
    elf: Path, geared: RobotFile
) -> None:
    """60 s from 10 cm off: every step answered with two commands, the
    ground truth ends within the robot's resolution of the reference (the
    bound of the host's lock-step acceptance test), and the run ends with
    both axes at zero and IDLE and exit status 0."""
    run = run_in_loop(elf, geared)
    steps = int(run.config["steps"])
    assert run.end["fault"] == Fault.FINISHED and run.returncode == 0
    assert run.end["ticks"] == steps + 1  # the last tick ends the run
    assert run.end["malformed"] == 0
    assert run.max_truth > 0.1  # it did start 10 cm off
    assert run.final_truth <= final_error_bound(geared, steps / geared.rate)
    _every_command_is_the_hosts(run, steps)
    _stops_both_axes(run, geared)
    assert 0 < run.end["stack"] < 64 * 1024
    # The firmware's own figures (BENCHMARKS.md; `pytest -s` shows them).
    e = run.end
    ns = 1e9 / e["systick_hz"]  # one SysTick count in ns, = instructions at icount shift=0
    print(
        f"\nfirmware figures: {e['ticks']} ticks, compute per tick mean "
        f"{e['step_systick_sum'] / e['ticks'] * ns:.0f} max {e['step_systick_max'] * ns:.0f} "
        f"instructions (±{ns:.0f}), stack high-water {e['stack']} B, "
        f"final error {run.final_truth * 1e3:.3f} mm"
    )


def _axis_error_at(step: int) -> Inject:
    def inject(k: int, emu: Emulator) -> tuple[bool, bool, bool]:
        if k == step:  # the left drive faults on its own (a gate driver fault)
            emu.left.disarm(AxisError.DRV_FAULT, emu.sim_t)
        return True, True, True

    return inject


@pytest.mark.parametrize("inject", [_estop_at, _axis_error_at], ids=["estop", "axis error"])
def test_a_drive_error_stops_both_axes(
    elf: Path, geared: RobotFile, inject: Callable[[int], Inject]
) -> None:
    """An Estop to the right axis, or the left drive's own fault: the axis's
    next heartbeat (a 100 ms stream) carries the error; at that tick the
    firmware commands both axes to zero and IDLE and ends with the
    drive-error status."""
    run = run_in_loop(elf, geared, inject(205))
    assert run.end["fault"] == Fault.DRIVE_ERROR and run.returncode == 1
    assert run.end["ticks"] == 211  # the heartbeat at step 210 reports it
    _stops_both_axes(run, geared)


def test_a_stale_encoder_stream_stops_both_axes(elf: Path, geared: RobotFile) -> None:
    """The right axis's estimates stop at step 100 (heartbeats continue):
    after the stale-ticks limit of empty ticks, zero and IDLE."""
    run = run_in_loop(elf, geared, lambda k, emu: (True, k < 100, True))
    assert run.end["fault"] == Fault.STALE_FEEDBACK and run.returncode == 1
    assert run.end["ticks"] == 100 + STALE_TICKS
    _stops_both_axes(run, geared)


def test_lost_heartbeats_stop_both_axes(elf: Path, geared: RobotFile) -> None:
    """Heartbeats stop after step 100's (estimates continue): after the
    heartbeat timeout in ticks, zero and IDLE."""
    run = run_in_loop(elf, geared, lambda k, emu: (k <= 100, True, True))
    assert run.end["fault"] == Fault.HEARTBEAT_LOST and run.returncode == 1
    assert run.end["ticks"] == 101 + HEARTBEAT_TICKS
    _stops_both_axes(run, geared)


@pytest.mark.slow
def test_dropped_estimates_neither_stop_nor_change_the_loop(elf: Path, geared: RobotFile) -> None:
    """A third of the encoder estimates lost (each drawn independently,
    seeded): the firmware holds each axis's last position as the host does,
    so every command is still the host core's, bit for bit; no axis misses
    the stale-ticks limit in a row, so the run finishes."""
    rng = np.random.default_rng(18)
    drops = rng.random((int(geared.rate * 60) + 1, 2)) < 1 / 3
    assert drops.any(axis=0).all()
    run = run_in_loop(
        elf, geared, lambda k, emu: (True, not drops[k, 0] or k == 0, not drops[k, 1] or k == 0)
    )
    steps = int(run.config["steps"])
    assert run.end["fault"] == Fault.FINISHED and run.returncode == 0
    _every_command_is_the_hosts(run, steps)


def test_heartbeats_lost_on_one_axis_name_it(elf: Path, geared: RobotFile) -> None:
    """Only the left axis's heartbeats stop after step 100's: the firmware
    stops for it, and names its node."""
    run = run_in_loop(elf, geared, injection(parse_fault("heartbeat-lost:left@1.01"), 100))
    assert run.end["fault"] == Fault.HEARTBEAT_LOST and run.returncode == 1
    assert run.end["ticks"] == 101 + HEARTBEAT_TICKS
    assert run.end["node"] == geared.left.node
    _stops_both_axes(run, geared)


def test_short_encoder_frames_are_counted_and_stop_as_stale(elf: Path, geared: RobotFile) -> None:
    """From step 100 the right axis's estimates arrive cut to 4 bytes: each
    is counted as malformed and none is read, so after the stale-ticks limit
    the run stops, naming the right axis; every command before was the
    host's, which read none of them either."""
    run = run_in_loop(elf, geared, injection(parse_fault("short-frames@1"), 100))
    assert run.end["fault"] == Fault.STALE_FEEDBACK and run.returncode == 1
    assert run.end["ticks"] == 100 + STALE_TICKS
    assert run.end["malformed"] == STALE_TICKS  # one a step, steps 100..119
    assert run.end["stale"] == STALE_TICKS
    assert run.end["node"] == geared.right.node
    _every_command_is_the_hosts(run, 100 + STALE_TICKS - 1)
    _stops_both_axes(run, geared)


def _estimate_replaced_at(step: int, **change: float) -> Inject:
    """The left axis's estimate at ``step`` (and after) with ``change``
    added to its fields (pos rev, vel rev/s), packed by hand (two
    little-endian f32, CAN Simple's layout) as the codec refuses NaN."""

    def inject(k: int, emu: Emulator) -> Sends:
        if k < step:
            return True, True, True
        est = emu.left.encoder_estimates()
        d = decode(est)
        pos, vel = (d.fields[n] + change.get(n, 0.0) for n in ("pos", "vel"))
        data = struct.pack("<ff", pos, vel)
        return (
            True,
            True,
            can.Message(arbitration_id=est.arbitration_id, data=data, is_extended_id=False),
        )

    return inject


@pytest.mark.parametrize(
    ("change", "fault", "ticks"),
    [
        # 2 x vel_limit (20.05 rev/s) x (1 + 20 ticks of slack) is 8.4 rev
        ({"pos": 9.0}, Fault.IMPLAUSIBLE_FEEDBACK, 101),
        ({"pos": float("nan")}, Fault.IMPLAUSIBLE_FEEDBACK, 101),
        ({"vel": 60.0}, Fault.IMPLAUSIBLE_FEEDBACK, 101),  # beyond 40.1 rev/s
        # a quarter of vel_limit (5 rev/s) off for 0.5 s
        ({"vel": 12.0}, Fault.NOT_FOLLOWING, 100 + FOLLOW_TICKS),
    ],
    ids=["jump", "nan", "too fast", "not following"],
)
def test_implausible_or_unfollowed_feedback_stops_both_axes(
    elf: Path, geared: RobotFile, change: dict[str, float], fault: Fault, ticks: int
) -> None:
    """The left axis's estimates altered from step 100: an estimate no wheel
    can give stops the run at the next tick, before the odometry takes it; a
    velocity far from the command, after the follow window."""
    run = run_in_loop(elf, geared, _estimate_replaced_at(100, **change))
    assert run.end["fault"] == fault and run.returncode == 1
    assert run.end["ticks"] == ticks
    assert run.end["node"] == geared.left.node
    _stops_both_axes(run, geared)


#: Each injectable fault: the exit status and the reason `ddmr run` gives.
CLI_FAULTS = {
    "stale-encoder": (Fault.STALE_FEEDBACK, "encoder estimate from an axis", "right"),
    "heartbeat-lost:left": (Fault.HEARTBEAT_LOST, "heartbeat stopped", "left"),
    "axis-error:left": (Fault.DRIVE_ERROR, "reported an axis error", "left"),
    "estop": (Fault.DRIVE_ERROR, "reported an axis error", "right"),
    "short-frames:left": (Fault.STALE_FEEDBACK, "encoder estimate from an axis", "left"),
}


def test_every_fault_of_the_emulator_has_a_cli_case() -> None:
    assert {spec.split(":")[0] for spec in CLI_FAULTS} == set(FAULTS)


def _ddmr(*args: str) -> int:
    """``ddmr ARGS``' exit status, whether returned or raised (usage errors)."""
    try:
        return main(list(args))
    except SystemExit as e:
        return int(e.code or 0)


@pytest.mark.parametrize("spec", CLI_FAULTS)
def test_ddmr_run_with_a_fault_exits_with_its_status_and_one_line(
    elf: Path, spec: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """``ddmr run --firmware ELF --emulate --fault ...``: the fault's exit
    status, one line on stderr naming the reason and the axis, and every
    command before the stop still the host's."""
    status, words, side = CLI_FAULTS[spec]
    rc = _ddmr("run", "--robot", str(GEARED), "--trajectory", "figure-eight",
               "--interface", "virtual", "--emulate", "--firmware", str(elf),
               "--fault", f"{spec}@0.5")  # fmt: skip
    out, err = capsys.readouterr()
    assert rc == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ddmr run: stopped: ")
    assert words in lines[0] and f"{side} (node " in lines[0]
    assert "equal to the host's" in out and "first difference" not in out


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--fault", "melt@1"], "fault must be KIND"),
        (["--fault", "estop:middle"], "right or left"),
        (["--fault", "estop@soon"], "time"),
    ],
)
def test_a_bad_fault_is_one_line_exit_2(
    elf: Path, args: list[str], text: str, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = _ddmr("run", "--robot", str(GEARED), "--interface", "virtual", "--emulate",
               "--firmware", str(elf), *args)  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and text in err and len(err.strip().splitlines()) == 1


def test_a_fault_without_firmware_is_one_line_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    rc = _ddmr("run", "--interface", "virtual", "--emulate", "--fault", "estop")
    err = capsys.readouterr().err
    assert rc == 2 and "--fault applies to --firmware" in err
