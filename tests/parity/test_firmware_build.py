"""``ddmr firmware build`` and ``ddmr run --firmware``: the firmware's
configuration from a robot file, and the built ELF in the loop.

The QEMU tests (marker ``qemu``) build the ``qemu`` board for the geared
example robot with the LTV law and a path from a CSV file, run it in
lockstep against the emulated drives through ``ddmr run --firmware ELF
--emulate``, and check what the firmware says it runs and that every
command it sent is the host's f32 controller's on the same feedback. They
skip, with the reason, without qemu-system-arm or the thumbv7em target.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from firmware_build import check_config, skip_without_qemu

from ddmr import trajectories
from ddmr.cli import main
from ddmr.firmware.build import footprint
from ddmr.firmware.config import MAX_PATH_SAMPLES
from ddmr.lawspec import parse_law
from ddmr.robotfile import load
from firmware_sim.qemu import lockstep

ROOT = Path(__file__).resolve().parents[2]
CRATE = ROOT / "crates" / "ddmr-fw"
GEARED = ROOT / "examples" / "geared_robot.toml"


def _path_csv(path: Path, samples: int, dt: float = 0.05) -> Path:
    """A timed path (t, x, y) from the example's start: a gentle curve at
    0.1 m/s; θ, v and ω are derived from it by the path reader."""
    t = np.arange(samples) * dt
    x, y = 1.1 + 0.1 * t, 0.8 + 0.01 * t**2
    np.savetxt(path, np.column_stack([t, x, y]), delimiter=",", header="t,x,y", comments="")
    return path


def test_the_default_configuration_is_the_example_robots(tmp_path, monkeypatch, capsys) -> None:
    """The configuration the crate builds without ``ddmr firmware build``
    (``src/default_config.rs``) is what the command writes for the geared
    example robot and the figure-eight: one generator, no hand-kept copy."""
    monkeypatch.chdir(ROOT)
    rc = main(["firmware", "build", "--robot", "examples/geared_robot.toml",
               "--trajectory", "figure-eight", "--config-only",
               "-o", str(tmp_path / "fw.elf")])  # fmt: skip
    assert rc == 0
    written = Path(capsys.readouterr().out.split()[-1])
    assert written.read_text() == (CRATE / "src" / "default_config.rs").read_text()


def test_a_path_the_firmware_cannot_hold_is_refused_before_cargo(tmp_path, capsys) -> None:
    """One sample more than the firmware's bound: one line naming the bound,
    exit 2, and no configuration written (cargo never ran)."""
    csv = _path_csv(tmp_path / "long.csv", MAX_PATH_SAMPLES + 1)
    crate = tmp_path / "crate"
    (crate / "src").mkdir(parents=True)
    (crate / "Cargo.toml").write_text("")
    (crate / "src" / "config.rs").write_text("")
    with pytest.raises(SystemExit) as e:
        main(["firmware", "build", "--robot", str(GEARED), "--trajectory", str(csv),
              "--crate", str(crate), "-o", str(tmp_path / "fw.elf")])  # fmt: skip
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"{MAX_PATH_SAMPLES + 1} samples" in err and f"at most {MAX_PATH_SAMPLES}" in err
    assert not (crate / "target").exists() and not list(tmp_path.glob("fw.*"))


def test_run_firmware_without_qemu_is_one_line(tmp_path, monkeypatch, capsys) -> None:
    """No qemu-system-arm on PATH: one line saying so, exit 2."""
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(SystemExit) as e:
        main(["run", "--robot", str(GEARED), "--interface", "virtual", "--emulate",
              "--firmware", str(tmp_path / "fw.elf")])  # fmt: skip
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "qemu-system-arm is not installed" in err


@pytest.mark.qemu
def test_a_path_and_the_ltv_law_build_and_run_as_the_host_runs_them(
    tmp_path, monkeypatch, capsys
) -> None:
    """``ddmr firmware build`` for the geared robot, the LTV law (its gain
    table as static data) and a 3 s path from a CSV file (its columns as
    static f32 arrays); ``ddmr run --firmware`` with the same words runs it
    to its end, exit 0, every one of its 2 × 300 commands the host's, bit
    for bit; the same ELF with other words (another law) is refused, exit
    1. Checked again here from the lockstep run itself, against the host's
    own objects."""
    skip_without_qemu()
    csv = _path_csv(tmp_path / "path.csv", 61)  # 0 .. 3 s
    elf = tmp_path / "fw.elf"
    words = ["--robot", str(GEARED), "--law", "ltv:v_max=0.3", "--trajectory", str(csv)]
    monkeypatch.chdir(ROOT)
    assert main(["firmware", "build", *words, "-o", str(elf)]) == 0
    out = capsys.readouterr().out
    size = footprint(elf)
    assert f"wrote {elf}" in out and size.flash > 0 and 0 < size.ram < 64 * 1024

    rc = main(["run", *words, "--interface", "virtual", "--emulate", "--firmware", str(elf)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert re.search(r"commands: 600 of 600 Set_Input_Vel equal", out), out

    # The same ELF run with other words (the robot file's own law): refused
    # as another configuration, exit 1, however well it ran.
    rc = main(["run", *words[:2], *words[4:], "--interface", "virtual", "--emulate",
               "--firmware", str(elf)])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 1 and "runs another configuration than this command: law ltv:" in err, err

    rf = load(GEARED)
    traj = trajectories.from_csv(csv, rf.robot)
    law = parse_law("ltv:v_max=0.3", 1 / rf.rate)
    start = tuple(float(c) for c in traj.sample(0.0)[:3])
    run = lockstep(elf, rf, traj, law, start)
    check_config(run.config, rf, law, traj, start)
    assert run.end["fault"] == 0 and run.end["ticks"] == 301 and run.returncode == 0
    fw = run.commands()[:600]
    assert fw == [p for pair in run.host[:300] for p in pair]


def _vector_table(elf: Path) -> tuple[int, int, int]:
    """The ELF's ``.vector_table``: its address, initial stack pointer and
    reset vector (what the chip reads at reset), from the section headers."""
    import struct

    data = elf.read_bytes()
    (shoff,) = struct.unpack_from("<I", data, 0x20)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x2E)
    headers = [struct.unpack_from("<IIIIII", data, shoff + i * shentsize) for i in range(shnum)]
    names = headers[shstrndx][4]
    for name_off, _, _, addr, offset, _ in headers:
        start = names + name_off
        if data[start : data.index(b"\0", start)] == b".vector_table":
            sp, reset = struct.unpack_from("<II", data, offset)
            return addr, sp, reset
    raise AssertionError("no .vector_table")


@pytest.mark.qemu
def test_the_stm32f446_board_builds_with_the_configuration_and_a_load_estimate(
    tmp_path, monkeypatch, capsys
) -> None:
    """``ddmr firmware build --board stm32f446 --estimate-load``: an ELF laid
    out for the STM32F446's memories (RM0390: flash at 0x0800_0000, 128 KiB
    of SRAM from 0x2000_0000, so the reset stack pointer is 0x2002_0000),
    within them, from the same generated configuration as the qemu board's;
    and a load estimate that is the QEMU run's instructions per step over
    180 MHz and the 10 ms period."""
    skip_without_qemu()
    monkeypatch.chdir(ROOT)
    elf = tmp_path / "stm32.elf"
    words = ["--robot", str(GEARED), "--duration", "2"]
    rc = main(["firmware", "build", *words, "--board", "stm32f446", "--estimate-load",
               "-o", str(elf)])  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0, out
    addr, sp, reset = _vector_table(elf)
    assert addr == 0x0800_0000 and sp == 0x2002_0000
    assert 0x0800_0000 < reset < 0x0808_0000  # in the 512 KiB of flash
    size = footprint(elf)
    assert 0 < size.flash < 512 * 1024 and 0 < size.ram < 128 * 1024
    assert "the stm32f446 board (STM32F446" in out
    m = re.search(
        r"est\. CPU load at 180 MHz: ([0-9.]+) % of the 10 ms period mean, ([0-9.]+) % at the "
        r"max \(([0-9]+) and ([0-9]+) instructions per step in a 201-tick lockstep run",
        out,
    )
    assert m, out
    mean_pct, max_pct, mean_n, max_n = (float(g) for g in m.groups())
    assert 0 < mean_n <= max_n
    assert mean_pct == pytest.approx(mean_n / 180e6 / 0.01 * 100, abs=0.006)
    assert max_pct == pytest.approx(max_n / 180e6 / 0.01 * 100, abs=0.006)

    # The configuration beside it is the qemu board's, word for word.
    qemu_rs = tmp_path / "qemu.rs"
    assert main(["firmware", "build", *words, "--config-only", "-o", str(qemu_rs)]) == 0
    assert elf.with_suffix(".rs").read_text() == qemu_rs.read_text()


def test_a_load_estimate_for_the_qemu_board_is_one_line(tmp_path, monkeypatch, capsys) -> None:
    """``--estimate-load`` estimates a real board's load: with the default
    board it is one line naming the flag, exit 2, before anything is built."""
    monkeypatch.chdir(ROOT)
    with pytest.raises(SystemExit) as e:
        main(["firmware", "build", "--robot", str(GEARED), "--estimate-load",
              "-o", str(tmp_path / "fw.elf")])  # fmt: skip
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--estimate-load" in err and "stm32f446" in err
    assert not list(tmp_path.iterdir())
