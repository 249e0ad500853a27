"""``ddmr compare``'s setup text is generated from its definitions, and docs match it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import ddmr
from ddmr import Robot
from ddmr.experiments import compare as cmp
from ddmr.experiments import compare_text

DOCS = Path(__file__).resolve().parents[2] / "docs" / "comparison.md"


def test_docs_setup_section_is_the_generated_one():
    text = DOCS.read_text()
    start = text.index("## Setup")
    end = text.index("\n## ", start + 1)
    assert text[start:end].rstrip() == compare_text.setup_markdown(), (
        "docs/comparison.md's setup is stale: run ./scripts/experiments"
    )


def test_wheel_share_of_the_circle_is_the_outer_wheels_over_the_limit():
    # Independent truth: the outer wheel turns at (v + ω·b)/r with ω = v/R.
    burger = Robot.turtlebot3_burger()
    v, radius = 0.2, 1.0
    outer = (v + v / radius * burger.half_track) / burger.wheel_radius
    share = round(100 * outer / burger.max_wheel_speed)
    text = compare_text.reference_text(cmp.references()["circle"])
    assert f"wheels at {share} % of" in text
    assert text.startswith("a circle (r = 1 m, v = 0.2 m/s)")


def test_figure_eight_peak_is_klancars():
    # ẋ = aΩcos, ẏ = 2aΩcos(2·): the peak |v| = sqrt(1 + 4)·aΩ at t = 0.
    import math

    peak = math.sqrt(5) * 0.7 * 2 * math.pi / 30.0
    text = compare_text.reference_text(cmp.references()["figure-eight"])
    assert f"peak {peak:.2g} m/s" in text


def test_prose_follows_a_changed_definition(monkeypatch):
    cond = dataclasses.replace(cmp.CONDITIONS[2], radius_scale=1.05)
    assert "wheels 5 % larger" in compare_text.condition_text(cond)
    contenders = (
        dataclasses.replace(
            cmp.CONTENDERS[3], build=lambda ref: ddmr.controllers.ramsete(3.0, 0.5)
        ),
    )
    monkeypatch.setattr(cmp, "CONTENDERS", contenders)
    assert "Laws: RAMSETE (b = 3, ζ = 0.5)." in compare_text.setup_markdown()
