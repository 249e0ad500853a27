"""The linearised closed loop's poles against eq. (17)."""

import itertools

import numpy as np
import pytest

import ddmr
from ddmr import Gains

# ζ = 1 makes eq. (17) a double root, whose numerical eigenvalues are only
# good to sqrt(machine epsilon): it has its own test below.
ZETAS = [0.1, 0.2, 0.5, 0.6, 0.707, 0.9, 0.99]
OMEGAS = [0.5, 1.0, 2.0, 5.0]
V_REFS = [-0.5, -0.01, 0.01, 0.22, 1.0]
W_REFS = [-2.0, -0.02, 0.0, 0.3, 2.84]


@pytest.mark.parametrize(("zeta", "omega_n"), list(itertools.product(ZETAS, OMEGAS)))
def test_pole_placement_poles_are_the_roots_of_eq_17(zeta, omega_n):
    expected = ddmr.desired_poles(zeta, omega_n)
    gains = Gains.pole_placement(zeta, omega_n)
    for v_r, w_r in itertools.product(V_REFS, W_REFS):
        got = ddmr.closed_loop_poles(gains, v_r, w_r)
        # Matched pairwise: both sorted, the multiset of roots must agree.
        assert np.max(np.abs(got - expected)) < 1e-9 * max(1.0, omega_n), (v_r, w_r, got, expected)


@pytest.mark.parametrize("omega_n", OMEGAS)
def test_critically_damped_design_matches_eq_17_polynomial(omega_n):
    gains = Gains.pole_placement(1.0, omega_n)
    wn = omega_n
    expected = [1.0, 4 * wn, 5 * wn * wn, 2 * wn**3]
    for v_r, w_r in itertools.product(V_REFS, W_REFS):
        m = ddmr.closed_loop_matrix(gains, v_r, w_r)
        np.testing.assert_allclose(np.poly(m), expected, rtol=1e-9, atol=1e-9)
        got = ddmr.closed_loop_poles(gains, v_r, w_r)
        # A double root perturbs by ~sqrt(eps)·scale.
        assert np.max(np.abs(got - ddmr.desired_poles(1.0, wn))) < 1e-6 * wn


@pytest.mark.parametrize(("zeta", "g"), [(0.6, 1.0), (0.9, 85.0), (0.3, 10.0)])
def test_scheduled_poles_follow_the_scheduled_frequency(zeta, g):
    gains = Gains.scheduled(zeta, g)
    for v_r, w_r in itertools.product(V_REFS, W_REFS):
        omega_n = np.sqrt(w_r**2 + g * v_r**2)
        got = ddmr.closed_loop_poles(gains, v_r, w_r)
        expected = ddmr.desired_poles(zeta, omega_n)
        assert np.max(np.abs(got - expected)) < 1e-9 * max(1.0, omega_n)


def test_desired_poles_are_where_the_design_says():
    # −2ζω_n and −ζω_n ± iω_n·sqrt(1 − ζ²).
    p = ddmr.desired_poles(0.6, 2.0)
    expected = sorted([-2.4, -1.2 - 1.6j, -1.2 + 1.6j], key=lambda z: (z.real, z.imag))
    assert p == pytest.approx(expected)


def test_the_papers_table_gains_do_not_place_eq_17_poles():
    # Table 1's k2 = 0.8 at v_r = 0.01: the poles are far from the design's.
    got = ddmr.closed_loop_poles(Gains.explicit(2.4, 0.8, 2.4), 0.01, 0.02)
    assert np.max(np.abs(got - ddmr.desired_poles(0.6, 2.0))) > 0.5
    assert np.all(got.real < 0), "still stable"
