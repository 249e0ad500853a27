"""``ddmr run`` and ``ddmr emulate`` as a user runs them, from the installed wheel."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from ddmr.can.logs import read_log


def ddmr(*args: str, cwd: Path, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ddmr", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_the_wheel_ships_the_emulator_and_the_dbc(tmp_path: Path) -> None:
    """Imported from outside the source tree, both come from site-packages."""
    code = (
        "import firmware_sim.emulator, ddmr.can.drivers.odrive.protocol as p; "
        "print(firmware_sim.emulator.__file__); print(p.DBC_PATH, p.DBC_PATH.is_file())"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    ).stdout.split("\n")
    assert "site-packages" in out[0]
    assert "site-packages" in out[1] and out[1].endswith("True")


@pytest.mark.parametrize("command", ["run", "emulate"])
def test_help(command: str, tmp_path: Path) -> None:
    r = ddmr(command, "--help", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "--interface" in r.stdout and "--channel" in r.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "--rate", "0"], "rate must be in [1, 1000] Hz, got 0.0"),
        (["run", "--left-node", "70"], "left_node must be an integer in 0..=63, got 70"),
        (["run", "--trajectory", "line", "--period", "5"], "period applies to periodic"),
        (["run", "--log", "run.txt"], "log file must end in one of .csv"),
        (["emulate", "--encoder-cpr", "0"], "cpr must be an integer >= 1, got 0"),
        (["emulate", "--drop", "1.5"], "drop must be in [0, 1), got 1.5"),
    ],
)
def test_bad_arguments_exit_2_naming_the_argument(args, message, tmp_path: Path) -> None:
    r = ddmr(*args, "--interface", "virtual", "--channel", "x", cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr


@pytest.mark.slow
def test_run_with_the_in_process_emulator(tmp_path: Path) -> None:
    r = ddmr(
        "run", "--interface", "virtual", "--channel", "cli", "--emulate", "--trajectory",
        "circle", "--duration", "2", "--log", "run.jsonl", cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "run finished after" in r.stdout and "loop: " in r.stdout
    assert "ground truth (in-process emulator): final position error" in r.stdout
    assert "pose (" in r.stderr  # the live status line
    rows = read_log(tmp_path / "run.jsonl")
    # A row per control step run; periods the scheduler made the loop miss
    # are skipped, not run late, so 2 s at 100 Hz is at most 200 steps.
    steps = int(re.search(r"run finished after (\d+) steps", r.stdout).group(1))
    assert len(rows["t"]) == steps and 0 < steps <= 200


def test_package_names_resolve_after_the_cli_is_built() -> None:
    """``ddmr.can.run`` is the controller, not a command module, whatever was loaded."""
    from ddmr.cli import build_parser

    build_parser()
    import ddmr.can

    assert ddmr.can.run.__module__ == "ddmr.can.runner"
    assert {"RunConfig", "get_driver", "Odometry"} <= set(dir(ddmr.can))
    # A vendor's names are its package's, not the vendor-neutral one's.
    assert not {"encode", "decode", "ODriveAxis", "AxisState"} & set(dir(ddmr.can))


@pytest.mark.parametrize("command", ["run", "emulate"])
def test_a_missing_socketcan_interface_is_a_clear_error(command: str, tmp_path: Path) -> None:
    r = ddmr(command, "--interface", "socketcan", "--channel", "nosuch0", cwd=tmp_path)
    assert r.returncode == 2
    assert "cannot open socketcan bus 'nosuch0'" in r.stderr and "Traceback" not in r.stderr
