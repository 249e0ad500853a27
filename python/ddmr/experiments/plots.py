"""PNG figures (matplotlib, headless): paths, errors, wheel speeds, poles."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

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


def paths(results: Mapping[str, SimResult], out: str | Path, title: str = "") -> Path:
    """x–y paths of each run over its reference (the first run's)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    first = next(iter(results.values()))
    ax.plot(first.q_ref[:, 0], first.q_ref[:, 1], "k--", lw=1, label="reference")
    for label, r in results.items():
        ax.plot(r.q[:, 0], r.q[:, 1], lw=1.2, label=label)
        ax.plot(r.q[0, 0], r.q[0, 1], "o", ms=3, color=ax.lines[-1].get_color())
    ax.set(xlabel="x [m]", ylabel="y [m]", title=title, aspect="equal")
    ax.legend(fontsize=7)
    return _save(fig, out)


def errors(results: Mapping[str, SimResult], out: str | Path, title: str = "") -> Path:
    """e1, e2, e3 over time, on a symmetric-log scale to show convergence."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True)
    for label, r in results.items():
        for i, ax in enumerate(axes):
            ax.plot(r.t, r.e[:, i], lw=1, label=label)
    for ax, name in zip(axes, ("e1 [m]", "e2 [m]", "e3 [rad]")):
        ax.set_yscale("symlog", linthresh=1e-4)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    return _save(fig, out)


def wheels(results: Mapping[str, SimResult], out: str | Path, limit: float | None) -> Path:
    """Commanded wheel speeds, with the wheel limit if there is one."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for label, r in results.items():
        line = ax.plot(r.t, r.wheel[:, 0], lw=1, label=f"{label} right")[0]
        ax.plot(r.t, r.wheel[:, 1], lw=1, ls=":", color=line.get_color(), label=f"{label} left")
    if limit is not None:
        for s in (1, -1):
            ax.axhline(s * limit, color="k", lw=0.8, ls="--")
    ax.set(xlabel="t [s]", ylabel="wheel speed [rad/s]")
    ax.legend(fontsize=6, ncol=2)
    return _save(fig, out)


def poles(sets: Sequence[tuple[str, np.ndarray]], out: str | Path, title: str = "") -> Path:
    """Pole map: each set of closed-loop poles in the complex plane."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    markers = "oxs^v+*D"
    for i, (label, p) in enumerate(sets):
        ax.plot(np.real(p), np.imag(p), markers[i % len(markers)], label=label, ms=6, mfc="none")
    ax.axvline(0, color="k", lw=0.8)
    ax.set(xlabel="Re(s)", ylabel="Im(s)", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, out)


def _save(fig: Figure, out: str | Path) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    with outputs.replacing(out) as tmp:  # never a half-written PNG
        fig.savefig(tmp, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return out
