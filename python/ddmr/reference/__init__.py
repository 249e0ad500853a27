"""A NumPy reference of the whole closed loop, bit-exact with the Rust core.

Every equation of ``ddmr_core`` is written here in NumPy, one module per
core module and in the core's operation order, so that the Python a user
reads is what the controller computes, to the last bit:

============================  =====================================================
module                        what it holds (paper equations)
============================  =====================================================
:mod:`~.math`                 sin/cos/atan2 backends, exact helpers, typed constants
:mod:`~.kinematics`           eq. (9) unicycle, eqs. (2)–(7) wheel/body conversions
:mod:`~.tracking`             eq. (10) tracking error, heading wrapping
:mod:`~.gains`                explicit, pole-placement (eq. 17) and scheduled gains
:mod:`~.law`                  eqs. (12) + (16); Kanayama, RAMSETE, matrix gain
:mod:`~.saturation`           curvature-keeping wheel-speed limits
:mod:`~.trajectory`           analytic references (arc, circle, figure-eight, lemniscate)
:mod:`~.integrate`            the RK4 step
:mod:`~.controller`           one control step
:mod:`~.sim`                  the closed loop: :func:`simulate`
:mod:`~.odometry`             the pose from wheel encoder positions (exact arcs)
:mod:`~.can`                  rad/s to the bus's f32 rev/s, Set_Input_Vel bytes
============================  =====================================================

The route for transcendentals: sin, cos and atan2 call the extension's
``_core.libm_sin/cos/atan2`` (the pinned Rust ``libm`` crate the core uses)
and nothing else of the core; all other arithmetic is NumPy's own, in
IEEE-exact elementwise operations. ``math="platform"`` swaps in NumPy's own
transcendentals, which agree to a few ulps. ``docs/parity.md`` states the
rules a change must follow to keep the two sides bit-identical, and
``ddmr parity`` checks them.
"""

from ddmr.reference.math import backend
from ddmr.reference.sim import Run, simulate, simulate_many

__all__ = ["Run", "backend", "simulate", "simulate_many"]
