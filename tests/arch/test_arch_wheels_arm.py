"""The aarch64 and armv7 release wheels in Debian 12 under qemu-user: see
arch_boxes.py for what each box checks and why there are two files."""

from __future__ import annotations

from pathlib import Path

import pytest

# The helpers, and the checks every box runs: pytest collects the imported
# test_* functions in this module too.
from arch_boxes import (  # noqa: F401
    BOXES,
    Guest,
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

pytestmark = pytest.mark.cross

HERE = [b for b in BOXES if b.arch.wheel != "x86_64"]


@pytest.fixture(scope="module")
def wheels(tmp_path_factory) -> dict[str, Path]:
    return build_wheels(tmp_path_factory, ["aarch64", "armv7"], sdist=False)


@pytest.fixture(scope="module", params=HERE, ids=[b.id for b in HERE])
def guest(request, wheels, tmp_path_factory) -> Guest:
    return make_guest(request.param, wheels, tmp_path_factory)
