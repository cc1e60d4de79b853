"""The (holonomic) manipulator: the 3R arm's M in closed form and by summation, its output and
dimensions, the holonomic extras (M, J, M_dot, Jdot qdot) against finite differences."""

from __future__ import annotations

import numpy as np
from helpers import (
    PROPERTY,
    small,
    system,
)
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays


def arm_M_closed_form(q):
    r"""Planar 3R, unit rods (m = l = 1, centre 1/2, I_c = 1/12), derived by hand:
    M_ij = sum_k m J_vk^T J_vk + I_c J_wk^T J_wk over the links' centres."""
    c2, c3, c23 = np.cos(q[1]), np.cos(q[2]), np.cos(q[1] + q[2])
    M11 = 4 + 3 * c2 + c3 + c23
    M12 = 5 / 3 + 3 / 2 * c2 + c3 + 1 / 2 * c23
    M13 = 1 / 3 + 1 / 2 * c3 + 1 / 2 * c23
    M22 = 5 / 3 + c3
    M23 = 1 / 3 + 1 / 2 * c3
    M33 = 1 / 3
    return np.array([[M11, M12, M13], [M12, M22, M23], [M13, M23, M33]])


def arm_M_by_summation(q):
    """The same inertia, summed numerically over the three rods' centre Jacobians."""
    a = np.cumsum(q)
    M = np.zeros((3, 3))
    for k in range(3):
        Jv = np.zeros((2, 3))
        for j in range(k + 1):
            # centre of link k relative to joint j
            dx = sum(np.cos(a[i]) for i in range(j, k)) + 0.5 * np.cos(a[k])
            dy = sum(np.sin(a[i]) for i in range(j, k)) + 0.5 * np.sin(a[k])
            Jv[:, j] = [-dy, dx]
        Jw = np.array([[1.0 if j <= k else 0.0 for j in range(3)]])
        M += Jv.T @ Jv + Jw.T @ Jw / 12
    return M


@PROPERTY
@given(arrays(float, 3, elements=st.floats(-4, 4)))
def test_3r_M_closed_form(q):
    s = system("arm3r")
    np.testing.assert_allclose(s.M(q), arm_M_closed_form(q), atol=1e-12)
    np.testing.assert_allclose(arm_M_by_summation(q), arm_M_closed_form(q), atol=1e-12)


def test_3r_output_and_dimensions():
    s = system("arm3r")
    assert (s.n, s.m, s.r, s.planar, s.holonomic) == (3, 3, 2, True, True)
    q = np.array([0.0, np.pi / 3, 0.0])
    a = np.cumsum(q)
    np.testing.assert_allclose(s.k(q), [np.cos(a).sum(), np.sin(a).sum()], atol=1e-12)


@PROPERTY
@given(arrays(float, 3, elements=small), arrays(float, 3, elements=st.floats(-2, 2)))
def test_3r_holonomic_extras(q, qd):
    s = system("arm3r")
    h = 1e-6
    np.testing.assert_allclose(s.M(q), s.F(q), atol=0)
    np.testing.assert_allclose(s.J(q), s.C(q), atol=0)
    Mdot = (s.M(q + h * qd) - s.M(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(s.M_dot(q, qd), Mdot, atol=1e-6)
    Jdot_qd = (s.J(q + h * qd) - s.J(q - h * qd)) / (2 * h) @ qd
    np.testing.assert_allclose(s.Jdot_qdot(q, qd), Jdot_qd, atol=1e-6)
