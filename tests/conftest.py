"""Shared pytest configuration: hypothesis profiles.

``HYPOTHESIS_PROFILE=ci`` runs the property tests with many more examples
(thousands over the suite, still well under a minute of generated calls);
the default profile is moderate for a developer's edit-test loop. Neither
has a deadline: a test must not fail because this machine, shared with
others, was slow for one example.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

# derandomize: CI draws the same 400 examples every run, so a red run is a
# regression, never the luck of the draw; the default profile explores anew.
settings.register_profile(
    "ci",
    max_examples=400,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("default", max_examples=60, deadline=None)
settings.register_profile("dev", max_examples=15, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
