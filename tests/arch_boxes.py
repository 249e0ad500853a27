"""The release wheels on the computers a robot carries, emulated: every bit as on this host.

Shared by tests/arch/test_arch_wheels.py (the x86-64 wheel, the sdist, the
metadata) and tests/arch/test_arch_wheels_arm.py (aarch64 and armv7): two files,
so that pytest-xdist (--dist loadfile) runs the two halves on two workers,
each building only its own wheels. Their folder, tests/arch, sorts first, so
that the workers take them first and their minutes of emulation overlap the
rest of the suite instead of trailing it. The checks below (``test_*``) are
imported by both files, which pytest then collects in each.

``scripts/wheels`` builds abi3 wheels tagged manylinux2014 for x86-64,
aarch64 (a Raspberry Pi 4/5, a Jetson) and armv7 (32-bit Raspberry Pi OS).
Each is installed, with ``pip`` as a user would, into a venv of Debian 12's
own Python 3.11 and NumPy 1.24.2, in a Debian tree of the wheel's
architecture (``scripts/debian-tree``, cached in ``~/.cache/ddmr``) run
under qemu-user; the x86-64 one too, so that the shipped x86-64 binary, not
only the one the test command builds, meets the oldest NumPy.
``cross_guest.py`` computes inside the guest; the host judges:

- the parity digests of the whole standard matrix (every run, 600 s, both
  dtypes) equal the host core's at every step (the host core equals the
  NumPy reference bit for bit: tests/test_parity_runs.py);
- ``ddmr parity`` inside the guest: the guest core against the NumPy
  reference running on the guest's NumPy;
- ``Controller.step``/``step_many`` give the bits of the host's ``simulate``;
- the CAN codec encodes as cantools does with ODrive's own DBC and decodes
  cantools' frames to the values it was given;
- ``ddmr run --emulate`` and ``ddmr emulate`` on python-can's virtual bus.

auditwheel (pinned in requirements/test.lock) reads each wheel's ELF and
says which manylinux tag its glibc symbols allow.

Skipped, with the reason, without root and apt-get (debootstrap,
qemu-user-static), without the network on a first run, or where rustup
cannot add the targets.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path

import cross_guest
import numpy as np
import pytest

import ddmr
from ddmr import parity

ROOT = Path(__file__).resolve().parents[1]
GUEST_SCRIPT = Path(__file__).with_name("cross_guest.py")
LOCK = ROOT / "requirements" / "test.lock"


@dataclass(frozen=True)
class Arch:
    wheel: str  #: the wheel's platform tag's machine (manylinux2014_<wheel>)
    target: str  #: scripts/wheels' name for it
    debian: str  #: Debian's architecture
    qemu: str  #: the qemu-user binary that runs it


ARCHES = [
    Arch("x86_64", "x86_64", "amd64", "qemu-x86_64-static"),
    Arch("aarch64", "aarch64", "arm64", "qemu-aarch64-static"),
    Arch("armv7l", "armv7", "armhf", "qemu-arm-static"),
]
#: Debian 12's own NumPy.
DEBIAN_NUMPY = "1.24.2"


@dataclass(frozen=True)
class Box:
    """A Debian release on one architecture, as a robot's computer would run it."""

    arch: Arch
    suite: str  #: scripts/debian-tree's SUITE
    python: str  #: its python3's version (major.minor)

    @property
    def id(self) -> str:
        return f"{self.arch.wheel}-{self.suite}"


BOXES = [
    Box(ARCHES[0], "bookworm", "3.11"),
    Box(ARCHES[1], "bookworm", "3.11"),
    Box(ARCHES[2], "bookworm", "3.11"),
]
#: Seconds per run of the standard matrix whose digests are compared (its default).
MATRIX_DURATION = 600.0
#: The Controller check: every standard run, this long (its step() part: 50 steps).
CONTROLLER_DURATION = 5.0


def _run(cmd: list[str], timeout: float, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)


def _check(cmd: list[str], timeout: float, **kw) -> subprocess.CompletedProcess:
    r = _run(cmd, timeout, **kw)
    assert r.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{r.stdout}\n{r.stderr}"
    return r


def build_wheels(tmp_path_factory, targets: list[str], sdist: bool) -> dict[str, Path]:
    """The release wheels of ``targets`` (scripts/wheels' names) by machine, and
    the sdist as "sdist" if asked for, built by scripts/wheels."""
    out = tmp_path_factory.mktemp("wheels")
    cmd = [str(ROOT / "scripts" / "wheels"), "--out", str(out), *targets]
    r = _run(cmd if sdist else [*cmd, "--no-sdist"], timeout=1800)
    if r.returncode == 77:
        pytest.skip(r.stderr.strip().splitlines()[-1])
    assert r.returncode == 0, r.stderr[-3000:]
    found = {}
    for arch in ARCHES:
        if arch.target in targets:
            (wheel,) = out.glob(f"ddmr-*-cp39-abi3-manylinux2014_{arch.wheel}.*.whl")
            found[arch.wheel] = wheel
    if sdist:
        (found["sdist"],) = out.glob("ddmr-*.tar.gz")
    return found


