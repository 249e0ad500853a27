"""The firmware on a real SocketCAN bus: the ``qemu`` board's UART joined
to vcan0 by python-can's ``can.bridge`` (slcan on one side, socketcan on the
other), the emulator serving the drives on vcan0 and can-utils' candump
listening, as it would to a board with a CAN transceiver. In lockstep (the
emulator the clock) every command crossing vcan0 is the host's f32 twin's,
bit for bit; in real time (its own SysTick, QEMU on the host's clock) the
run does its job at about the loop's rate.

In User-Mode Linux (``scripts/socketcan-uml``) the guest's root is the
host's filesystem, so ``qemu-system-arm``, cargo and the Rust target are
the host's (cargo from rustup's ``~/.cargo/bin``, which the guest's PATH
leaves out); where they are missing the test skips with the reason. Timing
under UML is reported, never judged beyond "about the loop's rate".
"""

from __future__ import annotations

import itertools
import os
import shutil
from pathlib import Path

import pytest
from firmware_build import skip_without_qemu

from ddmr.can.drivers.odrive.protocol import AxisState, decode, encode
from ddmr.can.presets import START, preset
from ddmr.can.supervision import Fault
from ddmr.cli import main
from ddmr.robotfile import load
from firmware_sim.qemu import lockstep, realtime

from .helpers import candump, in_uml, parse_candump, stop_candump

pytestmark = pytest.mark.vcan

ROOT = Path(__file__).resolve().parents[2]
GEARED = ROOT / "examples" / "geared_robot.toml"
DURATION = 4.0
#: Ground truth's final distance from the reference (m): generous, as in
#: tests/parity/test_firmware_realtime.py.
TRACKING_BOUND = 0.03


@pytest.fixture(scope="module")
def elf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The geared robot's firmware for DURATION s of the figure-eight."""
    rustup_bin = Path.home() / ".cargo" / "bin"
    with pytest.MonkeyPatch.context() as mp:
        if shutil.which("cargo") is None and (rustup_bin / "cargo").exists():
            mp.setenv("PATH", f"{rustup_bin}{os.pathsep}{os.environ['PATH']}")
        skip_without_qemu()
        # scripts/socketcan-uml builds the ELF on the host before the guest
        # boots (the same command as below): cargo under UML is slow.
        prebuilt = os.environ.get("DDMR_VCAN_FIRMWARE", "")
        if prebuilt:
            return Path(prebuilt)
        out = tmp_path_factory.mktemp("fw") / "fw.elf"
        rc = main(["firmware", "build", "--robot", str(GEARED), "--duration", str(DURATION),
                   "--crate", str(ROOT / "crates" / "ddmr-fw"), "-o", str(out)])  # fmt: skip
        assert rc == 0
        return out


def test_every_command_crosses_vcan_as_the_hosts_in_lockstep(
    elf: Path, tmp_path: Path, channel: str, can_utils: None, report
) -> None:
    """In lockstep, with every frame to and from the firmware crossing vcan0
    through ``can.bridge``: the run finishes (exit 0), every Set_Input_Vel
    payload is the host's f32 twin's on the same feedback, bit for bit, and
    candump on vcan0 saw each of them once, in order."""
    rf = load(GEARED)
    set_vel = {encode("Set_Input_Vel", n, vel=0.0, torque_ff=0.0).arbitration_id: n
               for n in (rf.right.node, rf.left.node)}  # fmt: skip
    dump_file = tmp_path / "candump.log"
    dump = candump(channel, ",".join(f"{i:03X}:7FF" for i in set_vel), dump_file)
    try:
        run = lockstep(elf, rf, preset("figure-eight"), rf.law(), START,
                       bus={"interface": "socketcan", "channel": channel})  # fmt: skip
    finally:
        seen = parse_candump(stop_candump(dump, dump_file))
    steps = round(DURATION * rf.rate)
    assert run.end["fault"] == Fault.FINISHED and run.returncode == 0, run.end
    assert run.end["ticks"] == steps + 1, run.end
    assert run.matching_steps(steps) == steps
    fw = run.commands()
    assert [bytes(d) for _, i, d in seen if i in set_vel] == fw
    report("firmware_vcan_lockstep", steps=steps, commands=len(fw), equal=len(fw))


def test_the_firmware_drives_the_emulator_over_vcan_through_can_bridge(
    elf: Path, tmp_path: Path, channel: str, can_utils: None, report
) -> None:
    """The run finishes (exit 0) with every tick but the last answered by
    two Set_Input_Vel and the last stopping both axes; candump on vcan0
    sees each of those commands once, at about 100 a second by its own
    timestamps; the robot ends within TRACKING_BOUND of the reference."""
    if in_uml():
        # QEMU's translated code under User-Mode Linux (every host call a
        # ptrace round trip) ran a 10 ms step in up to 8.7 ms and started
        # ticks up to 10 ms late: 24 overruns in 73 ticks, and the drives
        # stopped on it. The lockstep test above covers the bus path there.
        pytest.skip("real time needs a native kernel with vcan (QEMU under UML is too slow)")
    rf = load(GEARED)
    set_vel = {encode("Set_Input_Vel", n, vel=0.0, torque_ff=0.0).arbitration_id: n
               for n in (rf.right.node, rf.left.node)}  # fmt: skip
    dump_file = tmp_path / "candump.log"
    dump = candump(channel, ",".join(f"{i:03X}:7FF" for i in set_vel), dump_file)
    try:
        run = realtime(elf, rf, preset("figure-eight"), START, duration=DURATION,
                       bus={"interface": "socketcan", "channel": channel})  # fmt: skip
    finally:
        seen = parse_candump(stop_candump(dump, dump_file))
    steps = int(run.config["steps"])
    times = run.command_times(rf.right.node)
    gap = max((b - a for a, b in itertools.pairwise(times)), default=float("nan"))
    assert run.end["fault"] == Fault.FINISHED and run.returncode == 0, (
        f"{run.end}; {len(times)} commands, the longest gap {gap * 1e3:.0f} ms"
    )
    assert run.end["ticks"] == steps + 1 and run.end["rx_lost"] == 0
    last = [decode(m) for _, m in run.frames[-4:]]
    assert [d.name for d in last] == ["Set_Input_Vel", "Set_Axis_State"] * 2
    assert last[1].fields["state"] == AxisState.IDLE == last[3].fields["state"]
    # candump, an observer of its own, sees every command on the wire.
    for ident, node in set_vel.items():
        times = [t for t, i, _ in seen if i == ident]
        assert len(times) == steps + 1, (node, len(times))
        rate = (len(times) - 1) / (times[-1] - times[0])
        assert 0.5 * rf.rate < rate < 1.5 * rf.rate, rate
    assert run.final_truth < TRACKING_BOUND, run.final_truth
    p99, worst = run.period_jitter(rf.right.node, 1 / rf.rate)
    report(
        "firmware_vcan_realtime",
        commands_per_s=run.command_rate(rf.right.node),
        interval_p99_ms=p99 * 1e3,
        interval_max_ms=worst * 1e3,
        overruns=run.end["overruns"],
        final_error_cm=run.final_truth * 100,
    )
