"""The differential drive: the Pioneer's F is the paper's diagonal, other joints are held
fixed."""

from __future__ import annotations

import numpy as np
from helpers import (
    TIAGO,
    system,
)

import nhplan


# -- closed forms ----------------------------------------------------------------------------
def test_pioneer_F_is_the_papers_diag():
    s = system("pioneer")
    rng = np.random.default_rng(0)
    for q in rng.uniform(-3, 3, size=(5, 3)):
        np.testing.assert_allclose(s.F(q), np.diag([8.67, 0.256]), atol=1e-6)
        np.testing.assert_allclose(s.F(q), np.diag([8.67, 0.256]), atol=1e-12)
        th = q[2]
        np.testing.assert_allclose(
            s.G(q)[:3], [[np.cos(th), 0], [np.sin(th), 0], [0, 1]], atol=1e-15
        )
    assert (s.radius, s.track) == (0.0825, 0.326)
    assert [w.joint for w in s.wheels] == ["left_wheel_joint", "right_wheel_joint"]


def test_differential_drive_holds_other_joints_fixed():
    free = system("tiago_base")
    held = nhplan.load_system(TIAGO, "differential_drive", fixed={"arm_1_joint": 1.5})
    assert np.abs(free.F(np.zeros(3)) - held.F(np.zeros(3))).max() > 1e-3
    assert held.mass_matrix_is_constant  # arm held: M does not depend on (x, y, theta)
