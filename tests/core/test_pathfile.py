"""Path files: row-numbered errors, waypoint files planned for a robot, and
``to_csv`` writing what ``from_csv`` reads back bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ddmr
from ddmr import pathfile, trajectories

BURGER = ddmr.Robot.turtlebot3_burger()
U_TURN = [(0.0, 0.0), (0.5, 0.0), (0.8, 0.3), (0.5, 0.6), (0.0, 0.6)]


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("t,x,y\n0,0,0\n4,1,0\n4,2,0\n", "p.csv:4: t must increase (4 after 4)"),
        ("t,x,y\n0,0,0\n\n1,1,0\n0.5,2,0\n", "p.csv:5: t must increase (0.5 after 1)"),
        ("t,x,y\n0,0,0\n1,abc,0\n", "p.csv:3: x must be a number, got 'abc'"),
        ("t,x,y\n0,0,0\n1,1,\n", "p.csv:3: y must be a number, got ''"),
        ("t,x,y\n0,0,0\n1,nan,0\n", "p.csv:3: x must be finite, got nan"),
        ("t,x,y\n0,0,0\n1,1\n", "p.csv:3: 2 values for the header's 3 columns (t,x,y)"),
        ("x,y\n0,0\n1,1,1\n", "p.csv:3: 3 values for the header's 2 columns (x,y)"),
        ("x,y,theta\n0,0,0\n1,1,0\n", "column theta needs a t column"),
        ("x\n0\n1\n", "(waypoints); missing y"),
    ],
)
def test_a_bad_row_is_named_by_file_and_line(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ValueError) as e:
        trajectories.from_csv(write(tmp_path / "p.csv", text), BURGER)
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_waypoints_are_planned_for_the_robot_as_through_waypoints_plans_them(
    tmp_path: Path,
) -> None:
    text = "x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in U_TURN)
    f = write(tmp_path / "w.csv", text)
    from_file = trajectories.from_csv(f, BURGER)
    direct = trajectories.through_waypoints(U_TURN, robot=BURGER)
    for c in pathfile.CSV_COLUMNS:
        np.testing.assert_array_equal(from_file.params[c], direct.params[c])
    # The defaults: 0.8 of the Burger's top speed (6.6667 rad/s × 0.033 m),
    # reached in 1 s: on a straight 2 m, the profile's plateau is that speed.
    straight = trajectories.through_waypoints([(0, 0), (1, 0), (2, 0)], robot=BURGER).params
    top = 0.8 * BURGER.max_wheel_speed * BURGER.wheel_radius
    assert straight["v"].max() == pytest.approx(top, rel=1e-9)
    accel = np.diff(straight["v"]) / np.diff(straight["t"])
    assert accel.max() <= top / 1.0 * (1 + 1e-6)
    with pytest.raises(ValueError, match=r"holds waypoints .* needs the robot"):
        trajectories.from_csv(f)


def test_through_waypoints_requires_the_robot() -> None:
    with pytest.raises(ValueError, match="robot is required"):
        trajectories.through_waypoints(U_TURN, 0.2, 0.3)
    free = BURGER.unlimited()
    with pytest.raises(ValueError, match="max_speed is required for a robot without"):
        trajectories.through_waypoints(U_TURN, robot=free)
    assert trajectories.through_waypoints(U_TURN, 0.2, 0.3, free).kind == "sampled"


@given(seed=st.integers(0, 2**32 - 1), m=st.integers(2, 50))
def test_a_sampled_path_survives_the_round_trip_bit_for_bit(seed: int, m: int) -> None:
    import tempfile

    rng = np.random.default_rng(seed)
    t, x, y = trajectories.random_walk(rng, m)
    # θ derived (the direction of travel), v and ω of their own.
    path = trajectories.sampled(t, x, y, v=rng.uniform(-1, 1, m), w=rng.normal(0, 1, m))
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "p.csv"
        trajectories.to_csv(path, f)
        back = trajectories.from_csv(f)
    for c in pathfile.CSV_COLUMNS:
        assert np.array_equal(back.params[c], path.params[c]), c


def test_an_analytic_path_is_written_at_its_own_samples(tmp_path: Path) -> None:
    eight = trajectories.figure_eight()
    f = tmp_path / "eight.csv"
    trajectories.to_csv(eight, f, dt=0.05, duration=30.0)
    back = trajectories.from_csv(f)
    t = back.params["t"]
    assert len(t) == 601 and t[-1] == 600 * 0.05
    got, want = back.sample(t), eight.sample(t)
    for i in (0, 1, 3, 4):  # x, y, v, w: every bit
        np.testing.assert_array_equal(got[:, i], want[:, i])
    # θ: the same heading (the file's is unwrapped into one continuous angle)
    turn = np.remainder(got[:, 2] - want[:, 2] + np.pi, 2 * np.pi) - np.pi
    assert np.max(np.abs(turn)) < 1e-12
    with pytest.raises(ValueError, match="needs dt and duration"):
        trajectories.to_csv(eight, tmp_path / "x.csv")
    with pytest.raises(ValueError, match="dt and duration apply to analytic"):
        trajectories.to_csv(back, tmp_path / "x.csv", dt=0.1)


def test_an_existing_file_is_replaced_only_with_overwrite(tmp_path: Path) -> None:
    f = write(tmp_path / "keep.csv", "mine\n")
    path = trajectories.through_waypoints(U_TURN, robot=BURGER)
    with pytest.raises(OSError):
        trajectories.to_csv(path, f)
    assert f.read_text() == "mine\n"
    trajectories.to_csv(path, f, overwrite=True)
    assert f.read_text().startswith("t,x,y,theta,v,w\n")


def test_ddmr_plan_refuses_a_timed_path_and_an_existing_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from ddmr import cli

    timed = write(tmp_path / "timed.csv", "t,x,y\n0,0,0\n1,1,0\n")
    wp = write(tmp_path / "wp.csv", "x,y\n0,0\n1,0\n2,0.5\n")
    out = write(tmp_path / "out.csv", "mine\n")
    for argv, text in [
        ([str(timed), "-o", str(tmp_path / "x.csv")], "is already a timed path"),
        ([str(wp), "-o", str(out)], f"output {str(out)!r} exists: --overwrite replaces it"),
    ]:
        with pytest.raises(SystemExit) as e:
            cli.main(["plan", *argv])
        assert e.value.code == 2
        assert text in capsys.readouterr().err
    assert out.read_text() == "mine\n"
    assert cli.main(["plan", str(wp), "-o", str(out), "--overwrite"]) == 0
    back = trajectories.from_csv(out)
    direct = trajectories.through_waypoints([(0, 0), (1, 0), (2, 0.5)], robot=BURGER)
    for c in pathfile.CSV_COLUMNS:
        np.testing.assert_array_equal(back.params[c], direct.params[c])
