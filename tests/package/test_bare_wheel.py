"""A plain ``pip install`` of the wheel, without the ``experiments`` extra.

A user who installs ddmr alone has numpy and the CAN stack, but no
matplotlib, python-control or tqdm (``experiments``) and no Dask
(``cluster``). Every ``ddmr`` subcommand must still
either work or say in one line which extra it needs (exit status 2); none
may end in a traceback. This builds that user's venv from the wheel that
``scripts/test`` leaves in ``dist/`` and runs each command as they would.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LOCK = ROOT / "requirements" / "test.lock"
OPTIONAL = ("matplotlib", "control", "tqdm", "dask", "distributed")
INSTALL = "pip install 'ddmr[experiments]'"

#: Both CAN commands run on python-can's in-process bus, and once on a
#: SocketCAN interface that cannot exist: never on a real bus (can0 could
#: be a robot's), and with defaults otherwise. Where a default would take
#: minutes (parity's 600 s runs) the arguments are cheap ones.
#: (arguments, allowed exit statuses, text that stderr must hold).
COMMANDS = [
    (["--version"], {0}, ""),
    (["--help"], {0}, ""),
    ([], {2}, "a command is required"),
    (["demo"], {0}, ""),
    (["sweep"], {0}, ""),
    (["sweep", "--paper"], {0}, ""),
    (["sweep", "--plots", "img"], {2}, "--plots needs matplotlib, which is not installed: "),
    (["sweep", "--paper", "--plots", "img", "--markdown", "paper.md"], {2}, INSTALL),
    (["sweep", "--monte-carlo", "20", "--duration", "1", "--radius-error", "0.01"], {0}, ""),
    (["sweep", "--monte-carlo", "5", "--cluster", "local"], {2}, "pip install 'ddmr[cluster]'"),
    (
        ["sweep", "--monte-carlo", "5", "--scheduler", "tcp://127.0.0.1:8786"],
        {2},
        "--scheduler needs dask.distributed, which is not installed: pip install 'ddmr[cluster]'",
    ),
    (["compare"], {0}, "the 'placed K' law needs python-control"),
    (["compare", "--plots", "img"], {2}, INSTALL),
    (["parity", "--duration", "1", "--rows", "20"], {0}, ""),
    (["parity", "--math", "platform", "--duration", "1"], {0}, ""),
    (["parity", "--only", "nothing"], {2}, "matches no run"),
    (["run", "--channel", "ddmrnone0"], {2}, "cannot open socketcan bus 'ddmrnone0'"),
    (
        ["run", "--interface", "virtual", "--channel", "bare", "--emulate", "--duration", "2"],
        {0},
        "",
    ),
    (
        # The LTV law's Riccati solution is the core's: no SciPy needed.
        [
            *["run", "--interface", "virtual", "--channel", "bare", "--emulate"],
            *["--duration", "2", "--law", "ltv:v_max=0.3"],
        ],
        {0},
        "",
    ),
    (["emulate", "--channel", "ddmrnone0"], {2}, "cannot open socketcan bus 'ddmrnone0'"),
    (["emulate", "--interface", "virtual", "--channel", "bare", "--duration", "0.5"], {0}, ""),
]


def _wheel() -> Path:
    wheels = sorted((ROOT / "dist").glob("ddmr-*.whl"), key=lambda p: p.stat().st_mtime)
    if not wheels:
        pytest.fail(
            f"no wheel in {ROOT / 'dist'}: build it first "
            "(source scripts/env.sh && build_and_install, or ./scripts/test)",
            pytrace=False,
        )
    return wheels[-1]


def _check(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert r.returncode == 0, f"{' '.join(cmd)} failed:\n{r.stdout}\n{r.stderr}"
    return r


@pytest.fixture(scope="module")
def bare(tmp_path_factory) -> dict[str, str]:
    """A fresh venv holding the wheel and its base dependencies only; its environment."""
    wheel = _wheel()
    venv = tmp_path_factory.mktemp("bare") / "venv"
    _check([sys.executable, "-m", "venv", str(venv)], timeout=120)
    python = venv / "bin" / "python"
    pins = ["-c", str(LOCK)] if LOCK.is_file() else []
    pip = [str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    _check([*pip, str(wheel), *pins], timeout=300)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(venv)
    return env


@pytest.mark.slow
def test_the_venv_is_bare(bare, tmp_path):
    """The premise: ddmr from the fresh venv, and none of the extra's packages."""
    code = (
        "import importlib.util, ddmr; print(ddmr.__file__); "
        f"print([m for m in {OPTIONAL!r} if importlib.util.find_spec(m)])"
    )
    out = _check(["python", "-c", code], env=bare, cwd=tmp_path, timeout=60).stdout.split("\n")
    assert out[0].startswith(bare["VIRTUAL_ENV"])
    assert out[1] == "[]"


