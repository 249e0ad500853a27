"""Suites whose third-party truth cannot be installed here are not collected."""

from __future__ import annotations

import importlib.util

#: These compare ddmr with odrive-can (ODrive's DBC, client and mock), which
#: needs Python 3.11; the test extra installs it only there.
ODRIVE_CAN_SUITES = [
    "test_can_codec.py",
    "test_firmware_sim_protocol.py",
    "test_odrive_dbc.py",
    "test_odrive_enums.py",
    "test_odrive_interop.py",
]

collect_ignore = [] if importlib.util.find_spec("odrive_can") else ODRIVE_CAN_SUITES
