"""Robot files: the presets are the robots they name, every wrong value is refused by name."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ddmr import Gains, Robot
from ddmr.robotfile import PRESETS, load, preset

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "geared_robot.toml"


def test_the_burger_preset_is_the_cores_burger():
    rf = preset("turtlebot3-burger")
    core = Robot.turtlebot3_burger()
    assert rf.robot.wheel_radius == core.wheel_radius
    assert rf.robot.half_track == core.half_track and rf.wheel_separation == 0.160
    assert rf.robot.max_wheel_speed == pytest.approx(core.max_wheel_speed, rel=1e-4)
    assert (rf.left.node, rf.right.node, rf.left.direction, rf.right.direction) == (0, 1, 1, 1)
    assert rf.vel_limit is None and rf.current_limit is None  # nothing sent unasked
    law = rf.law()
    assert law.kind == Gains.scheduled(0.9, 85.0).kind and law.at(0.2, 0.1) == pytest.approx(
        Gains.scheduled(0.9, 85.0).at(0.2, 0.1)
    )


def test_every_preset_and_the_example_load():
    for name in PRESETS:
        assert preset(name).robot.wheel_radius == 0.033
    assert preset("turtlebot3_waffle_pi").wheel_separation == 0.287  # underscores accepted
    ex = load(EXAMPLE)
    assert (ex.robot.wheel_radius, ex.wheel_separation, ex.gear_ratio) == (0.08, 0.40, 10.0)
    assert ex.left.direction == -1 and ex.right.direction == 1
    assert ex.vel_limit == 25.0 and ex.emulator["current_limit"] == 20.0
    assert math.isclose(ex.emulator["wheel_inertia"], 10 * 0.08 * 0.08)


GOOD = """\
[robot]
wheel_radius = 0.05
wheel_separation = 0.3

[drives]
left = { node = 2, direction = -1 }
right = { node = 3, direction = 1 }

[controller]
law = "ramsete"
b = 2.0
zeta = 0.7
"""


def test_a_minimal_file_takes_the_defaults(tmp_path):
    p = tmp_path / "r.toml"
    p.write_text(GOOD)
    rf = load(p)
    assert rf.robot.max_wheel_speed is None and rf.gear_ratio == 1.0 and rf.rate == 100.0
    assert rf.encoder_cpr == 8192 and rf.left.node == 2 and rf.law_name == "ramsete"
    assert rf.law().kind == "ramsete"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            ("wheel_radius = 0.05", "wheel_radius = -0.05"),
            "[robot] wheel_radius must be finite and > 0 m, got -0.05",
        ),
        (
            ("wheel_radius = 0.05", 'wheel_radius = "5"'),
            "[robot] wheel_radius must be finite and > 0 m, got '5'",
        ),
        (
            ("wheel_separation = 0.3", "wheel_separation = 0.03"),
            "wheel_separation is the full distance",
        ),
        (
            ("wheel_separation = 0.3", "wheel_seperation = 0.3"),
            "[robot] unknown key wheel_seperation",
        ),
        (("node = 2,", "node = 64,"), "[drives] left.node must be an integer in 0..=63, got 64"),
        (("node = 3,", "node = 2,"), "[drives] left.node and right.node must differ, both are 2"),
        (("direction = -1", "direction = 0"), "[drives] left.direction must be 1 or -1, got 0"),
        (
            ("[drives]", "[drives]\ngear_ratio = 0"),
            "[drives] gear_ratio must be finite and > 0, got 0",
        ),
        (("[drives]", "[drives]\nencoder_cpr = 0"), "[drives] encoder_cpr must be an integer"),
        (
            ("[drives]", "[drives]\nvel_limit = inf"),
            "[drives] vel_limit must be finite and > 0 rev/s, got inf",
        ),
        (('law = "ramsete"', 'law = "pid"'), "[controller] law must be one of scheduled,"),
        (("b = 2.0", "bee = 2.0"), "[controller] law 'ramsete' takes b, zeta, not bee"),
        (("zeta = 0.7", "zeta = 2.0"), "zeta must be in (0, 1]"),
        (
            ("[controller]", "[controller]\nrate = 5000"),
            "[controller] rate must be in [1, 1000] Hz",
        ),
        (
            ("[controller]", "[emulator]\nvel_gain = -1\n[controller]"),
            "[emulator] vel_gain must be",
        ),
        (("[robot]", "[robots]"), "unknown table or key robots"),
        (("wheel_radius = 0.05", "wheel_radius = "), "not valid TOML"),
    ],
)
def test_a_wrong_value_is_one_line_naming_file_table_and_key(edit, message, tmp_path):
    p = tmp_path / "robot.toml"
    old, new = edit
    assert old in GOOD
    p.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ValueError) as e:
        load(p)
    text = str(e.value)
    assert "\n" not in text and text.startswith("robot.toml:")
    assert message in text, text


def test_a_missing_file_or_preset():
    with pytest.raises(ValueError, match=r"^cannot read robot file 'nope.toml'"):
        load("nope.toml")
    with pytest.raises(ValueError, match=r"^robot preset must be one of turtlebot3-burger"):
        preset("roomba")


@pytest.mark.parametrize(
    ("limit", "gear", "vel_limit", "refused"),
    [
        (8.0, 20.0, 25.0, True),  # 8 rad/s · 20 / 2π = 25.46 rev/s > 25
        (8.0, 20.0, 25.5, False),
        (2 * math.pi, 1.0, 1.0, False),  # exactly one motor turn a second: allowed
        (2 * math.pi * 1.0001, 1.0, 1.0, True),
    ],
)
def test_a_wheel_limit_the_drives_cannot_reach_is_refused_in_both_units(
    limit, gear, vel_limit, refused, tmp_path
):
    text = GOOD.replace("[robot]", f"[robot]\nmax_wheel_speed = {limit!r}", 1).replace(
        "[drives]",
        f"[drives]\ngear_ratio = {gear!r}\nvel_limit = {vel_limit!r}\ncurrent_limit = 5.0",
        1,
    )
    p = tmp_path / "fast.toml"
    p.write_text(text)
    if not refused:
        assert load(p).vel_limit == vel_limit
        return
    with pytest.raises(ValueError) as e:
        load(p)
    motor = limit / (2 * math.pi) * gear
    assert f"vel_limit {vel_limit:g} rev/s at the motor is below" in str(e.value)
    assert f"{limit:g} rad/s at the wheel is {motor:.4g} rev/s at the motor" in str(e.value)
    assert f"allows {vel_limit / gear * 2 * math.pi:.4g} rad/s at the wheel" in str(e.value)


def test_check_describes_the_example_in_both_units(capsys):
    from ddmr import cli

    example = Path(__file__).resolve().parents[2] / "examples" / "geared_robot.toml"
    assert cli.main(["check", str(example)]) == 0
    out = capsys.readouterr().out
    # 12 rad/s at the wheel through 10:1: 12/2π·10 = 19.1 rev/s at the motor.
    assert "wheel limit: 12 rad/s at the wheel (0.96 m/s), 19.1 rev/s at the motor" in out
    assert "vel_limit 25 rev/s at the motor (15.71 rad/s at the wheel), current_limit 20 A" in out
