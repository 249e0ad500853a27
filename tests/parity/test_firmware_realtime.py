"""The firmware in real time: ``crates/ddmr-fw``'s ``qemu`` board ticking on
its own SysTick (QEMU without ``-icount``, so its clock is the host's) and
the project's emulator serving the drives on the wall clock, as it serves a
host loop.

Nothing here can be bit-exact (which estimate reaches which tick depends on
the two clocks), so the run is judged as a bus would judge it: it finishes,
every period is answered with two commands, the commands come at about the
loop's rate, the robot tracks the reference, both axes end at zero and
IDLE. The bounds are loose on purpose: a loaded machine slows QEMU, and the
timing figures are measured and printed, never asserted tightly.

Needs ``qemu-system-arm`` and the ``thumbv7em-none-eabihf`` Rust target;
skipped, with the reason, where either is missing.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from firmware_build import check_config, skip_without_qemu

from ddmr.can.drivers.odrive.protocol import AxisState, decode
from ddmr.can.presets import START, preset
from ddmr.can.supervision import Fault
from ddmr.cli import main
from ddmr.robotfile import load
from firmware_sim.qemu import realtime

pytestmark = pytest.mark.qemu

ROOT = Path(__file__).resolve().parents[2]
GEARED = ROOT / "examples" / "geared_robot.toml"
#: Seconds of the figure-eight: long enough for the 10 cm start offset to
#: be tracked out, short enough for the suite.
DURATION = 4.0
#: Ground truth's final distance from the reference (m). The lockstep run
#: of the same robot ends within a few millimetres; real time adds up to a
#: period's lag between feedback and command: 3 cm is generous.
TRACKING_BOUND = 0.03


@pytest.fixture(scope="module")
def elf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The geared example robot and the figure-eight, DURATION s, built by
    ``ddmr firmware build`` (under the crate's build lock)."""
    skip_without_qemu()
    out = tmp_path_factory.mktemp("fw") / "rt.elf"
    crate = ROOT / "crates" / "ddmr-fw"
    rc = main(["firmware", "build", "--robot", str(GEARED), "--duration", str(DURATION),
               "--crate", str(crate), "-o", str(out)])  # fmt: skip
    assert rc == 0
    return out


def test_the_firmware_runs_the_figure_eight_on_its_own_clock(elf: Path) -> None:
    """Finished, exit 0; every tick but the last answered with two
    Set_Input_Vel, the last stopping both axes (zero, then IDLE); commands
    at about the loop's 100 Hz by the wall clock; ground truth within
    TRACKING_BOUND of the reference at the end; no byte lost, none
    malformed; and the firmware says it ran in real time."""
    rf = load(GEARED)
    run = realtime(elf, rf, preset("figure-eight"), START, duration=DURATION)
    check_config(run.config, rf, rf.law(), preset("figure-eight"), START)
    steps = int(run.config["steps"])
    e = run.end
    assert e["fault"] == Fault.FINISHED and run.returncode == 0, e
    assert e["realtime"] == 1 and e["ticks"] == steps + 1
    assert e["malformed"] == 0 and e["rx_lost"] == 0
    for node in (rf.right.node, rf.left.node):  # the stop's zero is one more
        assert len(run.command_times(node)) == steps + 1
    last = [decode(m) for _, m in run.frames[-4:]]
    assert [(d.name, d.node) for d in last] == [
        ("Set_Input_Vel", rf.right.node), ("Set_Axis_State", rf.right.node),
        ("Set_Input_Vel", rf.left.node), ("Set_Axis_State", rf.left.node),
    ]  # fmt: skip
    assert last[0].fields["vel"] == 0.0 == last[2].fields["vel"]
    assert last[1].fields["state"] == AxisState.IDLE == last[3].fields["state"]
    # About 100 a second: QEMU's clock is the host's, so only a stalled
    # QEMU leaves this range; the jitter is printed, not judged.
    rate = run.command_rate(rf.right.node)
    assert 0.5 * rf.rate < rate < 1.5 * rf.rate, rate
    assert run.final_truth < TRACKING_BOUND, run.final_truth
    assert run.final_odometry < TRACKING_BOUND, run.final_odometry
    p99, worst = run.period_jitter(rf.right.node, 1 / rf.rate)
    print(
        f"real time: {rate:.1f} commands/s, interval off by {p99 * 1e3:.2f} ms (p99), "
        f"{worst * 1e3:.2f} ms (max); overruns {e['overruns']}; tick latency max "
        f"{e['late_systick_max'] / e['systick_hz'] * 1e6:.0f} µs"
    )


def test_ddmr_run_realtime_prints_the_summary_and_exits_0(elf: Path, capsys) -> None:
    """``ddmr run --firmware ELF --emulate --realtime`` with the words the
    ELF was built with: exit 0 and the summary's lines, the real-time mode
    named, every step answered, the firmware's figures with its overruns."""
    rc = main(["run", "--robot", str(GEARED), "--duration", str(DURATION), "--interface",
               "virtual", "--emulate", "--realtime", "--firmware", str(elf)])  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0, out
    steps = round(DURATION * 100)
    assert re.search(rf"finished after {steps + 1} ticks .*real time", out), out
    assert f"commands: {steps} of {steps} steps answered" in out, out
    assert re.search(r"tracking: final position error [0-9.]+ cm by odometry", out), out
    assert re.search(r"firmware figures: .* overruns \d+; stack high-water \d+ B", out), out