@pytest.mark.slow
def test_installed_package_is_the_wheel_not_the_source_tree(bare, tmp_path):
    """Run from a temporary folder, so nothing of the source tree is importable."""
    code = "import ddmr, ddmr._core; print(ddmr.__file__); print(ddmr._core.__file__)"
    where = _check(["python", "-c", code], env=bare, cwd=tmp_path, timeout=60).stdout.split()
    assert all("site-packages" in p for p in where), where
    typed = Path(where[0]).parent
    assert (typed / "py.typed").exists() and (typed / "_core.pyi").exists()


@pytest.mark.slow
def test_the_ltv_law_is_built_without_scipy(bare, tmp_path):
    """controllers.ltv() solves its Riccati equations in the core: in a venv
    without SciPy it builds WPILib's table, and its gains stabilise."""
    code = (
        "import importlib.util, ddmr, numpy as np; "
        "assert importlib.util.find_spec('scipy') is None; "
        "law = ddmr.controllers.ltv(v_max=0.3); "
        "res = ddmr.simulate(ddmr.trajectories.figure_eight(period=45.0), law, "
        "q0=(1.1, 0.8, 0.0), duration=90.0); "
        "print(law.kind, len(law.params['K']), law.params['dt'], res.position_error[-1000:].max())"
    )
    out = _check(["python", "-c", code], env=bare, cwd=tmp_path, timeout=120).stdout.split()
    assert out[:3] == ["ltv", "60", "0.01"]
    assert float(out[3]) < 0.01


@pytest.mark.slow
def test_the_demo_converges_in_the_paper_scenario(bare, tmp_path):
    out = _check(["ddmr", "demo"], env=bare, cwd=tmp_path, timeout=300).stdout
    assert "Paper scenario" in out
    # The paper scenario's row at t = 20 s: the error has converged.
    row = next(line for line in out.splitlines() if line.strip().startswith("20.0"))
    assert float(row.split()[-1]) < 1e-9
    assert "time saturated" in out


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "statuses", "text"), COMMANDS, ids=[" ".join(a) or "(none)" for a, _, _ in COMMANDS]
)
def test_every_command_works_or_names_the_extra(bare, args, statuses, text, tmp_path):
    r = subprocess.run(
        ["ddmr", *args], env=bare, cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode in statuses, (r.returncode, r.stderr)
    assert text in r.stderr
    if r.returncode == 2:
        assert r.stderr.count("\n") == 1 and r.stderr.startswith("ddmr"), r.stderr
        assert r.stdout == ""
    if args[:1] == ["sweep"] and r.returncode == 0:
        assert r.stderr == ""  # progress bar asked for (the default), none without tqdm
    if args[:1] == ["compare"] and r.returncode == 0:
        # One note for the one law left out: python-control's placed K. The
        # LTV law's gains come from the core's Riccati solver: it runs.
        assert r.stderr.count("\n") == 1, r.stderr
        assert "placed K" not in r.stdout and "LTV (LQR)" in r.stdout and "RAMSETE" in r.stdout
    if "--plots" in args:
        assert not (tmp_path / "img").exists()
