"""What made the plots and the page cheaper, checked for what they must keep: the page's
quaternions equal meshcat's, a log axis reads the same numbers, a saved figure is drawn once
and laid out as ``tight_layout`` lays it out."""

from __future__ import annotations

import io

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from nhplan.viz.meshcat_import import import_meshcat  # noqa: E402

import_meshcat()  # meshcat without its zmq server's DeprecationWarning
from meshcat import transformations as tf  # noqa: E402

from nhplan.viz import plots  # noqa: E402
from nhplan.viz.log_axis import power_label  # noqa: E402
from nhplan.viz.scene import quaternions  # noqa: E402


def _meshcat_xyzw(M):
    w, x, y, z = tf.quaternion_from_matrix(M)
    return np.array([x, y, z, w])


def test_quaternions_match_meshcat_on_random_and_half_turn_rotations():
    rng = np.random.default_rng(7)
    mats = [tf.random_rotation_matrix(rng.random(3)) for _ in range(500)]
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -2, 3]):
        mats += [tf.rotation_matrix(a, axis) for a in (np.pi, np.pi - 1e-9, 1e-12, 2.0)]
    mats.append(np.eye(4))
    q = quaternions(np.array([M[:3, :3] for M in mats]))
    ref = np.array([_meshcat_xyzw(M) for M in mats])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)
    # the same rotation: q or -q (meshcat and we both keep w >= 0; at w = 0 either sign)
    err = np.minimum(np.abs(q - ref).max(axis=1), np.abs(q + ref).max(axis=1))
    assert err.max() < 1e-12
    assert np.all(q[:, 3] >= 0.0)


@pytest.mark.parametrize(
    ("value", "text"),
    [(1e-3, "10\u207b\u00b3"), (1.0, "10\u2070"), (1e5, "10\u2075"),
     (1e-17, "10\u207b\u00b9\u2077"), (2e-5, "2\u00d710\u207b\u2075"),
     (0.5, "5\u00d710\u207b\u00b9"), (0.0, ""), (np.nan, "")],
)  # fmt: skip
def test_power_label_reads_the_value(value, text):
    assert power_label(value) == text


def test_a_saved_figure_is_drawn_once_with_the_tight_layout(monkeypatch):
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(np.arange(10), np.arange(10) ** 2, label="a")
    ax.set_ylabel("a long label to make room for")
    fig.tight_layout()
    laid_out = [a.get_position().bounds for a in fig.axes]
    draws = []
    original = type(fig).draw
    monkeypatch.setattr(type(fig), "draw", lambda self, r: draws.append(1) or original(self, r))
    plots.freeze_layout(fig)
    fig.savefig(io.BytesIO(), format="png", dpi=50)
    assert len(draws) == 1
    np.testing.assert_allclose([a.get_position().bounds for a in fig.axes], laid_out)
    plt.close(fig)


def test_a_constrained_figure_is_laid_out_before_its_one_draw(monkeypatch):
    fig = plt.figure(figsize=(6, 4), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1], [0, 1])
    before = ax.get_position().bounds
    draws = []
    original = type(fig).draw
    monkeypatch.setattr(type(fig), "draw", lambda self, r: draws.append(1) or original(self, r))
    plots.freeze_layout(fig)
    assert ax.get_position().bounds != before  # the engine ran: margins for the tick labels
    fig.savefig(io.BytesIO(), format="png", dpi=50)
    assert len(draws) == 1
    plt.close(fig)


SCRIPT = """
import sys
from nhplan.viz.meshcat_import import pinocchio_meshcat_visualizer
cls = pinocchio_meshcat_visualizer()
quiet = "trimesh" not in sys.modules and "pinocchio.visualize" not in sys.modules
import pinocchio
untouched = not hasattr(pinocchio, "visualize")
from pinocchio.visualize import BaseVisualizer, MeshcatVisualizer  # the package, as usual
print(quiet, untouched, MeshcatVisualizer is cls, issubclass(cls, BaseVisualizer))
"""


def test_pinocchio_meshcat_converter_alone_and_the_package_left_as_it_was():
    import os
    import subprocess
    import sys

    from cli_helpers import ROOT

    proc = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "True", "True", "True"]
