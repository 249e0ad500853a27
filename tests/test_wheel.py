"""The built wheel installs into a fresh virtualenv and the demo runs there.

Run from a temporary folder, so that nothing of the source tree is importable:
what works here is what a user who ran ``pip install ddmr-*.whl`` gets.
"""

import subprocess
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
#: The test command's pins: the wheel's base dependencies at the locked versions.
LOCK = ROOT / "requirements" / "test.lock"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def fresh_env(tmp_path_factory):
    wheels = sorted(DIST.glob("ddmr-*.whl"))
    if not wheels:
        pytest.skip(f"no wheel in {DIST}: scripts/test builds one with maturin")
    root = tmp_path_factory.mktemp("fresh-venv")
    venv.create(root / "venv", with_pip=True)
    py = root / "venv" / "bin" / "python"
    pins = ["-c", str(LOCK)] if LOCK.exists() else []
    subprocess.run(
        [py, "-m", "pip", "install", "-q", *pins, str(wheels[-1])],
        check=True,
        cwd=root,
        timeout=600,
    )
    return root, py


def test_demo_runs_from_the_installed_wheel(fresh_env):
    root, py = fresh_env
    ddmr_cmd = py.parent / "ddmr"
    out = subprocess.run(
        [ddmr_cmd, "demo"], check=True, cwd=root, capture_output=True, text=True, timeout=300
    ).stdout
    assert "Paper scenario" in out
    # The paper scenario's row at t = 20 s: the error has converged.
    row = next(line for line in out.splitlines() if line.strip().startswith("20.0"))
    assert float(row.split()[-1]) < 1e-9
    assert "time saturated" in out


def test_installed_package_is_the_wheel_not_the_source_tree(fresh_env):
    root, py = fresh_env
    where = subprocess.run(
        [py, "-c", "import ddmr, ddmr._core; print(ddmr.__file__); print(ddmr._core.__file__)"],
        check=True,
        cwd=root,
        capture_output=True,
        text=True,
    ).stdout.split()
    assert all("site-packages" in p for p in where), where
    typed = Path(where[0]).parent
    assert (typed / "py.typed").exists() and (typed / "_core.pyi").exists()
