"""help() on the binding shows arguments and units; the stubs match the extension."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest

from ddmr import _core

CLASSES = [
    _core.Robot,
    _core.Gains,
    _core.Trajectory,
    _core.Law,
    _core.Controller,
    _core.WheelPair,
    _core.ControlStep,
]


def _public(cls: type) -> list[str]:
    return [n for n in vars(cls) if not n.startswith("_")]


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_public_method_documents_its_arguments(cls: type) -> None:
    assert cls.__doc__ and len(cls.__doc__) > 40
    try:
        ctor = [p for p in inspect.signature(cls).parameters]
    except ValueError:  # no constructor from Python (ControlStep)
        ctor = []
    assert all(p in cls.__doc__ for p in ctor), (cls.__name__, ctor)
    for name in _public(cls):
        doc = getattr(cls, name).__doc__
        assert doc, f"{cls.__name__}.{name} has no docstring"
        try:
            params = inspect.signature(getattr(cls, name)).parameters
        except (ValueError, TypeError):  # properties
            continue
        missing = [p for p in params if p not in ("self", "cls") and p not in doc]
        assert not missing, f"{cls.__name__}.{name}: {missing} not in its docstring"


def test_docs_give_units_and_ranges() -> None:
    assert "rad/s" in _core.Robot.__doc__ and "> 0" in _core.Robot.__doc__
    assert "(0, 1]" in _core.Gains.pole_placement.__doc__
    assert "speed (m/s" in _core.Trajectory.line.__doc__
    assert "dt (float): the control period Ts in s" in _core.Controller.__doc__


@pytest.mark.slow
def test_stubs_match_the_extension(tmp_path) -> None:
    # Run from an empty folder so that the installed ddmr (with its stub) is checked.
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "ddmr._core", "--concise"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout + out.stderr
