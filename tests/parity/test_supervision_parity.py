"""The firmware's supervision (``ddmr_core::supervision``, counted in ticks)
against the host's (``ddmr.can.supervision``, on its clock): the same
reports, tick by tick, must stop the run with the same fault, on the same
axis, at the same tick.

The core is reached through ``ddmr._core.supervise``, which feeds it a whole
run; the host's checks get the same reports through real
:class:`~ddmr.can.axis.Axis` objects. Reports arrive half a period before
the tick they count for, start-up saw both heartbeats a period earlier
still, and the period is 1/128 s, so every time the host subtracts is exact
and its seconds-based limits fall between ticks, never on one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ddmr import _core
from ddmr.can.axis import Axis, AxisBus
from ddmr.can.drivers import Encoder, Status
from ddmr.can.supervision import Fault, Supervisor, SupervisorLimits

DT = 1.0 / 128
CLOSED_LOOP, IDLE = 8, 1  #: ODrive's axis states

#: One report: ("heartbeat", axis, armed, faults) or ("estimate", axis, pos, vel).
Report = tuple[str, int, object, object]
Tick = tuple[list[Report], tuple[float, float] | None]


@dataclass(frozen=True)
class Limits:
    vel_limit: float
    stale_ticks: int
    follow_tolerance: float
    follow_ticks: int
    jump_margin: float
    heartbeat_ticks: int

    def host(self) -> SupervisorLimits:
        return SupervisorLimits(
            dt=DT,
            vel_limit=self.vel_limit,
            stale_ticks=self.stale_ticks,
            follow_tolerance=self.follow_tolerance,
            follow_ticks=self.follow_ticks,
            jump_margin=self.jump_margin,
            send_error_limit=1,  # never reached: no send is refused here
            send_error_ticks=1,
            heartbeat_timeout=self.heartbeat_ticks * DT,
        )


def core_trip(lim: Limits, ticks: list[Tick]) -> tuple[int, Fault, int] | None:
    out = _core.supervise(
        DT,
        lim.vel_limit,
        lim.stale_ticks,
        lim.follow_tolerance,
        lim.follow_ticks,
        lim.jump_margin,
        lim.heartbeat_ticks,
        ticks,
    )
    return None if out is None else (out[0], Fault(out[1]), out[2])


def host_trip(lim: Limits, ticks: list[Tick]) -> tuple[int, Fault, int] | None:
    """The host's Supervisor on the same reports; the axis read from the
    trip's reason, which names it."""
    ab = AxisBus(None)  # nothing is sent
    axes: tuple[Axis, Axis] = (ab.axis(1, "right"), ab.axis(0, "left"))
    for a in axes:  # start-up: both heartbeats, a period before tick 0's
        a.handle(Status(a.node, CLOSED_LOOP, True, False, 0), -1.5 * DT)
    sup = Supervisor(axes, lim.host())
    for k, (reports, commands) in enumerate(ticks):
        t = (k - 0.5) * DT
        for kind, i, x, y in reports:
            a = axes[i]
            if kind == "heartbeat":
                armed = bool(x)
                state = CLOSED_LOOP if armed else IDLE
                a.handle(Status(a.node, state, armed, not armed, int(y)), t)
            else:
                a.handle(Encoder(a.node, float(x), float(y)), t)
        trip = sup.before_step(k, k * DT, 0)
        if trip is not None:
            names = [f"{a.name} (node {a.node})" in trip.reason for a in axes]
            assert names.count(True) == 1, trip.reason
            return k, trip.fault, names.index(True)
        if commands is not None:
            for a, c in zip(axes, commands):
                sup.commanded(a, c)
    return None


def f32(x: float) -> float:
    return float(np.float32(x))


@st.composite
def limits(draw: st.DrawFn) -> Limits:
    vl = draw(st.sampled_from([2.0, 10.0, 37.5]))
    return Limits(
        vel_limit=vl,
        stale_ticks=draw(st.integers(1, 6)),
        follow_tolerance=draw(st.sampled_from([0.05, 0.25, 1.0])) * vl,
        follow_ticks=draw(st.integers(1, 8)),
        jump_margin=draw(st.sampled_from([1.0, 2.0])),
        heartbeat_ticks=draw(st.integers(1, 12)),
    )


