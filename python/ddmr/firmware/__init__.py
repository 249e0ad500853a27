"""The wheel loop as Cortex-M4F firmware (``crates/ddmr-fw``), from Python.

:mod:`ddmr.firmware.config` writes the firmware's configuration (robot,
law, reference) as Rust source from the same objects ``ddmr run`` builds;
:mod:`ddmr.firmware.build` builds an ELF with it and reads its flash and
RAM use. ``ddmr firmware build`` is the command line over both.
"""
