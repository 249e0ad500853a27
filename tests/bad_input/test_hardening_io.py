"""Bad input files and values, the way a user's worst day brings them.

Robot files that are not regular files, too big, nested without end, or
hold integers no float can hold; trajectory files that are empty, carry a
byte-order mark, misname a column or give θ in degrees; waypoints that go
there and back; traces that are cut, damaged or not traces at all; DBCs
that are not DBCs; the codec's integers beyond any fixed width. Each is
refused with one line naming what is wrong (``ValueError``, or the codec's
own ``CanCodecError``), never a traceback; from the command line, exit 2.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import can
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ddmr import _core, pathfile, robotfile, trajectories
from ddmr.can.drivers.odrive import protocol
from ddmr.can.drivers.odrive.protocol import CanCodecError

BURGER = robotfile.PRESETS["turtlebot3-burger"]


def ddmr(*args: str, cwd: Path, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ddmr", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def one_line(r: subprocess.CompletedProcess[str], text: str, status: int = 2) -> None:
    assert r.returncode == status, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and text in r.stderr, r.stderr


def burger_text() -> str:
    from importlib import resources

    return resources.files("ddmr.robots").joinpath(BURGER).read_text(encoding="utf-8")


# --- robot files ----------------------------------------------------------------------


def test_a_robot_file_that_is_a_fifo_or_a_device_is_refused_before_reading(tmp_path):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)  # no writer: reading it would block forever
    for path, text in ((fifo, "is not a regular file"), (Path("/dev/zero"), "not a regular")):
        with pytest.raises(ValueError, match=text):
            robotfile.load(path)


def test_a_robot_file_over_the_size_limit_is_refused_before_reading(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text(burger_text() + "#" * robotfile.MAX_FILE_BYTES)
    with pytest.raises(ValueError, match=rf"at most {robotfile.MAX_FILE_BYTES} bytes, got \d+"):
        robotfile.load(big)
    robotfile.load(_write(tmp_path, "ok.toml", burger_text()))  # the same file, short: loads


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


#: Every numeric key of the shipped robot file, and how to set it in TOML.
NUMERIC_KEYS = [
    ("robot", "wheel_radius"),
    ("robot", "wheel_separation"),
    ("robot", "max_wheel_speed"),
    ("drives", "gear_ratio"),
    ("drives", "encoder_cpr"),
    ("controller", "rate"),
    ("controller", "zeta"),
    ("controller", "g"),
]


@pytest.mark.parametrize(("table", "key"), NUMERIC_KEYS)
@pytest.mark.parametrize("digits", [400, 4000])
def test_an_integer_too_big_for_a_float_is_one_line_naming_its_key(table, key, digits, tmp_path):
    text = re.sub(rf"(?m)^{key} = \S+", f"{key} = 1{'0' * digits}", burger_text())
    assert text != burger_text()
    p = _write(tmp_path, "big.toml", text)
    with pytest.raises(ValueError) as e:
        robotfile.load(p)
    assert not isinstance(e.value, OverflowError)
    assert f"{table}.{key}" in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize(
    "value",
    ["[" * 100_000 + "]" * 100_000, "{a = " * 10_000 + "1" + "}" * 10_000],
    ids=["arrays", "inline-tables"],
)
def test_nesting_deeper_than_the_parser_can_go_is_one_line(value, tmp_path):
    p = _write(tmp_path, "deep.toml", f"deep = {value}\n")
    with pytest.raises(ValueError, match="nested too deep"):
        robotfile.load(p)


@pytest.mark.parametrize(
    ("edit", "text"),
    [
        (("direction = 1 }", "direction = -1.0 }"), "right.direction must be 1 or -1, got -1.0"),
        (("direction = 1 }", "direction = 1.0 }"), "right.direction must be 1 or -1, got 1.0"),
        (("node = 1,", "node = 1.0,"), "right.node must be an integer in 0..=63, got 1.0"),
        (("encoder_cpr = 8192", "encoder_cpr = 8192.0"), "encoder_cpr must be an integer"),
    ],
)
def test_integers_only_where_integers_are_meant(edit, text, tmp_path):
    body = burger_text()
    i = body.rindex(edit[0])  # the right wheel's (the last one)
    p = _write(tmp_path, "r.toml", body[:i] + edit[1] + body[i + len(edit[0]) :])
    with pytest.raises(ValueError, match=re.escape(text)):
        robotfile.load(p)


def test_bad_robot_files_from_the_command_line_are_one_line_exit_2(tmp_path):
    os.mkfifo(tmp_path / "fifo.toml")
    _write(tmp_path, "big.toml", burger_text().replace("g = 85.0", "g = 1" + "0" * 400))
    _write(tmp_path, "deep.toml", "a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    mirrored = burger_text()
    i = mirrored.rindex("direction = 1 }")
    _write(tmp_path, "dir.toml", mirrored[:i] + "direction = -1.0 }" + mirrored[i + 15 :])
    for name, text in (
        ("fifo.toml", "is not a regular file"),
        ("/dev/zero", "is not a regular file"),
        ("big.toml", "controller.g must be a number a float can hold"),
        ("deep.toml", "nested too deep"),
        ("dir.toml", "right.direction must be 1 or -1, got -1.0"),
    ):
        r = ddmr("run", "--interface", "virtual", "--emulate", "--robot", name, cwd=tmp_path)
        one_line(r, text)


# --- trajectory files and waypoints --------------------------------------------

#: An arc of radius 0.5 m in steps of 22.5°, as a path file in degrees would hold: sample
#: i at polar angle 22.5°·i, heading along the arc.
ARC_T = np.arange(7.0)
ARC_ANGLE = np.deg2rad(22.5 * np.arange(7))
ARC_X, ARC_Y = 0.5 * np.sin(ARC_ANGLE), 0.5 * (1 - np.cos(ARC_ANGLE))


def _csv(path: Path, header: str, cols: list[np.ndarray], bom: bool = False) -> Path:
    rows = "\n".join(",".join(repr(float(c[i])) for c in cols) for i in range(len(cols[0])))
    path.write_text(("\ufeff" if bom else "") + header + "\n" + rows + "\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("text", ["", "\n", "  \n\n \n"], ids=["empty", "newline", "blank"])
def test_an_empty_trajectory_file_is_one_line(text, tmp_path):
    p = tmp_path / "empty.csv"
    p.write_text(text)
    with pytest.raises(ValueError, match="is empty: it needs a header t,x,y"):
        trajectories.from_csv(p)


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    plain = trajectories.from_csv(_csv(tmp_path / "a.csv", "t,x,y", [ARC_T, ARC_X, ARC_Y]))
    bom = trajectories.from_csv(_csv(tmp_path / "b.csv", "t,x,y", [ARC_T, ARC_X, ARC_Y], True))
    times = np.linspace(0, 6, 61)
    assert np.array_equal(plain.sample(times), bom.sample(times))


@pytest.mark.parametrize(
    ("header", "text"),
    [
        ("t,x,y,thetaa", "unknown column 'thetaa'"),
        ("t,x,y,omega", "unknown column 'omega'"),
        ("t,x,y,x", "column x given more than once"),
        ("t,x,y, T", "unknown column 'T'"),
    ],
)
def test_unknown_or_repeated_columns_are_named(header, text, tmp_path):
    p = _csv(tmp_path / "c.csv", header, [ARC_T, ARC_X, ARC_Y, ARC_Y])
    with pytest.raises(ValueError, match=re.escape(text)):
        trajectories.from_csv(p)


@given(
    scale=st.floats(0.1, 10.0),
    step=st.sampled_from([5.0, 10.0, 15.0, 22.5, 30.0, 45.0, 60.0, 90.0]),
    turn=st.floats(-math.pi, math.pi),
    reverse=st.booleans(),
)
def test_theta_in_degrees_is_refused_naming_the_column_and_radians_pass(scale, step, turn, reverse):
    """An arc in steps of ``step``° (rotated by ``turn``, driven forward or
    backing up): θ in degrees is refused, the same θ in radians passes.

    The steps are the round ones paths use. Some others make degrees read
    as radians nearly right by coincidence (32 rad is five turns and 33.5°,
    close to 32°), and such a column is rightly not called degrees: radians
    explain it almost as well."""
    n = 8
    ang = np.deg2rad(step * np.arange(n))
    x = scale * np.sin(ang)
    y = scale * (1 - np.cos(ang))
    c, s = math.cos(turn), math.sin(turn)
    x, y = c * x - s * y, s * x + c * y
    heading = ang + turn + (math.pi if reverse else 0.0)
    t = np.arange(float(n))
    with pytest.raises(ValueError, match=r"column theta looks like degrees.*give theta in radians"):
        pathfile.check_heading_units(x, y, np.rad2deg(heading), "f")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # radians, confirmed by the path: no complaint
        pathfile.check_heading_units(x, y, heading, "f")
    trajectories.sampled(t, x, y, theta=heading)


def test_theta_in_degrees_from_the_command_line_is_one_line(tmp_path):
    _csv(tmp_path / "deg.csv", "t,x,y,theta", [ARC_T, ARC_X, ARC_Y, 22.5 * np.arange(7)])
    r = ddmr("run", "--interface", "virtual", "--emulate", "--trajectory", "deg.csv", cwd=tmp_path)
    one_line(r, "deg.csv': column theta looks like degrees")


def test_a_path_that_never_moves_or_a_heading_of_its_own_is_not_refused():
    t = np.arange(5.0)
    still = np.zeros(5)
    # Turning in place: nothing to compare with, so not refused; but 90 rad
    # is far more often 90°, so it is warned about.
    with pytest.warns(UserWarning, match=r"theta may be in degrees \(\|theta\| reaches 90"):
        pathfile.check_heading_units(still, still, np.full(5, 90.0), "f")
    # θ that matches neither reading (a reference may ask for a heading of its
    # own): north at 0.5 rad, or 0.5°: neither refused nor warned about.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pathfile.check_heading_units(still, t, np.full(5, 0.5), "f")


def test_run_and_sweep_read_an_existing_file_whatever_its_name(tmp_path):
    _csv(tmp_path / "UPPER.CSV", "t,x,y,theta", [ARC_T, ARC_X, ARC_Y, np.deg2rad(22.5) * ARC_T])
    (tmp_path / "path.txt").write_text((tmp_path / "UPPER.CSV").read_text())
    for name in ("UPPER.CSV", "path.txt"):
        assert trajectories.is_path_file(str(tmp_path / name))
        r = ddmr(
            "run", "--interface", "virtual", "--emulate", "--trajectory", name,
            "--duration", "0.2", "--quiet", cwd=tmp_path,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        s = ddmr(
            "sweep", "--trajectory", name, "--zeta", "0.6", "--omega-n", "2", "--duration", "1",
            cwd=tmp_path,
        )  # fmt: skip
        assert s.returncode == 0, s.stderr
    assert not trajectories.is_path_file("figure-eight")


@pytest.mark.parametrize(
    ("points", "named"),
    [
        ([(0, 0), (1, 0), (0, 0)], "points 0 (0.0, 0.0), 1 (1.0, 0.0), 2 (0.0, 0.0)"),
        ([(0, 0), (1, 1), (2, 2), (1.5, 1.5)], "points 1 (1.0, 1.0), 2 (2.0, 2.0), 3 (1.5, 1.5)"),
        ([(3, 0), (2, 0), (5, 0), (5, 5)], "points 0 (3.0, 0.0), 1 (2.0, 0.0), 2 (5.0, 0.0)"),
    ],
)
def test_waypoints_that_go_there_and_back_are_named(points, named):
    with pytest.raises(ValueError, match="go there and back") as e:
        trajectories.through_waypoints(points, 0.2, 0.3, _core.Robot.turtlebot3_burger())
    assert named in str(e.value)
    assert "must be finite" not in str(e.value)


def test_waypoints_that_turn_sharply_but_not_back_still_plan():
    burger = _core.Robot.turtlebot3_burger()
    path = trajectories.through_waypoints([(0, 0), (1, 0), (0, 0.05)], 0.2, 0.3, burger)
    assert np.all(np.isfinite(path.sample(np.linspace(0, path.params["t"][-1], 200))))


# --- ddmr decode -----------------------------------------------------------------


@pytest.fixture(scope="module")
def traces(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A short emulated run traced as .log and as .blf."""
    d = tmp_path_factory.mktemp("traces")
    out = {}
    for suffix in (".log", ".blf"):
        r = ddmr(
            "run", "--interface", "virtual", "--channel", f"decode{suffix}", "--emulate",
            "--duration", "0.2", "--quiet", "--trace", f"t{suffix}", cwd=d,
        )  # fmt: skip
        assert r.returncode == 0, r.stderr
        out[suffix] = d / f"t{suffix}"
    return out


