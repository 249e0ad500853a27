"""The QEMU firmware's matrix is generated from the registries, and is up to date.

``crates/ddmr-fw-qemu/src/matrix.rs`` holds every standard instance of
:mod:`ddmr.parity.standard` as its kind and parameter values; a registry
change without ``python -m ddmr.parity.firmware`` fails here (and the
Cortex-M4F parity test would then compare different runs).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ddmr import parity
from ddmr.firmware.config import arg_literal, f64_literal
from ddmr.parity import firmware

ROOT = Path(__file__).resolve().parents[2]


def test_matrix_rs_is_generated_from_the_registries():
    on_disk = (ROOT / firmware.MATRIX_RS).read_text()
    assert on_disk == firmware.rust_matrix(), (
        "crates/ddmr-fw-qemu/src/matrix.rs is out of date: run python -m ddmr.parity.firmware"
    )


def test_matrix_names_every_standard_run():
    text = firmware.rust_matrix()
    trajs = re.findall(r'^    \("(\w+)", Spec \{ kind: "(\w+)"', text.split("LAWS")[0], re.M)
    laws = re.findall(r'^    \("(\w+)", Spec', text.split("pub static LAWS")[1], re.M)
    runs = {f"{t}/{law}" for t, _ in trajs for law in laws}
    assert runs == {name for name, _ in parity.standard_runs(duration=1.0)}
    assert {kind for _, kind in trajs} == {r.trajectory.kind for _, r in parity.standard_runs(1.0)}


def test_floats_are_written_to_read_back_exactly():
    for x in (0.1, 1e-3, -0.15, 1.015, 2.0**-1074, 1e300, 30.0, -0.0):
        lit = f64_literal(x)
        assert float(lit) == x and ("." in lit or "e" in lit), lit


def test_a_value_the_firmware_cannot_hold_is_refused():
    with pytest.raises(ValueError, match="cannot hold"):
        arg_literal({"x": 1.0})
