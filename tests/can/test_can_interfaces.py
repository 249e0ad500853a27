"""Any CAN adapter python-can supports: ``--interface`` takes python-can's
names, and without it the bus comes from python-can's own configuration
(``CAN_INTERFACE``, ``CAN_CHANNEL``, ``CAN_BITRATE`` or its config file), as
python-can's tools choose it. Two processes on one host meet on
``udp_multicast``; python-can's ``virtual`` bus is one process's, and a run
that waits on it in vain says so."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from ddmr.can.bus import bus_config, interfaces


def ddmr(*args: str, cwd: Path, env: dict[str, str] | None = None, timeout: float = 60):
    return subprocess.run(
        [sys.executable, "-m", "ddmr", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def test_every_python_can_interface_is_offered() -> None:
    assert interfaces() == sorted(can.interfaces.VALID_INTERFACES)
    for name in ("pcan", "kvaser", "slcan", "gs_usb", "vector", "socketcand", "udp_multicast"):
        assert name in interfaces()


def test_the_command_line_comes_first_then_python_cans_configuration(monkeypatch) -> None:
    for k in ("CAN_INTERFACE", "CAN_CHANNEL", "CAN_BITRATE", "CAN_CONFIG"):
        monkeypatch.delenv(k, raising=False)
    monkeypatch.chdir(Path(__file__).parent)  # no can.ini here
    assert bus_config(None) == {"interface": "socketcan", "channel": "can0"}
    monkeypatch.setenv("CAN_INTERFACE", "pcan")
    monkeypatch.setenv("CAN_CHANNEL", "PCAN_USBBUS2")
    monkeypatch.setenv("CAN_BITRATE", "250000")
    want = {"interface": "pcan", "channel": "PCAN_USBBUS2", "bitrate": 250000}
    assert bus_config(None) == want
    given = {"interface": "socketcand", "channel": "can1", "bitrate": 500000}
    assert bus_config("socketcand", "can1", 500000) == given
    monkeypatch.setenv("CAN_INTERFACE", "pcann")  # a typo in the environment: not socketcan
    with pytest.raises(ValueError, match=r"python-can's configuration .*pcann"):
        bus_config(None)
    with pytest.raises(ValueError, match="interface must be one of python-can's: canalystii"):
        bus_config("pcann")
    with pytest.raises(ValueError, match=r"bitrate must be an integer in 1\.\.=8000000"):
        bus_config("pcan", bitrate=0)


def test_an_adapter_that_is_not_there_is_one_line_exit_2(tmp_path: Path) -> None:
    r = ddmr("run", "--interface", "slcan", "--channel", str(tmp_path / "ttyNONE"), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith("ddmr run: error: cannot open slcan bus")


def test_without_interface_the_environment_names_the_bus(tmp_path: Path) -> None:
    env = {"CAN_INTERFACE": "virtual", "CAN_CHANNEL": f"ddmr-env-{os.getpid()}"}
    r = ddmr("run", "--emulate", "--duration", "0.5", "--quiet", cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr
    assert "run finished after 50 steps" in r.stdout


def test_a_run_alone_on_a_virtual_bus_says_why_nothing_answers(tmp_path: Path) -> None:
    r = ddmr(
        "run", "--interface", "virtual", "--channel", "alone", "--startup-timeout", "0.3",
        cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 1, r.stderr  # a start-up failure, not an argument error
    assert "no heartbeat within 0.3 s" in r.stderr
    assert "python-can's virtual bus lives inside one process" in r.stderr
    assert "--interface udp_multicast" in r.stderr
    assert r.stderr.count("\n") == 1


def test_two_processes_on_one_host_meet_on_udp_multicast(tmp_path: Path) -> None:
    # A group of this test's own (IPv6 multicast, site-local scope), so that
    # nothing else on the host hears these frames or is heard.
    group = f"ff15:7079:7468:6f6e:6465:6d6f:{os.getpid() & 0xFFFF:x}:{int(time.time()) & 0xFFFF:x}"
    try:
        can.Bus(interface="udp_multicast", channel=group).shutdown()
    except (OSError, can.CanError) as e:
        pytest.skip(f"no IPv6 multicast on this host: {e}")
    bus = ["--interface", "udp_multicast", "--channel", group]
    emu = subprocess.Popen(
        [sys.executable, "-m", "ddmr", "emulate", *bus, "--duration", "20"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # Two processes on a loaded test machine: generous supervision, since
        # this checks that they meet, not how promptly the host schedules them.
        slack = ["--stale-ticks", "100", "--heartbeat-timeout", "2"]
        r = ddmr("run", *bus, "--duration", "1", "--quiet", *slack, cwd=tmp_path)
    finally:
        emu.terminate()
        _, emu_err = emu.communicate(timeout=30)
    assert r.returncode == 0, (r.stderr, emu_err)
    assert "run finished after 100 steps" in r.stdout
    assert "stop: both axes zeroed and IDLE (confirmed by their heartbeats)" in r.stdout
