"""Robot files that ship with ddmr (see :mod:`ddmr.robotfile`)."""
