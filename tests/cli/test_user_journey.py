"""A new user's journey with a robot of their own and a path of their own,
through the command line as they would type it: check the robot file, plan
the waypoints, compare the laws and sweep the gains on that robot, then
drive the emulated robot along the planned path with a trace.

The robot is none of the presets: 0.0625 m wheels 0.33 m apart, a 20:1
gearbox, a mirrored left motor, nodes 3 and 7, a 50 Hz loop.
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROBOT = """\
name = "U-turn tester"

[robot]
wheel_radius = 0.0625
wheel_separation = 0.33
max_wheel_speed = 8.0

[drives]
gear_ratio = 20.0
encoder_cpr = 8192
left = { node = 3, direction = -1 }
right = { node = 7, direction = 1 }
vel_limit = 30.0
current_limit = 10.0

[controller]
rate = 50.0
law = "scheduled"
zeta = 0.9
g = 85.0
"""

#: A U-turn: out along +x, round, and back 0.8 m to the left.
WAYPOINTS = [(0.0, 0.0), (1.0, 0.0), (1.5, 0.4), (1.0, 0.8), (0.0, 0.8)]


def ddmr(*args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    r = subprocess.run(
        [sys.executable, "-m", "ddmr", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 0, (args, r.returncode, r.stderr)
    return r


@pytest.fixture(scope="module")
def home(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("journey")
    (d / "mine.toml").write_text(ROBOT)
    with open(d / "uturn.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("x", "y"))
        w.writerows(WAYPOINTS)
    return d


def test_check_prints_the_limits_at_the_wheel_and_the_motor(home: Path) -> None:
    out = ddmr("check", "mine.toml", cwd=home).stdout
    # 8 rad/s at the wheel through 20:1 is 8/2π·20 = 25.46 rev/s at the motor.
    assert "8 rad/s at the wheel (0.5 m/s), 25.46 rev/s at the motor" in out
    assert "vel_limit 30 rev/s at the motor (9.425 rad/s at the wheel)" in out
    assert "left: node 3, direction -1; right: node 7, direction +1" in out


def test_plan_then_every_command_takes_the_robot_and_the_path(home: Path) -> None:
    plan = ddmr("plan", "uturn.csv", "--robot", "mine.toml", "-o", "path.csv", cwd=home)
    assert "robot: U-turn tester" in plan.stdout
    with open(home / "path.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == ("t", "x", "y", "theta", "v", "w")
    first, last = rows[0], rows[-1]
    assert (float(first["x"]), float(first["y"])) == WAYPOINTS[0]
    assert (float(last["x"]), float(last["y"])) == WAYPOINTS[-1]
    # The U-turn: it sets off along +x and arrives heading back along −x.
    assert math.cos(float(first["theta"])) > 0.9 and math.cos(float(last["theta"])) < -0.9

    compare = ddmr(
        "compare", "--robot", "mine.toml", "--trajectory", "path.csv", "--duration", "15",
        "--no-progress", cwd=home,
    )  # fmt: skip
    assert compare.stdout.startswith("robot: U-turn tester")
    assert "U-turn tester limits" in compare.stdout

    sweep = ddmr(
        "sweep", "--robot", "mine.toml", "--trajectory", "path.csv", "--monte-carlo", "8",
        "--radius-error", "0.02", "--duration", "15", "--no-progress", cwd=home,
    )  # fmt: skip
    assert (
        "robot U-turn tester (r 0.0625 m, separation 0.33 m), wheel limit 8 rad/s" in sweep.stdout
    )

    run = ddmr(
        "run", "--interface", "virtual", "--emulate", "--robot", "mine.toml",
        "--trajectory", "path.csv", "--duration", "3", "--trace", "run.log", "--quiet",
        cwd=home,
    )  # fmt: skip
    assert "run finished after 150 steps" in run.stdout  # 3 s at the file's 50 Hz
    decoded = ddmr("decode", "run.log", cwd=home).stdout
    # The mirrored left motor on node 3, the right one on node 7.
    for node in (3, 7):
        assert f"node  {node} Axis{node}_Set_Input_Vel Input_Vel=" in decoded