@st.composite
def runs(draw: st.DrawFn) -> tuple[Limits, list[Tick]]:
    """Limits and up to 80 ticks of reports: mostly healthy, with silences,
    bad heartbeats, wheels off their command, jumps and non-finite values
    mixed in at the rates that let each check fire in some runs."""
    lim = draw(limits())
    vl = lim.vel_limit
    pos = [0.0, 0.0]
    cmd = [0.0, 0.0]
    ticks: list[Tick] = []
    for _ in range(draw(st.integers(1, 80))):
        reports: list[Report] = []
        for i in draw(st.permutations([0, 1])):
            for _ in range(draw(st.sampled_from([1] * 8 + [0, 0, 2]))):
                armed = draw(st.sampled_from([True] * 80 + [False]))
                faults = draw(st.sampled_from([0] * 80 + [1, 0x800]))
                reports.append(("heartbeat", i, armed, faults))
            for _ in range(draw(st.sampled_from([1] * 12 + [0, 2]))):
                how = draw(st.sampled_from(["follow"] * 40 + ["any"] * 2 + ["jump", "nan"]))
                if how == "nan":
                    p, v = draw(st.sampled_from([(np.nan, 0.0), (0.0, np.inf), (np.inf, 1.0)]))
                    reports.append(("estimate", i, p, v))
                    continue
                if how == "follow":
                    v = f32(cmd[i] + draw(st.floats(-1.2, 1.2)) * lim.follow_tolerance)
                else:
                    v = f32(draw(st.floats(-2.5 * vl, 2.5 * vl)))
                scale = 60.0 if how == "jump" else 1.5
                pos[i] = f32(pos[i] + draw(st.floats(-scale, scale)) * vl * DT)
                reports.append(("estimate", i, pos[i], v))
        commands = None
        if draw(st.booleans()) or ticks:
            cmd = [f32(draw(st.floats(-1.5 * vl, 1.5 * vl))) for _ in range(2)]
            commands = (cmd[0], cmd[1])
        ticks.append((reports, commands))
    return lim, ticks


@settings(max_examples=200, deadline=None)
@given(runs())
def test_the_core_and_the_host_stop_at_the_same_tick_for_the_same_reason(
    run: tuple[Limits, list[Tick]],
) -> None:
    lim, ticks = run
    assert core_trip(lim, ticks) == host_trip(lim, ticks)


HEALTHY = Limits(10.0, 3, 2.5, 4, 2.0, 5)


def _tick(
    beats: list[Report], *estimates: Report, commands: tuple[float, float] | None = (0.0, 0.0)
) -> Tick:
    return [*beats, *estimates], commands


def _beat(*axes: int, armed: bool = True, faults: int = 0) -> list[Report]:
    return [("heartbeat", i, armed, faults) for i in axes]


def _est(i: int, pos: float = 0.0, vel: float = 0.0) -> Report:
    return ("estimate", i, pos, vel)


BOTH = _beat(0, 1)
#: Hand-made runs and the trip each must give (tick, fault, axis), counted
#: from the limits of HEALTHY: heartbeat 5 ticks, stale 3, follow 4 of
#: 2.5 rev/s, 20 rev/s the most a wheel can turn.
CASES = {
    "healthy": ([_tick(BOTH, _est(0), _est(1))] * 30, None),
    "heartbeat lost": (
        [_tick(BOTH if k < 3 else _beat(0), _est(0), _est(1)) for k in range(30)],
        (2 + 5, Fault.HEARTBEAT_LOST, 1),
    ),
    "axis error": (
        [_tick(BOTH, _est(0), _est(1))] * 7
        + [_tick([*_beat(0, faults=0x800), *_beat(0)], _est(0), _est(1))],
        (7, Fault.DRIVE_ERROR, 0),
    ),
    "stale": (
        [_tick(BOTH, _est(0), *([_est(1)] if k < 10 else [])) for k in range(30)],
        (9 + 3, Fault.STALE_FEEDBACK, 1),
    ),
    "non-finite": (
        [_tick(BOTH, _est(0), _est(1))] * 4 + [_tick(BOTH, _est(0, np.nan), _est(0), _est(1))],
        (4, Fault.IMPLAUSIBLE_FEEDBACK, 0),
    ),
    "jump": (
        # 20 rev/s over 1 tick + 3 ticks of slack: 0.625 rev is the most
        [_tick(BOTH, _est(0), _est(1, p)) for p in (0.0, 0.625, 1.3)],
        (2, Fault.IMPLAUSIBLE_FEEDBACK, 1),
    ),
    "not following": (
        [_tick(BOTH, _est(0, 0.0, 4.0), _est(1), commands=(7.0, 0.0))] * 3
        + [_tick(BOTH, _est(0, 0.0, 4.0), _est(1), commands=(12.0, 0.0))] * 5,
        # 7 -> 4 is 3 off from tick 1 on (tick 0 had no command yet); the
        # clamp holds 12 at 10, still 6 off: the fourth tick off is tick 4
        (4, Fault.NOT_FOLLOWING, 0),
    ),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_each_fault_is_found_where_the_limits_say(case: str) -> None:
    ticks, want = CASES[case]
    assert host_trip(HEALTHY, ticks) == want
    assert core_trip(HEALTHY, ticks) == want


def test_a_malformed_report_is_refused_naming_its_shape() -> None:
    with pytest.raises(ValueError, match="heartbeat"):
        _core.supervise(DT, 10.0, 3, 2.5, 4, 2.0, 5, [([("stop", 0, 1.0, 2.0)], None)])
    with pytest.raises(ValueError, match="stale_ticks"):
        _core.supervise(DT, 10.0, 0, 2.5, 4, 2.0, 5, [])
