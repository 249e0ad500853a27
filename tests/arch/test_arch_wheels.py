"""The x86-64 release wheel in Debian 12 under qemu-user, the sdist, and the
wheels' metadata: see arch_boxes.py for what each box checks and why there
are two files."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

# The helpers, and the checks every box runs: pytest collects the imported
# test_* functions in this module too.
from arch_boxes import (  # noqa: F401
    BOXES,
    DEBIAN_NUMPY,
    LOCK,
    ROOT,
    Guest,
    _check,
    _run,
    build_wheels,
    make_guest,
    test_can_codec_meets_odrives_dbc,
    test_controller_gives_the_bits_of_the_hosts_simulate,
    test_each_wheel_is_tagged_manylinux2014_abi3_and_auditwheel_agrees,
    test_emulate_serves_the_virtual_bus_and_stops_on_time,
    test_guest_runs_debians_python_and_numpy_with_the_installed_wheel,
    test_parity_digests_of_the_standard_matrix_equal_the_hosts_at_every_step,
    test_parity_inside_the_guest_against_the_reference_on_debians_numpy,
    test_run_with_the_in_process_emulator_on_the_virtual_bus,
    test_the_premise_of_leaving_armv7_float32_out_of_the_guest_reference_check,
)

from ddmr import parity

pytestmark = pytest.mark.cross

HERE = [b for b in BOXES if b.arch.wheel == "x86_64"]


@pytest.fixture(scope="module")
def wheels(tmp_path_factory) -> dict[str, Path]:
    return build_wheels(tmp_path_factory, ["x86_64"], sdist=True)


@pytest.fixture(scope="module", params=HERE, ids=[b.id for b in HERE])
def guest(request, wheels, tmp_path_factory) -> Guest:
    return make_guest(request.param, wheels, tmp_path_factory)


def test_the_wheels_metadata_claims_what_these_tests_run(wheels):
    """Requires-Python is the oldest Python a box runs, each box's Python is a
    classifier, and the NumPy range holds every NumPy the boxes run, its floor
    being the oldest series they run."""
    from packaging.requirements import Requirement
    from packaging.specifiers import SpecifierSet

    with zipfile.ZipFile(wheels["x86_64"]) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        lines = z.read(meta).decode().splitlines()
    field = {x.split(": ", 1)[0]: x.split(": ", 1)[1] for x in lines if ": " in x}
    oldest = min(BOXES, key=lambda b: tuple(map(int, b.python.split("."))))
    assert SpecifierSet(field["Requires-Python"]) == SpecifierSet(f">={oldest.python}")
    classifiers = {x.split(": ", 1)[1] for x in lines if x.startswith("Classifier: ")}
    for box in BOXES:
        assert f"Programming Language :: Python :: {box.python}" in classifiers, box.id
    (numpy,) = [
        Requirement(x.split(": ", 1)[1]) for x in lines if x.startswith("Requires-Dist: numpy")
    ]
    assert numpy.specifier.contains(DEBIAN_NUMPY) and numpy.specifier.contains(np.__version__)
    assert not numpy.specifier.contains("1.23.5")  # the floor is the oldest series run here


def test_the_sdist_holds_every_crate_the_extension_needs(wheels):
    """What ``pip install ddmr-VERSION.tar.gz`` compiles: the binding, the core, the lock."""
    import tarfile

    with tarfile.open(wheels["sdist"]) as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    for path in (
        "pyproject.toml",
        "Cargo.lock",
        "crates/ddmr-py/Cargo.toml",
        "crates/ddmr-core/Cargo.toml",
        "python/ddmr/__init__.py",
        "firmware_sim/__init__.py",
    ):
        assert path in names, path


@pytest.mark.slow
def test_pip_installs_the_sdist_on_a_machine_with_rust(wheels, tmp_path):
    """``pip install ddmr-VERSION.tar.gz`` compiles the extension (maturin from
    PyPI in pip's isolated build environment, at the lock's version) into a
    working ddmr: the parity digests of a short matrix equal this venv's core,
    and ``ddmr emulate`` (the emulator package, which only the sdist's own
    file list brings) runs."""
    venv = tmp_path / "venv"
    _check([sys.executable, "-m", "venv", str(venv)], timeout=120)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    # The lock pins the build tool and the dependencies alike; the target folder
    # under target/ keeps the compiled dependencies from one run to the next.
    # Not the project's own crates: every file of the sdist carries maturin's
    # fixed timestamp (2006), so cargo would take a previous run's build of
    # them for up to date; their fingerprints go, and they are compiled anew.
    target = ROOT / "target" / "sdist"
    for stale in (target / "release" / ".fingerprint").glob("ddmr-*"):
        shutil.rmtree(stale)
    env["PIP_CONSTRAINT"] = str(LOCK)
    env["CARGO_TARGET_DIR"] = str(target)
    python = str(venv / "bin" / "python")
    r = _run([python, "-m", "pip", "install", "-q", "--disable-pip-version-check",
              str(wheels["sdist"])], timeout=1800, env=env, cwd=tmp_path)  # fmt: skip
    if r.returncode != 0 and "Could not find a version" in r.stderr:
        pytest.skip(f"pip cannot reach the package index (no network?): {r.stderr[-300:]}")
    assert r.returncode == 0, r.stderr[-3000:]
    code = (
        "import sys, numpy as np, ddmr; from ddmr import parity; print(ddmr._core.__file__);"
        " np.save(sys.stdout.buffer, np.concatenate([parity.step_digests(parity.run_core(r, d)[0])"
        " for d in ('float32', 'float64') for _, r in parity.standard_runs(duration=5.0)]))"
    )
    done = subprocess.run([python, "-c", code], capture_output=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr.decode()
    where, _, data = done.stdout.partition(b"\n")
    assert where.decode().startswith(str(venv)), where
    theirs = np.load(io.BytesIO(data))
    ours = np.concatenate(
        [
            parity.step_digests(parity.run_core(r, d)[0])
            for d in ("float32", "float64")
            for _, r in parity.standard_runs(duration=5.0)
        ]
    )
    assert np.array_equal(theirs, ours)
    r = _run([str(venv / "bin" / "ddmr"), "emulate", "--interface", "virtual", "--channel",
              "sdist", "--duration", "0.2"], timeout=120, env=env, cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "stopped; true pose" in r.stderr
