"""Where a run starts: a path from data begins at its own first pose, and a
start far from the path is refused before any frame goes out.

Without this, ``ddmr run --trajectory mine.csv`` began at the presets'
(1.1, 0.8, 0) wherever the path was, and the controller's first act on a
real robot was to drive it at full speed toward the path.
"""

from __future__ import annotations

import csv
import itertools
import math
from pathlib import Path

import can
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ddmr import Gains, cli, trajectories
from ddmr.can.bus import START
from ddmr.can.presets import preset
from ddmr.can.runner import MAX_START_ERROR, RunConfig

_channels = itertools.count()
LAW = Gains.scheduled(zeta=0.9, g=85.0)


def channel() -> str:
    return f"ddmr-start-{next(_channels)}"


def write_path(path: Path, x0: float, y0: float) -> Path:
    """A gentle 6 s path along +x from (x0, y0): 0.1 m/s."""
    rows = [(t, x0 + 0.1 * t, y0) for t in (0.0, 2.0, 4.0, 6.0)]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("t", "x", "y"))
        w.writerows(rows)
    return path


def test_a_path_from_data_starts_at_its_first_pose(tmp_path: Path) -> None:
    traj = trajectories.from_csv(write_path(tmp_path / "p.csv", -3.0, 2.0))
    cfg = RunConfig(trajectory=traj, law=LAW)
    x, y, th = traj.sample(0.0)[:3]
    assert cfg.start == (x, y, th) == (-3.0, 2.0, 0.0)


def test_a_preset_starts_where_the_emulator_puts_the_robot() -> None:
    assert RunConfig(trajectory=preset("figure-eight"), law=LAW).start == START


@given(
    d=st.floats(0.0, 5.0),
    bearing=st.floats(-math.pi, math.pi),
    bound=st.floats(0.01, 3.0),
)
def test_a_start_farther_than_the_bound_is_refused_naming_the_distance(
    d: float, bearing: float, bound: float
) -> None:
    traj = trajectories.line(0.1, 0.0, start=(0.5, -0.5))
    start = (0.5 + d * math.cos(bearing), -0.5 + d * math.sin(bearing), 0.0)
    dist = math.hypot(start[0] - 0.5, start[1] + 0.5)  # d, as rounded in start
    if dist <= bound:
        assert (
            RunConfig(trajectory=traj, law=LAW, start=start, max_start_error=bound).start == start
        )
    else:
        with pytest.raises(
            ValueError, match=rf"is {dist:.3g} m from .*max_start_error = {bound:g} m"
        ):
            RunConfig(trajectory=traj, law=LAW, start=start, max_start_error=bound)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "1"])
def test_a_bad_bound_is_refused(bad: object) -> None:
    with pytest.raises(ValueError, match=r"max_start_error must be > 0 m"):
        RunConfig(trajectory=preset("line"), law=LAW, max_start_error=bad)  # type: ignore[arg-type]


def test_no_bound_is_the_user_asking_for_it() -> None:
    far = (100.0, 0.0, 0.0)
    cfg = RunConfig(trajectory=preset("line"), law=LAW, start=far, max_start_error=math.inf)
    assert cfg.start == far


def test_the_default_bound_admits_every_presets_own_start() -> None:
    """The presets start near START (≤ 0.1 m): their defaults must not be refused."""
    from ddmr.can.presets import PRESETS

    for name in PRESETS:
        x, y = preset(name).sample(0.0)[:2]
        assert math.hypot(x - START[0], y - START[1]) <= MAX_START_ERROR / 2


def status(argv: list[str]) -> int:
    """``ddmr ARGV``'s exit status, in this process (its virtual bus is ours)."""
    try:
        return cli.main(argv)
    except SystemExit as e:  # an argument error: argparse's one line, status 2
        return int(e.code or 0)


def _listen(chan: str) -> can.BusABC:
    return can.Bus(interface="virtual", channel=chan, receive_own_messages=False)


def test_ddmr_run_refuses_a_far_start_before_any_frame_is_sent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_path(tmp_path / "p.csv", 0.0, 0.0)
    chan = channel()
    with _listen(chan) as bus:
        argv = ["run", "--interface", "virtual", "--channel", chan, "--trajectory", str(path)]
        code = status([*argv, "--start", "1", "0", "0", "--emulate", "--quiet"])
        err = capsys.readouterr().err.strip()
        assert code == 2
        assert err.count("\n") == 0
        assert "is 1 m from the reference's first position (0, 0)" in err
        assert bus.recv(timeout=0.2) is None  # not a frame: neither ours nor the emulator's


def test_the_robot_file_and_the_flag_set_the_bound(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_path(tmp_path / "p.csv", 0.0, 0.0)
    burger = (Path(cli.__file__).parent / "robots" / "turtlebot3_burger.toml").read_text()
    robot = tmp_path / "far.toml"
    robot.write_text(burger.replace("[controller]\n", "[controller]\nmax_start_error = 0.05\n"))
    argv = ["run", "--interface", "virtual", "--trajectory", str(path), "--quiet"]
    argv += ["--start", "0.1", "0", "0", "--duration", "0.5"]
    # 0.1 m: within the default bound, beyond the file's.
    code = status([*argv, "--channel", channel(), "--robot", str(robot), "--emulate"])
    assert code == 2
    assert "max_start_error = 0.05 m" in capsys.readouterr().err
    # The flag over the file's key: the user asking for it.
    flag = ["--max-start-error", "0.2"]
    assert status([*argv, "--channel", channel(), "--robot", str(robot), *flag, "--emulate"]) == 0


def test_a_bad_bound_in_the_robot_file_names_the_file(tmp_path: Path) -> None:
    from ddmr.robotfile import load

    burger = (Path(cli.__file__).parent / "robots" / "turtlebot3_burger.toml").read_text()
    robot = tmp_path / "bad.toml"
    robot.write_text(burger.replace("[controller]\n", "[controller]\nmax_start_error = -1\n"))
    with pytest.raises(ValueError, match=r"bad.toml: \[controller\] max_start_error must be"):
        load(robot)