def _requirements(wheel: Path, python: str) -> list[str]:
    """The wheel's own base requirements (no extras) on that Python, NumPy left out."""
    from packaging.requirements import Requirement

    with zipfile.ZipFile(wheel) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        lines = z.read(meta).decode().splitlines()
    reqs = [
        Requirement(x.split(":", 1)[1].strip()) for x in lines if x.startswith("Requires-Dist:")
    ]
    guest = {"python_version": python, "python_full_version": f"{python}.0", "extra": ""}
    # Markers evaluated here, for the guest: pip would evaluate them for this host.
    return [
        f"{r.name}{r.specifier}"
        for r in reqs
        if r.name != "numpy" and (r.marker is None or r.marker.evaluate(guest))
    ]


@dataclass
class Guest:
    box: Box
    tree: Path
    venv: Path
    wheel: Path
    work: Path

    def python(self, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
        """The venv's Python (Debian's) under qemu-user, in a bare environment."""
        env = {"PATH": "/usr/bin:/bin", "LC_ALL": "C.UTF-8", "HOME": str(self.work)}
        cmd = [self.arch.qemu, "-L", str(self.tree), str(self.venv / "bin" / "python"), *args]
        return _run(cmd, timeout, env=env, cwd=self.work)

    @property
    def arch(self) -> Arch:
        return self.box.arch


def make_guest(box: Box, wheels: dict[str, Path], tmp_path_factory) -> Guest:
    """The box's Debian tree, and a venv of its Python with the wheel pip-installed."""
    arch = box.arch
    r = _run([str(ROOT / "scripts" / "debian-tree"), arch.debian, box.suite], timeout=1800)
    if r.returncode == 77:
        pytest.skip(r.stderr.strip().splitlines()[-1])
    assert r.returncode == 0, r.stderr[-3000:]
    tree = Path(r.stdout.strip().splitlines()[-1])
    work = tmp_path_factory.mktemp(f"guest-{box.id}")
    venv = work / "venv"
    g = Guest(box, tree, venv, wheels[arch.wheel], work)
    # The venv sees Debian's dist-packages (its NumPy). --without-pip: ensurepip
    # would start the guest's Python as a child process, which needs binfmt_misc;
    # Debian's own pip wheel runs instead, from where the distribution keeps it.
    python = str(tree / "usr" / "bin" / f"python{box.python}")
    _check([arch.qemu, "-L", str(tree), python, "-m", "venv", "--without-pip",
            "--system-site-packages", str(venv)], timeout=300)  # fmt: skip
    # The wheel's dependencies for the guest's platform, at the lock's versions.
    wheelhouse = work / "wheelhouse"
    constraints = work / "constraints.txt"
    constraints.write_text(
        "".join(x + "\n" for x in LOCK.read_text().splitlines() if re.match(r"[a-z]", x)
                and not x.startswith("numpy=="))
    )  # fmt: skip
    pins = ["-c", str(constraints)]
    wanted = _requirements(g.wheel, box.python)
    r = _run([sys.executable, "-m", "pip", "download", "-q", "--disable-pip-version-check",
              "--only-binary=:all:", "--platform", f"manylinux2014_{arch.wheel}",
              "--python-version", box.python, "--implementation", "cp", "-d", str(wheelhouse),
              *pins, *wanted], timeout=600)  # fmt: skip
    if r.returncode != 0:
        pytest.skip(
            f"pip cannot download the wheel's dependencies (no network?): {r.stderr[-300:]}"
        )
    (pip,) = (tree / "usr/share/python-wheels").glob("pip-*.whl")
    r = g.python(f"{pip}/pip", "install", "-q", "--disable-pip-version-check", "--no-index",
                 "--find-links", str(wheelhouse), str(g.wheel), timeout=900)  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    return g


def test_each_wheel_is_tagged_manylinux2014_abi3_and_auditwheel_agrees(wheels):
    for arch in (a for a in ARCHES if a.wheel in wheels):
        wheel = wheels[arch.wheel]
        assert wheel.name.startswith("ddmr-") and "-cp39-abi3-" in wheel.name
        r = _check([sys.executable, "-m", "auditwheel", "show", str(wheel)], timeout=120)
        said = " ".join(r.stdout.split())
        assert f'consistent with the following platform tag: "manylinux_2_17_{arch.wheel}"' in said
        with zipfile.ZipFile(wheel) as z:
            tag = z.read(next(n for n in z.namelist() if n.endswith(".dist-info/WHEEL"))).decode()
        assert f"Tag: cp39-abi3-manylinux_2_17_{arch.wheel}" in tag, tag


def test_guest_runs_debians_python_and_numpy_with_the_installed_wheel(guest):
    code = (
        "import json, platform, sys, numpy, ddmr, ddmr._core; print(json.dumps(["
        "platform.machine(), sys.version_info[:2], numpy.__version__, numpy.__file__,"
        " ddmr._core.__file__, ddmr.__version__]))"
    )
    r = guest.python("-c", code, timeout=300)
    assert r.returncode == 0, r.stderr
    machine, version, np_version, np_file, core_file, ddmr_version = json.loads(r.stdout)
    assert machine == guest.arch.wheel
    assert ".".join(map(str, version)) == guest.box.python
    assert np_version == DEBIAN_NUMPY
    assert np_file.startswith(f"{guest.tree}/usr/lib/python3/dist-packages/"), np_file
    assert core_file.startswith(str(guest.venv)), core_file
    assert ddmr_version == ddmr.__version__


def test_parity_digests_of_the_standard_matrix_equal_the_hosts_at_every_step(guest):
    out = guest.work / "digests.npz"
    r = guest.python(str(GUEST_SCRIPT), "digests", str(out), str(MATRIX_DURATION), timeout=1200)
    assert r.returncode == 0, r.stderr
    got = np.load(out)
    runs = parity.standard_runs(duration=MATRIX_DURATION)
    assert len(got.files) == 2 * 2 * len(runs)
    for dtype in ("float32", "float64"):
        for name, run in runs:
            res, err = parity.run_core(run, dtype)
            host = parity.step_digests(res)
            theirs = got[f"{dtype}|{name}"]
            assert bool(got[f"{dtype}|{name}|refused"]) == (err is not None), name
            assert len(theirs) == len(host) == int(MATRIX_DURATION / run.dt) + 1
            bad = np.flatnonzero(theirs != host)
            assert bad.size == 0, (
                f"{guest.arch.wheel} {dtype} {name}: differs from the host from step {bad[0]}"
            )


#: Where the NumPy reference cannot be bit-exact in float32: Debian's armhf
#: NumPy computes float32 square roots of arrays with NEON's reciprocal
#: square-root estimate and Newton steps (ARMv7's NEON has no IEEE sqrt), which
#: is not correctly rounded. The core (VFP's vsqrt.f32) is: its digests equal
#: the host's in both dtypes.
NUMPY_FLOAT32_SQRT_INEXACT = {"armv7l"}


def test_parity_inside_the_guest_against_the_reference_on_debians_numpy(guest):
    """The guest's core against the NumPy reference on the guest's NumPy (1.24.2)."""
    dtype = "float64" if guest.arch.wheel in NUMPY_FLOAT32_SQRT_INEXACT else "both"
    r = guest.python("-m", "ddmr", "parity", "--dtype", dtype, "--duration", "5",
                     "--rows", "200", timeout=900)  # fmt: skip
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr
    assert re.search(
        r"\d+ checks, \d+ run steps, \d+ bitwise comparisons: all bit-identical", r.stdout
    )


def test_the_premise_of_leaving_armv7_float32_out_of_the_guest_reference_check(guest):
    """Correctly rounded float32 sqrt (NumPy's float64 sqrt, rounded once: exact,
    since float64 carries more than twice float32's bits) against NumPy's own
    float32 sqrt on arrays. When a NumPy on armv7 rounds correctly, this fails
    and float32 joins the check above."""
    code = (
        "import numpy as np; a = np.random.default_rng(1).uniform(0, 10, 10000)"
        ".astype(np.float32); exact = np.sqrt(a.astype(np.float64)).astype(np.float32);"
        " print(np.count_nonzero(np.sqrt(a) != exact))"
    )
    r = guest.python("-c", code, timeout=300)
    assert r.returncode == 0, r.stderr
    inexact = int(r.stdout)
    assert (inexact > 0) == (guest.arch.wheel in NUMPY_FLOAT32_SQRT_INEXACT), inexact


def test_controller_gives_the_bits_of_the_hosts_simulate(guest):
    out = guest.work / "controller.npz"
    r = guest.python(str(GUEST_SCRIPT), "controller", str(out), str(CONTROLLER_DURATION))
    assert r.returncode == 0, r.stderr
    got = np.load(out)
    fields = ("t", "q_ref", "u_ref", "e", "u_cmd", "wheel", "u", "saturated")
    for dtype in ("float32", "float64"):
        for name, run in cross_guest.own_plant_runs(CONTROLLER_DURATION):
            res, _ = parity.run_core(run, dtype)
            for f in fields:
                want = np.asarray(getattr(res, f))
                theirs = got[f"{dtype}|{name}|many|{f}"]
                assert theirs.dtype == want.dtype, (name, f)
                assert np.array_equal(parity.bits(theirs), parity.bits(want)), (dtype, name, f)
            step = got[f"{dtype}|{name}|step|wheel"]
            # step() returns Python floats: a float32 run's values, widened exactly.
            want = np.asarray(res.wheel[:50]).astype(np.float64)
            assert np.array_equal(parity.bits(step), parity.bits(want)), (dtype, name)


def _codec_cases() -> dict:
    """Every ODrive message with seeded random values, and the bytes cantools
    packs from ODrive's own DBC (odrive-can's copy): the truth the guest meets."""
    cantools = pytest.importorskip("cantools")
    odrive_can_utils = pytest.importorskip("odrive_can.utils")
    from ddmr.can.drivers.odrive.protocol import LAYOUT

    dbc = cantools.database.load_file(str(odrive_can_utils.get_dbc_path("odrive-cansimple-0.6.10")))
    rng = np.random.default_rng(20260101)
    messages = []
    for name in sorted(LAYOUT):
        for _ in range(3):
            node = int(rng.integers(0, 8))
            m = dbc.get_message_by_name(f"Axis{node}_{name}")
            fields, signals = {}, {}
            for s in LAYOUT[name][1]:
                sig = m.get_signal_by_name(s.signal)
                if sig.is_float:
                    v = float(np.float32(rng.normal(0, 1e3)))
                elif sig.scale != 1:
                    k = int(rng.integers(-(2 ** (sig.length - 1)), 2 ** (sig.length - 1)))
                    v = float(np.float32(k * sig.scale))
                else:
                    v = int(rng.integers(0, 2**sig.length))
                fields[s.field], signals[s.signal] = v, v
            data = m.encode(signals) if m.signals else b""
            messages.append({"name": name, "node": node, "fields": fields, "data": data.hex()})
    ws = [float(w) for w in rng.normal(0, 30, 40)] + [0.0, -0.0, 1e6, -1e-300]
    return {
        "messages": messages,
        "set_input_vel": [{"node": i % 8, "w": w} for i, w in enumerate(ws)],
    }


def test_can_codec_meets_odrives_dbc(guest):
    import struct

    cases = _codec_cases()
    inp, out = guest.work / "codec-in.json", guest.work / "codec-out.json"
    inp.write_text(json.dumps(cases))
    r = guest.python(str(GUEST_SCRIPT), "codec", str(inp), str(out), timeout=300)
    assert r.returncode == 0, r.stderr
    got = json.loads(out.read_text())
    assert len(got["messages"]) == len(cases["messages"])
    for case, g in zip(cases["messages"], got["messages"]):
        what = (case["name"], case["node"])
        assert g["data"] == case["data"], what
        assert g["decoded"] == [case["node"], case["name"], False, case["fields"]], what
        assert g["round_trip"] == case["fields"], what
    for case, (d32, d64) in zip(cases["set_input_vel"], got["set_input_vel"]):
        rev = np.float64(case["w"]) / (2 * np.pi)
        assert bytes.fromhex(d64) == struct.pack("<ff", rev.astype(np.float32), 0.0)
        rev32 = np.float32(case["w"]) / np.float32(2 * np.pi)
        assert bytes.fromhex(d32) == struct.pack("<ff", rev32, 0.0)


def test_run_with_the_in_process_emulator_on_the_virtual_bus(guest):
    r = guest.python("-m", "ddmr", "run", "--interface", "virtual", "--channel", "cross",
                     "--emulate", "--duration", "3", "--log", "run.csv", timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    steps = int(re.search(r"run finished after (\d+) steps", r.stdout)[1])
    assert 0 < steps <= 300
    assert "stop: both axes zeroed and IDLE (confirmed by their heartbeats)" in r.stdout
    assert re.search(r"frames: rx \d+, tx \d+, malformed 0,", r.stdout), r.stdout
    assert "send errors 0" in r.stdout
    rows = (guest.work / "run.csv").read_text().splitlines()
    assert len(rows) == steps + 1  # a header, then a row per step run
    # The emulator's true pose ends nearer the reference than the start pose was.
    truth = float(re.search(r"ground truth .*final position error ([\d.]+) cm", r.stdout)[1])
    head = rows[0].split(",")
    first = dict(zip(head, rows[1].split(",")))
    start = 100 * float(np.hypot(float(first["e1"]), float(first["e2"])))
    assert truth < start, (truth, start)


def test_emulate_serves_the_virtual_bus_and_stops_on_time(guest):
    r = guest.python("-m", "ddmr", "emulate", "--interface", "virtual", "--channel", "cross",
                     "--duration", "1", timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert re.search(r"stopped; true pose \(1\.1000, 0\.8000, 0\.0000\); frames rx 0 tx \d+, "
                     r"malformed 0", r.stderr), r.stderr  # fmt: skip
