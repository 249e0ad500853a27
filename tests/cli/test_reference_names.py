"""The named references of ``ddmr run``, ``ddmr sweep`` and ``ddmr compare``:
three tables sized for three uses (a Burger near the emulator's start, the
paper's study, the comparison's wheel-limit stress), but one vocabulary. A
name means the same kind of path wherever a command offers it, and every
name one command offers that another also offers is spelt alike."""

from __future__ import annotations

from ddmr.can.presets import PRESETS, preset
from ddmr.commands.sweep import SWEEP_REFERENCES
from ddmr.experiments.compare import REFERENCES as COMPARE_REFERENCES

#: A name only one table has, and why.
OWN = {"paper": "the paper's constant-(v_r, ω_r) arc: sweep's study", "line": "run's straight line"}


def _kinds() -> dict[str, dict[str, str]]:
    return {
        "run": {n: preset(n).kind for n in PRESETS},
        "sweep": {n: make()[0].kind for n, make in SWEEP_REFERENCES.items()},
        "compare": {n: make().kind for n, make in COMPARE_REFERENCES.items()},
    }


def test_a_name_is_the_same_kind_of_path_in_every_command() -> None:
    tables = _kinds()
    names = set().union(*tables.values())
    for n in sorted(names):
        kinds = {cmd: t[n] for cmd, t in tables.items() if n in t}
        assert len(set(kinds.values())) == 1, (n, kinds)
        assert len(kinds) > 1 or n in OWN, f"{n!r} is offered by {set(kinds)} only"


def test_the_comparison_offers_no_name_the_sweep_lacks() -> None:
    """sweep --trajectory NAME takes each reference compare ranks the laws on."""
    assert set(COMPARE_REFERENCES) <= set(SWEEP_REFERENCES)
