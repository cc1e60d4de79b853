"""Properties (hypothesis, derandomized) of the solver and of run files: random coefficients give
a Jacobian equal to central differences and right inverses (DC and pinv) with ``J J# = I``, the
DC inverse annihilating internal forces; random mutations of a valid run file never raise
anything but an NhplanError, and the command line never exits 3 for them.

(``A(q) G(q) = 0`` and ``F`` symmetric positive semi-definite at random ``q`` are in
test_system_contract.py.)
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml
from conftest import ROOT
from helpers import endpoint_central_differences
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import nhplan
from nhplan import NhplanError
from nhplan.cli import main
from nhplan.config import load_run
from nhplan.endogenous.inverses import right_inverse

URDF = ROOT / "urdf"
PROPERTY = settings(
    derandomize=True,
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

#: (system kind, URDF, q0, coefficient scale): spaces small enough for many examples
SPACES = {
    "pioneer": ("differential_drive", "pioneer2dx.urdf", [1.0, 0.0, math.pi / 4], 1.0),
    "ball": ("rolling_ball", "rolling_ball.urdf", [0, 0, 0, math.pi / 4, math.pi / 2], 1.0),
    "car": ("car", "car.urdf", [0.0, 0.0, 0.0, 0.0], 0.3),
}
_CACHE: dict[str, nhplan.EndogenousSpace] = {}


def space(name: str) -> nhplan.EndogenousSpace:
    if name not in _CACHE:
        kind, urdf, q0, _ = SPACES[name]
        system = nhplan.load_system(URDF / urdf, kind=kind)
        _CACHE[name] = nhplan.EndogenousSpace(
            system, q0, horizon=3.0, basis=nhplan.TrigonometricBasis(1), steps=30
        )
    return _CACHE[name]


@st.composite
def coefficients(draw, name):
    sp = space(name)
    scale = SPACES[name][3]
    values = draw(st.lists(st.floats(-1.0, 1.0), min_size=sp.s, max_size=sp.s).map(np.asarray))
    return scale * values


@pytest.mark.parametrize("name", sorted(SPACES))
@PROPERTY
@given(data=st.data())
def test_random_lambda_jacobian_and_right_inverses(name, data):
    sp = space(name)
    lam = data.draw(coefficients(name))
    ev = sp.evaluate(lam, jacobian=True, metric=True)
    assume(ev.finite)  # the car's bicycle model is defined for |delta| < pi/2 only
    J, R = ev.J, ev.R
    # J equals central differences of the endpoint map (the exact discrete derivative)
    fd = endpoint_central_differences(sp, lam, 1e-6)
    scale = max(1.0, float(np.abs(J).max()))
    assert np.abs(fd - J).max() <= 1e-6 * scale
    for inverse in ("dc", "pinv"):
        inv = right_inverse(J, inverse, R)
        assume(not inv.diagnostics.singular)
        Jsharp = inv.matrix()
        np.testing.assert_allclose(J @ Jsharp, np.eye(sp.r), atol=1e-8)
    # the DC inverse: J R^-1 (I - J^T J#^T) f = 0 for any internal force f (eq. (35))
    dc = right_inverse(J, "dc", R)
    f = data.draw(st.lists(st.floats(-1, 1), min_size=sp.s, max_size=sp.s).map(np.asarray))
    transmitted = J @ dc.solve_weight(f - J.T @ dc.transpose_apply(f))
    assert np.abs(transmitted).max() <= 1e-8 * max(1.0, float(np.abs(f).max()))
    # and it is the R-weighted minimum-norm solution: R J# w is in the row space of J
    w = np.array([0.3, -0.2, 0.1])
    v = dc.apply(w)
    coef = np.linalg.lstsq(J.T, R @ v, rcond=None)[0]
    np.testing.assert_allclose(J.T @ coef, R @ v, atol=1e-8 * max(1.0, np.abs(R @ v).max()))


# -- random mutations of a valid run -----------------------------------------------------------
def valid_run() -> dict:
    return {
        "name": "fuzz",
        "robot": {"urdf": str(URDF / "pioneer2dx.urdf"), "system": "differential_drive"},
        "q0": [0, 0, 0],
        "horizon": 5.0,
        "basis": {"kind": "trigonometric", "harmonics": 1},
        "lambda0": [0.2, 0, 0, 0, 0.1, 0],
        "steps": 20,
        "task": {
            "kind": "plan",
            "goal": [0.5, 0.2, 0.3],
            "inverse": "dc",
            "mode": "fixed",
            "gamma": 0.5,
            "tolerance": 1e-4,
            "max_iterations": 3,
        },
        "output": {"animation": False, "plots": False},
    }


def _paths(node, prefix=()):
    """Every key path (and list index) of a nested run mapping."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=10),
    st.sampled_from(["pi/2", "-2*pi/3", "1e-4", "dc", "pinv", "adaptive", "immobilize", "car",
                     "rolling_ball", "manipulator", "1e400", "pi/0", ""]),
)  # fmt: skip
garbage = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=5), st.dictionaries(st.text(max_size=6), children, max_size=3)
    ),
    max_leaves=8,
)
mutation = st.tuples(st.sampled_from(["drop", "replace", "add key"]), st.integers(0, 10**6),
                     garbage, st.text(min_size=1, max_size=8))  # fmt: skip


def mutate(data: dict, ops) -> dict:
    data = copy.deepcopy(data)
    for op, where, value, new_key in ops:
        paths = _paths(data)
        if not paths:
            break
        path = paths[where % len(paths)]
        parent = data
        for p in path[:-1]:
            parent = parent[p]
        last = path[-1]
        if op == "drop":
            del parent[last]
        elif op == "replace":
            parent[last] = value
        elif isinstance(parent, dict):
            parent[new_key] = value
    return data


def _bounded(cfg) -> bool:
    """A valid mutated run that is cheap enough to execute in the suite."""
    t = cfg.task
    if cfg.output.plots or cfg.output.animation:
        return False
    if t.kind == "immobilize":
        return cfg.steps <= 40 and cfg.basis.harmonics <= 2 and t.options.theta_end <= 1.0
    return cfg.steps <= 200 and cfg.basis.harmonics <= 4 and t.options.max_iterations <= 50


@settings(PROPERTY, max_examples=80)
@given(st.lists(mutation, min_size=1, max_size=3))
def test_mutated_runs_raise_only_nhplan_errors(tmp_path_factory, ops):
    tmp = tmp_path_factory.mktemp("fuzz")
    data = mutate(valid_run(), ops)
    path = tmp / "run.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True))
    try:
        cfg = load_run(path)  # schema + dimensions against the loaded system
    except NhplanError:
        cfg = None
    code = None
    if cfg is None or _bounded(cfg):
        code = main(["run", str(path), "--out", str(tmp / "out"), "--quiet"])
        assert code != 3
        assert code == 2 if cfg is None else code in (0, 1)


@settings(PROPERTY, max_examples=50)
@given(st.integers(0, 10**6), st.text(min_size=1, max_size=12))
def test_corrupted_yaml_text_raises_only_nhplan_errors(tmp_path_factory, where, junk):
    text = yaml.safe_dump(valid_run())
    i = where % (len(text) + 1)
    path = tmp_path_factory.mktemp("fuzz") / "run.yaml"
    path.write_text(text[:i] + junk + text[i:], encoding="utf-8")
    try:
        load_run(path)
    except NhplanError:
        pass