def test_a_torn_last_record_is_reported_as_torn_not_decoded(traces, tmp_path):
    whole = traces[".log"].read_text()
    lines = whole.splitlines(keepends=True)
    torn = tmp_path / "torn.log"
    torn.write_text("".join(lines[:-1]) + lines[-1][:20])  # cut mid-record, as a full disk does
    full = ddmr("decode", str(traces[".log"]), cwd=tmp_path)
    r = ddmr("decode", str(torn), cwd=tmp_path)
    assert r.returncode == 0 and "Traceback" not in r.stderr
    assert r.stdout.splitlines() == full.stdout.splitlines()[:-1]  # every complete frame
    assert r.stderr.count("\n") == 1
    assert f"torn record (line {len(lines)}:" in r.stderr and "not decoded" in r.stderr
    assert "undecodable" not in r.stdout


def test_a_malformed_record_is_an_error_naming_its_line(traces, tmp_path):
    lines = traces[".log"].read_text().splitlines(keepends=True)
    bad = tmp_path / "bad.log"
    bad.write_text("".join(lines[:4]) + lines[4][:20] + "\n" + "".join(lines[5:]))
    one_line(ddmr("decode", str(bad), cwd=tmp_path), "line 5 is not a candump record")


def test_a_candump_record_without_its_direction_flag_is_not_taken_for_rx(traces, tmp_path):
    lines = traces[".log"].read_text().splitlines()
    plain = tmp_path / "plain.log"  # as `candump -l` writes it: no R/T
    plain.write_text("".join(line.rsplit(" ", 1)[0] + "\n" for line in lines))
    r = ddmr("decode", str(plain), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = r.stdout.splitlines()
    assert len(out) == len(lines)
    assert all(line.split()[1] == "??" for line in out)


@pytest.mark.parametrize("cut", ["empty", "1-byte", "half", "random"])
def test_a_cut_or_foreign_blf_is_one_line_or_reported_torn(cut, traces, tmp_path):
    data = traces[".blf"].read_bytes()
    body = {
        "empty": b"",
        "1-byte": data[:1],
        "half": data[: len(data) // 2],
        "random": np.random.default_rng(22).bytes(4096),
    }[cut]
    p = tmp_path / f"{cut}.blf"
    p.write_bytes(body)
    r = ddmr("decode", str(p), cwd=tmp_path)
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    if cut == "half":  # the frames before the cut, then the cut said
        assert r.returncode == 0
        whole = ddmr("decode", str(traces[".blf"]), cwd=tmp_path).stdout.splitlines()
        got = r.stdout.splitlines()
        assert 0 < len(got) < len(whole) and got == whole[: len(got)]
        assert f"its header says {len(data)} bytes, the file has {len(body)}" in r.stderr
    else:
        one_line(r, "not a BLF file")


def test_a_dbc_that_is_not_a_dbc_is_one_line(traces, tmp_path):
    dbc = tmp_path / "random.dbc"
    dbc.write_bytes(np.random.default_rng(1).bytes(300))
    one_line(ddmr("decode", str(traces[".log"]), "--dbc", str(dbc), cwd=tmp_path), "random.dbc")


def test_frames_that_are_not_can_simple_say_what_they_are(tmp_path):
    log = tmp_path / "odd.log"
    log.write_text(
        "(1.0) can0 1234567D#0102 R\n"  # 29-bit id ending in 0x0D, as Set_Input_Vel's
        "(1.1) can0 00D##10000000000000000 T\n"  # CAN FD on Set_Input_Vel's id
        "(1.2) can0 00D#R T\n"  # RTR of a command
        "(1.3) can0 009#R T\n"  # RTR of a readable message: a request
    )
    r = ddmr("decode", str(log), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ext, fd, rtr_cmd, request = r.stdout.splitlines()
    assert "29-bit id, not CAN Simple" in ext and "Set_Input_Vel" not in ext
    assert "CAN FD frame, not CAN Simple" in fd and "Set_Input_Vel" not in fd
    assert "Set_Input_Vel not CAN Simple" in rtr_cmd and "cannot be requested" in rtr_cmd
    assert "request" not in rtr_cmd.split("(")[0]
    assert "Get_Encoder_Estimates request (RTR)" in request
    # The protocol's own word agrees: the codec refuses the RTR of a command.
    with pytest.raises(CanCodecError, match="cannot be requested"):
        protocol.decode(
            can.Message(arbitration_id=0x00D, is_extended_id=False, is_remote_frame=True)
        )


# --- the codec's integers ---------------------------------------------------------------

HUGE = st.integers(min_value=2**63, max_value=2**200) | st.integers(
    max_value=-(2**63), min_value=-(2**200)
)


@given(node=HUGE | st.integers(64, 2**62) | st.integers(-(2**62), -1))
def test_an_out_of_range_node_is_the_codecs_error_naming_it(node):
    for call in (
        lambda: protocol.encode("Set_Axis_State", node, state=8),
        lambda: protocol.set_input_vel(node, 1.0),
        lambda: _core.can_encode("Heartbeat", node, None, True),
    ):
        with pytest.raises(CanCodecError, match=r"node_id must be in 0\.\.=63") as e:
            call()
        assert not isinstance(e.value, OverflowError)


@given(ident=HUGE | st.integers(2**32, 2**62) | st.integers(-(2**62), -1))
def test_an_out_of_range_arbitration_id_is_the_codecs_error_naming_it(ident):
    with pytest.raises(CanCodecError, match=r"arbitration_id must be in 0\.\.=0xFFFFFFFF"):
        _core.can_decode(ident, b"", False)


def test_the_codec_still_takes_numpy_integers_and_refuses_bools_and_floats():
    assert protocol.encode("Set_Axis_State", np.int64(3), state=8).arbitration_id == 3 << 5 | 7
    for bad in (True, 1.0, "1", None):
        with pytest.raises(TypeError, match="node_id must be an integer"):
            protocol.encode("Set_Axis_State", bad, state=8)  # type: ignore[arg-type]
