"""PNG figures (matplotlib, headless): paths, errors, wheel speeds, poles."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np

from ddmr import outputs
from ddmr.simulation import SimResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _pyplot() -> ModuleType:
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed, none assumed
    import matplotlib.pyplot as plt

    return plt


def paths(results: Mapping[str, SimResult], out: str | Path, title: str) -> Path:
    """x–y paths of each run over its reference (the first run's), each
    run's start marked; ``title`` says what ran (reference, robot, start)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    first = next(iter(results.values()))
    ax.plot(first.q_ref[:, 0], first.q_ref[:, 1], "k--", lw=1, label="reference")
    for label, r in results.items():
        ax.plot(r.q[:, 0], r.q[:, 1], lw=1.2, label=label)
        ax.plot(r.q[0, 0], r.q[0, 1], "o", ms=3, color=ax.lines[-1].get_color())
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal")
    _title(ax, title)
    ax.legend(fontsize=7)
    return _save(fig, out)


#: The smallest |error| the error plots show (m, rad): below it, a run has
#: converged to rounding, and a log axis would spend its decades on noise.
ERROR_FLOOR = 1e-9


def errors(results: Mapping[str, SimResult], out: str | Path, title: str) -> Path:
    """|e1|, |e2|, |e3| over time on log axes (labelled decades, floored at
    :data:`ERROR_FLOOR`): convergence reads as a slope, and every tick as
    a number."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    for label, r in results.items():
        for i, ax in enumerate(axes):
            ax.plot(r.t, np.maximum(np.abs(r.e[:, i]), ERROR_FLOOR), lw=1, label=label)
    for ax, name in zip(axes, ("|e1| [m]", "|e2| [m]", "|e3| [rad]")):
        ax.set_yscale("log")
        ax.set_ylim(bottom=ERROR_FLOOR)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3, which="major")
    _title(axes[0], title)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    return _save(fig, out)


def wheels(
    results: Mapping[str, SimResult], out: str | Path, limit: float | None, title: str
) -> Path:
    """Commanded wheel speeds, right wheel above and left below, with the
    wheel limit (dashed) if there is one; one legend, beside the panels."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for label, r in results.items():
        for ax, i in zip(axes, (0, 1)):
            ax.plot(r.t, r.wheel[:, i], lw=1, label=label)
    for ax, side in zip(axes, ("right", "left")):
        if limit is not None:
            for s in (1, -1):
                ax.axhline(s * limit, color="k", lw=0.8, ls="--")
        ax.set_ylabel(f"{side} wheel [rad/s]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    shown = "" if limit is None else f" (limit ±{limit:.3g} rad/s dashed)"
    _title(axes[0], title + shown)
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, out)


def poles(sets: Sequence[tuple[str, np.ndarray]], out: str | Path, title: str) -> Path:
    """Pole map: each set of closed-loop poles in the complex plane."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    markers = "oxs^v+*D"
    for i, (label, p) in enumerate(sets):
        ax.plot(np.real(p), np.imag(p), markers[i % len(markers)], label=label, ms=6, mfc="none")
    ax.axvline(0, color="k", lw=0.8)
    ax.set(xlabel="Re(s) [1/s]", ylabel="Im(s) [rad/s]")
    _title(ax, title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, out)


def _title(ax: Any, text: str) -> None:
    """``text`` as the panel's title, each of its lines wrapped to fit the figure."""
    import textwrap

    lines = [w for part in text.split("\n") for w in textwrap.wrap(part, 80)]
    ax.set_title("\n".join(lines), fontsize=9)


def _save(fig: Figure, out: str | Path) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    with outputs.replacing(out) as tmp:  # never a half-written PNG
        fig.savefig(tmp, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return out
