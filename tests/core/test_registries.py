"""The registries are complete and tell the truth about their instances.

Every kind the core has (asked of the core, never listed here) has an
entry in :data:`ddmr.laws.FAMILIES`, :data:`ddmr.laws.GAIN_FORMS` or
:data:`ddmr.trajectories.FAMILIES`; each entry's standard instances and
random generator, and the tests' strategy for the kind, give instances of
that kind; and each entry's prose names only parameters its kind has.
"""

from __future__ import annotations

import kind_strategies
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ddmr import _core, laws, parity, trajectories

REGISTRIES = {
    "law": (_core.law_kinds, laws.FAMILIES, laws.kind_of),
    "gain form": (_core.gain_kinds, laws.GAIN_FORMS, lambda g: g.kind),
    "trajectory": (_core.trajectory_kinds, trajectories.FAMILIES, lambda t: t.kind),
}


@pytest.mark.parametrize("family", REGISTRIES)
def test_every_kind_of_the_core_has_an_entry(family):
    kinds, registry, _ = REGISTRIES[family]
    missing = [k for k in kinds() if k not in registry]
    assert not missing, f"{family} kinds of the core with no registry entry: {missing}"
    assert list(registry) == list(kinds()), "entries in the core's order, none extra"
    assert all(entry.kind == key for key, entry in registry.items())


def _entries() -> list:
    return [
        pytest.param(entry, kind_of, id=f"{family}:{key}")
        for family, (_, registry, kind_of) in REGISTRIES.items()
        for key, entry in registry.items()
    ]


@pytest.mark.parametrize(("entry", "kind_of"), _entries())
def test_random_instances_are_of_their_kind(entry, kind_of):
    rng = np.random.default_rng(9)
    for _ in range(20):
        assert kind_of(entry.random(rng)) == entry.kind


STRATEGIES = {
    "law": kind_strategies.LAWS,
    "gain form": kind_strategies.GAIN_FORMS,
    "trajectory": kind_strategies.TRAJECTORIES,
}


@pytest.mark.parametrize(
    ("family", "kind"), [(f, k) for f in REGISTRIES for k in REGISTRIES[f][0]()]
)
@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_strategy_draws_are_of_their_kind(family, kind, data):
    # The tests' strategies are derived from the core's description: every
    # kind of the core has one, and it draws values of that kind.
    kind_of = REGISTRIES[family][2]
    assert kind_of(data.draw(STRATEGIES[family][kind])) == kind


@pytest.mark.parametrize(("entry", "kind_of"), _entries())
def test_standard_instances_and_prose_match_the_kind(entry, kind_of):
    rng = np.random.default_rng(1)
    for value in entry.standard().values():
        inst = value[0] if isinstance(value, tuple) else value
        assert kind_of(inst) == entry.kind
    # The prose's symbols are parameters of the kind (read from an instance).
    params = entry.random(rng).params
    assert set(entry.symbols) <= set(params), (entry.kind, set(entry.symbols) - set(params))


def test_the_matrix_is_every_standard_instance():
    names = {n for n, _ in parity.standard_runs(duration=1.0)}
    std_t = [n for f in trajectories.FAMILIES.values() for n in f.standard()]
    std_l = [n for f in laws.FAMILIES.values() for n in f.standard()]
    assert names == {f"{t}/{law}" for t in std_t for law in std_l}


def test_prose_is_read_from_the_instance():
    assert laws.describe(_core.Gains.scheduled(0.9, 85.0)) == (
        "the paper's law with Klančar's scheduled gains (ζ = 0.9, g = 85)"
    )
    assert (
        trajectories.describe(trajectories.circle(1.5, 0.25))
        == "a circle (r = 1.5 m, v = 0.25 m/s)"
    )


def test_every_kind_of_law_can_be_named_on_the_command_line():
    def build(name, spec):
        return laws.build_law(name, {"K": laws.STANDARD_K} if "K" in spec.required else {})

    reachable = {laws.kind_of(build(n, spec)) for n, spec in laws.LAWS.items()}
    assert reachable == set(laws.FAMILIES)


@pytest.mark.parametrize("kind", _core.law_kinds())
def test_every_kind_of_law_is_a_contender_of_the_comparison(kind):
    """``ddmr compare`` ranks every kind: its entry's contenders, or (none
    listed) the kind's defaults under its title; each builds a law of the
    kind for the comparison's references."""
    from ddmr.experiments import compare, extras

    contenders = laws.FAMILIES[kind].contenders()
    assert contenders
    assert {c.name for c in contenders} <= {c.name for c in compare.CONTENDERS}
    ref = trajectories.circle(1.0, 0.2)
    for c in contenders:
        if c.needs is None or extras.installed(c.needs):
            assert laws.kind_of(c.build(ref)) == kind, c.name
    if laws.FAMILIES[kind].compare is None:
        [c] = contenders
        assert c.name == laws.FAMILIES[kind].title
        assert c.build(ref) == _core.Law.make(kind)
