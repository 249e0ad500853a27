"""``--law NAME[:key=value,...]``: every law from one command-line word."""

from __future__ import annotations

import subprocess
import sys

import pytest

import ddmr
from ddmr import controllers
from ddmr.lawspec import parse_law


@pytest.mark.parametrize(
    "spec, want",
    [
        ("scheduled", ddmr.Gains.scheduled(0.9, 85.0)),
        ("scheduled:zeta=0.5,g=10", ddmr.Gains.scheduled(0.5, 10.0)),
        ("pole-placement:zeta=0.6,omega_n=2", ddmr.Gains.pole_placement(0.6, 2.0)),
        ("explicit:k1=1,k2=2,k3=3", ddmr.Gains.explicit(1.0, 2.0, 3.0)),
        ("kanayama:kx=1, ky=2, kth=3", controllers.kanayama(1.0, 2.0, 3.0)),
        ("ramsete:b=2,zeta=0.7", controllers.ramsete(2.0, 0.7)),
        ("ltv:v_max=0.3", controllers.ltv(dt=0.01, v_max=0.3)),
        (
            "ltv:q_x=0.1,q_y=0.2,q_theta=1,r_v=0.5,r_w=1,v_max=0.2,w_max=1,w_nodes=3",
            controllers.ltv((0.1, 0.2, 1.0), (0.5, 1.0), 0.01, 0.2, w_max=1.0, w_nodes=3),
        ),
    ],
)
def test_each_spec_is_the_law_its_constructor_makes(spec: str, want: object) -> None:
    assert parse_law(spec, 0.01) == want


def test_the_ltv_law_is_discretised_for_the_loop_period() -> None:
    assert parse_law("ltv", 0.02) == controllers.ltv(dt=0.02)
    assert parse_law("ltv", 0.02) != controllers.ltv(dt=0.01)


@pytest.mark.parametrize(
    "spec, match",
    [
        ("lqr", "law must be one of scheduled, pole-placement"),
        ("ramsete:c=1", "ramsete takes b, zeta"),
        ("ramsete:b", "ramsete takes b, zeta"),
        ("ramsete:b=fast", "ramsete: b must be a number"),
        ("ramsete:b=nan", "ramsete: b must be finite"),
        ("ramsete:b=2,zeta=3", "zeta must be in"),
    ],
)
def test_bad_specs_name_what_is_wrong(spec: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        parse_law(spec, 0.01)


def test_ddmr_run_answers_a_bad_law_in_one_line() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "ddmr", "run", "--interface", "virtual", "--law", "ltv:v_mx=1"],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "ltv takes q_x" in out.stderr
